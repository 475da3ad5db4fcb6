"""
How the benchmark scripts run their jobs: through submitit, as processes of this machine (``local``) or as a SLURM
job array (``slurm``, one job per array task, spread over the cluster's nodes).

    executor = make_executor("slurm", Path("benchmarks/runs/submitit"), name="tune", timeout_min=600)
    jobs = executor.map_array(run_command, commands, folders, environments)
"""

import ctypes
import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

EXECUTORS = ("local", "slurm")
_PR_SET_PDEATHSIG = 1


def make_executor(
    kind: str,
    folder: Path,
    *,
    name: str,
    timeout_min: int,
    cpus_per_task: int = 1,
    slurm_partition: str | None = None,
    slurm_array_parallelism: int | None = None,
) -> Any:
    """
    :param kind: ``local`` (processes here) or ``slurm``
    :param folder: Where submitit keeps each job's pickles and logs (on a filesystem the nodes share, for SLURM)
    :param name: The jobs' name
    :param timeout_min: A job's time limit in minutes
    :param cpus_per_task: CPU cores of each job
    :param slurm_partition: With ``slurm``: the partition (else the cluster's default)
    :param slurm_array_parallelism: With ``slurm``: how many tasks of an array run at once (else all that fit)
    :return: A ``submitit.AutoExecutor``
    """
    import cloudpickle
    import submitit

    if kind not in EXECUTORS:
        raise ValueError(f"executor {kind!r}: expected one of {', '.join(EXECUTORS)}")
    # The scripts import this module from their own folder, which the job's interpreter does not have on its path
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    executor = submitit.AutoExecutor(folder=folder, cluster=kind)
    executor.update_parameters(timeout_min=timeout_min, name=name, cpus_per_task=cpus_per_task)
    if kind == "slurm":
        if slurm_partition:
            executor.update_parameters(slurm_partition=slurm_partition)
        if slurm_array_parallelism:
            executor.update_parameters(slurm_array_parallelism=slurm_array_parallelism)
    return executor


def _die_with_parent() -> None:
    """In the child, before it runs: default SIGINT (a script started in the background ignores it), and on Linux a
    SIGKILL when the job process dies (submitit's local executor kills a cancelled job a second after its SIGINT)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)


def run_command(command: list[str], cwd: str, env: dict[str, str]) -> int:
    """
    A job: run ``command`` in ``cwd`` with ``env`` added to the job's environment, its output in the job's log.
    Interrupted (a cancelled local job gets SIGINT), the command gets SIGINT too and a few seconds to stop.

    :param command: The command line
    :param cwd: Its working directory (created if missing)
    :param env: Variables set for it
    :return: Its exit code (a non-zero one raises, so that submitit records the job as failed)
    """
    Path(cwd).mkdir(parents=True, exist_ok=True)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    process = subprocess.Popen(command, cwd=cwd, env={**os.environ, **env}, preexec_fn=_die_with_parent)
    try:
        code = process.wait()
    except KeyboardInterrupt:
        process.send_signal(signal.SIGINT)
        try:
            code = process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            code = process.wait()
    if code != 0:
        raise subprocess.CalledProcessError(code, command)
    return code
