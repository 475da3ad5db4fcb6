"""Rollout buffers that also store, per step and per env, the option in force and its termination."""

from collections.abc import Generator

import numpy as np
import torch as th
from stable_baselines3.common.buffers import DictRolloutBuffer, RolloutBuffer
from stable_baselines3.common.vec_env import VecNormalize

from sb3_options.common.type_aliases import DictOptionRolloutBufferSamples, OptionRolloutBufferSamples
from sb3_options.common.utils import numpy_to_device

# Per-step fields added to SB3's rollout buffer, all of shape (n_steps, n_envs).
_OPTION_FIELDS = {
    "options": np.int64,  # option w_t active at s_t, the one that chose a_t
    "previous_options": np.int64,  # option w_{t-1}, whose termination is evaluated at s_t
    "terminations": np.float32,  # whether w_{t-1} terminated at s_t (the Bernoulli draw)
    "termination_probs": np.float32,  # beta_{w_{t-1}}(s_t), the probability of that draw (for logging)
    "etas": np.float32,  # deliberation cost in force for the transition t (for logging)
    "termination_etas": np.float32,  # deliberation cost of the transition t-1, used at s_t
}


class _OptionFields:
    """
    The option-specific part of the rollout buffers, placed before SB3's buffer class in the MRO.

    The termination loss of the option ``w_{t-1}`` is evaluated at ``s_t``, which is the observation stored at
    step ``t``: storing ``w_{t-1}`` and its ``eta`` next to it avoids keeping a second copy of the observations
    (``s_{t+1}``). It is masked where ``s_t`` starts an episode, since ``w_{t-1}`` then belongs to another episode.
    """

    _samples_type: type
    buffer_size: int
    n_envs: int
    pos: int
    full: bool
    generator_ready: bool
    episode_starts: np.ndarray
    options: np.ndarray
    previous_options: np.ndarray
    terminations: np.ndarray
    termination_probs: np.ndarray
    etas: np.ndarray
    termination_etas: np.ndarray
    termination_masks: np.ndarray
    #: ``log pi_w(a_t | s_t)`` of every option before the update, shape (n_steps, n_envs, num_options) and flattened
    #: with the other fields by ``get``, when the algorithm needs it (``OptionCritic(intra_option_clip="own")`` sets
    #: it before sampling); ``None`` otherwise
    old_option_log_probs: np.ndarray | None

    def reset(self) -> None:
        for name, dtype in _OPTION_FIELDS.items():
            setattr(self, name, np.zeros((self.buffer_size, self.n_envs), dtype=dtype))
        self.old_option_log_probs = None
        self._packed: tuple[np.ndarray, np.ndarray] | None = None
        super().reset()  # type: ignore[misc]

    def add(
        self,
        obs: np.ndarray | dict[str, np.ndarray],
        action: np.ndarray,
        reward: np.ndarray,
        episode_start: np.ndarray,
        value: th.Tensor,
        log_prob: th.Tensor,
        option: np.ndarray,
        previous_option: np.ndarray,
        termination: np.ndarray,
        eta: np.ndarray,
        termination_eta: np.ndarray,
        termination_prob: np.ndarray | None = None,
    ) -> None:
        """
        :param obs: Observation ``s_t``
        :param action: Action ``a_t``
        :param reward: Reward ``r_t``
        :param episode_start: Whether ``s_t`` starts an episode
        :param value: ``Q_Omega(s_t, w_t)``
        :param log_prob: ``log pi_{w_t}(a_t | s_t)``
        :param option: ``w_t``
        :param previous_option: ``w_{t-1}``
        :param termination: Whether ``w_{t-1}`` terminated at ``s_t``
        :param eta: Deliberation cost of transition ``t``
        :param termination_eta: Deliberation cost of transition ``t-1``
        :param termination_prob: Termination probability of ``w_{t-1}`` at ``s_t`` (for logging)
        """
        # each a value per env, shape (n_envs,) (or one value for all): assigned into the row as it is, a reshape
        # costing more than the copy on a rollout step
        self.options[self.pos] = option
        self.previous_options[self.pos] = previous_option
        self.terminations[self.pos] = termination
        self.etas[self.pos] = eta
        self.termination_etas[self.pos] = termination_eta
        if termination_prob is not None:
            self.termination_probs[self.pos] = termination_prob
        super().add(obs, action, reward, episode_start, value, log_prob)  # type: ignore[misc]

    def get(self, batch_size: int | None = None) -> Generator:
        """
        :param batch_size: Minibatch size (the whole buffer when ``None``)
        :return: A generator of shuffled minibatches
        """
        assert self.full, "The rollout buffer must be full before sampling from it"
        if not self.generator_ready:
            self.termination_masks = 1.0 - self.episode_starts
            for name in (*_OPTION_FIELDS, "termination_masks"):
                setattr(self, name, self.swap_and_flatten(getattr(self, name)))  # type: ignore[attr-defined]
            if self.old_option_log_probs is not None:
                self.old_option_log_probs = self.swap_and_flatten(self.old_option_log_probs)  # type: ignore[attr-defined]
        yield from super().get(batch_size)  # type: ignore[misc]

    def _get_samples(self, batch_inds: np.ndarray, env: VecNormalize | None = None):  # type: ignore[no-untyped-def]
        # SB3's fields and ours, each a fresh copy of its rows shared with its tensor; the per-sample scalars are packed
        # once per rollout into one float and one integer array, so that a minibatch indexes and wraps two arrays
        # instead of eight (each row of the packed arrays is contiguous, as the separate arrays are: the same numbers)
        if self._packed is None:
            self._packed = self._pack()
        floats, integers = self._packed
        device = self.device  # type: ignore[attr-defined]
        # np.take along the samples: C-contiguous rows, where floats[:, batch_inds] would give strided ones
        scalars = numpy_to_device(np.take(floats, batch_inds, 1), device)
        values, log_probs, advantages, returns, termination_etas, masks = scalars
        options, previous_options = numpy_to_device(np.take(integers, batch_inds, 1), device)
        if isinstance(self.observations, dict):  # type: ignore[attr-defined]
            observations = {key: numpy_to_device(obs[batch_inds], device) for key, obs in self.observations.items()}  # type: ignore[attr-defined]
        else:
            observations = numpy_to_device(self.observations[batch_inds], device)  # type: ignore[attr-defined]
        # float32 as SB3's buffers return them (backward compatible)
        actions = numpy_to_device(self.actions[batch_inds].astype(np.float32, copy=False), device)  # type: ignore[attr-defined]
        return self._samples_type(
            observations,
            actions,
            values,
            log_probs,
            advantages,
            returns,
            options,
            previous_options,
            termination_etas,
            masks,
            None if self.old_option_log_probs is None else numpy_to_device(self.old_option_log_probs[batch_inds], device),
        )

    def _pack(self) -> tuple[np.ndarray, np.ndarray]:
        """:return: The flattened per-sample floats and option indices, one row per field, one column per sample."""
        names = ("values", "log_probs", "advantages", "returns", "termination_etas", "termination_masks")
        floats = np.stack([getattr(self, name).reshape(-1) for name in names]).astype(np.float32, copy=False)
        return floats, np.stack([self.options.reshape(-1), self.previous_options.reshape(-1)])


