"""
Distributed tuning: two literal ``python -m rl_zoo3.train -optimize`` workers at the same time on one Optuna study
stored in a real PostgreSQL server (``zoo_plugin.postgres_server``), as on a cluster where each machine runs the same
command against the same ``--storage``; workers started together on a database created empty, a worker killed
mid-trial, and workers sharing one journal file.
"""

import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pytest

from zoo_plugin.postgres_server import LocalPostgres, postgres_bin, storage_url

N_TRIALS = 2  # per worker
#: One short trial of the literal zoo command, for the tests of starting, killing and sharing workers
ZOO = [
    sys.executable, "-m", "rl_zoo3.train", "--algo", "option_critic", "--env", "CartPole-v1", "-optimize", "--n-jobs",
    "1", "--sampler", "random", "--pruner", "none", "--n-evaluations", "1", "--eval-episodes", "1", "--no-optim-plots",
    "--num-threads", "1", "--verbose", "0", "-f", "logs",
]  # fmt: skip
ZOO_ENV = {**os.environ, "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg", "PYTHONWARNINGS": "ignore"}


def start_worker(folder: Path, *arguments: str, env: dict | None = None) -> subprocess.Popen:
    """One ``rl_zoo3.train -optimize`` worker in a folder of its own."""
    folder.mkdir(parents=True, exist_ok=True)
    return subprocess.Popen(
        [*ZOO, *arguments], cwd=folder, env=env or ZOO_ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )


def empty_database(server: LocalPostgres, name: str) -> str:
    """A database created as a cluster's DBA hands it over: no table in it. :return: its URL"""
    import sqlalchemy

    server._psql(f'CREATE DATABASE "{name}"')
    url = server.url.rsplit("/", 1)[0] + "/" + name
    engine = sqlalchemy.create_engine(url)
    assert sqlalchemy.inspect(engine).get_table_names() == []
    engine.dispose()
    return url


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@pytest.fixture
def server():
    # Under /tmp (not pytest's tmp_path, mode 0700 and root's): the server's unprivileged user must reach its folder
    with tempfile.TemporaryDirectory(prefix="sb3-options-pg-") as folder:
        os.chmod(folder, 0o755)
        with LocalPostgres(Path(folder) / "data", port=free_port(), database="studies") as pg:
            yield pg


def test_server_programs_and_url():
    assert Path(postgres_bin("initdb")).name == "initdb"
    with pytest.raises(FileNotFoundError, match="not_a_postgres_program"):
        postgres_bin("not_a_postgres_program")
    assert storage_url(5432, "db", "me") == "postgresql+psycopg://me@127.0.0.1:5432/db"
    with pytest.raises(ValueError, match="port"):
        LocalPostgres("/tmp/unused", port=80)


