"""
A benchmark-only slower interest for Four-Rooms: the interest head's logits multiplied by ``scale`` during training, so
that with Adam (whose step on a weight does not depend on its gradient's size) the logits move ``scale`` times as far per
update as the other heads', from the same uniform start (zero logits). At the end of training the factor is folded into
the head's weights, so the saved model is a plain ``interest_functions=True`` policy. It measures whether interest that
follows the option values more slowly lets the values divide the rooms first; the zoo's ``callback`` list names it
(``benchmarks/suites/options.yml``, ``callbacks``), and ``zoo_suite.py`` puts this folder on the training process's path.
"""

from typing import Any

import torch as th
from stable_baselines3.common.callbacks import BaseCallback


class SlowInterest(BaseCallback):
    """
    :param scale: Factor on the interest logits while training, in (0, 1]
    """

    def __init__(self, scale: float = 0.1, verbose: int = 0):
        super().__init__(verbose)
        if not 0.0 < scale <= 1.0:
            raise ValueError(f"scale must be in (0, 1], got {scale}")
        self.scale = float(scale)
        self._hook: Any = None

    def _on_training_start(self) -> None:
        policy = self.model.policy
        if not getattr(policy, "interest_functions", False):
            raise ValueError("SlowInterest needs a policy with interest_functions=True")
        # a checkpoint saved mid-run holds the unfolded weights, so a resumed run scales them again
        self._hook = policy.interest_net.register_forward_hook(lambda module, inputs, output: output * self.scale)

    def _on_training_end(self) -> None:
        if self._hook is None:
            return
        self._hook.remove()
        self._hook = None
        with th.no_grad():
            for parameter in self.model.policy.interest_net.parameters():
                parameter.mul_(self.scale)

    def _on_step(self) -> bool:
        return True
