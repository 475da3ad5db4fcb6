"""
Four-Rooms, the paper's Figure 2: for an agent trained with the tabular configuration of ``four_rooms.py`` (goal in
the east doorway, no goal change), the termination probability of each option over the grid (walls in yellow) and one
episode coloured by the active option; for the original option-critic and the flexible deliberation cost.

Writes benchmarks/results/four_rooms_maps/{variant}_seed{seed}.json (the maps and the trajectory) and the PNGs;
an existing JSON is redrawn, not retrained.

    python benchmarks/four_rooms_maps.py --episodes 1000 --seed 0
"""

import argparse
import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.callbacks import StopTrainingOnMaxEpisodes
from stable_baselines3.common.env_util import make_vec_env

from sb3_options import DeliberationCostCallback, OptionCritic
from sb3_options.plots import (
    plot_option_trajectory,
    plot_termination_maps,
    rollout_option_trajectory,
    termination_maps_from_model,
)

sys.path.insert(0, str(Path(__file__).parent))
from four_rooms import POLICY_KWARGS, TABULAR  # noqa: E402

RESULTS = Path(__file__).parent / "results" / "four_rooms_maps"


def train_and_map(variant: str, seed: int, episodes: int, termination_lr_scale: float) -> dict:
    env = make_vec_env("FourRooms-v0", n_envs=1, seed=seed, env_kwargs=dict(goal_change_episodes=None))
    policy_kwargs = dict(**POLICY_KWARGS, termination_lr_scale=termination_lr_scale)
    model = OptionCritic("MlpPolicy", env, seed=seed, policy_kwargs=policy_kwargs, **TABULAR)
    callbacks = [StopTrainingOnMaxEpisodes(episodes)]
    if variant == "flexible":
        callbacks.append(DeliberationCostCallback())
    model.learn(10**8, callback=callbacks)
    grid = gym.make("FourRooms-v0", goal_change_episodes=None)
    maps = termination_maps_from_model(model, grid)
    trajectory = rollout_option_trajectory(model, grid, deterministic=False, max_steps=300, seed=seed + 1)
    return {
        "variant": variant,
        "seed": seed,
        "episodes": episodes,
        "termination_lr_scale": termination_lr_scale,
        "timesteps": model.num_timesteps,
        "goal": list(grid.unwrapped.goal),
        "termination_maps": np.where(np.isnan(maps), None, maps).tolist(),
        "trajectory": [[list(cell), int(option)] for cell, option in trajectory],
        "mean_option_duration": model.option_stats.summary().get("options/mean_duration"),
    }


def draw(result: dict, folder: Path) -> None:
    grid = gym.make("FourRooms-v0", goal_change_episodes=None)
    wall_mask = grid.unwrapped.wall_mask
    maps = np.array(result["termination_maps"], dtype=float)
    goal = tuple(result["goal"])
    name = f"{result['variant']}_seed{result['seed']}"
    titles = [f"{result['variant']}: option {k}" for k in range(len(maps))]
    plot_termination_maps(maps, wall_mask, goal=goal, titles=titles).savefig(folder / f"{name}_terminations.png", dpi=110)
    trajectory = [(tuple(cell), option) for cell, option in result["trajectory"]]
    plot_option_trajectory(trajectory, wall_mask, goal=goal, num_options=len(maps)).savefig(
        folder / f"{name}_trajectory.png", dpi=110
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--variants", nargs="+", choices=("original", "flexible"), default=["original", "flexible"])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--termination-lr-scale", type=float, default=1.0)
    args = parser.parse_args()
    th.set_num_threads(1)  # one core per run: two runs share this 2-core machine
    RESULTS.mkdir(parents=True, exist_ok=True)
    for variant in args.variants:
        path = RESULTS / f"{variant}_seed{args.seed}.json"
        if not path.exists():
            path.write_text(json.dumps(train_and_map(variant, args.seed, args.episodes, args.termination_lr_scale)) + "\n")
        result = json.loads(path.read_text())
        draw(result, RESULTS)
        print(f"{variant}: {result['timesteps']} steps, mean option duration {result['mean_option_duration']}")


if __name__ == "__main__":
    main()
