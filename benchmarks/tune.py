"""
Tune an ``option_critic`` entry the way a cluster does: N workers run the literal zoo command

    python -m rl_zoo3.train --algo option_critic --env ENV -optimize --storage URL --study-name NAME ...

at the same time against one Optuna study on a PostgreSQL server (here a local one, ``zoo_plugin.postgres_server``;
on a cluster each machine runs the same command against the cluster's server). When the workers are done the study
is copied into a SQLite file under benchmarks/tuning/studies/ (loadable with ``optuna.load_study`` without a server),
with a CSV of its trials and a JSON summary: the command, the best trial, and the selected trial (the best final
evaluation, ties broken by the mean of the trial's evaluations, i.e. by how early it got there) with the entry it
converts to.

    python benchmarks/tune.py --env CartPole-v1 --study oc-cartpole --trials 120 -n 30000 -params n_envs:8

The workers are jobs of the benchmark harness's executor (``benchmarks/executor.py``, submitit): processes of this
machine with ``--executor local`` (the default), a SLURM job array with ``--executor slurm``, one worker per array
task on whichever nodes the cluster gives, all on the study of ``--storage`` (a database server every node reaches,
e.g. the cluster's PostgreSQL; without ``--storage``, a local server on 127.0.0.1):

    python benchmarks/tune.py --env CartPole-v1 --study oc-cartpole --trials 120 -n 30000 --workers 32 \\
        --executor slurm --storage postgresql+psycopg://user@db-host:5432/optuna --slurm-partition cpu
    python benchmarks/tune.py --env CartPole-v1 --study oc-cartpole --storage postgresql+psycopg://... --export-only

With SLURM the script submits the array and returns; ``--export-only`` exports the study once the jobs are done.
Resumable: the local server's data directory (``--data-dir``) or the cluster's database keeps the study; running the
same command again continues it up to ``--trials`` finished trials (the zoo's ``--max-total-trials``); on a machine
without the data directory, the committed SQLite copy is loaded into the server first. A worker killed mid-trial
leaves a trial whose heartbeat stops: the next worker fails it and runs it again (``zoo_plugin.study_storage``). On
the local server, which no other worker uses, the trials left RUNNING when this script starts or once its workers
are done are marked FAIL (at the start, queued again too), so that every trial of the study is accounted for.
``kill -INT`` or ``-TERM`` of this script stops its local workers (the zoo ends their running trials as FAIL) and
exports the study; ``--export-only`` exports a study without running a worker.
``--enqueue '{"learning_rate": 7e-4, ...}'`` queues a reference trial (an entry in the sampler's raw parameters) before
the workers start; repeated, it queues several, run in order. The study's ``-params`` are held: the sampler draws
only the other keys (``zoo_plugin.sampler``). ``--objective train_average_return`` makes each trial report its
training episodes' average return, the paper's metric, instead of the zoo's final evaluation (``zoo_plugin.objective``;
every trial records both).

Every export also writes the selected trial as a candidate entry, ``benchmarks/tuning/{study}.yml``: the env's entry
of ``hyperparams/option_critic.yml`` with the trial's parameters in the zoo's notation (``lin_`` schedules,
``policy_kwargs`` as a ``dict(...)`` string, the flexible cost's arguments under ``callback``), which
``python benchmarks/zoo_suite.py --suite candidates --env ENV --variants {study}`` runs on the env's benchmark budget
before it replaces anything. ``--candidate-only`` writes it from the committed summary, with no server.
"""

import argparse
import ast
import json
import signal
import sys
from pathlib import Path

ROOT = Path(__file__).parents[1]
TUNING = Path(__file__).parent / "tuning"
RUNS = Path(__file__).parent / "runs" / "tuning"