def test_two_workers_share_one_postgres_study(server, tmp_path):
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    command = [
        sys.executable, "-m", "rl_zoo3.train", "--algo", "option_critic", "--env", "CartPole-v1", "-optimize",
        "--storage", server.url, "--study-name", "oc-cartpole", "--n-trials", str(N_TRIALS), "--n-jobs", "1",
        "--sampler", "random", "--pruner", "none", "-n", "600", "--n-evaluations", "1", "--eval-episodes", "2",
        "--no-optim-plots", "--num-threads", "1", "--verbose", "0",
    ]  # fmt: skip
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    workers = []
    for index in range(2):  # started together, not one after the other
        folder = tmp_path / f"worker{index}"
        folder.mkdir()
        workers.append(
            subprocess.Popen(
                [*command, "--seed", str(index), "-f", "logs"],
                cwd=folder,
                env=env,
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                text=True,
            )
        )
    outputs = [worker.communicate(timeout=600)[0] for worker in workers]
    for worker, output in zip(workers, outputs, strict=True):
        assert worker.returncode == 0, output[-3000:]

    study = optuna.load_study(study_name="oc-cartpole", storage=server.url)
    trials = study.get_trials(deepcopy=False)
    assert len(trials) == 2 * N_TRIALS
    assert sorted(trial.number for trial in trials) == list(range(2 * N_TRIALS))
    assert all(trial.state == optuna.trial.TrialState.COMPLETE for trial in trials)
    # Each worker's trials, exactly once each: the worker records itself (host:pid) on every trial it runs
    by_worker = sorted(trial.user_attrs["worker"] for trial in trials)
    host = socket.gethostname()
    assert by_worker == sorted(f"{host}:{worker.pid}" for worker in workers for _ in range(N_TRIALS))
    # The flexible cost of the CartPole entry is tuned too: every trial drew its kappa rule and scale
    assert all({"kappa_rule", "flexible_scale", "num_options", "termination_lr_scale"} <= set(t.params) for t in trials)

    # The best trial reads back, and converts to the hyperparameters that `--trial-id` would train with
    from zoo_plugin.sampler import convert_option_critic_params

    best = study.best_trial
    assert best.value == max(trial.value for trial in trials)
    params = convert_option_critic_params(best.params)
    callback_kwargs = params["callback"][0]["sb3_options.DeliberationCostCallback"]
    assert callback_kwargs == {"kappa_rule": best.params["kappa_rule"], "scale": best.params["flexible_scale"]}

    # Stopped and started again, the server still has the study: it can be resumed
    server.stop()
    assert not server.running()
    server.start()
    assert len(optuna.load_study(study_name="oc-cartpole", storage=server.url).trials) == 2 * N_TRIALS


def test_server_refuses_a_busy_port(server, tmp_path):
    folder = Path(tempfile.mkdtemp(prefix="sb3-options-pg-"))
    os.chmod(folder, 0o755)
    try:
        with pytest.raises(RuntimeError, match=f"did not start on port {server.port}"):
            LocalPostgres(folder / "data", port=server.port).start(timeout=20)
    finally:
        subprocess.run(["rm", "-rf", str(folder)], check=True)


def test_tune_selects_exports_and_accounts_for_cut_trials(tmp_path, monkeypatch):
    import importlib.util
    import json

    import optuna

    spec = importlib.util.spec_from_file_location("tune", Path(__file__).parents[1] / "benchmarks" / "tune.py")
    tune = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tune)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    url = f"sqlite:///{tmp_path / 'study.db'}"
    study = optuna.create_study(study_name="s", storage=url, direction="maximize")
    params = {"one_minus_gamma": 0.01, "one_minus_gae_lambda": 0.05, "kappa_rule": "duration", "flexible_scale": 0.3}
    distributions = {
        "one_minus_gamma": optuna.distributions.FloatDistribution(0.0001, 0.03, log=True),
        "one_minus_gae_lambda": optuna.distributions.FloatDistribution(0.0001, 0.3, log=True),
        "kappa_rule": optuna.distributions.CategoricalDistribution(["duration", "reselect", "literal"]),
        "flexible_scale": optuna.distributions.FloatDistribution(0.01, 3.0, log=True),
    }
    for curve in ([100.0, 500.0, 500.0], [500.0, 500.0, 500.0], [300.0, 400.0, 480.0]):
        trial = optuna.trial.create_trial(
            params=params, distributions=distributions, value=curve[-1], intermediate_values=dict(enumerate(curve))
        )
        study.add_trial(trial)
    study.ask()  # a trial that a killed worker left RUNNING
    # The same final value: the trial that got there first is selected
    assert tune.select_trial(study).number == 1
    assert tune.fail_orphaned_trials(url, "s") == 1
    assert [t.state.name for t in study.trials] == ["COMPLETE"] * 3 + ["FAIL"]
    assert tune.fail_orphaned_trials(url, "missing-study") == 0

    summary = tune.export_study(url, "s", tmp_path / "out")
    copy = optuna.load_study(study_name="s", storage=f"sqlite:///{tmp_path / 'out' / 's.db'}")
    assert len(copy.trials) == 4 and copy.best_value == 500.0
    assert summary["states"] == {"COMPLETE": 3, "FAIL": 1} and summary["selected_trial"] == 1
    assert json.loads((tmp_path / "out" / "s.json").read_text())["selected_entry"]["callback"] == repr(
        [{"sb3_options.DeliberationCostCallback": {"kappa_rule": "duration", "scale": 0.3}}]
    )
    assert (tmp_path / "out" / "s_trials.csv").read_text().count("\n") == 5
    # A new machine: the committed copy goes into an empty server before the workers start
    empty = f"sqlite:///{tmp_path / 'server.db'}"
    assert tune.restore_study(empty, "s", tmp_path / "out")
    assert len(optuna.load_study(study_name="s", storage=empty).trials) == 4
    assert not tune.restore_study(empty, "s", tmp_path / "out")  # already there
    # When the script starts, a trial cut by an earlier run is queued again too, with its parameters
    cut = study.ask({"flexible_scale": distributions["flexible_scale"]})
    assert tune.fail_orphaned_trials(url, "s", retry=True) == 1
    assert [t.state.name for t in study.trials[-2:]] == ["FAIL", "WAITING"]
    assert study.trials[-1].params == cut.params and study.trials[-1].system_attrs["failed_trial"] == cut.number


