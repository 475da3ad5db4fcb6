"""
Env-steps per second of OptionCritic against SB3's A2C and PPO with matched configurations, measured side by side
in one process, one torch thread each. The two models train in alternating chunks (a few rollouts and their updates
each), so that the machine's drift in speed, large on a shared host, falls on both alike. Each chunk is timed twice:
by the wall clock and by the process's CPU time (``time.process_time``), which leaves out the time the process waits
while other processes hold its core. The ratio is the median of the chunk pairs' ratios of CPU time (what the code
costs; with one torch thread and in-process envs it is the wall time on a free core), the wall-clock ratio is kept
beside it, and the steps per second are each model's over all its chunks, by the wall clock.

- vs A2C: n_envs=8, n_steps=5, net_arch pi/vf [64, 64], RMSprop(alpha=0.99, eps=1e-5), lr 7e-4, one update per
  rollout on the whole rollout, advantages not normalised (A2C's default; OptionCritic: n_epochs=1, batch_size=None,
  gae_lambda=1, normalize_advantage=False: the A2OC form).
- vs PPO: n_envs=1, n_steps=2048, batch_size=64, n_epochs=10 (PPO's defaults, OptionCritic's defaults).

    python benchmarks/throughput.py                 # writes benchmarks/results/throughput.json
    python benchmarks/throughput.py --quick --output /tmp/throughput.json  # shorter budgets, a probe
    python benchmarks/throughput.py --optimizer-loop --output benchmarks/results/throughput_optimizer_loop.json
    python benchmarks/throughput.py --breakdown     # where the time goes: benchmarks/results/throughput_breakdown.json
    python benchmarks/throughput.py --groups-probe  # one optimizer group against two: throughput_groups_probe.json
    python benchmarks/throughput.py --zoo Acrobot-v1 Pendulum-v1 Hopper-v5 Swimmer-v5 MountainCarContinuous-v0 \
        LunarLanderContinuous-v3  # the zoo's settings on the held-out suite's envs: throughput_own_env.json
    python benchmarks/throughput.py --zoo Acrobot-v1 Pendulum-v1 Hopper-v5 --baseline-fused \
        --output benchmarks/results/throughput_own_env_fused_baseline.json

``--zoo ENV ...`` builds both models as ``python -m rl_zoo3.train`` does (its envs, normalisation, callbacks): OptionCritic
on the entry it gets for the env (for an env without an option_critic entry, the fallback built from PPO's zoo entry)
and PPO on PPO's zoo entry with the same settings (gSDE included where the entry has it), a chunk being at least
one rollout and its update. Each row records both models' optimizer implementation; ``--baseline-fused`` gives PPO's
the fused kernel of OptionCritic's default, so that the ratio is the option machinery's alone
(``throughput_own_env_fused_baseline.json``).

``--groups-probe`` times the A2C form's update (``train``) of two OptionCritic models in one process, alternating:
one as built (the termination head in the others' parameter group at ``termination_lr_scale=1``, the parameters to
clip listed once per ``learn``) and one in the layout before (the head in a second group at the same rate, the
parameters listed at every update), both on their own first rollout.

``--breakdown`` splits each model's rollout and update into phases (the policy's step, the env's step, the values at
the rollout's end, the update, and the rest of the rollout loop) in CPU time, and counts the torch operations each
runs (exact, from torch's profiler: what the option machinery adds, independent of the host's speed).
"""

import argparse
import functools
import json
import platform
import statistics
import time
import warnings
from pathlib import Path

import torch as th
from stable_baselines3 import A2C, PPO
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.env_util import make_vec_env

from sb3_options import OptionCritic
from sb3_options.option_critic.policies import with_fast_optimizer_default

RESULT = Path(__file__).parent / "results" / "throughput.json"
BREAKDOWN = RESULT.with_name("throughput_breakdown.json")
GROUPS_PROBE = RESULT.with_name("throughput_groups_probe.json")
ZOO_SETTINGS = RESULT.with_name("throughput_own_env.json")

