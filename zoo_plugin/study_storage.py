"""
Optuna storages that a study shared by many ``rl_zoo3.train -optimize`` workers can rely on: workers started at the
same moment on a database that has no tables yet, workers killed mid-trial, studies resumed later.

The zoo passes ``--storage`` to ``optuna.create_study`` as it is. With sb3-options installed, a database URL (any
``--storage`` but a ``.log`` journal file) becomes a :class:`ClusterRDBStorage` built by :func:`cluster_storage`,
for every algorithm of the zoo:

- the schema is created once: under a PostgreSQL advisory lock on the study database (workers wait for each other
  for the fraction of a second it takes), and on any database, a worker that loses a race to create a table or type
  builds its storage again (:func:`create_rdb_storage`);
- every running trial records a heartbeat (Optuna's ``heartbeat_interval``), and a trial whose heartbeat is older
  than the grace period (its worker was killed: SIGKILL, out of memory, a node lost, a scheduler's time limit) is
  marked FAIL and queued again with the same parameters, at most ``SB3_OPTIONS_TRIAL_RETRIES`` times
  (:class:`optuna.storages.RetryHeartbeatStaleTrialCallback`), by the next worker that starts a trial or starts at
  all. A trial that raises (or is stopped with Ctrl-C) is FAIL as before and is not retried.

Environment variables, read by each worker when it creates the storage:

- ``SB3_OPTIONS_HEARTBEAT``: seconds between heartbeats (default 60); ``0`` or ``off`` turns heartbeats off, and
  with them the failing and retrying of trials whose worker died;
- ``SB3_OPTIONS_HEARTBEAT_GRACE``: seconds without a heartbeat after which a running trial counts as dead (default
  twice the interval; it must exceed the interval);
- ``SB3_OPTIONS_TRIAL_RETRIES``: how many times a trial whose worker died is run again (default 1; 0: never).
"""

import contextlib
import hashlib
import inspect
import logging
import os
import random
import time
import warnings
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import optuna
import sqlalchemy
from optuna.storages import RDBStorage

from zoo_plugin.module_proxy import ModuleWith

HEARTBEAT_VAR = "SB3_OPTIONS_HEARTBEAT"
GRACE_VAR = "SB3_OPTIONS_HEARTBEAT_GRACE"
RETRIES_VAR = "SB3_OPTIONS_TRIAL_RETRIES"
DEFAULT_INTERVAL = 60
DEFAULT_RETRIES = 1
#: Advisory lock key of schema creation: one 64-bit number, the same in every worker (PostgreSQL scopes it to the database)
SCHEMA_LOCK_KEY = int.from_bytes(hashlib.sha256(b"optuna schema creation").digest()[:8], "big", signed=True)
#: Attempts at building the storage when another worker creates the same schema at the same moment
CREATION_ATTEMPTS = 8

_PATCHED = "_sb3_options_study_storage"
_logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class HeartbeatSettings:
    """
    :param interval: Seconds between a running trial's heartbeats; ``None``: no heartbeat, no retry
    :param grace: Seconds without a heartbeat after which a running trial is failed
    :param retries: Times a trial whose worker died is queued again
    """

    interval: int | None = DEFAULT_INTERVAL
    grace: int | None = 2 * DEFAULT_INTERVAL
    retries: int = DEFAULT_RETRIES


def _seconds(environ: Mapping[str, str], name: str, default: int, minimum: int) -> int:
    raw = environ.get(name, "").strip()
    if not raw:
        return default
    try:
        value = int(raw)
    except ValueError:
        raise ValueError(f"{name}={raw!r}: expected a whole number of seconds") from None
    if value < minimum:
        raise ValueError(f"{name}={raw!r}: expected at least {minimum}")
    return value