def test_candidate_entry_is_what_the_trial_trained(tmp_path):
    """The selected trial written as a zoo entry gives, once the zoo has read it, the trial's constructor arguments."""
    import argparse
    import importlib.util

    import yaml
    from rl_zoo3.exp_manager import ExperimentManager

    from sb3_options import DeliberationCostCallback
    from zoo_plugin.sampler import convert_option_critic_params

    spec = importlib.util.spec_from_file_location("tune", Path(__file__).parents[1] / "benchmarks" / "tune.py")
    tune = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tune)
    params = {
        "kappa_rule": "literal", "flexible_scale": 0.13, "batch_size_pow": 6, "n_steps_pow": 11, "one_minus_gamma": 0.004,
        "one_minus_gae_lambda": 0.016, "learning_rate": 0.0017, "lr_schedule": "linear", "ent_coef": 0.0012,
        "clip_range": 0.2, "n_epochs": 20, "max_grad_norm": 1.3, "net_arch": "shared_small", "activation_fn": "tanh",
        "num_options": 8, "epsilon": 0.06, "epsilon_schedule": "linear", "termination_coef": 1.5,
        "termination_lr_scale": 0.62,
    }  # fmt: skip
    command = "python -m rl_zoo3.train --algo option_critic -optimize -n 1000 -params n_envs:4 -f logs"
    summary = {"study": "s", "selected_trial": 3, "trials": 5, "states": {"COMPLETE": 5}, "selected_params": params}
    path = tune.write_candidate({**summary, "command": command}, "LunarLander-v3", tmp_path)
    assert path == tmp_path / "s.yml" and "trial 3 of the Optuna study s" in path.read_text()
    entry = yaml.safe_load(path.read_text())["LunarLander-v3"]
    assert entry["n_envs"] == 4 and entry["intra_option_policies"] is True  # the study's -params; the rest of the entry

    # --trial: another trial of the study's SQLite copy, in a file of its own
    import optuna

    (tmp_path / "studies").mkdir()
    study = optuna.create_study(study_name="s", storage=f"sqlite:///{tmp_path / 'studies' / 's.db'}", direction="maximize")
    choices = optuna.distributions.CategoricalDistribution([5, 10, 20])
    for n_epochs in (5, 10):
        study.add_trial(
            optuna.trial.create_trial(params={"n_epochs": n_epochs}, distributions={"n_epochs": choices}, value=n_epochs)
        )
    other = tune.write_candidate({**summary, "command": command}, "LunarLander-v3", tmp_path, trial=1)
    assert other == tmp_path / "s-trial1.yml" and "trial 1 of the Optuna study s" in other.read_text()
    assert "selected trial, 3, is in s.yml" in other.read_text()
    assert yaml.safe_load(other.read_text())["LunarLander-v3"]["n_epochs"] == 10

    exp = ExperimentManager(argparse.Namespace(), "option_critic", "LunarLander-v3", str(tmp_path / "logs"), config=str(path))
    hyperparams, _ = exp.read_hyperparameters()
    hyperparams, _, callbacks, _ = exp._preprocess_hyperparams(hyperparams)
    expected = convert_option_critic_params(params)
    [cost] = [callback for callback in callbacks if isinstance(callback, DeliberationCostCallback)]
    assert (cost.cost_kwargs["kappa_rule"], cost.cost_kwargs["scale"]) == ("literal", 0.13)
    for key, value in expected.items():
        if key == "callback":
            continue
        if callable(value) or callable(hyperparams[key]):  # schedules (the zoo makes clip_range one)
            schedule = value if callable(value) else lambda _, value=value: value
            assert [hyperparams[key](p) for p in (1.0, 0.5, 0.0)] == [schedule(p) for p in (1.0, 0.5, 0.0)], key
        else:
            assert hyperparams[key] == value, key