A2C_MATCH = dict(
    n_steps=5, learning_rate=7e-4, gamma=0.99, ent_coef=0.0, vf_coef=0.5, max_grad_norm=0.5, normalize_advantage=False
)
RMSPROP = dict(optimizer_class=th.optim.RMSprop, optimizer_kwargs=dict(alpha=0.99, eps=1e-5, weight_decay=0))
NET = dict(net_arch=dict(pi=[64, 64], vf=[64, 64]))


def configs(optimizer_loop: bool = False) -> dict[str, dict]:
    """
    :param optimizer_loop: OptionCritic's optimizer with ``foreach=False``, the per-tensor loop that torch runs on CPU
        unless told and that A2C and PPO run here (OptionCritic's default is the fused kernel, else foreach: faster)
    :return: Per form (``a2c``, ``ppo``): the number of envs and the (class, keyword arguments) of each model
    """
    loop = dict(foreach=False) if optimizer_loop else {}
    # the option-critic update these results measure: without the intra-option keys (the constructor's defaults
    # before 0.3.0)
    plain = dict(intra_option_policies=False, intra_option_values=False, normalize_termination_advantage=False)
    oc_a2c_kwargs = dict(optimizer_class=RMSPROP["optimizer_class"], optimizer_kwargs={**RMSPROP["optimizer_kwargs"], **loop})
    oc_ppo_kwargs = dict(optimizer_kwargs=dict(eps=1e-5, **loop)) if optimizer_loop else {}
    return {
        "a2c": {
            "n_envs": 8,
            "baseline": (A2C, dict(**A2C_MATCH, gae_lambda=1.0, policy_kwargs=dict(**NET, **RMSPROP))),
            "option_critic": (
                OptionCritic,
                dict(
                    **A2C_MATCH,
                    **plain,
                    gae_lambda=1.0,
                    n_epochs=1,
                    batch_size=None,
                    clip_range=None,
                    policy_kwargs=dict(**NET, **oc_a2c_kwargs),
                ),
            ),
        },
        "ppo": {
            "n_envs": 1,
            "baseline": (PPO, dict(n_steps=2048, batch_size=64, n_epochs=10, policy_kwargs=NET)),
            "option_critic": (
                OptionCritic,
                dict(n_steps=2048, batch_size=64, n_epochs=10, **plain, policy_kwargs=dict(**NET, **oc_ppo_kwargs)),
            ),
        },
    }


def machine() -> str:
    """:return: The processor (or machine type) a result file records"""
    return platform.processor() or platform.machine()


def optimizer_implementation(model: BaseAlgorithm) -> str:
    """:return: Which of torch's implementations the model's optimizer runs: ``fused``, ``foreach`` or ``loop``"""
    defaults = model.policy.optimizer.defaults
    return "fused" if defaults.get("fused") else "foreach" if defaults.get("foreach") else "loop"


def build(config: dict, key: str, env_id: str) -> BaseAlgorithm:
    """:return: The model ``key`` (``option_critic`` or ``baseline``) of a configuration, on ``env_id``, seed 0, CPU"""
    algo, kwargs = config[key]
    return algo("MlpPolicy", make_vec_env(env_id, n_envs=config["n_envs"], seed=0), seed=0, device="cpu", **kwargs)


def alternating_chunks(
    config: dict, env_id: str, chunk_steps: int, chunks: int
) -> tuple[dict[str, dict[str, list[float]]], dict[str, str]]:
    """
    Train OptionCritic and the baseline alternately, ``chunk_steps`` at a time after one warm-up chunk each.

    :return: Per model, the seconds of each chunk by the wall clock (``wall``) and in CPU time (``cpu``), and its
        optimizer's implementation (:func:`optimizer_implementation`)
    """
    models = {}
    for key in ("option_critic", "baseline"):
        models[key] = (build(config, key, env_id), None)
        models[key][0].learn(chunk_steps, log_interval=None)
    return timed_chunks(models, chunk_steps, chunks)


