"""
How much a finished run's options learn from each other's steps: its final model acts as training does (stochastic
options and actions) on the harness's evaluation env, and at each step every option's probability of the action taken
is read, giving the weight ``min(1, pi_w(a | s) / pi_{w_t}(a | s))`` that ``intra_option_policies`` and
``intra_option_values`` give an option ``w`` not in force (``sb3_options.common.statistics.option_agreement``, logged
in training as ``train/option_agreement``). Near 1 the options act alike and share every step; near 0 each option
learns from its own steps only, as a separate policy.

    python benchmarks/option_agreement.py --suite own_env --env Swimmer-v5 --seeds 0 1 2 3 4

Writes benchmarks/results/option_agreement/{suite}/{env}/{variant}_seed{seed}.json: the mean weight over the steps,
and the options' shares of those steps.
"""

import argparse
import json
import sys
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from eval_modes import ModePolicy  # noqa: E402
from zoo_suite import RESULTS, RUNS, Run, code_version  # noqa: E402

OUT = Path(__file__).parent / "results" / "option_agreement"


def measure_agreement(run: Run, n_steps: int) -> dict:
    """The options' agreement over ``n_steps`` steps of ``run``'s final model acting stochastically, seeded as the harness."""
    import torch as th
    from gymnasium import spaces

    from sb3_options import OptionCritic
    from sb3_options.common.statistics import option_agreement

    th.set_num_threads(1)
    episodes, _, checkpoint, complete = run.history()
    if checkpoint is None or not complete:
        raise FileNotFoundError(f"{run.run_dir}: no finished run to measure")
    model = OptionCritic.load(checkpoint, device="cpu")
    np.random.seed(10_000 + run.seed)
    th.manual_seed(10_000 + run.seed)
    env = run.eval_env(checkpoint, episodes)
    acting = ModePolicy(model, "stochastic")
    space = model.policy.action_space
    observation, starts = env.reset(), np.ones(env.num_envs, dtype=bool)
    log_probs, options = [], []
    for _ in range(n_steps):
        actions, in_force, heads = acting.act(observation, starts)
        with th.no_grad():
            every = model._every_option_log_prob(heads, th.as_tensor(actions, device=model.device))
        log_probs.append(every.numpy(force=True))
        options.append(in_force)
        if isinstance(space, spaces.Box):
            actions = np.clip(actions.reshape((-1, *space.shape)), space.low, space.high)
        observation, _, starts, _ = env.step(actions)
    env.close()
    option_log_probs, steps = np.concatenate(log_probs), np.concatenate(options)
    shares = np.bincount(steps, minlength=model.num_options) / len(steps)
    return {"agreement": option_agreement(option_log_probs, steps), "option_shares": [round(float(s), 4) for s in shares]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--suite", default="own_env")
    parser.add_argument("--env", required=True)
    parser.add_argument("--variant", default="fallback")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    parser.add_argument("--steps", type=int, default=2000, help="steps of the final model acting, a seed")
    parser.add_argument("--runs", type=Path, default=RUNS, help="folder of the zoo's logs and checkpoints")
    parser.add_argument("--output", type=Path, default=OUT)
    args = parser.parse_args()
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    for seed in args.seeds:
        path = args.output / args.suite / args.env / f"{args.variant}_seed{seed}.json"
        if path.exists():
            continue
        run = Run(args.suite, args.env, args.variant, seed, 50_000, RESULTS, args.runs.resolve())
        if run.spec["algo"] != "option_critic":
            parser.error(f"--variant {args.variant}: an option-critic variant, got {run.spec['algo']}")
        measured = measure_agreement(run, args.steps)
        path.parent.mkdir(parents=True, exist_ok=True)
        result = dict(suite=args.suite, env=args.env, variant=args.variant, seed=seed, steps=args.steps)
        result.update(measured, code=code_version())
        path.write_text(json.dumps(result, indent=2) + "\n")
        print(f"{args.env} {args.variant} seed {seed}: agreement {measured['agreement']:.3f}", flush=True)


if __name__ == "__main__":
    main()