def heartbeat_settings(environ: Mapping[str, str] | None = None) -> HeartbeatSettings:
    """
    :param environ: The environment to read (``os.environ`` by default)
    :return: The heartbeat, grace period and retries that ``SB3_OPTIONS_HEARTBEAT``, ``SB3_OPTIONS_HEARTBEAT_GRACE`` and
        ``SB3_OPTIONS_TRIAL_RETRIES`` ask for
    """
    environ = os.environ if environ is None else environ
    retries = _seconds(environ, RETRIES_VAR, DEFAULT_RETRIES, 0)
    if environ.get(HEARTBEAT_VAR, "").strip().lower() in ("0", "off", "none", "false", "no"):
        return HeartbeatSettings(interval=None, grace=None, retries=retries)
    interval = _seconds(environ, HEARTBEAT_VAR, DEFAULT_INTERVAL, 1)
    grace = _seconds(environ, GRACE_VAR, 2 * interval, 1)
    if grace <= interval:
        raise ValueError(f"{GRACE_VAR}={grace} must exceed {HEARTBEAT_VAR}={interval}: a live trial would count as dead")
    return HeartbeatSettings(interval=interval, grace=grace, retries=retries)


class ClusterRDBStorage(RDBStorage):
    """
    Optuna's RDBStorage whose heartbeat survives a database error: the heartbeat thread of a trial logs the error
    and tries again at the next beat, where RDBStorage's would end and leave a live trial to be failed as dead.
    """

    def record_heartbeat(self, trial_id: int) -> None:
        try:
            super().record_heartbeat(trial_id)
        except Exception as exc:  # a dropped connection, a restarting server: the next beat reconnects
            _logger.warning(f"Heartbeat of trial id {trial_id} not recorded ({exc!r}); trying again at the next beat")


def retry_callback(retries: int) -> Callable:
    """:return: Optuna's callback that queues a dead worker's trial again, at most ``retries`` times."""
    # Optuna 4.9 renamed RetryFailedTrialCallback; older versions have only the old name
    retry = getattr(optuna.storages, "RetryHeartbeatStaleTrialCallback", None) or optuna.storages.RetryFailedTrialCallback
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        return retry(max_retry=retries)


def _is_creation_race(exc: BaseException) -> bool:
    """Whether ``exc`` (or what caused it) is another worker creating the same table, type or row first."""
    while exc is not None:
        if isinstance(exc, sqlalchemy.exc.IntegrityError):
            return True
        text = str(exc).lower()
        if isinstance(exc, sqlalchemy.exc.SQLAlchemyError) and ("already exists" in text or "database is locked" in text):
            return True
        exc = exc.__cause__ or exc.__context__
    return False


@contextlib.contextmanager
def schema_lock(url: str) -> Iterator[None]:
    """
    Hold a PostgreSQL advisory lock on the study database (on other databases: nothing), so that one worker at a time
    creates or checks Optuna's schema. The lock is the connection's: a worker that dies holding it releases it.

    :param url: The SQLAlchemy URL of the database
    """
    if sqlalchemy.engine.make_url(url).get_backend_name() != "postgresql":
        yield
        return
    engine = sqlalchemy.create_engine(url, poolclass=sqlalchemy.pool.NullPool)
    try:
        with engine.connect().execution_options(isolation_level="AUTOCOMMIT") as connection:
            connection.execute(sqlalchemy.text("SELECT pg_advisory_lock(:key)"), {"key": SCHEMA_LOCK_KEY})
            try:
                yield
            finally:
                connection.execute(sqlalchemy.text("SELECT pg_advisory_unlock(:key)"), {"key": SCHEMA_LOCK_KEY})
    finally:
        engine.dispose()


