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
        base = super()._get_samples(batch_inds, env)  # type: ignore[misc]
        device = self.device  # type: ignore[attr-defined]

        # the indexed arrays are fresh copies: shared with the tensor instead of copied again (SB3's to_torch copies, a
        # third of the dispatches of these fields on a minibatch)
        return self._samples_type(
            *base,
            numpy_to_device(self.options[batch_inds].flatten(), device),
            numpy_to_device(self.previous_options[batch_inds].flatten(), device),
            numpy_to_device(self.termination_etas[batch_inds].flatten(), device),
            numpy_to_device(self.termination_masks[batch_inds].flatten(), device),
            None if self.old_option_log_probs is None else numpy_to_device(self.old_option_log_probs[batch_inds], device),
        )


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
