"""
Which part of a greedy evaluation loses return against the stochastic policy: each finished option-critic run of a
suite evaluated again, from its final model, under the ways ``predict`` can act, on the harness's evaluation env.

    python benchmarks/eval_modes.py --suite own_env --env Acrobot-v1 --seeds 0 1 2 3 4

Modes (one change from the stochastic policy each, then the deterministic forms):

- ``stochastic``: ``predict(deterministic=False)``, as training acts (epsilon-greedy options, sampled terminations,
  sampled actions);
- ``stochastic_options_mode_actions``: the options as training runs them, the mode of each option's action;
- ``greedy_options_sampled_actions``: greedy options ended by the policy's ``deterministic_terminations`` rule, sampled
  actions;
- ``threshold`` / ``median``: ``predict(deterministic=True)`` under that ``deterministic_terminations`` rule (greedy
  option choice, the mode of the action);
- ``interrupt``: the greedy option at every step (the option with the highest value is chosen again at each state, so
  an option runs while no other is worth more: Sutton, Precup & Singh 1999's interruption), the mode of the action.

Writes benchmarks/results/eval_modes/{suite}/{env}/{variant}_seed{seed}.json: returns per mode (20 episodes by default,
the evaluation env and seeds of benchmarks/zoo_suite.py).
"""

import argparse
import json
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from zoo_suite import RESULTS, RUNS, Run, code_version  # noqa: E402

OUT = Path(__file__).parent / "results" / "eval_modes"
MODES = (
    "stochastic",
    "stochastic_options_mode_actions",
    "greedy_options_sampled_actions",
    "threshold",
    "median",
    "interrupt",
)


def within_space(actions: np.ndarray, space: Any) -> np.ndarray:
    """The actions an env is given: Box actions clipped to the space, as SB3's ``predict`` clips them; others as they are."""
    from gymnasium import spaces

    if isinstance(space, spaces.Box):
        return np.clip(actions.reshape((-1, *space.shape)), space.low, space.high)
    return actions


class ModePolicy:
    """``predict`` of an OptionCritic policy acting in one of :data:`MODES` (one env), for ``evaluate_policy``."""

    def __init__(self, model, mode: str):
        self.policy, self.mode = model.policy, mode
        self.options: np.ndarray | None = None
        self.survival: np.ndarray | None = None

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        actions, options, _ = self.act(observation, episode_start)
        return within_space(actions, self.policy.action_space), options

    def act(self, observation, episode_start):
        """
        :return: The actions as the policy's distributions give them (Box actions not yet clipped to the space), the
            options in force, and the policy's heads at ``observation``
        """
        import torch as th

        policy = self.policy
        obs, _ = policy.obs_to_tensor(observation)
        batch = len(episode_start)
        previous = np.zeros(batch, dtype=np.int64) if self.options is None else self.options
        starts = np.asarray(episode_start, dtype=bool)
        with th.no_grad():
            heads = policy.forward_heads(obs)
            values = heads.option_values.numpy(force=True)
            betas = heads.termination_probs.numpy(force=True)
            greedy_options = self.mode in ("greedy_options_sampled_actions", "threshold", "median", "interrupt")
            if self.mode == "interrupt":
                betas = np.ones_like(betas)  # every step ends the option: the greedy one is chosen again
            rule = policy.deterministic_terminations
            if self.mode in ("threshold", "median"):
                policy.deterministic_terminations = self.mode
            survival = None if self.survival is None else np.where(starts, 1.0, self.survival)
            interest = None if heads.interest is None else heads.interest.numpy(force=True)
            options, terminations, beta = policy.select_options(
                values, betas, previous, starts, float(policy.epsilon), greedy_options, survival, interest
            )
            policy.deterministic_terminations = rule
            # the median rule's survival: the probability that the option would still run since it was chosen
            kept = ~(starts | terminations)
            self.survival = np.where(kept, (1.0 if survival is None else survival) * (1.0 - beta), 1.0)
            self.options = options
            sampled = self.mode in ("stochastic", "greedy_options_sampled_actions")
            # with gSDE, sampled actions use the exploration matrices as predict's do
            option_tensor = th.as_tensor(options, device=heads.option_values.device)
            distribution = policy.action_distribution(heads, option_tensor, with_noise=sampled)
            actions = (distribution.sample() if sampled else distribution.mode()).cpu().numpy()
        return actions, options, heads


