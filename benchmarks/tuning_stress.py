"""
Workers started at the same moment on a database created empty: N literal zoo workers

    python -m rl_zoo3.train --algo option_critic --env CartPole-v1 -optimize --storage URL --study-name s ...

started together (one short trial each) on a fresh, empty PostgreSQL database of a local server
(``zoo_plugin.postgres_server``), repeated; each repetition records the workers' exit codes, the error of any worker
that crashed and the states of the study's trials. Writes benchmarks/results/tuning_stress.json (with ``--baseline``,
tuning_stress_baseline.json: the zoo without sb3-options, ``SB3_OPTIONS_ZOO_HOOK=0`` and ``--algo a2c``, whose
workers create the schema with Optuna's own storage). ``--kill`` measures a dead worker instead, with the default
heartbeat settings: a worker killed with SIGKILL mid-trial, another started ``--wait`` seconds later (three trials),
and when the killed trial turned FAIL (tuning_stress_kill.json).

    python benchmarks/tuning_stress.py --repetitions 20 --workers 3
    python benchmarks/tuning_stress.py --repetitions 20 --workers 3 --baseline
    python benchmarks/tuning_stress.py --kill --repetitions 2
"""

import argparse
import json
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RESULTS = Path(__file__).parent / "results"


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def table_count(url: str) -> int:
    import sqlalchemy

    engine = sqlalchemy.create_engine(url)
    try:
        return len(sqlalchemy.inspect(engine).get_table_names())
    finally:
        engine.dispose()


def crash_line(output: str) -> str | None:
    """The exception that ended a worker (the last ``module.Error: message`` line after a traceback), if one did."""
    lines = output.splitlines()
    if not any(line.startswith("Traceback") for line in lines):
        return None
    errors = [line for line in lines if re.match(r"[A-Za-z_][\w.]*(Error|Exception|Interrupt|Exit)\b", line)]
    return errors[-1][:300] if errors else "Traceback"


def empty_database(server, name: str) -> str:
    """:return: The URL of a new database of the server, with no table in it (as a cluster's DBA hands it over)"""
    server._psql(f'CREATE DATABASE "{name}"')
    return server.url.rsplit("/", 1)[0] + "/" + name


def zoo_command(url: str, algo: str, steps: int, trials: int) -> list[str]:
    """The literal zoo worker: one study ``s`` on ``url``, ``trials`` trials of ``steps`` steps."""
    return [
        sys.executable, "-m", "rl_zoo3.train", "--algo", algo, "--env", "CartPole-v1", "-optimize", "--storage", url,
        "--study-name", "s", "--n-trials", str(trials), "--n-jobs", "1", "--sampler", "random", "--pruner", "none",
        "-n", str(steps), "--n-evaluations", "1", "--eval-episodes", "1", "--no-optim-plots", "--num-threads", "1",
        "--verbose", "0", "-f", "logs",
    ]  # fmt: skip


def zoo_env(baseline: bool = False) -> dict[str, str]:
    """The workers' environment: the heartbeat settings left at their defaults."""
    env = {
        key: value for key, value in os.environ.items() if not key.startswith(("SB3_OPTIONS_HEARTBEAT", "SB3_OPTIONS_TRIAL"))
    }
    env.update(OMP_NUM_THREADS="1", MPLBACKEND="Agg", PYTHONWARNINGS="ignore")
    if baseline:
        env["SB3_OPTIONS_ZOO_HOOK"] = "0"
    return env


def repetition(server, index: int, args: argparse.Namespace, folder: Path) -> dict:
    """One start: a new empty database, ``args.workers`` workers started together, their outcome."""
    import optuna

    url = empty_database(server, f"stress{index}")
    tables_before = table_count(url)
    command = zoo_command(url, "a2c" if args.baseline else "option_critic", args.steps, 1)
    env = zoo_env(args.baseline)
    started = time.time()
    workers = []
    for worker in range(args.workers):  # together: nothing between the starts
        cwd = folder / f"rep{index}" / f"worker{worker}"
        cwd.mkdir(parents=True)
        seeded = [*command, "--seed", str(worker)]
        workers.append(subprocess.Popen(seeded, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True))
    try:
        outputs = [worker.communicate(timeout=args.timeout)[0] for worker in workers]
    finally:
        for worker in workers:  # none is left running when the script stops
            if worker.poll() is None:
                worker.kill()
    codes = [worker.returncode for worker in workers]
    states: dict[str, int] = {}
    try:
        for trial in optuna.load_study(study_name="s", storage=url).trials:
            states[trial.state.name] = states.get(trial.state.name, 0) + 1
    except Exception as exc:  # no study: every worker crashed before creating it
        states = {"no study": 1, "error": repr(exc)[:200]}
    return {
        "repetition": index,
        "tables_before": tables_before,
        "exit_codes": codes,
        "crashed": sum(code != 0 for code in codes),
        "errors": [line for line in (crash_line(output) for output in outputs) if line],
        "trial_states": states,
        "seconds": round(time.time() - started, 1),
    }


