"""Environments shipped with sb3-options."""

import gymnasium as gym

from sb3_options.envs.four_rooms import DEFAULT_GOAL, FourRoomsEnv, expected_steps_to_goal

__all__ = ["DEFAULT_GOAL", "FourRoomsEnv", "expected_steps_to_goal", "register_envs"]


def register_envs() -> None:
    """
    Register the environments of this package with gymnasium (``FourRooms-v0``).
    Safe to call several times: ids already in ``gymnasium.registry`` are left alone.
    """
    if "FourRooms-v0" not in gym.registry:
        gym.register(
            id="FourRooms-v0",
            entry_point="sb3_options.envs.four_rooms:FourRoomsEnv",
            max_episode_steps=1000,
        )
