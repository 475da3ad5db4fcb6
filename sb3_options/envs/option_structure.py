"""How the options of a model divide Four-Rooms in greedy episodes, and a callback that logs it during training."""

from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecNormalize

from sb3_options.common.statistics import live_options, option_structure
from sb3_options.envs.four_rooms import FourRoomsEnv
from sb3_options.plots.option_maps import (
    bottleneck_termination_ratio,
    rollout_option_trajectory,
    room_purity,
    termination_maps_from_model,
)


def greedy_trajectories(model: Any, env: gym.Env, n_episodes: int) -> list[list[tuple[tuple[int, int], int]]]:
    """
    :param model: An OptionCritic trained on Four-Rooms
    :param env: A Four-Rooms env (``gym.make("FourRooms-v0", ...)``), reset with the seeds ``0 .. n_episodes - 1``
    :param n_episodes: Number of greedy (``deterministic=True``) episodes
    :return: Each episode's ``(cell, option)`` steps, as :func:`~sb3_options.plots.option_maps.rollout_option_trajectory`
        returns them
    """
    return [rollout_option_trajectory(model, env, deterministic=True, seed=seed) for seed in range(n_episodes)]


def four_rooms_option_structure(
    model: Any, env: gym.Env, n_episodes: int = 20, live: list[int] | None = None
) -> dict[str, float | int]:
    """
    The option structure of ``model`` on Four-Rooms, in ``n_episodes`` greedy episodes.

    :param model: An OptionCritic trained on Four-Rooms
    :param env: The Four-Rooms env to run (its goal is the one the model is scored on; make it with
        ``goal_change_episodes=None`` so that the goal stays)
    :param n_episodes: Number of greedy episodes, from the starts that the seeds ``0 .. n_episodes - 1`` draw
    :param live: The options to score for room purity and the doorway ratio; by default the live ones of these
        episodes (at least :data:`~sb3_options.common.statistics.LIVE_SHARE` of their steps)
    :return: ``live_options`` (in these episodes), ``options_per_episode`` (distinct options in an episode, mean),
        ``room_purity`` (:func:`~sb3_options.plots.option_maps.room_purity` of the options scored) and
        ``doorway_termination_ratio`` (:func:`~sb3_options.plots.option_maps.bottleneck_termination_ratio` of the
        options scored, the goal left out)
    """
    if isinstance(n_episodes, bool) or not isinstance(n_episodes, (int, np.integer)) or n_episodes < 1:
        raise ValueError(f"n_episodes must be a positive integer, got {n_episodes!r}")
    grid = env.unwrapped
    if not isinstance(grid, FourRoomsEnv):
        raise TypeError(f"env must be a FourRoomsEnv (FourRooms-v0), got {type(grid).__name__}")
    trajectories = greedy_trajectories(model, env, n_episodes)
    steps = np.zeros(model.num_options, dtype=np.int64)
    for trajectory in trajectories:
        for _, option in trajectory[:-1]:  # the last entry repeats the final cell's option
            steps[option] += 1
    structure = option_structure(steps)
    if live is None:
        live = live_options(structure["shares"])
    maps = termination_maps_from_model(model, grid)
    return {
        "live_options": int(structure["live_options"]),
        "options_per_episode": float(np.mean([len({option for _, option in trajectory}) for trajectory in trajectories])),
        "room_purity": room_purity(trajectories, grid.rooms, live),
        "doorway_termination_ratio": bottleneck_termination_ratio(maps, grid.doorways, live, exclude=[grid.goal]),
    }


class FourRoomsStructureCallback(BaseCallback):
    """
    Log how the options divide Four-Rooms while an :class:`~sb3_options.OptionCritic` trains there: every
    ``eval_freq`` calls, ``n_episodes`` greedy episodes on a copy of the first training env (its goal at that time,
    kept fixed; its observation type and slip probability), scored by :func:`four_rooms_option_structure` and logged
    as ``eval/live_options``, ``eval/options_per_episode``, ``eval/room_purity`` and ``eval/doorway_termination_ratio``
    (beside ``EvalCallback``'s ``eval/mean_reward``). The greedy episodes use their own env and the model's stateless
    ``predict``: training is the same with or without it. Name it under ``callback:`` in an RL Zoo hyperparameter file.

    :param eval_freq: Calls (steps of the vectorised env) between two scorings, as ``EvalCallback``'s
    :param n_episodes: Greedy episodes per scoring
    :param verbose: 1 prints each scoring
    """

    def __init__(self, eval_freq: int = 10_000, n_episodes: int = 20, verbose: int = 0):
        super().__init__(verbose)
        for name, value in (("eval_freq", eval_freq), ("n_episodes", n_episodes)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
        self.eval_freq = int(eval_freq)
        self.n_episodes = int(n_episodes)
        self.last_structure: dict[str, float | int] | None = None

    def _init_callback(self) -> None:
        if not callable(getattr(getattr(self.model, "policy", None), "termination_probabilities", None)):
            raise TypeError(f"FourRoomsStructureCallback needs an OptionCritic model, got {type(self.model).__name__}")
        grid = self.training_env.get_attr("unwrapped", [0])[0]
        if not isinstance(grid, FourRoomsEnv):
            raise TypeError(f"FourRoomsStructureCallback needs a Four-Rooms training env, got {type(grid).__name__}")
        if isinstance(self.training_env, VecNormalize) and self.training_env.norm_obs:
            raise ValueError("FourRoomsStructureCallback runs raw observations: train Four-Rooms without norm_obs")
        self._env_kwargs = {"observation_type": grid.observation_type, "slip_prob": grid.slip_prob}

    def _on_step(self) -> bool:
        if self.n_calls % self.eval_freq == 0:
            goal = self.training_env.get_attr("goal", [0])[0]
            env = gym.make("FourRooms-v0", goal=goal, goal_change_episodes=None, **self._env_kwargs)
            self.last_structure = four_rooms_option_structure(self.model, env, self.n_episodes)
            for key, value in self.last_structure.items():
                self.logger.record(f"eval/{key}", value)
            if self.verbose >= 1:
                print(f"Four-Rooms options at {self.num_timesteps} steps: {self.last_structure}")
        return True
