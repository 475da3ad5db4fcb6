"""
A benchmark-only start for the interest functions on Four-Rooms: each option's interest seeded high in one room and low
elsewhere (option ``k`` in room ``k``, the doorways at 0.5), as the stored runs of Khetarpal et al.'s tabular code start,
then learned as usual, or held there (``frozen``: fixed initiation preferences by room). It measures what a seeded
start changes against the uniform start that ``OptionCriticPolicy(interest_functions=True)`` has; the zoo's
``callback`` list names it (``benchmarks/suites/options.yml``, ``callbacks``), and ``zoo_suite.py`` puts this folder on
the training process's path.
"""

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback


class SeededRoomInterest(BaseCallback):
    """
    :param high: Initial interest of each option in its own room
    :param low: Initial interest of each option in the other rooms
    :param frozen: Hold the interest at its seeded values (no interest learning), so that what the interest loss
        does to the rooms is told apart from what the terminations do at the doorways
    """

    def __init__(self, high: float = 0.9, low: float = 0.1, frozen: bool = False, verbose: int = 0):
        super().__init__(verbose)
        if not 0.0 < low < 1.0 or not 0.0 < high < 1.0:
            raise ValueError(f"high and low must be probabilities in (0, 1), got high={high} and low={low}")
        self.high, self.low, self.frozen = float(high), float(low), bool(frozen)

    def _on_training_start(self) -> None:
        if self.frozen:  # Adam skips parameters without gradients; a resumed run is held too
            self.model.policy.interest_net.requires_grad_(False)
        if self.model.num_timesteps > 0:  # a resumed run keeps what it learned
            return
        from sb3_options.envs.four_rooms import FourRoomsEnv

        policy = self.model.policy
        env = FourRoomsEnv(observation_type="onehot")
        cells = len(env.free_cells)
        if not getattr(policy, "interest_functions", False) or policy.interest_net.in_features != cells:
            raise ValueError(
                "SeededRoomInterest needs interest_functions=True on Four-Rooms' one-hot observations with net_arch=[] "
                f"(an interest head on the {cells} cells)"
            )
        rooms = np.array([env.rooms[cell] for cell in env.free_cells])
        if policy.num_options != rooms.max() + 1:
            raise ValueError(f"SeededRoomInterest needs one option per room ({rooms.max() + 1}), got {policy.num_options}")
        logit = {True: np.log(self.high / (1 - self.high)), False: np.log(self.low / (1 - self.low))}
        weights = np.array([[logit[room == k] if room >= 0 else 0.0 for room in rooms] for k in range(policy.num_options)])
        with th.no_grad():
            policy.interest_net.weight.copy_(th.as_tensor(weights, dtype=policy.interest_net.weight.dtype))
            policy.interest_net.bias.zero_()

    def _on_step(self) -> bool:
        return True