def timed_chunks(
    models: dict[str, tuple[BaseAlgorithm, list | None]], chunk_steps: int, chunks: int
) -> tuple[dict[str, dict[str, list[float]]], dict[str, str]]:
    """
    Train the models (already warmed up) alternately, ``chunk_steps`` at a time, ``chunks`` times each.

    :param models: Per key (``option_critic``, ``baseline``), the model and the callbacks of its ``learn``
    :return: Per key, the seconds of each chunk by the wall clock (``wall``) and in CPU time (``cpu``), and the
        implementation of its optimizer (:func:`optimizer_implementation`)
    """
    seconds: dict[str, dict[str, list[float]]] = {key: {"wall": [], "cpu": []} for key in models}
    for _ in range(chunks):
        for key, (model, callbacks) in models.items():
            wall, cpu = time.perf_counter(), time.process_time()
            model.learn(chunk_steps, callback=callbacks, reset_num_timesteps=False, log_interval=None)
            seconds[key]["cpu"].append(time.process_time() - cpu)
            seconds[key]["wall"].append(time.perf_counter() - wall)
    return seconds, {key: optimizer_implementation(model) for key, (model, _) in models.items()}


def zoo_model(algo: str, env_id: str, folder: Path) -> tuple[BaseAlgorithm, list]:
    """
    ``algo`` on ``env_id`` as ``python -m rl_zoo3.train --algo ALGO --env ENV --seed 0`` builds it, with the callbacks
    its entry names; PPO on the zoo's PPO entry that OptionCritic's fallback reads (another version's where the zoo
    has none for ``env_id``), gSDE included where the entry has it, as the fallback has it.
    """
    import argparse

    from rl_zoo3.exp_manager import ExperimentManager

    import zoo_plugin

    zoo_plugin.register()
    hyperparams, config = None, None
    if algo == "ppo":
        import yaml

        from zoo_plugin.fallback import ppo_zoo_entry

        _, entry = ppo_zoo_entry(env_id)
        config = folder / "ppo.yml"  # the entry the fallback reads, under this env id (Hopper-v4's for Hopper-v5)
        config.write_text(yaml.safe_dump({env_id: entry}))
    manager = ExperimentManager(
        argparse.Namespace(), algo, env_id, str(folder), hyperparams=hyperparams, seed=0, eval_freq=-1, device="cpu",
        config=None if config is None else str(config),
    )  # fmt: skip
    model, _ = manager.setup_experiment()
    return model, manager.callbacks


def with_fused_optimizer(model: BaseAlgorithm) -> BaseAlgorithm:
    """:return: The model, its policy's optimizer rebuilt with torch's fused kernel (the same groups and settings)"""
    optimizer = model.policy.optimizer
    groups = [{k: v for k, v in group.items() if k not in ("foreach", "fused")} for group in optimizer.param_groups]
    model.policy.optimizer = type(optimizer)(groups, fused=True)
    return model