def create_rdb_storage(url: str, settings: HeartbeatSettings | None = None, attempts: int = CREATION_ATTEMPTS) -> RDBStorage:
    """
    An RDB storage on ``url``, its schema created if the database has none, safe to call from any number of workers
    at once (:func:`schema_lock`, and on other databases a lost race retried after a short random wait).

    :param url: The SQLAlchemy URL of the database
    :param settings: Heartbeat, grace period and retries (:func:`heartbeat_settings` by default)
    :param attempts: Times a lost race is retried before its error is raised
    :return: A :class:`ClusterRDBStorage`
    """
    settings = heartbeat_settings() if settings is None else settings
    kwargs: dict[str, Any] = {"engine_kwargs": {"pool_pre_ping": True}}  # a connection dropped during a long trial
    with warnings.catch_warnings():
        # Heartbeats and their callback are "experimental" in Optuna; the warning would come with every worker
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        if settings.interval is not None:
            kwargs.update(heartbeat_interval=settings.interval, grace_period=settings.grace)
            name = "heartbeat_stale_trial_callback"
            if name not in inspect.signature(RDBStorage.__init__).parameters:
                name = "failed_trial_callback"
            kwargs[name] = retry_callback(settings.retries) if settings.retries > 0 else None
        for attempt in range(attempts):
            try:
                with schema_lock(url):
                    return ClusterRDBStorage(url, **kwargs)
            except Exception as exc:
                if attempt == attempts - 1 or not _is_creation_race(exc):
                    raise
                time.sleep(random.uniform(0.05, 0.25) * (attempt + 1))
    raise AssertionError("unreachable")


def cluster_storage(storage: Any, settings: HeartbeatSettings | None = None) -> Any:
    """
    :param storage: What the zoo passes to ``optuna.create_study``: ``None``, a journal storage, or a URL
    :param settings: Heartbeat, grace period and retries (:func:`heartbeat_settings` by default)
    :return: A :func:`create_rdb_storage` for a URL, ``storage`` itself otherwise
    """
    if isinstance(storage, str) and not storage.endswith(".log"):
        return create_rdb_storage(storage, settings)
    return storage


def fail_stale_trials(study: optuna.Study) -> None:
    """Fail (and queue again) the study's trials whose worker died, when its storage records heartbeats."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        optuna.storages.fail_stale_trials(study)


def create_study(*args: Any, storage: Any = None, **kwargs: Any) -> optuna.Study:
    """
    ``optuna.create_study`` on :func:`cluster_storage`, whose trials left by dead workers are failed (and queued
    again) first: the zoo counts RUNNING trials towards ``--max-total-trials`` before it runs any.
    """
    study = optuna.create_study(*args, storage=cluster_storage(storage), **kwargs)
    fail_stale_trials(study)
    return study


class MaxTrialsCallback(optuna.study.MaxTrialsCallback):
    """
    Optuna's MaxTrialsCallback (the zoo's ``--max-total-trials``, which counts RUNNING trials as taken) that fails the
    trials of dead workers before it counts: the worker then runs the retry in the dead trial's place, where it would
    stop with the dead trial still RUNNING. Only where a trial count stops the worker: with ``--n-trials`` a retry
    queued after the worker's last trial would be left WAITING, while Optuna's own check, before each trial, runs it.
    """

    def __call__(self, study: optuna.Study, trial: optuna.trial.FrozenTrial) -> None:
        fail_stale_trials(study)
        super().__call__(study, trial)


def patch_study_creation(module: ModuleType) -> None:
    """
    Make ``rl_zoo3.exp_manager``'s ``-optimize`` create its study through :func:`create_study` and count its trials
    with :class:`MaxTrialsCallback` (every algorithm).

    :param module: The ``rl_zoo3.exp_manager`` module
    """
    if getattr(module, _PATCHED, False) or not isinstance(getattr(module, "optuna", None), ModuleType):
        return
    module.optuna = ModuleWith(module.optuna, create_study=create_study)  # Optuna itself, but for create_study
    if getattr(module, "MaxTrialsCallback", None) is optuna.study.MaxTrialsCallback:
        module.MaxTrialsCallback = MaxTrialsCallback
    setattr(module, _PATCHED, True)