def test_workers_started_together_on_an_empty_database(server, tmp_path):
    import optuna
    import sqlalchemy

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    url = empty_database(server, "empty")
    arguments = ["--storage", url, "--study-name", "s", "--n-trials", "1", "-n", "256"]
    workers = [start_worker(tmp_path / f"worker{index}", *arguments, "--seed", str(index)) for index in range(3)]
    outputs = [worker.communicate(timeout=300)[0] for worker in workers]
    for worker, output in zip(workers, outputs, strict=True):
        assert worker.returncode == 0, output[-3000:]
    trials = optuna.load_study(study_name="s", storage=url).trials
    assert [trial.state.name for trial in trials] == ["COMPLETE"] * 3
    # The literal command records heartbeats: every trial beat while it ran
    engine = sqlalchemy.create_engine(url)
    with engine.connect() as connection:
        beating = connection.execute(sqlalchemy.text("SELECT count(DISTINCT trial_id) FROM trial_heartbeats")).scalar()
    engine.dispose()
    assert beating == 3


def test_a_killed_workers_trial_is_failed_and_retried(server, tmp_path):
    """
    A worker killed (SIGKILL) mid-trial; another started right after, with a trial count: once the grace period has
    passed, the killed trial is FAIL, its retry COMPLETE, and no trial is left RUNNING or WAITING.
    """
    import optuna
    import sqlalchemy
    from optuna.trial import TrialState

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    interval, grace = 1, 3
    env = {**ZOO_ENV, "SB3_OPTIONS_HEARTBEAT": str(interval), "SB3_OPTIONS_HEARTBEAT_GRACE": str(grace)}
    url = empty_database(server, "killed")
    study_arguments = ["--storage", url, "--study-name", "s"]
    victim = start_worker(tmp_path / "victim", *study_arguments, "--n-trials", "1", "-n", "1000000", env=env)
    engine = sqlalchemy.create_engine(url)

    def query(sql: str, **params) -> list:
        try:
            with engine.connect() as connection:
                return list(connection.execute(sqlalchemy.text(sql), params))
        except sqlalchemy.exc.ProgrammingError:  # no table yet: the victim has not created the schema
            return []

    deadline = time.time() + 120
    while not (beating := query("SELECT trial_id FROM trials JOIN trial_heartbeats USING (trial_id) WHERE state = 'RUNNING'")):
        assert victim.poll() is None and time.time() < deadline, victim.communicate()[0][-3000:]
        time.sleep(0.2)
    [(trial_id,)] = beating
    time.sleep(1.5 * interval)  # training, and beating
    victim.send_signal(signal.SIGKILL)
    killed_at = time.time()
    victim.communicate()
    failed_at: list[float] = []

    def watch() -> None:  # when the killed trial turns FAIL
        while not failed_at and time.time() < killed_at + 120:
            if query("SELECT state FROM trials WHERE trial_id = :id", id=trial_id) == [("FAIL",)]:
                failed_at.append(time.time())
            time.sleep(0.1)

    watcher = threading.Thread(target=watch)
    watcher.start()
    arguments = [*study_arguments, "--max-total-trials", "2", "--n-trials", "2", "-n", "256"]
    survivor = start_worker(tmp_path / "survivor", *arguments, env=env)
    output = survivor.communicate(timeout=300)[0]
    watcher.join()
    engine.dispose()
    assert survivor.returncode == 0, output[-3000:]

    trials = optuna.load_study(study_name="s", storage=url).trials
    assert [trial.state for trial in trials].count(TrialState.FAIL) == 1 and trials[0].state == TrialState.FAIL
    assert [trial.state for trial in trials[1:]] == [TrialState.COMPLETE] * 2  # --max-total-trials 2 finished trials
    [retry] = [trial for trial in trials if trial.system_attrs.get("failed_trial") == 0]
    assert retry.params == trials[0].params and retry.user_attrs["worker"].endswith(f":{survivor.pid}")
    # Failed once the grace period had passed since its last heartbeat, not before, by the first worker to look
    assert failed_at and grace - interval <= failed_at[0] - killed_at <= 90, failed_at
    print(f"killed trial failed {failed_at[0] - killed_at:.1f} s after the kill (grace {grace} s)")


