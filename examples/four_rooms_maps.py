"""
Learn options on FourRooms-v0 and draw them: the termination probability of every option in every cell (the top
row of Figure 2 of the flexible-deliberation-cost paper) and one episode coloured by the active option (its bottom
row). Needs matplotlib (``pip install "sb3-options[plots]"``).

    python examples/four_rooms_maps.py

SB3_OPTIONS_EXAMPLE_TIMESTEPS shortens the budget (the tests use 256), SB3_OPTIONS_EXAMPLE_OUTPUT says where the
PNG files go (default: the current directory).
"""

import os
from pathlib import Path

import gymnasium as gym
import torch as th
from stable_baselines3.common.env_util import make_vec_env

import sb3_options  # noqa: F401  (registers FourRooms-v0)
from sb3_options import DeliberationCostCallback, OptionCritic
from sb3_options.plots import (
    plot_option_trajectory,
    plot_termination_maps,
    rollout_option_trajectory,
    termination_maps_from_model,
)

TIMESTEPS = int(os.environ.get("SB3_OPTIONS_EXAMPLE_TIMESTEPS", 30_000))
OUTPUT = Path(os.environ.get("SB3_OPTIONS_EXAMPLE_OUTPUT", "."))
OUTPUT.mkdir(parents=True, exist_ok=True)

# One torch thread: for networks this small more threads only contend for the cores (several times slower on a busy
# machine)
th.set_num_threads(1)

# A fixed goal (the east doorway) for the whole run: no goal change, so that the maps show one task's options
env_kwargs = dict(goal_change_episodes=None)
env = make_vec_env("FourRooms-v0", n_envs=1, seed=0, env_kwargs=env_kwargs)

# Tabular heads (no hidden layer over one-hot observations), the rollout and learning rate of the FourRooms-v0 entry;
# the intra-option keys stay at the constructor's defaults (the entry sets them to false)
model = OptionCritic(
    "MlpPolicy",
    env,
    num_options=4,
    learning_rate=3e-3,
    n_steps=128,
    batch_size=32,
    n_epochs=4,
    ent_coef=0.01,
    policy_kwargs=dict(net_arch=[], ortho_init=False),
    seed=0,
)
model.learn(total_timesteps=TIMESTEPS, callback=DeliberationCostCallback())
stats = model.option_stats.summary()
print(f"{model.num_timesteps} steps; mean option duration {stats.get('options/mean_duration', float('nan')):.1f} steps")

# beta_w(s) of every option w in every free cell, NaN on walls: an array (num_options, 13, 13)
grid_env = gym.make("FourRooms-v0", **env_kwargs)
maps = termination_maps_from_model(model, grid_env)
fig = plot_termination_maps(maps, grid_env.unwrapped.wall_mask, goal=grid_env.unwrapped.goal)
fig.savefig(OUTPUT / "four_rooms_termination_maps.png", dpi=120)

# One episode with the stateful predict: each move coloured by the option that made it
trajectory = rollout_option_trajectory(model, grid_env, deterministic=False, max_steps=200, seed=1)
fig = plot_option_trajectory(
    trajectory, grid_env.unwrapped.wall_mask, goal=grid_env.unwrapped.goal, num_options=model.num_options
)
fig.savefig(OUTPUT / "four_rooms_trajectory.png", dpi=120)
print(f"saved {OUTPUT / 'four_rooms_termination_maps.png'} and {OUTPUT / 'four_rooms_trajectory.png'}")
