"""The study storage of the zoo's ``-optimize`` (``zoo_plugin.study_storage``) on SQLite: settings, heartbeats, retries."""

import datetime

import optuna
import pytest
import sqlalchemy
from optuna.trial import TrialState

from zoo_plugin import study_storage
from zoo_plugin.study_storage import HeartbeatSettings, heartbeat_settings

# A trial asked for by hand (as the tests do) has no heartbeat thread: Optuna warns about it
pytestmark = pytest.mark.filterwarnings("ignore:Heartbeat of storage:UserWarning")
COUNTED = (TrialState.COMPLETE, TrialState.RUNNING, TrialState.PRUNED)  # what the zoo's --max-total-trials counts


@pytest.fixture(autouse=True)
def quiet():
    optuna.logging.set_verbosity(optuna.logging.WARNING)


def age_heartbeat(url: str, trial_id: int, seconds: float = 3600.0) -> None:
    """Date the trial's last heartbeat ``seconds`` back, as if its worker had died then."""
    engine = sqlalchemy.create_engine(url)
    old = datetime.datetime.now(datetime.timezone.utc).replace(tzinfo=None) - datetime.timedelta(seconds=seconds)
    with engine.begin() as connection:
        connection.execute(
            sqlalchemy.text("UPDATE trial_heartbeats SET heartbeat = :old WHERE trial_id = :id"), {"old": old, "id": trial_id}
        )
    engine.dispose()


def running_trial(study: optuna.Study) -> optuna.trial.Trial:
    """A trial that a worker started, with its first heartbeat, as Optuna's optimize loop does."""
    trial = study.ask({"x": optuna.distributions.FloatDistribution(0.0, 1.0)})
    study._storage.record_heartbeat(trial._trial_id)
    return trial


def test_settings_from_the_environment():
    assert heartbeat_settings({}) == HeartbeatSettings(interval=60, grace=120, retries=1)
    assert heartbeat_settings({"SB3_OPTIONS_HEARTBEAT": "5"}) == HeartbeatSettings(interval=5, grace=10, retries=1)
    custom = {"SB3_OPTIONS_HEARTBEAT": "2", "SB3_OPTIONS_HEARTBEAT_GRACE": "7", "SB3_OPTIONS_TRIAL_RETRIES": "0"}
    assert heartbeat_settings(custom) == HeartbeatSettings(interval=2, grace=7, retries=0)
    for off in ("0", "off", "OFF"):
        assert heartbeat_settings({"SB3_OPTIONS_HEARTBEAT": off}).interval is None
    with pytest.raises(ValueError, match="must exceed"):
        heartbeat_settings({"SB3_OPTIONS_HEARTBEAT": "10", "SB3_OPTIONS_HEARTBEAT_GRACE": "10"})
    with pytest.raises(ValueError, match="whole number"):
        heartbeat_settings({"SB3_OPTIONS_HEARTBEAT": "1.5"})
    with pytest.raises(ValueError, match="at least 0"):
        heartbeat_settings({"SB3_OPTIONS_TRIAL_RETRIES": "-1"})


def test_storage_kinds(tmp_path):
    url = f"sqlite:///{tmp_path / 'study.db'}"
    storage = study_storage.cluster_storage(url, HeartbeatSettings(interval=3, grace=9, retries=2))
    assert isinstance(storage, study_storage.ClusterRDBStorage)
    assert (storage.heartbeat_interval, storage.grace_period) == (3, 9)
    assert storage.get_heartbeat_interval() == 3
    off = study_storage.cluster_storage(url, HeartbeatSettings(interval=None, grace=None))
    assert off.get_heartbeat_interval() is None
    journal = str(tmp_path / "study.log")
    assert study_storage.cluster_storage(journal) == journal  # the zoo opens journal files itself
    assert study_storage.cluster_storage(None) is None


def test_lost_creation_race_is_retried_and_other_errors_are_not(tmp_path, monkeypatch):
    url = f"sqlite:///{tmp_path / 'study.db'}"
    calls = []
    original = study_storage.ClusterRDBStorage.__init__

    def racing_init(self, *args, **kwargs):
        calls.append(1)
        if len(calls) < 3:  # another worker created the schema first, twice
            raise sqlalchemy.exc.ProgrammingError("CREATE TABLE studies", {}, Exception('relation "studies" already exists'))
        original(self, *args, **kwargs)

    monkeypatch.setattr(study_storage.ClusterRDBStorage, "__init__", racing_init)
    assert isinstance(study_storage.create_rdb_storage(url, HeartbeatSettings()), study_storage.ClusterRDBStorage)
    assert len(calls) == 3

    def refused(self, *args, **kwargs):
        calls.append(1)
        raise sqlalchemy.exc.OperationalError("connect", {}, Exception("password authentication failed"))

    calls.clear()
    monkeypatch.setattr(study_storage.ClusterRDBStorage, "__init__", refused)
    with pytest.raises(sqlalchemy.exc.OperationalError, match="password"):
        study_storage.create_rdb_storage(url, HeartbeatSettings())
    assert len(calls) == 1


