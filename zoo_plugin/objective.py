"""
What an ``option_critic`` trial of ``rl_zoo3.train -optimize`` reports to Optuna.

The zoo's objective is the deterministic evaluation at the trial's end. The paper's metric is the average return of
all training episodes, and the two can rank entries differently (``docs/benchmark.md``: trials of the study
``oc-lunarlander-v3-base`` that evaluate higher after 200k steps average far less over the paper's 2000 episodes).
Every trial records its training episodes' average return (``trial.user_attrs["train_average_return"]``, with
``train_episodes``); with ``SB3_OPTIONS_OBJECTIVE=train_average_return`` in the workers' environment it is also the
trial's value, which the sampler then optimises. Pruning still reads the zoo's intermediate evaluations.
"""

import math
import os
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

ENV_VAR = "SB3_OPTIONS_OBJECTIVE"
#: ``evaluation``: the zoo's own objective; ``train_average_return``: the trial's training episodes' average return
OBJECTIVES = ("evaluation", "train_average_return")


def objective_name() -> str:
    """:return: The objective chosen by ``SB3_OPTIONS_OBJECTIVE`` (``evaluation`` when unset)."""
    name = os.environ.get(ENV_VAR, "").strip() or "evaluation"
    if name not in OBJECTIVES:
        raise ValueError(f"{ENV_VAR}={name!r}: accepted values are {', '.join(OBJECTIVES)}")
    return name


class TrainingReturnRecorder(BaseCallback):
    """
    Average return of the training episodes that ended during ``learn`` (the ``episode`` entries that SB3's Monitor
    puts in ``infos``), written into the trial's user attributes at the end of training.

    :param trial: The Optuna trial being trained
    """

    def __init__(self, trial: Any):
        super().__init__()
        self.trial = trial
        self.total_return = 0.0
        self.episodes = 0

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            episode = info.get("episode")
            if episode is not None:
                self.total_return += float(episode["r"])
                self.episodes += 1
        return True

    @property
    def average_return(self) -> float:
        """:return: The average return of the episodes so far (-inf before the first one ends)."""
        return self.total_return / self.episodes if self.episodes else -math.inf

    def _on_training_end(self) -> None:
        self.trial.set_user_attr("train_episodes", self.episodes)
        self.trial.set_user_attr("train_average_return", self.average_return)
