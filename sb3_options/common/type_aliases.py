"""Named tuples of the option-critic family: head outputs, one step of the hierarchy, evaluations, buffer samples."""

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import torch as th
from stable_baselines3.common.type_aliases import TensorDict

if TYPE_CHECKING:
    from sb3_options.common.distributions import AnyIntraOptionDistribution


class OptionHeads(NamedTuple):
    """Outputs of the option-critic heads for a batch of observations, every option at once."""

    #: ``Q_Omega(s, w)`` for every option, shape (batch, num_options)
    option_values: th.Tensor
    #: ``beta_w(s)`` for every option, shape (batch, num_options)
    termination_probs: th.Tensor
    #: Categorical logits (Discrete) or Gaussian means (Box), shape (batch, num_options, action_dim)
    action_params: th.Tensor
    #: With gSDE (``use_sde``): the policy latent, detached, whose noise and variance the Gaussian policies use
    latent_sde: th.Tensor | None = None
    #: With interest functions: ``I_w(s)`` in (0, 1) for every option, shape (batch, num_options)
    interest: th.Tensor | None = None
    #: With gSDE: the log standard deviation of every option's actions, shape (batch, num_options, action_dim)
    sde_log_std: th.Tensor | None = None


class OptionStep(NamedTuple):
    """One step of the hierarchy at a batch of observations (``OptionCriticPolicy._act``)."""

    heads: OptionHeads
    #: Option in force after the termination draws, shape (batch,)
    options: np.ndarray
    #: Whether the previous option terminated here, shape (batch,) (False at episode starts)
    terminations: np.ndarray
    #: ``beta`` of the previous option here, shape (batch,)
    previous_betas: np.ndarray
    #: The intra-option policy of each row's option
    distribution: "AnyIntraOptionDistribution"
    actions: th.Tensor
    #: ``Q_Omega(s, w)`` of each row's option, shape (batch,)
    values: th.Tensor
    #: ``log pi_w(a | s)`` of the actions, shape (batch,)
    log_prob: th.Tensor


class OptionEvaluation(NamedTuple):
    """``OptionCriticPolicy.evaluate_actions``: PPO's three values for the options in force, and the heads."""

    #: ``Q_Omega(s, w)`` of each row's option, shape (batch,)
    values: th.Tensor
    #: ``log pi_w(a | s)``, shape (batch,)
    log_prob: th.Tensor
    #: Entropy of ``pi_w(. | s)``, shape (batch,)
    entropy: th.Tensor
    #: Every option's heads, for the termination and intra-option value terms
    heads: OptionHeads


class OptionRolloutBufferSamples(NamedTuple):
    observations: th.Tensor
    actions: th.Tensor
    old_values: th.Tensor
    old_log_prob: th.Tensor
    advantages: th.Tensor
    returns: th.Tensor
    options: th.Tensor
    previous_options: th.Tensor
    termination_etas: th.Tensor
    termination_masks: th.Tensor
    #: ``log pi_w(a_t | s_t)`` of every option before the update (``OptionCritic(intra_option_clip="own")``)
    old_option_log_probs: th.Tensor | None = None


class DictOptionRolloutBufferSamples(NamedTuple):
    observations: TensorDict
    actions: th.Tensor
    old_values: th.Tensor
    old_log_prob: th.Tensor
    advantages: th.Tensor
    returns: th.Tensor
    options: th.Tensor
    previous_options: th.Tensor
    termination_etas: th.Tensor
    termination_masks: th.Tensor
    #: ``log pi_w(a_t | s_t)`` of every option before the update (``OptionCritic(intra_option_clip="own")``)
    old_option_log_probs: th.Tensor | None = None