def test_heartbeat_survives_a_database_error(tmp_path, caplog, monkeypatch):
    storage = study_storage.create_rdb_storage(f"sqlite:///{tmp_path / 'study.db'}", HeartbeatSettings(1, 3, 1))

    def server_gone(self, trial_id: int) -> None:
        raise sqlalchemy.exc.OperationalError("UPDATE trial_heartbeats", {}, Exception("server closed the connection"))

    monkeypatch.setattr(optuna.storages.RDBStorage, "record_heartbeat", server_gone)
    storage.record_heartbeat(0)  # logged, not raised: the heartbeat thread goes on to the next beat
    assert "Heartbeat of trial id 0 not recorded" in caplog.text


def test_a_dead_trial_is_failed_and_retried_once(tmp_path):
    url = f"sqlite:///{tmp_path / 'study.db'}"
    settings = HeartbeatSettings(interval=1, grace=5, retries=1)
    study = study_storage.create_study(storage=url, study_name="s", direction="maximize")
    storage = study._storage

    dead = running_trial(study)
    study_storage.fail_stale_trials(study)
    assert study.trials[0].state == TrialState.RUNNING  # beating within the grace period: alive

    age_heartbeat(url, dead._trial_id)
    # A worker that starts later fails it as it creates the study, and queues it again with the same parameters
    study = study_storage.create_study(
        storage=study_storage.cluster_storage(url, settings), study_name="s", load_if_exists=True
    )
    assert [t.state for t in study.trials] == [TrialState.FAIL, TrialState.WAITING]
    assert study.trials[1].params == study.trials[0].params
    assert study.trials[1].system_attrs["failed_trial"] == 0

    # The retry dies too: failed, and not queued again (one retry)
    retry = study.ask()
    assert retry.number == 1 and retry.params == dead.params
    storage.record_heartbeat(retry._trial_id)
    age_heartbeat(url, retry._trial_id)
    study_storage.fail_stale_trials(study)
    assert [t.state for t in study.trials] == [TrialState.FAIL, TrialState.FAIL]


def test_a_trial_count_leaves_no_dead_trial_behind(tmp_path, monkeypatch):
    """
    With --max-total-trials the zoo counts RUNNING trials: a dead one found after a worker's trial is failed before the
    count, so the worker runs its retry in its place instead of stopping with the dead trial still RUNNING.
    """
    monkeypatch.setenv("SB3_OPTIONS_HEARTBEAT", "1")
    monkeypatch.setenv("SB3_OPTIONS_HEARTBEAT_GRACE", "5")
    url = f"sqlite:///{tmp_path / 'study.db'}"
    study = study_storage.create_study(storage=url, study_name="s", direction="maximize")
    dead = running_trial(study)

    def objective(trial: optuna.Trial) -> float:
        if trial.number == 1:  # the other worker dies while this trial runs
            age_heartbeat(url, dead._trial_id)
        return trial.suggest_float("x", 0.0, 1.0)

    study.optimize(objective, callbacks=[study_storage.MaxTrialsCallback(2, states=COUNTED)])
    assert [t.state for t in study.trials] == [TrialState.FAIL, TrialState.COMPLETE, TrialState.COMPLETE]
    assert study.trials[2].system_attrs["failed_trial"] == 0 and study.trials[2].params == dead.params

    # Without a trial count (--n-trials), Optuna's own check before each trial runs the retry at once
    study = study_storage.create_study(storage=url, study_name="n", direction="maximize")
    dead = running_trial(study)
    age_heartbeat(url, dead._trial_id)
    study.optimize(lambda trial: trial.suggest_float("x", 0.0, 1.0), n_trials=1)
    assert [t.state for t in study.trials] == [TrialState.FAIL, TrialState.COMPLETE]
    assert study.trials[1].params == dead.params


def test_the_zoo_creates_its_study_through_the_storage():
    import rl_zoo3.exp_manager as exp_manager

    assert exp_manager.optuna.create_study is study_storage.create_study
    assert exp_manager.MaxTrialsCallback is study_storage.MaxTrialsCallback
    assert exp_manager.optuna.TrialPruned is optuna.TrialPruned  # the rest is Optuna's
    study_storage.patch_study_creation(exp_manager)  # idempotent
    assert exp_manager.optuna._module is optuna