def fail_orphaned_trials(url: str, study_name: str, retry: bool = False) -> int:
    """
    Mark the trials that no worker is running any more (left RUNNING by a kill) as FAIL: only where no worker runs.

    :param url: The study's storage
    :param study_name: The study
    :param retry: Queue each one again too, as the heartbeat of a dead worker's trial would (``SB3_OPTIONS_TRIAL_RETRIES``)
    :return: How many were marked
    """
    import optuna

    from zoo_plugin.study_storage import create_rdb_storage, heartbeat_settings, retry_callback

    storage = create_rdb_storage(url)
    try:
        study_id = storage.get_study_id_from_name(study_name)
    except KeyError:
        return 0
    orphans = [t for t in storage.get_all_trials(study_id, deepcopy=False) if t.state == optuna.trial.TrialState.RUNNING]
    retries = heartbeat_settings().retries if retry else 0
    study = optuna.load_study(study_name=study_name, storage=storage) if retries else None
    for trial in orphans:
        storage.set_trial_state_values(trial._trial_id, optuna.trial.TrialState.FAIL)
        if study is not None:
            retry_callback(retries)(study, storage.get_trial(trial._trial_id))
    return len(orphans)


def restore_study(url: str, study_name: str, out_dir: Path) -> bool:
    """Copy the committed SQLite copy of a study into the server when the server does not have it (a new machine)."""
    import optuna

    db = out_dir / f"{study_name}.db"
    if not db.exists() or study_name in optuna.get_all_study_names(storage=url):
        return False
    optuna.copy_study(from_study_name=study_name, from_storage=f"sqlite:///{db}", to_storage=url)
    return True


def enqueue_trial(url: str, study_name: str, params: dict) -> None:
    """Queue a trial with these raw sampler parameters (``trial.params``), once: the next free worker runs it."""
    import optuna

    study = optuna.create_study(study_name=study_name, storage=url, direction="maximize", load_if_exists=True)
    study.enqueue_trial(params, skip_if_exists=True)


def selection_key(trial) -> tuple[float, float]:
    """The final evaluation (the zoo's objective), then the mean of the trial's evaluations: among trials that end at
    the same value (CartPole's 500), the one that got there first."""
    intermediate = list(trial.intermediate_values.values())
    return trial.value, (sum(intermediate) / len(intermediate) if intermediate else trial.value)


def select_trial(study):
    """The trial whose parameters become the entry (:func:`selection_key`)."""
    import optuna

    return max(study.get_trials(states=[optuna.trial.TrialState.COMPLETE]), key=selection_key)


def zoo_notation(params: dict) -> dict:
    """
    What ``zoo_plugin.sampler.convert_option_critic_params`` builds from a trial's raw parameters (``trial.params``),
    written as a zoo hyperparameter file writes it: linear schedules as ``lin_<initial value>``, ``policy_kwargs`` as
    a ``dict(...)`` string (activations as ``nn.<Class>``); the flexible cost's arguments stay under ``callback``.
    """
    from rl_zoo3.utils import SimpleLinearSchedule
    from torch import nn

    from zoo_plugin.sampler import convert_option_critic_params

    def written(value):
        if isinstance(value, SimpleLinearSchedule):
            return f"lin_{value.initial_value!r}"
        if isinstance(value, type) and issubclass(value, nn.Module):
            return f"nn.{value.__name__}"
        return value

    entry = {key: written(value) for key, value in convert_option_critic_params(params).items()}
    if "policy_kwargs" in entry:
        keywords = ", ".join(
            f"{key}={written(value) if isinstance(value, type) else repr(value)}"
            for key, value in entry["policy_kwargs"].items()
        )
        entry["policy_kwargs"] = f"dict({keywords})"
    return entry