class OptionRolloutBuffer(_OptionFields, RolloutBuffer):
    """
    :class:`~stable_baselines3.common.buffers.RolloutBuffer` for option-critic: the stored ``values`` are the
    option values ``Q_Omega(s_t, w_t)`` of the option in force, so SB3's GAE(lambda) computation gives returns
    and advantages that follow the actual trajectory of options (and bootstrap through their terminations).
    Each step also stores the option, the previous option, its termination draw and the deliberation cost.

    :param buffer_size: Max number of element in the buffer
    :param observation_space: Observation space
    :param action_space: Action space
    :param device: PyTorch device
    :param gae_lambda: Factor for trade-off of bias vs variance for Generalized Advantage Estimator
    :param gamma: Discount factor
    :param n_envs: Number of parallel environments
    """

    _samples_type = OptionRolloutBufferSamples


class DictOptionRolloutBuffer(_OptionFields, DictRolloutBuffer):
    """
    :class:`OptionRolloutBuffer` for ``Dict`` observation spaces.

    :param buffer_size: Max number of element in the buffer
    :param observation_space: Observation space
    :param action_space: Action space
    :param device: PyTorch device
    :param gae_lambda: Factor for trade-off of bias vs variance for Generalized Advantage Estimator
    :param gamma: Discount factor
    :param n_envs: Number of parallel environments
    """

    _samples_type = DictOptionRolloutBufferSamples
