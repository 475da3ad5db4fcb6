"""
A throw-away local PostgreSQL server for Optuna studies shared by several ``rl_zoo3.train -optimize`` workers.

    python -m zoo_plugin.postgres_server start --data-dir /tmp/oc-pg --port 54329   # prints the storage URL
    python -m rl_zoo3.train --algo option_critic --env CartPole-v1 -optimize --storage "$URL" --study-name oc &
    python -m rl_zoo3.train --algo option_critic --env CartPole-v1 -optimize --storage "$URL" --study-name oc &
    python -m zoo_plugin.postgres_server stop --data-dir /tmp/oc-pg

The server has its own data directory and port, listens on 127.0.0.1 only, trusts local connections (it is for one
machine's or one trusted network's workers, not a production database) and keeps its socket in the data directory.
``initdb`` refuses to run as root: as root, the server runs as the unprivileged system user ``sb3options-pg``, created
on first use. ``start`` also creates Optuna's tables once, so that workers starting at the same moment do not race to
create them. The URL names the psycopg 3 driver explicitly (``postgresql+psycopg://``, installed by the ``tuning``
extra): a bare ``postgresql://`` leaves the driver to SQLAlchemy's default, psycopg 3 from SQLAlchemy 2.1 on but
psycopg2 (not installed) on SQLAlchemy 2.0.

A later ``start`` on the same data directory reuses it: the studies in it survive a stop, so a study can be resumed
by starting the server again and rerunning the same worker commands.
"""

import argparse
import os
import pwd
import shutil
import subprocess
import sys
from pathlib import Path

SERVER_USER = "sb3options-pg"
DEFAULT_PORT = 54329
DEFAULT_DATABASE = "optuna"


def postgres_bin(name: str) -> str:
    """
    :param name: A PostgreSQL server program (``initdb``, ``pg_ctl``)
    :return: Its path: from PATH, else Debian's ``/usr/lib/postgresql/<version>/bin`` (newest version)
    """
    found = shutil.which(name)
    if found:
        return found
    versions = sorted(Path("/usr/lib/postgresql").glob("*/bin"), key=lambda p: int(p.parent.name), reverse=True)
    for folder in versions:
        if (folder / name).exists():
            return str(folder / name)
    raise FileNotFoundError(
        f"{name} not found on PATH nor under /usr/lib/postgresql/*/bin: install PostgreSQL's server "
        "(Debian: apt install postgresql)"
    )


def storage_url(port: int, database: str, user: str) -> str:
    """:return: The SQLAlchemy URL of the server's database, with the psycopg 3 driver."""
    return f"postgresql+psycopg://{user}@127.0.0.1:{port}/{database}"


class LocalPostgres:
    """
    One PostgreSQL server on its own data directory and port, run as an unprivileged user.

    :param data_dir: Data directory (created by :meth:`start` if empty or missing)
    :param port: TCP port on 127.0.0.1
    :param database: Database created for the studies
    """

    def __init__(self, data_dir: str | Path, port: int = DEFAULT_PORT, database: str = DEFAULT_DATABASE):
        if not 1024 <= int(port) <= 65535:
            raise ValueError(f"port must be in [1024, 65535], got {port!r}")
        self.data_dir = Path(data_dir).resolve()
        self.port = int(port)
        self.database = database
        self.user = SERVER_USER if os.geteuid() == 0 else pwd.getpwuid(os.geteuid()).pw_name

    @property
    def url(self) -> str:
        return storage_url(self.port, self.database, self.user)

    def _run(self, *command: str, check: bool = True) -> subprocess.CompletedProcess:
        """Run a server program as the server's user (``runuser`` when we are root)."""
        prefix = ["runuser", "-u", self.user, "--"] if os.geteuid() == 0 else []
        result = subprocess.run([*prefix, *command], capture_output=True, text=True)
        if check and result.returncode != 0:
            raise RuntimeError(f"{' '.join(command)} failed (exit {result.returncode}):\n{result.stdout}{result.stderr}")
        return result

    def _ensure_user(self) -> None:
        if os.geteuid() != 0:
            return
        try:
            pwd.getpwnam(self.user)
        except KeyError:
            subprocess.run(["useradd", "--system", "--no-create-home", "--shell", "/usr/sbin/nologin", self.user], check=True)

    def running(self) -> bool:
        if not (self.data_dir / "PG_VERSION").exists():
            return False
        return self._run(postgres_bin("pg_ctl"), "status", "-D", str(self.data_dir), check=False).returncode == 0

    def start(self, timeout: float = 60.0) -> str:
        """
        Initialise the data directory if needed, start the server, create the database and Optuna's tables.

        :param timeout: Seconds to wait for the server to accept connections
        :return: The storage URL
        """
        self._ensure_user()
        if not (self.data_dir / "PG_VERSION").exists():
            self.data_dir.mkdir(parents=True, exist_ok=True)
            if os.geteuid() == 0:
                shutil.chown(self.data_dir, self.user)
            # The server's user must be able to reach the data directory: its parents need o+x (/tmp/... does)
            self._run(postgres_bin("initdb"), "-D", str(self.data_dir), "-U", self.user, "--auth=trust", "-E", "UTF8")
        if not self.running():
            options = f"-c listen_addresses=127.0.0.1 -p {self.port} -c unix_socket_directories={self.data_dir}"
            log = self.data_dir / "server.log"
            result = self._run(
                postgres_bin("pg_ctl"), "start", "-D", str(self.data_dir), "-l", str(log), "-o", options, "-w",
                "-t", str(int(timeout)), check=False,
            )  # fmt: skip
            if result.returncode != 0:
                tail = log.read_text()[-2000:] if log.exists() else ""
                raise RuntimeError(f"PostgreSQL did not start on port {self.port}:\n{result.stdout}{result.stderr}\n{tail}")
        self._create_database()
        self._create_optuna_tables()
        return self.url

    def _psql(self, sql: str) -> str:
        result = self._run(
            "psql", "-h", str(self.data_dir), "-p", str(self.port), "-U", self.user, "-d", "postgres", "-tAc", sql
        )  # fmt: skip
        return result.stdout.strip()

    def _create_database(self) -> None:
        if self._psql(f"SELECT 1 FROM pg_database WHERE datname = '{self.database}'") != "1":
            self._psql(f'CREATE DATABASE "{self.database}"')

    def _create_optuna_tables(self) -> None:
        import optuna

        # Creating the storage creates the schema; workers created at once would otherwise race to create it
        optuna.storages.RDBStorage(self.url).remove_session()

    def stop(self) -> None:
        """Stop the server (fast shutdown: open transactions are rolled back, committed trials are kept)."""
        if self.running():
            self._run(postgres_bin("pg_ctl"), "stop", "-D", str(self.data_dir), "-m", "fast", "-w")

    def __enter__(self) -> "LocalPostgres":
        self.start()
        return self

    def __exit__(self, *exc_info) -> None:
        self.stop()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("action", choices=["start", "stop", "status", "url"])
    parser.add_argument("--data-dir", type=Path, required=True, help="the server's data directory")
    parser.add_argument("--port", type=int, default=DEFAULT_PORT)
    parser.add_argument("--database", default=DEFAULT_DATABASE)
    args = parser.parse_args()
    server = LocalPostgres(args.data_dir, args.port, args.database)
    if args.action == "start":
        print(server.start())
    elif args.action == "stop":
        server.stop()
    elif args.action == "status":
        running = server.running()
        print("running" if running else "stopped")
        sys.exit(0 if running else 1)
    else:
        print(server.url)


if __name__ == "__main__":
    main()
