"""
Long runs without loss (issue: reliability): OptionCritic with the shipped RL Zoo hyperparameters and the flexible
deliberation cost for 1,000,000 steps, checking after every update that the losses and every parameter are finite,
checkpointing every 50,000 steps so that a run cut off (a session ending) continues where it stopped.

    python benchmarks/long_run.py --env LunarLander-v3 --seed 0
    python benchmarks/long_run.py --env HalfCheetah-v5 --seed 0

Writes benchmarks/results/long_run/{env}_seed{seed}.json (and .csv: one row per update) when finished; the
checkpoints live in benchmarks/runs/ (not committed).
"""

import argparse
import csv
import json
import math
import sys
import time
import warnings
from pathlib import Path

import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import VecNormalize

from sb3_options import DeliberationCostCallback, OptionCritic
from sb3_options.common.resume import resumable_learn

sys.path.insert(0, str(Path(__file__).parent))
from zoo_entry import hyperparameters, with_schedules  # noqa: E402

RESULTS = Path(__file__).parent / "results" / "long_run"
RUNS = Path(__file__).parent / "runs"
KEYS = ("train/loss", "train/value_loss", "train/policy_gradient_loss", "train/termination_loss", "train/approx_kl")


class FinitenessMonitor(BaseCallback):
    """After every update: append the losses to a CSV and stop with an error if a loss or a parameter is not finite."""

    def __init__(self, csv_path: Path):
        super().__init__()
        self.csv_path = csv_path

    def _on_training_start(self) -> None:
        if not self.csv_path.exists():
            with self.csv_path.open("w", newline="") as file:
                csv.writer(file).writerow(["timestep", *KEYS, "max_abs_parameter"])

    def _on_rollout_start(self) -> None:
        values = self.model.logger.name_to_value
        if "train/loss" not in values:
            return  # no update since the last dump yet
        largest = max(p.detach().abs().max().item() for p in self.model.policy.parameters())
        row = [self.num_timesteps, *(float(values.get(key, math.nan)) for key in KEYS), largest]
        with self.csv_path.open("a", newline="") as file:
            csv.writer(file).writerow(row)
        if not all(math.isfinite(v) for v in row[1:4]) or not math.isfinite(largest):
            raise FloatingPointError(f"non-finite loss or parameter at timestep {self.num_timesteps}: {row}")

    def _on_step(self) -> bool:
        return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="LunarLander-v3")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timesteps", type=int, default=1_000_000)
    parser.add_argument("--save-freq", type=int, default=50_000)
    args = parser.parse_args()
    th.set_num_threads(1)  # one core per run: two runs share this 2-core machine
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    entry, n_envs, normalize, env_kwargs = hyperparameters(args.env)

    name = f"{args.env}_seed{args.seed}"
    RESULTS.mkdir(parents=True, exist_ok=True)
    result_path = RESULTS / f"{name}.json"
    if result_path.exists():
        print(result_path.read_text())
        return

    def make_env():
        return make_vec_env(args.env, n_envs=n_envs, seed=args.seed, env_kwargs=env_kwargs)

    def build(env):
        return OptionCritic("MlpPolicy", VecNormalize(env) if normalize else env, seed=args.seed, **with_schedules(entry))

    start = time.time()
    csv_path = RESULTS / f"{name}.csv"
    model, _ = resumable_learn(
        OptionCritic,
        build,
        make_env,
        args.timesteps,
        RUNS / name,
        args.save_freq,
        callbacks=lambda: [DeliberationCostCallback(), FinitenessMonitor(csv_path)],
    )
    eval_env = make_vec_env(args.env, n_envs=1, seed=10_000 + args.seed, env_kwargs=env_kwargs)
    if normalize:
        eval_env = VecNormalize.load(str(RUNS / name / "vecnormalize.pkl"), eval_env)
        eval_env.training, eval_env.norm_reward = False, False
    mean, std = evaluate_policy(model, eval_env, n_eval_episodes=10, deterministic=True)
    with csv_path.open() as file:
        rows = list(csv.DictReader(file))
    result = {
        "env": args.env,
        "seed": args.seed,
        "timesteps": model.num_timesteps,
        "updates_checked": len(rows),
        "all_finite": all(math.isfinite(float(row[key])) for row in rows for key in (*KEYS[:4], "max_abs_parameter")),
        "max_abs_loss": max(abs(float(row["train/loss"])) for row in rows),
        "max_abs_parameter": max(float(row["max_abs_parameter"]) for row in rows),
        "eval_mean": float(mean),
        "eval_std": float(std),
        "seconds_this_attempt": time.time() - start,
        "hyperparameters": {key: str(value) for key, value in entry.items()},
    }
    result_path.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
