"""
The three deliberation-cost variants side by side on CartPole-v1, same seed and budget: the original option-critic
(no cost), Harb et al.'s fixed cost and the paper's flexible cost. Prints, for each, the deterministic evaluation,
the mean option duration and the option switches per training episode (the quantity of the paper's Figure 5), and
writes one CSV of training episodes per variant (OptionEpisodeRecorder).

    python examples/fixed_vs_flexible.py

One seed is an illustration, not a benchmark: see benchmarks/ for the multi-seed results. SB3_OPTIONS_EXAMPLE_TIMESTEPS
shortens the budget (the tests use 256), SB3_OPTIONS_EXAMPLE_OUTPUT says where the CSV files go (default: the
current directory).
"""

import os
from pathlib import Path

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import CallbackList
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

from sb3_options import DeliberationCostCallback, OptionCritic, OptionEpisodeRecorder

TIMESTEPS = int(os.environ.get("SB3_OPTIONS_EXAMPLE_TIMESTEPS", 100_000))
OUTPUT = Path(os.environ.get("SB3_OPTIONS_EXAMPLE_OUTPUT", "."))

# One torch thread: for networks this small more threads only contend for the cores (several times slower on a busy
# machine)
th.set_num_threads(1)
SEED = 0

# name -> (OptionCritic's fixed deliberation_cost, whether DeliberationCostCallback replaces it)
VARIANTS = {
    "original": (0.0, False),  # Bacon et al. (2017): eta = 0
    "fixed": (0.02, False),  # Harb et al. (2018): eta = 0.02, in reward units
    "flexible": (0.0, True),  # the paper: eta = 1 / (1 + kappa), kappa counted per env
}

print(f"{'variant':10s} {'evaluation':>16s} {'option duration':>16s} {'switches/episode':>17s}")
for name, (deliberation_cost, flexible) in VARIANTS.items():
    env = make_vec_env("CartPole-v1", n_envs=1, seed=SEED)
    model = OptionCritic("MlpPolicy", env, deliberation_cost=deliberation_cost, seed=SEED)
    recorder = OptionEpisodeRecorder(csv_path=OUTPUT / f"episodes_{name}.csv")
    callbacks = [recorder, DeliberationCostCallback()] if flexible else [recorder]
    model.learn(total_timesteps=TIMESTEPS, callback=CallbackList(callbacks))

    eval_env = make_vec_env("CartPole-v1", n_envs=1, seed=10_000 + SEED)
    mean_return, std_return = evaluate_policy(model, eval_env, n_eval_episodes=10, deterministic=True)
    stats = model.option_stats.summary()
    # Switches per episode over the last 100 training episodes
    switches = np.mean([row["switches"] for row in recorder.episodes[-100:]]) if recorder.episodes else float("nan")
    duration = stats.get("options/mean_duration", float("nan"))
    print(f"{name:10s} {mean_return:8.1f} +/- {std_return:5.1f} {duration:16.1f} {switches:17.1f}")
