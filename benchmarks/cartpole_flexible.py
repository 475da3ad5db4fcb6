"""
Acceptance check of the core algorithm: OptionCritic with the flexible deliberation cost on CartPole-v1,
deterministic evaluation after at most 100,000 steps, one result file per seed (finished seeds are skipped).

    python benchmarks/cartpole_flexible.py --seeds 0 1 2
"""

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch as th
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

from sb3_options import DeliberationCostCallback, OptionCritic

RESULTS = Path(__file__).parent / "results" / "cartpole_flexible"


def run(seed: int, total_timesteps: int, n_eval_episodes: int) -> dict:
    env = make_vec_env("CartPole-v1", n_envs=1, seed=seed)
    model = OptionCritic("MlpPolicy", env, seed=seed)
    start = time.time()
    model.learn(total_timesteps, callback=DeliberationCostCallback())
    eval_env = make_vec_env("CartPole-v1", n_envs=1, seed=10_000 + seed)
    mean, std = evaluate_policy(model, eval_env, n_eval_episodes=n_eval_episodes, deterministic=True)
    return {
        "env": "CartPole-v1",
        "algo": "option_critic (defaults) + DeliberationCostCallback()",
        "seed": seed,
        "timesteps": model.num_timesteps,
        "eval_mean": float(mean),
        "eval_std": float(std),
        "n_eval_episodes": n_eval_episodes,
        "train_seconds": time.time() - start,
        "mean_option_duration": float(np.mean(model.option_stats.segment_lengths)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--timesteps", type=int, default=100_000)
    parser.add_argument("--n-eval-episodes", type=int, default=20)
    args = parser.parse_args()
    th.set_num_threads(1)  # one core per run: two runs share this 2-core machine
    RESULTS.mkdir(parents=True, exist_ok=True)
    for seed in args.seeds:
        path = RESULTS / f"seed_{seed}.json"
        if not path.exists():
            path.write_text(json.dumps(run(seed, args.timesteps, args.n_eval_episodes), indent=2) + "\n")
    rows = [json.loads((RESULTS / f"seed_{seed}.json").read_text()) for seed in args.seeds]
    for row in rows:
        print(f"seed {row['seed']}: {row['eval_mean']:.1f} +/- {row['eval_std']:.1f} at {row['timesteps']} steps")
    means = [row["eval_mean"] for row in rows]
    print(f"all seeds >= 475: {all(m >= 475 for m in means)}; mean over seeds {np.mean(means):.1f}")


if __name__ == "__main__":
    main()