def test_workers_share_one_journal_file(tmp_path):
    """The zoo's other cluster storage: Optuna's journal file, shared by workers started together."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    journal = tmp_path / "studies" / "study.log"
    arguments = ["--storage", str(journal), "--study-name", "s", "--n-trials", "1", "-n", "256"]
    workers = [start_worker(tmp_path / f"worker{index}", *arguments, "--seed", str(index)) for index in range(2)]
    outputs = [worker.communicate(timeout=300)[0] for worker in workers]
    for worker, output in zip(workers, outputs, strict=True):
        assert worker.returncode == 0, output[-3000:]
    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(journal)))
    trials = optuna.load_study(study_name="s", storage=storage).trials
    assert sorted(trial.number for trial in trials) == [0, 1]
    assert [trial.state.name for trial in trials] == ["COMPLETE"] * 2
    assert sorted(trial.user_attrs["worker"].rsplit(":", 1)[1] for trial in trials) == sorted(str(w.pid) for w in workers)


def test_tune_runs_its_workers_through_the_executor(server, tmp_path):
    """benchmarks/tune.py on a study database of its --storage: its workers are submitit jobs (local processes here)."""
    url = empty_database(server, "tune")
    command = [
        sys.executable, str(Path(__file__).parents[1] / "benchmarks" / "tune.py"), "--env", "CartPole-v1", "--study", "t",
        "--trials", "2", "--workers", "2", "-n", "256", "--n-evaluations", "1", "--eval-episodes", "1", "--storage", url,
        "--output-dir", str(tmp_path / "out"), "--runs-dir", str(tmp_path / "runs"),
    ]  # fmt: skip
    result = subprocess.run(command, capture_output=True, text=True, timeout=300, env=ZOO_ENV)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert result.stdout.count("worker ") >= 2 and "submitit" in result.stdout
    summary = json.loads((tmp_path / "out" / "studies" / "t.json").read_text())
    assert summary["trials"] == 2 and summary["states"] == {"COMPLETE": 2}
    assert "-m rl_zoo3.train --algo option_critic" in summary["command"]  # each job ran the literal zoo command
    assert (tmp_path / "out" / "t.yml").exists()
    assert server.running()  # an external --storage: the script leaves its server alone