def kill_repetition(server, index: int, args: argparse.Namespace, folder: Path) -> dict:
    """
    A worker killed (SIGKILL) ``args.kill_after`` seconds into its trial, another started ``args.wait`` seconds later,
    both with the default heartbeat settings: when the killed trial turned FAIL, and the study's trials at the end.
    """
    import optuna
    import sqlalchemy

    url = empty_database(server, f"kill{index}")
    engine = sqlalchemy.create_engine(url)

    def query(sql: str, **params) -> list:
        try:
            with engine.connect() as connection:
                return list(connection.execute(sqlalchemy.text(sql), params))
        except sqlalchemy.exc.ProgrammingError:  # no table yet
            return []

    (folder / f"kill{index}" / "victim").mkdir(parents=True)
    (folder / f"kill{index}" / "survivor").mkdir(parents=True)
    victim = subprocess.Popen(
        zoo_command(url, "option_critic", 10**7, 1), cwd=folder / f"kill{index}" / "victim", env=zoo_env(),
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        while not (beating := query("SELECT trial_id FROM trials JOIN trial_heartbeats USING (trial_id)")):
            time.sleep(0.2)
        time.sleep(args.kill_after)
    finally:
        victim.kill()
        victim.wait()
    killed_at = time.time()
    [(trial_id,)] = beating
    state = "SELECT state FROM trials WHERE trial_id = :id"
    time.sleep(args.wait)
    state_before_survivor = query(state, id=trial_id)[0][0]
    started = time.time()
    survivor = subprocess.Popen(
        zoo_command(url, "option_critic", args.steps, 3), cwd=folder / f"kill{index}" / "survivor", env=zoo_env(),
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    failed_at = None
    while survivor.poll() is None:
        if failed_at is None and query(state, id=trial_id) == [("FAIL",)]:
            failed_at = time.time()
        time.sleep(0.1)
    output = survivor.communicate()[0]
    engine.dispose()
    trials = optuna.load_study(study_name="s", storage=url).trials
    return {
        "repetition": index,
        "killed_after_seconds_of_heartbeats": args.kill_after,
        "survivor_started_seconds_after_kill": round(started - killed_at, 1),
        "killed_trial_state_before_survivor": state_before_survivor,
        "killed_trial_failed_seconds_after_kill": None if failed_at is None else round(failed_at - killed_at, 1),
        "killed_trial_failed_seconds_after_survivor_start": None if failed_at is None else round(failed_at - started, 1),
        "survivor_exit_code": survivor.returncode,
        "survivor_error": crash_line(output),
        "trials": [
            {"number": t.number, "state": t.state.name, "retry_of": t.system_attrs.get("failed_trial")} for t in trials
        ],
        "left_running_or_waiting": sum(t.state.name in ("RUNNING", "WAITING") for t in trials),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repetitions", type=int, default=20)
    parser.add_argument("--workers", type=int, default=3, help="workers started together on each empty database")
    parser.add_argument("--steps", type=int, default=256, help="steps of each worker's one trial")
    parser.add_argument("--timeout", type=float, default=600, help="seconds a repetition's workers may take")
    parser.add_argument("--baseline", action="store_true", help="the zoo without sb3-options (A2C, hook off)")
    parser.add_argument(
        "--kill", action="store_true", help="instead: a worker killed mid-trial, another started --wait seconds later"
    )
    parser.add_argument("--kill-after", type=float, default=5.0, help="with --kill: seconds into the trial")
    parser.add_argument("--wait", type=float, default=150.0, help="with --kill: seconds (the default grace period: 120)")
    parser.add_argument("--output", type=Path, help="default: benchmarks/results/tuning_stress[_baseline|_kill].json")
    args = parser.parse_args()
    name = "tuning_stress_kill" if args.kill else "tuning_stress_baseline" if args.baseline else "tuning_stress"
    output = args.output or RESULTS / f"{name}.json"

    import optuna
    import sqlalchemy

    from zoo_plugin.postgres_server import LocalPostgres

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    # Stopped with SIGTERM, the script stops its server and removes its folder on the way out, as on Ctrl-C
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    records = []
    # Under /tmp, readable by all: as root the server runs as an unprivileged user that must reach its folder
    with tempfile.TemporaryDirectory(prefix="sb3-options-stress-") as folder:
        os.chmod(folder, 0o755)
        with LocalPostgres(Path(folder) / "data", port=free_port(), database="unused") as server:
            for index in range(args.repetitions):
                records.append((kill_repetition if args.kill else repetition)(server, index, args, Path(folder)))
                print(json.dumps(records[-1]), flush=True)
    if args.kill:
        result = {"command": " ".join([Path(sys.argv[0]).as_posix(), *sys.argv[1:]]), "records": records}
        result["versions"] = {"optuna": optuna.__version__, "sqlalchemy": sqlalchemy.__version__}
        output.write_text(json.dumps(result, indent=2) + "\n")
        return
    starts_without_crash = sum(record["crashed"] == 0 for record in records)
    complete = sum(record["trial_states"].get("COMPLETE", 0) == args.workers for record in records)
    result = {
        "command": " ".join([Path(sys.argv[0]).as_posix(), *sys.argv[1:]]),
        "zoo": "without sb3-options (a2c, SB3_OPTIONS_ZOO_HOOK=0)" if args.baseline else "with sb3-options (option_critic)",
        "versions": {"optuna": optuna.__version__, "sqlalchemy": sqlalchemy.__version__},
        "workers": args.workers,
        "repetitions": args.repetitions,
        "starts_without_crash": starts_without_crash,
        "workers_crashed": sum(record["crashed"] for record in records),
        "starts_with_every_trial_complete": complete,
        "records": records,
    }
    output.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps({key: value for key, value in result.items() if key != "records"}, indent=2))


if __name__ == "__main__":
    main()