def zoo_chunks(
    env_id: str, chunks: int, folder: Path, baseline_fused: bool = False
) -> tuple[int, dict[str, dict[str, list[float]]], int, dict[str, str]]:
    """
    OptionCritic and PPO at the zoo's settings for ``env_id``, trained alternately after one warm-up chunk each
    (``baseline_fused``: PPO's optimizer rebuilt with the fused kernel, as OptionCritic's default runs).

    :return: The steps of a chunk (at least one rollout of each), per model the seconds of each chunk by the wall
        clock (``wall``) and in CPU time (``cpu``), OptionCritic's number of envs, and per model its optimizer's
        implementation
    """
    built = {"option_critic": zoo_model("option_critic", env_id, folder), "baseline": zoo_model("ppo", env_id, folder)}
    if baseline_fused:
        with_fused_optimizer(built["baseline"][0])
    rollout = max(model.n_envs * model.n_steps for model, _ in built.values())
    chunk_steps = rollout * -(-4096 // rollout)
    for model, callbacks in built.values():
        model.learn(chunk_steps, callback=callbacks, log_interval=None)
    seconds, optimizers = timed_chunks(built, chunk_steps, chunks)
    return chunk_steps, seconds, built["option_critic"][0].n_envs, optimizers


def _phase_hooks(model: BaseAlgorithm, is_option_critic: bool) -> dict[str, tuple[object, str]]:
    """:return: Per phase, the object and method name that runs it (the same phases for both models)"""
    return {
        "policy step": (model.policy, "_act" if is_option_critic else "forward"),
        "env step": (model.env, "step"),
        "values at rollout end": (model.policy, "continuation_values" if is_option_critic else "predict_values"),
        "buffer add": (model.rollout_buffer, "add"),
        "update": (model, "train"),
    }


def _timed(seconds: dict[str, float], phase: str, method):  # type: ignore[no-untyped-def]
    def run(*args, **kwargs):  # type: ignore[no-untyped-def]
        start = time.process_time()
        try:
            return method(*args, **kwargs)
        finally:
            seconds[phase] += time.process_time() - start

    return run


def phase_breakdown(config: dict, env_id: str, rollouts: int, rounds: int, profiled: int = 4) -> dict[str, dict]:
    """
    CPU time and torch operations per phase of each model's rollout and update, alternating ``rounds`` times.

    :param rollouts: Rollouts (each with its update) a model trains per round
    :param profiled: Rollouts and updates run under torch's profiler to count the operations (the counts are the
        same on every repetition but for the rare truncation bootstrap; the profiler slows a run several times)
    :return: Per model, microseconds per rollout of each phase (``"rest of rollout"``: the loop's own work) and torch
        operations per rollout of the rollout and of the update
    """
    from torch.profiler import ProfilerActivity, profile

    models, seconds = {}, {}
    for key in ("option_critic", "baseline"):
        model = build(config, key, env_id)
        model.learn(model.n_steps * model.n_envs, log_interval=None)  # warm-up, before the hooks
        hooks = _phase_hooks(model, key == "option_critic")
        seconds[key] = dict.fromkeys([*hooks, "rollout"], 0.0)
        for phase, (owner, name) in hooks.items():
            setattr(owner, name, _timed(seconds[key], phase, getattr(owner, name)))
        model.collect_rollouts = _timed(seconds[key], "rollout", model.collect_rollouts)  # type: ignore[method-assign]
        models[key] = model
    for _ in range(rounds):
        for model in models.values():
            model.learn(rollouts * model.n_steps * model.n_envs, reset_num_timesteps=False, log_interval=None)
    result = {}
    for key, model in models.items():
        steps = {phase: value / (rollouts * rounds) * 1e6 for phase, value in seconds[key].items()}
        inside = sum(value for phase, value in steps.items() if phase not in ("rollout", "update"))
        steps["rest of rollout"] = steps.pop("rollout") - inside
        callback = model._init_callback(None)
        parts = {
            "rollout": functools.partial(model.collect_rollouts, model.env, callback, model.rollout_buffer, model.n_steps),
            "update": model.train,
        }
        ops = {}
        for part, run in parts.items():
            with profile(activities=[ProfilerActivity.CPU]) as prof:
                for _ in range(profiled):
                    run()
            ops[part] = sum(event.count for event in prof.key_averages()) / profiled
        result[key] = {"us_per_rollout": {k: round(v, 1) for k, v in steps.items()}, "torch_ops": ops}
    return result


def write_breakdown(envs: list[str], forms: list[str], optimizer_loop: bool, rounds: int, output: Path) -> None:
    """Run :func:`phase_breakdown` on each env and form, print it and write it to ``output`` (replacing the rows of
    those envs and forms, keeping the others)."""
    rollouts = {"a2c": 200, "ppo": 1}  # a round: one throughput chunk
    profiled = {"a2c": 4, "ppo": 1}  # PPO's form: 2048 steps and 320 minibatches a rollout
    rows = []
    for env_id in envs:
        for name, config in configs(optimizer_loop).items():
            if name not in forms:
                continue
            phases = phase_breakdown(config, env_id, rollouts[name], rounds, profiled[name])
            rows.append({"env": env_id, "form": name.upper(), "n_envs": config["n_envs"], "rounds": rounds, **phases})
            print(f"{env_id} vs {name.upper()}, us per rollout (OptionCritic / baseline):")
            oc, base = phases["option_critic"], phases["baseline"]
            for phase, value in oc["us_per_rollout"].items():
                print(f"  {phase:24s} {value:10.1f} {base['us_per_rollout'][phase]:10.1f}")
            for part in ("rollout", "update"):
                print(f"  torch ops per {part:9s} {oc['torch_ops'][part]:10.0f} {base['torch_ops'][part]:10.0f}")
    # the rows of the other envs and forms stay (one form can be remeasured on its own)
    measured = {(row["env"], row["form"]) for row in rows}
    kept = json.loads(output.read_text())["rows"] if output.exists() else []
    rows = [row for row in kept if (row["env"], row["form"]) not in measured] + rows
    output.parent.mkdir(parents=True, exist_ok=True)
    output.write_text(json.dumps({"machine": machine(), "rows": rows}, indent=2) + "\n")


def groups_probe(env_id: str, pairs: int = 40, updates: int = 50) -> dict:
    """
    :param pairs: Alternating pairs of timings
    :param updates: Updates (``train()`` calls) per timing
    :return: Microseconds of CPU time per update of each layout (per pair) and their medians
    """
    config = configs()["a2c"]
    models = {}
    for layout in ("one group", "two groups"):
        model = build(config, "option_critic", env_id)
        model.learn(model.n_steps * model.n_envs, log_interval=None)
        models[layout] = model
    policy = models["two groups"].policy
    termination = list(policy.termination_net.parameters())
    others = [p for p in policy.parameters() if all(p is not q for q in termination)]
    groups = [{"params": others, "lr_scale": 1.0}, {"params": termination, "lr_scale": 1.0}]
    kwargs = with_fast_optimizer_default(policy.optimizer_class, policy.optimizer_kwargs)
    policy.optimizer = policy.optimizer_class(groups, lr=policy.optimizer.param_groups[0]["lr"], **kwargs)
    listed_once = models["two groups"]._parameters_to_clip

    def listed_every_update() -> tuple[list, bool]:
        models["two groups"]._clipped_parameters = None
        return listed_once()

    models["two groups"]._parameters_to_clip = listed_every_update  # type: ignore[method-assign]
    micros: dict[str, list[float]] = {layout: [] for layout in models}
    for _ in range(pairs):
        for layout, model in models.items():
            start = time.process_time()
            for _ in range(updates):
                model.train()
            micros[layout].append(round((time.process_time() - start) / updates * 1e6, 1))
    saved = [two - one for one, two in zip(micros["one group"], micros["two groups"], strict=True)]
    return {
        "env": env_id,
        "form": "A2C",
        "pairs": pairs,
        "updates_per_timing": updates,
        "param_groups": {layout: len(model.policy.optimizer.param_groups) for layout, model in models.items()},
        "us_per_update": micros,
        "median_us_per_update": {layout: statistics.median(values) for layout, values in micros.items()},
        "median_us_saved_per_update": round(statistics.median(saved), 1),
    }


def chunk_ratios(seconds: dict[str, dict[str, list[float]]], clock: str) -> list[float]:
    """:return: Baseline seconds over OptionCritic's, chunk pair by chunk pair, on ``clock`` (``wall`` or ``cpu``)"""
    pairs = zip(seconds["option_critic"][clock], seconds["baseline"][clock], strict=True)
    return [base / oc for oc, base in pairs]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--envs", nargs="+", default=["CartPole-v1", "HalfCheetah-v5"])
    parser.add_argument("--chunks", type=int, default=12, help="alternating chunks per model and configuration")
    parser.add_argument("--forms", nargs="+", default=["a2c", "ppo"], choices=["a2c", "ppo"], help="configurations to run")
    parser.add_argument(
        "--optimizer-loop", action="store_true", help="OptionCritic's optimizer with foreach=False, as A2C's and PPO's run"
    )
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--breakdown", action="store_true", help="time and count each phase instead (see above)")
    parser.add_argument("--output", type=Path, default=None, help="result file (default: the committed one)")
    parser.add_argument("--groups-probe", action="store_true", help="one optimizer group against two (see above)")
    parser.add_argument("--zoo", nargs="+", metavar="ENV", help="OptionCritic against PPO at the zoo's settings (see above)")
    parser.add_argument("--baseline-fused", action="store_true", help="with --zoo: PPO's optimizer on the fused kernel too")
    args = parser.parse_args()
    th.set_num_threads(1)
    warnings.filterwarnings("ignore", message=".*settotalmass.*")
    # chunk steps: 200 rollouts of 8 x 5 (A2C form), one rollout of 2048 and its 10 epochs (PPO form)
    chunk_steps = {"a2c": 8_000, "ppo": 2_048}
    chunks = 4 if args.quick else args.chunks
    if args.breakdown:
        write_breakdown(args.envs, args.forms, args.optimizer_loop, rounds=chunks, output=args.output or BREAKDOWN)
        return
    if args.groups_probe:
        rows = [groups_probe(env_id, pairs=10 if args.quick else 40) for env_id in args.envs]
        for row in rows:
            print(f"{row['env']}: {row['median_us_per_update']}, {row['median_us_saved_per_update']} us saved per update")
        result = {"machine": machine(), "rows": rows}
        (args.output or GROUPS_PROBE).write_text(json.dumps(result, indent=2) + "\n")
        return
    output = args.output or (ZOO_SETTINGS if args.zoo else RESULT)
    rows = []
    if args.zoo:
        forms = [(env_id, "zoo", None) for env_id in args.zoo]
    else:
        forms = [(env_id, name, config) for env_id in args.envs for name, config in configs(args.optimizer_loop).items()]
    for env_id, name, config in forms:
        if name == "zoo":
            import tempfile

            with tempfile.TemporaryDirectory() as folder:
                chunk_steps[name], seconds, n_envs, optimizers = zoo_chunks(env_id, chunks, Path(folder), args.baseline_fused)
            config = {"n_envs": n_envs}
        elif name in args.forms:
            seconds, optimizers = alternating_chunks(config, env_id, chunk_steps[name], chunks)
        else:
            continue
        ratios, wall_ratios = chunk_ratios(seconds, "cpu"), chunk_ratios(seconds, "wall")
        oc = chunk_steps[name] * chunks / sum(seconds["option_critic"]["wall"])
        base = chunk_steps[name] * chunks / sum(seconds["baseline"]["wall"])
        ratio, wall_ratio = statistics.median(ratios), statistics.median(wall_ratios)
        rows.append(
            {
                "env": env_id,
                "baseline": "PPO at the zoo's settings" if name == "zoo" else name.upper(),
                "n_envs": config["n_envs"],
                "chunk_steps": chunk_steps[name],
                "chunks": chunks,
                "optimizers": optimizers,
                "option_critic_fps": round(oc, 1),
                "baseline_fps": round(base, 1),
                "ratio": round(ratio, 3),
                "clock": "cpu",
                "chunk_ratios": [round(r, 3) for r in ratios],
                "wall_ratio": round(wall_ratio, 3),
                "wall_chunk_ratios": [round(r, 3) for r in wall_ratios],
                "chunk_seconds": {key: [round(x, 3) for x in clocks["wall"]] for key, clocks in seconds.items()},
                "chunk_cpu_seconds": {key: [round(x, 3) for x in clocks["cpu"]] for key, clocks in seconds.items()},
            }
        )
        label = "PPO" if name == "zoo" else name.upper()
        print(
            f"{env_id:16s} vs {label:3s}: OptionCritic {oc:8.0f} steps/s, {label} {base:8.0f}, "
            f"ratio {ratio:.2f} in CPU time (chunks {min(ratios):.2f}-{max(ratios):.2f}), "
            f"{wall_ratio:.2f} by the wall clock ({min(wall_ratios):.2f}-{max(wall_ratios):.2f})"
        )
    output.parent.mkdir(parents=True, exist_ok=True)
    output.write_text(
        json.dumps(
            {
                "machine": machine(),
                "torch_threads": 1,
                "option_critic_optimizer": "loop (foreach=False)" if args.optimizer_loop else "OptionCritic's default",
                "baseline_optimizer": "fused (--baseline-fused)" if args.baseline_fused else "SB3's default",
                "rows": rows,
            },
            indent=2,
        )
        + "\n"
    )


if __name__ == "__main__":
    main()