def study_params(command: str | None) -> dict:
    """The ``-params`` of a study's zoo command (``key:value`` words after ``-params``), which every trial trained with."""
    words = (command or "").split()
    if "-params" not in words:
        return {}
    values = {}
    for word in words[words.index("-params") + 1 :]:
        if word.startswith("-"):
            break
        key, value = word.split(":", 1)
        try:
            values[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            values[key] = value  # a name, as the zoo would read it
    return values


def write_candidate(summary: dict, env_id: str, out_dir: Path = TUNING, trial: int | None = None) -> Path:
    """
    The selected trial of a study as ``{out_dir}/{study}.yml``: today's shipped entry for ``env_id`` with the study's
    ``-params`` and the trial's parameters (the flexible cost's merged into the entry's ``DeliberationCostCallback``,
    as the trial's were). With ``trial``, that trial instead (of the study's SQLite copy in ``out_dir/studies``), as
    ``{out_dir}/{study}-trial{N}.yml``.
    """
    selected = summary["selected_trial"]
    if trial is not None:
        import optuna

        storage = f"sqlite:///{out_dir / 'studies' / summary['study']}.db"
        params = optuna.load_study(study_name=summary["study"], storage=storage).trials[trial].params
        summary = {**summary, "selected_trial": trial, "selected_params": params}
    import yaml

    from zoo_plugin.registration import with_deliberation_kwargs

    entry = dict(yaml.safe_load((ROOT / "hyperparams" / "option_critic.yml").read_text())[env_id])
    entry.update(study_params(summary.get("command")))
    drawn = zoo_notation(summary["selected_params"])
    cost = drawn.pop("callback", [{}])[0].get("sb3_options.DeliberationCostCallback")
    entry.update(drawn)
    if cost is not None:
        entry["callback"] = with_deliberation_kwargs(entry.get("callback"), lambda: cost)
    study = summary["study"]
    path = out_dir / (f"{study}.yml" if trial is None else f"{study}-trial{trial}.yml")
    if trial is not None:
        chosen = f"chosen with --trial {trial} (the study's selected trial, {selected}, is in {study}.yml)."
    elif summary.get("objective", "evaluation") == "evaluation":
        chosen = "with the best final evaluation (ties: the best mean of its evaluations)."
    else:
        chosen = "with the best average return of its training episodes (the study's objective)."
    header = [
        f"# Candidate for {env_id}: trial {summary['selected_trial']} of the Optuna study {study}",
        f"# (benchmarks/tuning/studies/{study}.db and .json: {summary['trials']} trials, "
        + ", ".join(f"{count} {state}" for state, count in summary["states"].items())
        + "), the trial",
        f"# {chosen} Written by benchmarks/tune.py: the",
        "# entry of hyperparams/option_critic.yml when the file was written, with the study's -params and the trial's",
        "# parameters. Run on the env's benchmark budget:",
        f"#   python benchmarks/zoo_suite.py --suite candidates --env {env_id} --variants {path.stem}",
    ]
    path.write_text("\n".join(header) + "\n" + yaml.safe_dump({env_id: entry}, sort_keys=False, width=1000))
    return path


def export_study(url: str, study_name: str, out_dir: Path) -> dict:
    """Copy the study into ``{out_dir}/{study_name}.db`` (SQLite) and write its trials (CSV) and a summary (JSON)."""
    import optuna

    from zoo_plugin.sampler import convert_option_critic_params

    out_dir.mkdir(parents=True, exist_ok=True)
    db = out_dir / f"{study_name}.db"
    db.unlink(missing_ok=True)
    optuna.copy_study(from_study_name=study_name, from_storage=url, to_storage=f"sqlite:///{db}")
    study = optuna.load_study(study_name=study_name, storage=url)
    study.trials_dataframe().to_csv(out_dir / f"{study_name}_trials.csv", index=False)
    states: dict[str, int] = {}
    workers: dict[str, int] = {}
    for trial in study.trials:
        states[trial.state.name] = states.get(trial.state.name, 0) + 1
        worker = trial.user_attrs.get("worker", "?")
        workers[worker] = workers.get(worker, 0) + 1
    best = study.best_trial
    selected = select_trial(study)
    summary = {
        "study": study_name,
        "command": study.user_attrs.get("command"),
        "objective": study.user_attrs.get("objective", "evaluation"),
        "trials": len(study.trials),
        "states": states,
        "trials_per_worker": workers,
        "best_trial": best.number,
        "best_value": best.value,
        "best_params": best.params,
        "selected_trial": selected.number,
        "selected_value": selected.value,
        "selected_intermediate_values": selected.intermediate_values,
        "selected_params": selected.params,
        "selected_entry": {key: repr(value) for key, value in convert_option_critic_params(selected.params).items()},
        "top5": [
            {"number": t.number, "value": t.value, "intermediate_values": t.intermediate_values, "params": t.params}
            for t in sorted(study.get_trials(states=[optuna.trial.TrialState.COMPLETE]), key=selection_key, reverse=True)[:5]
        ],
    }
    (out_dir / f"{study_name}.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", required=True)
    parser.add_argument("--study", required=True, help="Optuna study name")
    parser.add_argument("--trials", type=int, default=100, help="finished trials in the study (--max-total-trials)")
    parser.add_argument("--workers", type=int, default=2, help="workers: local processes (one per core) or array tasks")
    parser.add_argument("-n", "--n-timesteps", type=int, help="steps of each trial (required to run workers)")
    parser.add_argument("--n-evaluations", type=int, default=3)
    parser.add_argument("--eval-episodes", type=int, default=10)
    parser.add_argument("--port", type=int, default=54329, help="the local server's port (without --storage)")
    parser.add_argument("--data-dir", type=Path, default=Path("/tmp/sb3-options-postgres"), help="the server's data")
    parser.add_argument(
        "--storage", help="the study's database, which every worker reaches (default: a local server on 127.0.0.1)"
    )
    parser.add_argument("--executor", choices=("local", "slurm"), default="local", help="how the workers run (submitit)")
    parser.add_argument("--timeout-min", type=int, default=24 * 60, help="a worker's time limit")
    parser.add_argument("--slurm-partition", help="with --executor slurm")
    parser.add_argument("--output-dir", type=Path, default=TUNING, help="candidate entries; studies/: study copies")
    parser.add_argument("--runs-dir", type=Path, default=RUNS, help="the workers' folders and logs")
    parser.add_argument("-params", nargs="*", default=[], help="passed to the zoo as -params")
    parser.add_argument(
        "--objective",
        choices=["evaluation", "train_average_return"],
        default="evaluation",
        help="what a trial reports: the zoo's evaluation at its end, or its training episodes' average return",
    )
    parser.add_argument(
        "--enqueue",
        type=json.loads,
        action="append",
        default=[],
        help="a trial to run first, as JSON raw sampler parameters (a reference entry); repeat it to queue several, in order",
    )
    parser.add_argument("--keep-server", action="store_true", help="leave the server running at the end")
    parser.add_argument("--export-only", action="store_true", help="run no worker: account for cut trials and export")
    parser.add_argument("--candidate-only", action="store_true", help="write the candidate entry from the summary")
    parser.add_argument("--trial", type=int, help="with --candidate-only: that trial's entry, not the selected one's")
    args = parser.parse_args()
    if args.candidate_only:
        summary = json.loads((args.output_dir / "studies" / f"{args.study}.json").read_text())
        print(f"wrote {write_candidate(summary, args.env, args.output_dir, trial=args.trial)}")
        return
    if args.n_timesteps is None and not args.export_only:
        parser.error("-n/--n-timesteps is required to run workers")

    if args.executor == "slurm" and args.storage is None and not args.export_only:
        parser.error("--executor slurm needs --storage: the nodes do not reach a server on this machine's 127.0.0.1")
    from zoo_plugin.postgres_server import LocalPostgres

    server = None if args.storage else LocalPostgres(args.data_dir, args.port)
    url = args.storage or server.start()
    print(f"storage: {url}", flush=True)
    if restore_study(url, args.study, args.output_dir / "studies"):
        print(f"study {args.study} restored from {args.output_dir / 'studies' / args.study}.db", flush=True)
    # On the local server no worker runs yet: RUNNING trials were cut. Elsewhere the workers' heartbeats tell.
    orphans = fail_orphaned_trials(url, args.study, retry=True) if server is not None else 0
    if orphans:
        print(f"{orphans} trial(s) left RUNNING by an earlier cut marked FAIL and queued again", flush=True)
    for params in args.enqueue:
        enqueue_trial(url, args.study, params)
    command = [
        sys.executable, "-m", "rl_zoo3.train", "--algo", "option_critic", "--env", args.env, "-optimize",
        "--storage", url, "--study-name", args.study, "--max-total-trials", str(args.trials), "--n-trials",
        str(args.trials), "--n-jobs", "1", "--sampler", "tpe", "--pruner", "median", "-n", str(args.n_timesteps),
        "--n-evaluations", str(args.n_evaluations), "--eval-episodes", str(args.eval_episodes), "--no-optim-plots",
        "--num-threads", "1", "--verbose", "0", "-f", "logs",
    ]  # fmt: skip
    if args.params:
        command += ["-params", *args.params]
    if args.export_only:
        finish(server, url, args, codes=[])
        return
    sys.path.insert(0, str(Path(__file__).parent))
    from executor import make_executor, run_command

    run_dir = args.runs_dir / args.study
    executor = make_executor(
        args.executor, run_dir / "submitit", name=f"tune-{args.study}", timeout_min=args.timeout_min,
        slurm_partition=args.slurm_partition,
    )  # fmt: skip
    folders = [str(run_dir / f"worker{index}") for index in range(args.workers)]
    env = {"OMP_NUM_THREADS": "1", "PYTHONWARNINGS": "ignore", "SB3_OPTIONS_OBJECTIVE": args.objective}
    if args.executor == "slurm":
        jobs = executor.map_array(run_command, [command] * args.workers, folders, [env] * args.workers)
        print(f"submitted {len(jobs)} SLURM workers, array {jobs[0].job_id.split('_')[0]} (logs: {run_dir / 'submitit'});")
        print(f"once they are done: python {' '.join(sys.argv)} --export-only", flush=True)
        return
    jobs = [executor.submit(run_command, command, folder, env) for folder in folders]  # all at once: one per core
    for index, job in enumerate(jobs):
        print(f"worker {index}: job {job.job_id}, log {job.paths.stdout}", flush=True)

    def stop_workers(signum: int, _frame) -> None:
        print(f"signal {signum}: stopping the workers (their running trials end as FAIL)", flush=True)
        for job in jobs:
            job.cancel()

    signal.signal(signal.SIGTERM, stop_workers)
    signal.signal(signal.SIGINT, stop_workers)
    codes = []
    for job in jobs:
        try:
            codes.append(job.result())
        except Exception as exc:  # the worker failed or was stopped: its log says why
            print(f"job {job.job_id}: {str(exc).strip().splitlines()[-1] if str(exc).strip() else exc!r}", flush=True)
            codes.append(1)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    jobs.clear()  # submitit's jobs clean up as they are deleted: now, not at interpreter exit
    finish(server, url, args, codes)


def finish(server, url: str, args: argparse.Namespace, codes: list[int]) -> None:
    """Once no worker runs: account for the trials they left RUNNING (local server), export the study, stop the server."""
    try:
        orphans = fail_orphaned_trials(url, args.study) if server is not None else 0
        if orphans:
            print(f"{orphans} trial(s) left RUNNING marked FAIL", flush=True)
        summary = export_study(url, args.study, args.output_dir / "studies")
        print(json.dumps({k: summary[k] for k in ("trials", "states", "trials_per_worker", "best_trial", "selected_trial")}))
        print(f"candidate entry: {write_candidate(summary, args.env, args.output_dir)}", flush=True)
    finally:
        if server is not None and not args.keep_server:
            server.stop()
    if any(codes):
        sys.exit(f"worker exit codes {codes}")


if __name__ == "__main__":
    main()
