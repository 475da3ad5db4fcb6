"""
What an ``option_critic`` trial of ``rl_zoo3.train -optimize`` reports to Optuna.

The zoo's objective is the deterministic evaluation at the trial's end. The paper's metric is the average return of
all training episodes, and the two can rank entries differently (``docs/benchmark.md``: trials of the study
``oc-lunarlander-v3-base`` that evaluate higher after 200k steps average far less over the paper's 2000 episodes).
Every trial records its training episodes' average return (``trial.user_attrs["train_average_return"]``, with
``train_episodes``); with ``SB3_OPTIONS_OBJECTIVE=train_average_return`` in the workers' environment it is also the
trial's value, which the sampler then optimises, and what the trial reports at the zoo's intermediate evaluations, so
that the pruner compares trials on the number they are ranked by (:class:`TrainingReturnTrial`). A study keeps what
its first trial reported (study user attribute ``intermediate_values``): a study whose trials reported evaluations
before the attribute existed goes on reporting evaluations, so that its pruner compares like with like.
"""

import math
import os
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

ENV_VAR = "SB3_OPTIONS_OBJECTIVE"
#: ``evaluation``: the zoo's own objective; ``train_average_return``: the trial's training episodes' average return
OBJECTIVES = ("evaluation", "train_average_return")


#: Study user attribute: what its trials report at the intermediate evaluations (one of :data:`OBJECTIVES`)
INTERMEDIATE_ATTR = "intermediate_values"


def objective_name() -> str:
    """:return: The objective chosen by ``SB3_OPTIONS_OBJECTIVE`` (``evaluation`` when unset)."""
    name = os.environ.get(ENV_VAR, "").strip() or "evaluation"
    if name not in OBJECTIVES:
        raise ValueError(f"{ENV_VAR}={name!r}: accepted values are {', '.join(OBJECTIVES)}")
    return name


def intermediate_values(study: Any, objective: str) -> str:
    """
    What the trials of ``study`` report at the zoo's intermediate evaluations, fixed by the study's first trial.

    :param study: The Optuna study
    :param objective: The objective of this worker (:func:`objective_name`)
    :return: ``objective`` for a new study; ``evaluation`` for a study whose trials reported before the study recorded
        the choice (they reported the zoo's evaluations); else the study's recorded choice
    """
    name = study.user_attrs.get(INTERMEDIATE_ATTR)
    if name is None:
        reported_before = any(trial.intermediate_values for trial in study.get_trials(deepcopy=False))
        name = "evaluation" if reported_before else objective
        study.set_user_attr(INTERMEDIATE_ATTR, name)
    return name


class TrainingReturnTrial:
    """
    An Optuna trial whose ``report`` gives the average return of the training episodes so far in place of the value
    passed (the zoo's ``TrialEvalCallback`` passes its evaluation); everything else is the wrapped trial's. The
    :class:`TrainingReturnRecorder` built with it supplies the average. Before any training episode has ended it reports
    nothing, and a trial with no report at a step is not pruned there.

    :param trial: The Optuna trial
    """

    def __init__(self, trial: Any):
        self.trial = trial
        self.recorder: TrainingReturnRecorder | None = None

    def report(self, value: float, step: int) -> None:
        """:param value: Ignored (the zoo's evaluation); :param step: The intermediate step"""
        if self.recorder is not None and self.recorder.episodes:
            self.trial.report(self.recorder.average_return, step)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.trial, name)


class TrainingReturnRecorder(BaseCallback):
    """
    Average return of the training episodes that ended during ``learn`` (the ``episode`` entries that SB3's Monitor
    puts in ``infos``), written into the trial's user attributes at the end of training.

    :param trial: The Optuna trial being trained (a :class:`TrainingReturnTrial` reports the average this records)
    """

    def __init__(self, trial: Any):
        super().__init__()
        self.trial = trial
        self.total_return = 0.0
        self.episodes = 0
        if isinstance(trial, TrainingReturnTrial):
            trial.recorder = self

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
