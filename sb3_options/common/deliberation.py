"""
Deliberation cost: the margin ``eta`` added to the termination advantage (Harb et al. 2018),
and its flexible form ``eta = 1 / (1 + kappa)`` (the flexible-deliberation-cost paper).

Everything here is plain numpy, one entry per environment, so that it can be tested on scripted
option sequences and saved with the model.

Timing convention (shared with :class:`~sb3_options.OptionCritic`): at every rollout step ``t`` and for
every env ``i``, once the option ``w_t`` active at ``s_t`` is known, :meth:`FlexibleDeliberationCost.step`
is called with

- ``episode_starts[i]``: ``s_t`` is the first state of an episode (``w_t`` was chosen fresh),
- ``terminations[i]``: the option ``w_{t-1}`` terminated at ``s_t`` (Bernoulli draw of ``beta``),
  always ``False`` at an episode start,
- ``options[i]``: ``w_t``, ``previous_options[i]``: ``w_{t-1}`` (ignored at an episode start).

It returns the ``eta`` in force for the transition ``t``, i.e. the margin used in the termination loss of
``w_t`` at ``s_{t+1}``.
"""

from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import numpy as np

from sb3_options.common.utils import check_finite_float, drop_removed_keywords

KAPPA_RULES = ("duration", "reselect", "literal")
ETA_SCHEDULES = ("inverse", "inverse_sqrt", "exponential")
#: Keywords removed after sb3-options 0.1.0, each with its value that changed nothing (every state 0.1.0 saved has it)
REMOVED_KEYWORDS = {"relative_to": None}
#: What a state saved by sb3-options 0.1.0 has of ``relative_to``'s running gap: nothing it did without it
REMOVED_STATE = ("gap_momentum", "gap_scale", "gap_updates")


@runtime_checkable
class DeliberationCostSource(Protocol):
    """
    What an algorithm asks for the deliberation cost in force while something other than its fixed
    ``deliberation_cost`` provides it (:class:`~sb3_options.DeliberationCostCallback` does).
    """

    def deliberation_costs(
        self, options: np.ndarray, previous_options: np.ndarray, terminations: np.ndarray, episode_starts: np.ndarray
    ) -> np.ndarray:
        """
        The ``eta`` of each env for the transition from the current state, with the timing convention of this
        module (:meth:`FlexibleDeliberationCost.step`).
        """
        ...


def _check_choice(name: str, value: str, accepted: tuple[str, ...]) -> None:
    if value not in accepted:
        raise ValueError(f"Unknown {name} {value!r}: accepted values are {', '.join(repr(v) for v in accepted)}")


def eta_schedule(schedule: str, scale: float = 1.0, decay: float = 1.0) -> Callable[[np.ndarray], np.ndarray]:
    """
    The map from ``kappa`` to ``eta``.

    - ``"inverse"``: ``scale / (1 + kappa)`` (the paper),
    - ``"inverse_sqrt"``: ``scale / sqrt(1 + kappa)`` (slower decay, one of the paper's suggested variants),
    - ``"exponential"``: ``scale * exp(-decay * kappa)``.

    :param schedule: Name of the schedule
    :param scale: Multiplier of the cost, in reward units
    :param decay: Rate of the exponential schedule
    :return: A vectorised function of ``kappa``
    """
    _check_choice("schedule", schedule, ETA_SCHEDULES)
    if schedule == "inverse":
        return lambda kappa: scale / (1.0 + kappa)
    if schedule == "inverse_sqrt":
        return lambda kappa: scale / np.sqrt(1.0 + kappa)
    return lambda kappa: scale * np.exp(-decay * kappa)


