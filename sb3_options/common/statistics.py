"""Running statistics of option use: durations, switches per episode, termination probability, usage."""

from collections import deque

import numpy as np

#: An option is *live* when it takes at least this share of the steps
LIVE_SHARE = 0.1


def live_options(shares: np.ndarray | list[float]) -> list[int]:
    """
    :param shares: Each option's share of the steps, shape (num_options,)
    :return: The live options (at least :data:`LIVE_SHARE` of the steps), in order
    """
    return [k for k, share in enumerate(shares) if share >= LIVE_SHARE]


def option_structure(step_counts: np.ndarray) -> dict[str, float | list[float]]:
    """
    How the steps are spread over the options.

    :param step_counts: Steps spent in each option, shape (num_options,)
    :return: ``shares`` (of the steps, per option), ``entropy`` (of the shares, normalised by ``log(num_options)``:
        1 when every option has the same share, 0 when one option has them all; 0 with a single option) and
        ``live_options`` (options with at least :data:`LIVE_SHARE` of the steps)
    """
    counts = np.asarray(step_counts, dtype=np.float64)
    total = counts.sum()
    shares = counts / total if total > 0 else np.zeros_like(counts)
    nonzero = shares[shares > 0]
    # + 0.0: one option with every step gives -0.0
    entropy = float(-(nonzero * np.log(nonzero)).sum() / np.log(len(counts))) + 0.0 if len(counts) > 1 else 0.0
    return {"shares": shares.tolist(), "entropy": entropy, "live_options": len(live_options(shares))}


def option_agreement(option_log_probs: np.ndarray, options: np.ndarray) -> float:
    """
    How much the options not in force learn from a rollout's steps: the mean over steps and over those options of the
    weight ``min(1, pi_w(a_t | s_t) / pi_{w_t}(a_t | s_t))`` that ``intra_option_policies`` and ``intra_option_values``
    give them. 1 where every option would take the actions as the one in force did, 0 where none would (the options
    then learn from their own steps only, as separate policies).

    :param option_log_probs: ``log pi_w(a_t | s_t)`` of every option, shape (..., num_options)
    :param options: The option in force at each step, shape (...)
    :return: The mean weight; nan with a single option
    """
    num_options = option_log_probs.shape[-1]
    if num_options < 2:
        return float("nan")
    log_probs = option_log_probs.reshape(-1, num_options).astype(np.float64)
    in_force = np.take_along_axis(log_probs, options.reshape(-1, 1).astype(np.int64), axis=1)
    weights = np.exp(np.minimum(log_probs - in_force, 0.0))
    # the option in force weighs 1 in each row's sum
    return float(np.mean((weights.sum(axis=1) - 1.0) / (num_options - 1)))


class OptionStatistics:
    """
    Per-env bookkeeping of how options are used during training.

    A *segment* is a maximal run of steps of one env with the same option (re-choosing the option that just
    terminated continues the segment); a *switch* is a change of option inside an episode, the quantity of the
    paper's Figure 5.

    :param n_envs: Number of environments
    :param num_options: Number of options
    :param window_size: Number of finished segments and episodes averaged over
    """

    def __init__(self, n_envs: int, num_options: int, window_size: int = 100):
        self.n_envs = n_envs
        self.num_options = num_options
        self.segment_lengths: deque[int] = deque(maxlen=10 * window_size)
        self.episode_switches: deque[int] = deque(maxlen=window_size)
        self._current_length = np.zeros(n_envs, dtype=np.int64)
        self._current_switches = np.zeros(n_envs, dtype=np.int64)
        self._previous_options = np.zeros(n_envs, dtype=np.int64)
        # steps of the current episode in each option, over its segments that ended (the current one is added on read,
        # so that a step costs no per-option update)
        self._closed_option_steps = np.zeros((n_envs, num_options), dtype=np.int64)
        self._rows = np.arange(n_envs)
        self.reset_counters()

    def reset_counters(self) -> None:
        """Restart the per-log-interval counters (usage, termination probability and rate)."""
        self.usage = np.zeros(self.num_options, dtype=np.int64)
        self._termination_prob_sum = 0.0
        self._termination_count = 0
        self._termination_samples = 0

    def on_options(self, options: np.ndarray, episode_starts: np.ndarray) -> None:
        """
        Record the options chosen for the current step (segments and switches only: the rest is counted per rollout).

        :param options: Option of each env at ``s_t``
        :param episode_starts: Whether ``s_t`` starts an episode
        """
        # np.count_nonzero rather than .any(): a ufunc reduction costs ~1 us on these few elements, twice a step
        switched = options != self._previous_options
        any_start = np.count_nonzero(episode_starts) > 0
        if any_start:
            switched &= ~episode_starts
        if np.count_nonzero(switched):
            self.segment_lengths.extend(self._current_length[switched].tolist())
            rows = self._rows[switched]
            self._closed_option_steps[rows, self._previous_options[rows]] += self._current_length[rows]
            self._current_switches += switched
            self._current_length[switched] = 0
        if any_start:
            self._current_length[episode_starts] = 0
            self._current_switches[episode_starts] = 0
            self._closed_option_steps[episode_starts] = 0
        self._current_length += 1
        self._previous_options = options

    def on_rollout(
        self, options: np.ndarray, terminations: np.ndarray, episode_starts: np.ndarray, termination_probs: np.ndarray
    ) -> None:
        """
        Count usage, termination draws and probabilities over a whole rollout at once.

        :param options: Options of the rollout, shape (n_steps, n_envs)
        :param terminations: Whether the previous option terminated at each step
        :param episode_starts: Whether each step starts an episode (no termination is drawn there)
        :param termination_probs: ``beta`` of the previous option at each step
        """
        ongoing = 1.0 - episode_starts
        self.usage += np.bincount(options.ravel(), minlength=self.num_options)
        self._termination_prob_sum += float(np.sum(termination_probs * ongoing))
        self._termination_count += int(np.sum(terminations * ongoing))
        self._termination_samples += int(np.sum(ongoing))

    @property
    def current_switches(self) -> np.ndarray:
        """Option switches of each env's current episode so far."""
        return self._current_switches

    @property
    def current_option_steps(self) -> np.ndarray:
        """Steps of each env's current episode so far in each option, shape (n_envs, num_options)."""
        steps = self._closed_option_steps.copy()
        steps[self._rows, self._previous_options] += self._current_length
        return steps

    def on_dones(self, dones: np.ndarray) -> None:
        """
        Close the segments and episodes of the envs whose episode just ended.

        :param dones: Whether each env's episode ended at this step
        """
        if not np.count_nonzero(dones):
            return
        for idx in np.flatnonzero(dones):
            self.segment_lengths.append(int(self._current_length[idx]))
            self.episode_switches.append(int(self._current_switches[idx]))

    def summary(self) -> dict[str, float]:
        """:return: the values to log, under SB3 logger keys."""
        out: dict[str, float] = {}
        if self.segment_lengths:
            out["options/mean_duration"] = float(np.mean(self.segment_lengths))
        if self.episode_switches:
            out["options/switches_per_episode"] = float(np.mean(self.episode_switches))
        if self._termination_samples:
            out["options/termination_prob"] = self._termination_prob_sum / self._termination_samples
            out["options/termination_rate"] = self._termination_count / self._termination_samples
        if self.usage.sum():
            structure = option_structure(self.usage)
            for option, share in enumerate(structure["shares"]):
                out[f"options/usage_{option}"] = share
            out["options/usage_entropy"] = structure["entropy"]
            out["options/live_options"] = float(structure["live_options"])
        return out