def final_model(run: Run) -> tuple[Any, list[dict], Path]:
    """
    :return: ``run``'s final model (on the CPU, one torch thread), its training episodes and its checkpoint
    :raises FileNotFoundError: where the run has not finished
    """
    import torch as th

    from sb3_options import OptionCritic

    th.set_num_threads(1)
    episodes, _, checkpoint, complete = run.history()
    if checkpoint is None or not complete:
        raise FileNotFoundError(f"{run.run_dir}: no finished run to measure")
    return OptionCritic.load(checkpoint, device="cpu"), episodes, checkpoint


def evaluate_modes(run: Run, n_episodes: int) -> dict:
    """The returns of every mode from ``run``'s final model, on its evaluation env, each seeded as the harness seeds."""
    import torch as th
    from stable_baselines3.common.evaluation import evaluate_policy

    model, episodes, checkpoint = final_model(run)
    modes = {}
    for mode in MODES:
        np.random.seed(10_000 + run.seed)
        th.manual_seed(10_000 + run.seed)
        returns, lengths = evaluate_policy(
            ModePolicy(model, mode),
            run.eval_env(checkpoint, episodes),
            n_eval_episodes=n_episodes,
            return_episode_rewards=True,
        )
        modes[mode] = {"mean": float(np.mean(returns)), "std": float(np.std(returns)), "returns": [float(r) for r in returns]}
    return modes


def final_models_main(
    doc: str,
    output: Path,
    amount: tuple[str, int, str],
    measure: Callable[[Run, int], dict],
    describe: Callable[[dict], str],
) -> None:
    """
    The command line of a script that measures each finished option-critic run of a suite from its final model, and
    writes one result file a seed, ``{output}/{suite}/{env}/{variant}_seed{seed}.json`` (a measured seed is skipped).

    :param doc: The script's description
    :param output: The default folder of its result files
    :param amount: ``(name, default, help)`` of its option for how much each model is run (episodes, steps)
    :param measure: What a run's final model gives, for that amount: the keys added to its result file
    :param describe: The line printed for a seed's measurement
    """
    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--suite", default="own_env")
    parser.add_argument("--env", required=True)
    parser.add_argument("--variant", default="fallback")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    name, default, help_text = amount
    parser.add_argument(f"--{name}", type=int, default=default, help=help_text)
    parser.add_argument("--runs", type=Path, default=RUNS, help="folder of the zoo's logs and checkpoints")
    parser.add_argument("--output", type=Path, default=output)
    args = parser.parse_args()
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    for seed in args.seeds:
        path = args.output / args.suite / args.env / f"{args.variant}_seed{seed}.json"
        if path.exists():
            continue
        run = Run(args.suite, args.env, args.variant, seed, 50_000, RESULTS, args.runs.resolve())
        if run.spec["algo"] != "option_critic":
            parser.error(f"--variant {args.variant}: an option-critic variant, got {run.spec['algo']}")
        measured = measure(run, getattr(args, name))
        path.parent.mkdir(parents=True, exist_ok=True)
        result = {"suite": args.suite, "env": args.env, "variant": args.variant, "seed": seed, name: getattr(args, name)}
        result.update(measured, code=code_version())
        path.write_text(json.dumps(result, indent=2) + "\n")
        print(f"{args.env} {args.variant} seed {seed}: {describe(measured)}", flush=True)


def main() -> None:
    final_models_main(
        __doc__,
        OUT,
        ("episodes", 20, "evaluation episodes a mode"),
        lambda run, episodes: {"modes": evaluate_modes(run, episodes)},
        lambda measured: ", ".join(f"{mode} {row['mean']:.1f}" for mode, row in measured["modes"].items()),
    )


if __name__ == "__main__":
    main()