class FlexibleDeliberationCost:
    """
    Per-env state of the flexible deliberation cost: the counter ``kappa`` and the cost ``eta``.

    Counting rules for ``kappa`` (the paper's text and its Algorithm 1 read differently):

    - ``"duration"`` (default): ``kappa`` is the number of steps the active option has been running, i.e. since a
      different option was last chosen (re-choosing the same option after a termination does not reset it).
      This is what the paper's text describes throughout (abstract, Sections 1, 4 and 6: a cost "inversely
      proportional to the time spent in a given option", "that decreases over time as the agent remains within
      the same option"), it is defined at every step, and it keeps ``eta`` high exactly when options are short,
      which is when the cost is needed to prevent their degeneration into primitive actions.
    - ``"reselect"``: at each termination ``kappa += 1`` if the newly chosen option is the one that terminated,
      else ``kappa = 0`` (Algorithm 1, lines 15-21, with ``w_previous`` read as the terminating option).
    - ``"literal"``: Algorithm 1 exactly as printed: ``w_previous`` is overwritten after every choice, so the test
      on line 16 never sees a change; ``kappa`` counts every termination and is never reset (not even at episode
      starts), and ``eta`` anneals over training.

    With ``"duration"`` and ``"reselect"``, ``kappa`` restarts at 0 at every episode start.

    :param n_envs: Number of environments
    :param kappa_rule: One of ``"duration"``, ``"reselect"``, ``"literal"``
    :param schedule: One of ``"inverse"``, ``"inverse_sqrt"``, ``"exponential"`` (see :func:`eta_schedule`)
    :param scale: Multiplier of ``eta`` (reward units); the paper uses 1
    :param decay: Rate of the ``"exponential"`` schedule
    :param smoothing: Moving-average coefficient in [0, 1) applied to ``kappa`` before the schedule
        (``kappa_s <- smoothing * kappa_s + (1 - smoothing) * kappa``): the paper's suggested mitigation of
        abrupt changes of ``eta``; 0 disables it
    """

    def __init__(
        self,
        n_envs: int,
        kappa_rule: str = "duration",
        schedule: str = "inverse",
        scale: float = 1.0,
        decay: float = 1.0,
        smoothing: float = 0.0,
    ):
        if isinstance(n_envs, bool) or not isinstance(n_envs, (int, np.integer)) or n_envs < 1:
            raise ValueError(f"n_envs must be a positive integer, got {n_envs!r}")
        _check_choice("kappa_rule", kappa_rule, KAPPA_RULES)
        _check_choice("schedule", schedule, ETA_SCHEDULES)
        self.n_envs = int(n_envs)
        self.kappa_rule = kappa_rule
        self.schedule = schedule
        self.scale = check_finite_float("scale", scale, low=0.0)
        self.decay = check_finite_float("decay", decay, low=0.0)
        self.smoothing = check_finite_float("smoothing", smoothing, low=0.0)
        if self.smoothing >= 1.0:
            raise ValueError(f"smoothing must be in [0, 1), got {self.smoothing:g}")
        self._schedule_fn = eta_schedule(schedule, self.scale, self.decay)
        self.kappa = np.zeros(self.n_envs, dtype=np.float64)
        self.smoothed_kappa = np.zeros(self.n_envs, dtype=np.float64)
        self.eta = self._schedule_fn(self.smoothed_kappa)

    def config(self) -> dict[str, Any]:
        """:return: The constructor arguments, to compare a saved state with a requested configuration."""
        return {
            "n_envs": self.n_envs,
            "kappa_rule": self.kappa_rule,
            "schedule": self.schedule,
            "scale": self.scale,
            "decay": self.decay,
            "smoothing": self.smoothing,
        }

    def step(
        self,
        options: np.ndarray,
        previous_options: np.ndarray,
        terminations: np.ndarray,
        episode_starts: np.ndarray,
    ) -> np.ndarray:
        """
        Update ``kappa`` and ``eta`` after the option of each env was chosen for the current step.

        :param options: Option active at ``s_t`` for each env, shape (n_envs,)
        :param previous_options: Option active at ``s_{t-1}`` for each env (ignored at episode starts)
        :param terminations: Whether ``previous_options`` terminated at ``s_t``
        :param episode_starts: Whether ``s_t`` starts an episode
        :return: ``eta`` in force for the transition from ``s_t``, shape (n_envs,)
        """
        options = np.asarray(options).reshape(self.n_envs)
        previous_options = np.asarray(previous_options).reshape(self.n_envs)
        starts = np.asarray(episode_starts, dtype=bool).reshape(self.n_envs)
        terminated = np.asarray(terminations, dtype=bool).reshape(self.n_envs) & ~starts
        same = options == previous_options

        if self.kappa_rule == "duration":
            self.kappa = np.where(starts | ~same, 0.0, self.kappa + 1.0)
        elif self.kappa_rule == "reselect":
            updated = np.where(same, self.kappa + 1.0, 0.0)
            self.kappa = np.where(starts, 0.0, np.where(terminated, updated, self.kappa))
        else:  # literal
            self.kappa = self.kappa + terminated

        if self.smoothing > 0.0:
            smoothed = self.smoothing * self.smoothed_kappa + (1.0 - self.smoothing) * self.kappa
            # A new episode restarts the average too, except for the literal rule which never resets.
            if self.kappa_rule != "literal":
                smoothed = np.where(starts, self.kappa, smoothed)
            self.smoothed_kappa = smoothed
        else:
            self.smoothed_kappa = self.kappa.copy()
        self.eta = self._schedule_fn(self.smoothed_kappa)
        return self.eta.astype(np.float32)

    def reset(self, env_indices: np.ndarray | None = None) -> None:
        """
        Set ``kappa`` back to 0 (and ``eta`` to its initial value).

        :param env_indices: Envs to reset (all when ``None``)
        """
        idx = slice(None) if env_indices is None else np.asarray(env_indices)
        self.kappa[idx] = 0.0
        self.smoothed_kappa[idx] = 0.0
        self.eta = self._schedule_fn(self.smoothed_kappa)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        del state["_schedule_fn"]  # a lambda: rebuilt from the config on load
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        # a state saved by sb3-options 0.1.0 in reward units loads (its option-gap fields did nothing then); one
        # measured in option-value gaps is refused (a ValueError, which SB3's load passes on)
        state = drop_removed_keywords("DeliberationCostCallback", state, REMOVED_KEYWORDS)
        self.__dict__.update({key: value for key, value in state.items() if key not in REMOVED_STATE})
        self._schedule_fn = eta_schedule(self.schedule, self.scale, self.decay)
