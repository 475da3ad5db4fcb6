"""sb3-options: the option-critic architecture with fixed and flexible deliberation cost for Stable-Baselines3."""

from sb3_options.common.callbacks import DeliberationCostCallback, OptionEpisodeRecorder
from sb3_options.common.deliberation import FlexibleDeliberationCost
from sb3_options.common.mujoco_warnings import filter_mujoco_warnings
from sb3_options.envs import FourRoomsEnv, register_envs
from sb3_options.envs.option_structure import FourRoomsStructureCallback
from sb3_options.option_critic import OptionCritic

# FourRooms-v0 is available as soon as the package is imported, as gymnasium's own environments are.
register_envs()
filter_mujoco_warnings()

__version__ = "0.3.0"

__all__ = [
    "DeliberationCostCallback",
    "FlexibleDeliberationCost",
    "FourRoomsEnv",
    "FourRoomsStructureCallback",
    "OptionCritic",
    "OptionEpisodeRecorder",
    "__version__",
]
