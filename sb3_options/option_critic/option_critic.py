"""OptionCritic: the option-critic architecture with (fixed or flexible) deliberation cost, for SB3."""

import io
import math
import pathlib
import warnings
from statistics import fmean
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.save_util import load_from_zip_file
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import FloatSchedule, explained_variance, obs_as_tensor
from stable_baselines3.common.vec_env import VecEnv
from torch.nn import functional as F

from sb3_options.common.buffers import DictOptionRolloutBuffer, OptionRolloutBuffer
from sb3_options.common.deliberation import DeliberationCostSource, FlexibleDeliberationCost
from sb3_options.common.distributions import every_option_log_prob, gaussian_entropy
from sb3_options.common.statistics import OptionStatistics, option_agreement
from sb3_options.common.type_aliases import OptionHeads
from sb3_options.common.utils import (
    check_bool,
    check_finite_float,
    clip_grad_norm,
    drop_removed_keywords,
    forms_one_group,
    gather_options,
    reject_removed_keywords,
)
from sb3_options.option_critic.policies import (
    REMOVED_POLICY_KEYWORDS,
    CnnPolicy,
    MlpPolicy,
    MultiInputPolicy,
    OptionCriticPolicy,
    check_action_space,
    scale_learning_rates,
)

SelfOptionCritic = TypeVar("SelfOptionCritic", bound="OptionCritic")

SUPPORTED_OBSERVATION_SPACES = (spaces.Box, spaces.Discrete, spaces.MultiDiscrete, spaces.MultiBinary, spaces.Dict)
#: ``intra_option_clip``: the ratio PPO's clip bounds for the options that did not take the action
INTRA_OPTION_CLIPS = ("behaviour", "own")
#: Keywords removed after sb3-options 0.1.0, each with its value that changed nothing (every model 0.1.0 saved has it)
REMOVED_KEYWORDS = {"option_diversity_coef": 0.0}


def _check_int(name: str, value: Any, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


def _check_schedule(name: str, value: Any, low: float, high: float | None = None) -> Schedule:
    """Accept a float in range or a callable of the remaining progress whose end points are in range."""
    if isinstance(value, FloatSchedule):
        return value
    if callable(value):
        for progress in (1.0, 0.0):
            check_finite_float(f"{name}({progress:g})", value(progress), low, high)
        return FloatSchedule(value)
    return FloatSchedule(check_finite_float(name, value, low, high))


def _one_group_if_unscaled(saved: dict[str, Any], optimizer: th.optim.Optimizer) -> dict[str, Any]:
    """
    An optimizer state saved with the termination head in a second parameter group at the same learning rate (models
    saved before such a head joined the others' group), as one group for ``optimizer``: the same parameters in the
    same order (the termination head's last), so the same state. Any other state is returned as it is.

    :param saved: The optimizer's state dict as saved
    :param optimizer: The optimizer that will load it
    :return: The state dict to load
    """
    groups = saved.get("param_groups", [])
    if len(optimizer.param_groups) != 1 or len(groups) != 2 or any(group.get("lr_scale", 1.0) != 1.0 for group in groups):
        return saved
    merged = {**groups[0], "params": [*groups[0]["params"], *groups[1]["params"]]}
    return {**saved, "param_groups": [merged]}


class OptionCritic(OnPolicyAlgorithm):
    """
    Option-critic (Bacon et al. 2017) with the deliberation cost of Harb et al. (2018) and, through
    :class:`~sb3_options.DeliberationCostCallback`, the flexible deliberation cost ``eta = 1 / (1 + kappa)``.

    One algorithm covers the advantage option-critic (A2OC: ``n_epochs=1``, ``batch_size=None``,
    ``gae_lambda=1``, where the clipped objective reduces to the plain policy gradient) and the proximal form
    (PPOC, Klissarov et al. 2017: several epochs over minibatches, clipped intra-option policy objective,
    GAE(lambda) on the option-value critic). The defaults are PPO's.

    Losses, for the option ``w_t`` in force at ``s_t``:

    - critic: ``(G_t - Q_Omega(s_t, w_t))^2``, ``G_t`` the GAE(lambda) return along the actual trajectory of
      options, bootstrapped at the end of a rollout with ``U(s_T, w) = (1 - beta_w(s_T)) Q_Omega(s_T, w)
      + beta_w(s_T) V_Omega(s_T)``;
    - intra-option policy: clipped ``-log pi_w(a_t | s_t) A_t`` and ``-ent_coef * H(pi_w(. | s_t))``;
    - termination (Eq. 5 of the flexible-deliberation-cost paper), at ``s_{t+1}`` for ``w_t``, masked where the
      episode ended: ``beta_w(s_{t+1}) * stopgrad(Q_Omega(s_{t+1}, w) - V_Omega(s_{t+1}) + eta_t)``, with
      ``V_Omega`` the value of the policy over options (epsilon-greedy; Boltzmann with the policy's
      ``option_temperature``). A larger ``eta`` makes terminating costlier.
      With ``num_options=1`` there is no termination loss (ending the only option chooses it again): the update is
      PPO's.
      (The code computes it one row of the rollout later, for ``w_{t-1}`` at the stored ``s_t``: ``_termination_loss``.)
    - interest (with the policy's ``interest_functions``): ``-weight_t sum_w pi_I(w | s_t) stopgrad(Q_Omega(s_t, w))``,
      the weight ``stopgrad(beta_{w_{t-1}}(s_t))`` (1 at an episode start): where an option is chosen, the interest
      moves the choice towards the options worth more there (``_interest_loss``).

    :param policy: The policy model to use (MlpPolicy, CnnPolicy, MultiInputPolicy, ...)
    :param env: The environment to learn from (if registered in Gym, can be str)
    :param learning_rate: The learning rate, it can be a function of the current progress remaining (from 1 to 0)
    :param n_steps: The number of steps to run for each environment per update
    :param batch_size: Minibatch size (``None``: the whole rollout, as A2OC)
    :param n_epochs: Number of epochs when optimizing the surrogate loss
    :param gamma: Discount factor
    :param gae_lambda: Factor for trade-off of bias vs variance for Generalized Advantage Estimator
    :param clip_range: Clipping parameter of the intra-option policy ratio, it can be a function of the current
        progress remaining (from 1 to 0); ``None``: no clipping (the plain policy gradient of A2OC)
    :param clip_range_vf: Clipping parameter for the option-value function (``None``: no clipping)
    :param normalize_advantage: Whether to normalize the advantage of each minibatch
    :param ent_coef: Entropy coefficient of the intra-option policies
    :param vf_coef: Option-value loss coefficient
    :param termination_coef: Termination loss coefficient
    :param max_grad_norm: The maximum value for the gradient clipping
    :param num_options: Number of options
    :param epsilon: Exploration rate of the policy over options (a uniform choice in place of the greedy or, with the
        policy's ``option_temperature``, the Boltzmann one), in [0, 1], it can be a function of
        the current progress remaining (from 1 to 0)
    :param deliberation_cost: Fixed deliberation cost ``eta`` (0.0: the original option-critic; a positive value:
        Harb et al.'s fixed cost). Replaced by the flexible cost while a ``DeliberationCostCallback`` is in use
    :param target_kl: Limit the KL divergence between updates (``None``: no limit)
    :param intra_option_values: Also regress the value of every option that did not run to the return of each
        transition, weighted by how likely its policy was to take the action, relative to the option that took it
        (clipped at 1): an approximate intra-option value update (Sutton, Precup & Singh 1999), so that the values of
        options that seldom run are corrected instead of staying at their initial estimate, where the greedy policy
        over options never picks them. ``False``: only the option in force learns its value (option-critic). ``None``
        (default): on, unless ``option_weighted_updates`` weighs the values itself
    :param intra_option_policies: Also update the intra-option policy of every option from each transition, not only
        the option that took the action: every option ``w`` gets PPO's clipped surrogate with the ratio
        ``pi_w(a_t | s_t) / pi_{w_t, old}(a_t | s_t)`` (the importance weight of off-option data) and the same advantage,
        and the sum over options is divided by the sum of their agreement weights ``min(1, pi_w / pi_{w_t})``, so that
        the loss is the option-critic one where the other options disagree and the mean over options where they agree
        (one option: PPO's loss exactly). Approximate (the advantage is that of the option in force): it spends every
        transition on every option whose policy would have taken the action, so that several options do not each learn
        from a fraction of the data. ``False``: only the option in force updates its policy (option-critic). ``None``
        (default): on, unless ``option_weighted_updates`` weighs the policies itself
    :param intra_option_clip: With ``intra_option_policies``, which ratio PPO's clip bounds for an option ``w`` that did
        not take the action. ``"behaviour"``: ``pi_w / pi_{w_t, old}`` as above, which for another option can be far from
        1 before any update (with Gaussian policies by orders of magnitude): an option that prefers the action more than
        the option in force is clipped away from a positive advantage, and a negative one pushes it with the whole
        ratio. ``"own"``: each option's ratio to its own policy before the update, ``pi_w / pi_{w, old}``, clipped as
        PPO clips it, weighted by the constant ``rho_w = min(1, pi_{w, old} / pi_{w_t, old})`` and normalised by the
        sum of those weights; the option in force has PPO's per-sample term (PPO's loss exactly with one option). The
        old probabilities of every option are computed once per update, before it changes the policy (one more
        forward pass over the rollout). ``None`` (default): ``"own"`` with ``intra_option_policies``, else ``"behaviour"``
    :param normalize_termination_advantage: Divide the termination loss by the standard deviation of the mini-batch's
        advantages (the scale ``normalize_advantage`` divides the policy's advantages by). The margin
        ``Q - V + eta`` is in return units while the policy loss is normalised; on LunarLander its gradient on the
        policy layers that the termination head shares is about 10 times the policy loss's early in training and slows
        learning. The sign of the margin, i.e. where terminating pays, is unchanged (the termination head's own steps
        change little under Adam). ``False``: the margin in return units (option-critic). True by default
    :param option_weighted_updates: The option-weighted multi-update of Klissarov & Precup ("Flexible Option Learning",
        2021), as the mixing probability ``eta`` in [0, 1]: every option ``w`` learns its policy and value from each
        transition with the weight ``eta * P(w | s_t, w_{t-1}) * min(1, pi_{w, old}(a_t | s_t) / pi_{w_t, old}(a_t | s_t))
        + (1 - eta) [w = w_t]``, ``P(w | s, w') = beta_{w'}(s) pi(w | s) + (1 - beta_{w'}(s)) [w = w']`` the probability
        that ``w`` is the option in force at ``s`` (the policy over options ``pi`` at an episode start); each option's
        PPO ratio is to its own policy before the update. ``None`` (default): off. Replaces ``intra_option_policies``
        and ``intra_option_values``, whose weights are the likelihood ratio alone
    :param use_sde: Whether to use generalized State Dependent Exploration (gSDE) instead of independent action
        noise (``Box`` actions only): each option's Gaussian policy explores with the noise of its own exploration
        matrix (see ``OptionCriticPolicy(use_sde=...)``)
    :param sde_sample_freq: Sample new gSDE exploration matrices every n steps (-1: only at the start of each rollout)
    :param rollout_buffer_class: Rollout buffer class to use (an ``OptionRolloutBuffer`` by default)
    :param rollout_buffer_kwargs: Keyword arguments to pass to the rollout buffer on creation
    :param stats_window_size: Window size for the rollout logging
    :param tensorboard_log: The log location for tensorboard (if None, no logging)
    :param policy_kwargs: Additional arguments to be passed to the policy on creation
    :param verbose: Verbosity level: 0 for no output, 1 for info messages, 2 for debug messages
    :param seed: Seed for the pseudo random generators
    :param device: Device on which the code should be run ("auto": the GPU if possible)
    :param _init_setup_model: Whether or not to build the network at the creation of the instance
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "MlpPolicy": MlpPolicy,
        "CnnPolicy": CnnPolicy,
        "MultiInputPolicy": MultiInputPolicy,
    }
    policy: OptionCriticPolicy
    rollout_buffer: OptionRolloutBuffer

    def __init__(
        self,
        policy: str | type[OptionCriticPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 3e-4,
        n_steps: int = 2048,
        batch_size: int | None = 64,
        n_epochs: int = 10,
        gamma: float = 0.99,
        gae_lambda: float = 0.95,
        clip_range: float | Schedule | None = 0.2,
        clip_range_vf: float | Schedule | None = None,
        normalize_advantage: bool = True,
        ent_coef: float = 0.0,
        vf_coef: float = 0.5,
        termination_coef: float = 1.0,
        max_grad_norm: float = 0.5,
        num_options: int = 4,
        epsilon: float | Schedule = 0.05,
        deliberation_cost: float = 0.0,
        target_kl: float | None = None,
        intra_option_values: bool | None = None,
        intra_option_policies: bool | None = None,
        intra_option_clip: str | None = None,
        normalize_termination_advantage: bool = True,
        option_weighted_updates: float | None = None,
        use_sde: bool = False,
        sde_sample_freq: int = -1,
        rollout_buffer_class: type[RolloutBuffer] | None = None,
        rollout_buffer_kwargs: dict[str, Any] | None = None,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ):
        # Validate before anything is built, so that bad input never reaches torch.
        n_steps = _check_int("n_steps", n_steps, 1)
        n_epochs = _check_int("n_epochs", n_epochs, 1)
        use_sde = check_bool("use_sde", use_sde)
        sde_sample_freq = _check_int("sde_sample_freq", sde_sample_freq, -1)
        num_options = _check_int("num_options", num_options, 1)
        if batch_size is not None:
            batch_size = _check_int("batch_size", batch_size, 1)
            if normalize_advantage and batch_size == 1:  # as PPO (SB3 issue #440)
                raise ValueError("batch_size must be greater than 1 with normalize_advantage=True, got 1")
        for name, value, low, high in (
            ("gamma", gamma, 0.0, 1.0),
            ("gae_lambda", gae_lambda, 0.0, 1.0),
            ("ent_coef", ent_coef, None, None),
            ("vf_coef", vf_coef, 0.0, None),
            ("termination_coef", termination_coef, 0.0, None),
            ("max_grad_norm", max_grad_norm, 0.0, None),
            ("deliberation_cost", deliberation_cost, None, None),
        ):
            check_finite_float(name, value, low, high)
        if target_kl is not None:
            check_finite_float("target_kl", target_kl, 0.0)
        self.epsilon = _check_schedule("epsilon", epsilon, 0.0, 1.0)
        self.clip_range = None if clip_range is None else _check_schedule("clip_range", clip_range, 0.0)
        self.clip_range_vf = None if clip_range_vf is None else _check_schedule("clip_range_vf", clip_range_vf, 0.0)
        if not (callable(learning_rate) or check_finite_float("learning_rate", learning_rate, 0.0) >= 0):
            raise ValueError(f"learning_rate must be a non-negative float or a schedule, got {learning_rate!r}")

        policy_kwargs = dict(policy_kwargs or {})
        if "epsilon" in policy_kwargs:
            # the policy's epsilon is the algorithm's schedule at each rollout, not a constructor choice of its own
            raise ValueError(
                f"policy_kwargs['epsilon']={policy_kwargs['epsilon']!r}: set the exploration of the policy over options "
                "with OptionCritic(epsilon=...) (a float in [0, 1] or a schedule)"
            )
        reject_removed_keywords("OptionCriticPolicy", policy_kwargs, REMOVED_POLICY_KEYWORDS)
        if "use_sde" in policy_kwargs:
            raise ValueError(f"policy_kwargs['use_sde']={policy_kwargs['use_sde']!r}: set gSDE with OptionCritic(use_sde=...)")
        if policy_kwargs.get("num_options", num_options) != num_options:
            raise ValueError(
                f"num_options={num_options} and policy_kwargs['num_options']={policy_kwargs['num_options']} differ: "
                "set num_options only"
            )

        super().__init__(
            policy,
            env,
            learning_rate=learning_rate,
            n_steps=n_steps,
            gamma=gamma,
            gae_lambda=gae_lambda,
            ent_coef=ent_coef,
            vf_coef=vf_coef,
            max_grad_norm=max_grad_norm,
            use_sde=use_sde,
            sde_sample_freq=sde_sample_freq,
            rollout_buffer_class=rollout_buffer_class,
            rollout_buffer_kwargs=rollout_buffer_kwargs,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            policy_kwargs=policy_kwargs,
            verbose=verbose,
            device=device,
            seed=seed,
            _init_setup_model=False,
        )
        self.batch_size = batch_size
        self.n_epochs = n_epochs
        self.normalize_advantage = normalize_advantage
        self.termination_coef = float(termination_coef)
        self.num_options = num_options
        self.deliberation_cost = float(deliberation_cost)
        self.target_kl = target_kl
        # the keys are on by default (suite defaults: the constructor learns with them where it does not without), and
        # off where the option-weighted multi-update takes their place
        if intra_option_values is None:
            intra_option_values = option_weighted_updates is None
        if intra_option_policies is None:
            intra_option_policies = option_weighted_updates is None
        if intra_option_clip is None:
            intra_option_clip = "own" if intra_option_policies else "behaviour"
        flags = dict(
            intra_option_values=intra_option_values,
            intra_option_policies=intra_option_policies,
            normalize_termination_advantage=normalize_termination_advantage,
        )
        for name, flag in flags.items():
            if not isinstance(flag, (bool, np.bool_)):
                raise ValueError(f"{name} must be True or False, got {flag!r}")
        self.intra_option_values = bool(intra_option_values)
        self.intra_option_policies = bool(intra_option_policies)
        self.intra_option_clip = intra_option_clip
        self._check_intra_option_clip()
        self.normalize_termination_advantage = bool(normalize_termination_advantage)
        if option_weighted_updates is not None:
            option_weighted_updates = check_finite_float("option_weighted_updates", option_weighted_updates, 0.0, 1.0)
            if self.intra_option_policies or self.intra_option_values:
                raise ValueError(
                    f"option_weighted_updates={option_weighted_updates:g} weighs every option's policy and value update "
                    "itself: set intra_option_policies=False and intra_option_values=False with it"
                )
            if clip_range_vf is not None:
                raise ValueError("option_weighted_updates does not take clip_range_vf: set clip_range_vf=None with it")
        self.option_weighted_updates = option_weighted_updates
        #: Flexible deliberation-cost state (kappa, eta per env), kept here by DeliberationCostCallback so that it is
        #: saved with the model and a resumed run continues where it stopped.
        self.deliberation: FlexibleDeliberationCost | None = None
        #: What gives the deliberation cost in force during ``learn`` instead of ``deliberation_cost`` (None: the fixed
        #: cost); set with :meth:`use_deliberation_cost_source` by DeliberationCostCallback, not saved.
        self.deliberation_cost_source: DeliberationCostSource | None = None
        self._last_options: np.ndarray | None = None
        self._last_etas: np.ndarray | None = None
        self.option_stats: OptionStatistics | None = None
        # the policy and its parameters as train() clips their gradients, listed once per call to learn (not saved)
        self._clipped_parameters: tuple[BasePolicy, list[th.nn.Parameter], bool] | None = None

        if self.env is not None:
            self._check_spaces(self.observation_space, self.action_space)
            buffer_size = self.n_steps * self.env.num_envs
            if normalize_advantage and buffer_size < 2:
                raise ValueError(
                    f"n_steps * n_envs must be greater than 1 with normalize_advantage=True, got n_steps={self.n_steps} "
                    f"and n_envs={self.env.num_envs} (a rollout of one step has no advantage to normalise)"
                )
            if batch_size is not None and buffer_size % batch_size > 0:
                # As PPO: warn and train on the truncated mini-batch (the whole rollout when batch_size exceeds it)
                warnings.warn(
                    f"You have specified a mini-batch size of {batch_size}, but because the rollout buffer is of size "
                    f"n_steps * n_envs = {buffer_size}, after every {buffer_size // batch_size} untruncated "
                    f"mini-batches, there will be a truncated mini-batch of size {buffer_size % batch_size}\n"
                    "We recommend using a batch_size that is a factor of n_steps * n_envs.\n"
                    f"Info: (n_steps={self.n_steps} and n_envs={self.env.num_envs})"
                )
        if _init_setup_model:
            self._setup_model()

    def _maybe_recommend_cpu(self, mlp_class_name: str = "OptionCriticPolicy") -> None:
        super()._maybe_recommend_cpu(mlp_class_name)

    @staticmethod
    def _check_spaces(observation_space: spaces.Space, action_space: spaces.Space) -> None:
        check_action_space("OptionCritic", action_space)
        if not isinstance(observation_space, SUPPORTED_OBSERVATION_SPACES):
            raise TypeError(
                f"OptionCritic does not support the observation space {observation_space}: supported are "
                + ", ".join(space.__name__ for space in SUPPORTED_OBSERVATION_SPACES)
            )

    def _check_intra_option_clip(self) -> None:
        if self.intra_option_clip not in INTRA_OPTION_CLIPS:
            raise ValueError(f"intra_option_clip must be one of {INTRA_OPTION_CLIPS}, got {self.intra_option_clip!r}")
        if self.intra_option_clip != "behaviour" and not self.intra_option_policies:
            raise ValueError(f"intra_option_clip={self.intra_option_clip!r} needs intra_option_policies=True")

    def _drop_removed_keywords(self) -> None:
        """
        Drop what a model saved by an earlier release brings of the keywords removed since (``load`` puts the saved data
        in ``__dict__`` before it calls ``_setup_model``; ``__init__`` rejects them): at their neutral values they go,
        at others loading fails with a message naming the release to load the model with.
        """
        saved = {key: self.__dict__.pop(key) for key in REMOVED_KEYWORDS if key in self.__dict__}
        drop_removed_keywords("OptionCritic", saved, REMOVED_KEYWORDS)
        self.policy_kwargs = drop_removed_keywords("OptionCriticPolicy", self.policy_kwargs, REMOVED_POLICY_KEYWORDS)

    def _setup_model(self) -> None:
        self._drop_removed_keywords()
        self._check_intra_option_clip()  # again for load(path, intra_option_clip=...)
        # load(path, epsilon=...) or clip_range=... overrides set plain values: make schedules of them again
        self.epsilon = _check_schedule("epsilon", self.epsilon, 0.0, 1.0)
        if self.clip_range is not None:
            self.clip_range = _check_schedule("clip_range", self.clip_range, 0.0)
        if self.clip_range_vf is not None:
            self.clip_range_vf = _check_schedule("clip_range_vf", self.clip_range_vf, 0.0)
        self._setup_lr_schedule()
        self.set_random_seed(self.seed)
        dict_obs = isinstance(self.observation_space, spaces.Dict)
        expected_buffer = DictOptionRolloutBuffer if dict_obs else OptionRolloutBuffer
        if self.rollout_buffer_class is None:
            self.rollout_buffer_class = expected_buffer
        elif not (isinstance(self.rollout_buffer_class, type) and issubclass(self.rollout_buffer_class, expected_buffer)):
            # the rollout stores each step's option, termination and deliberation cost, which SB3's buffers cannot
            space = "Dict" if dict_obs else "non-Dict"
            raise TypeError(
                f"rollout_buffer_class must be {expected_buffer.__name__} or a subclass of it for {space} observations "
                f"(it stores the options), got {self.rollout_buffer_class!r}"
            )
        self.rollout_buffer = self.rollout_buffer_class(
            self.n_steps,
            self.observation_space,  # type: ignore[arg-type]
            self.action_space,
            device=self.device,
            gamma=self.gamma,
            gae_lambda=self.gae_lambda,
            n_envs=self.n_envs,
            **self.rollout_buffer_kwargs,
        )
        self.policy = self.policy_class(  # type: ignore[assignment]
            self.observation_space,
            self.action_space,
            self.lr_schedule,
            epsilon=self.epsilon(1.0),
            # Not stored in policy_kwargs, so that load(path, policy_kwargs=<the ones given>) compares equal, as in SB3
            **{**self.policy_kwargs, "num_options": self.num_options, "use_sde": self.use_sde},
        )
        self.policy = self.policy.to(self.device)
        self._maybe_recommend_cpu()

    def _update_learning_rate(self, optimizers: list[th.optim.Optimizer] | th.optim.Optimizer) -> None:
        super()._update_learning_rate(optimizers)
        for optimizer in optimizers if isinstance(optimizers, list) else [optimizers]:
            scale_learning_rates(optimizer)

    def _setup_learn(
        self,
        total_timesteps: int,
        callback: MaybeCallback = None,
        reset_num_timesteps: bool = True,
        tb_log_name: str = "run",
        progress_bar: bool = False,
    ) -> tuple[int, BaseCallback]:
        # A DeliberationCostCallback among the callbacks initialised below hands in its cost for this call to learn.
        self.deliberation_cost_source = None
        self._clipped_parameters = None
        total_timesteps, callback = super()._setup_learn(
            total_timesteps, callback, reset_num_timesteps, tb_log_name, progress_bar
        )
        # The progress that the first rollout's epsilon reads: this call's, as SB3 computes it after each rollout, not
        # the one saved with the model (past 0 when its last rollout overshot the budget; stale after a reset)
        self._update_current_progress_remaining(self.num_timesteps, total_timesteps)
        if self._last_options is None or self._last_options.shape != (self.n_envs,):
            self._last_options = np.zeros(self.n_envs, dtype=np.int64)
            self._last_etas = np.zeros(self.n_envs, dtype=np.float32)
        if self.option_stats is None or self.option_stats.n_envs != self.n_envs:
            self.option_stats = OptionStatistics(self.n_envs, self.num_options, self._stats_window_size)
        return total_timesteps, callback

    def _checked_epsilon(self) -> float:
        """
        :return: The epsilon schedule at the remaining progress, clamped to [0, 1] (a model saved at the end of
            training holds it a little below 0), checked in [0, 1]: a schedule is checked at its end points when
            given, this catches one that leaves [0, 1] in between
        """
        progress = min(max(self._current_progress_remaining, 0.0), 1.0)
        return check_finite_float(f"epsilon({progress:.4g})", self.epsilon(progress), 0.0, 1.0)

    def _deliberation_costs(
        self, options: np.ndarray, previous_options: np.ndarray, terminations: np.ndarray, episode_starts: np.ndarray
    ) -> np.ndarray:
        """:return: the deliberation cost in force for the transition from the current observation, per env."""
        if self.deliberation_cost_source is not None:
            return self.deliberation_cost_source.deliberation_costs(options, previous_options, terminations, episode_starts)
        return np.full(self.n_envs, self.deliberation_cost, dtype=np.float32)

    def use_deliberation_cost_source(self, source: DeliberationCostSource | None) -> None:
        """
        Take the deliberation cost of each transition from ``source`` instead of the fixed ``deliberation_cost``
        (None: back to the fixed cost). Reset at the start of every ``learn``.

        :param source: An object with the method ``deliberation_costs`` (e.g. a ``DeliberationCostCallback``)
        """
        if source is not None and not isinstance(source, DeliberationCostSource):
            raise TypeError(f"source must have a deliberation_costs method (DeliberationCostSource), got {source!r}")
        self.deliberation_cost_source = source

    def _check_finite(self, observations: np.ndarray | dict[str, np.ndarray], rewards: np.ndarray) -> None:
        """Stop at the first NaN or infinite reward or observation, before it reaches the buffer and the weights."""
        # A sum is finite when every term is (barring overflow, which the exact check below then sorts out); integer
        # observations sum to an integer, always finite
        if isinstance(observations, dict):
            arrays = list(observations.items())
            if math.isfinite(float(rewards.sum()) + sum(float(array.sum()) for _, array in arrays)):
                return
        else:
            if math.isfinite(float(rewards.sum()) + float(observations.sum())):
                return
            arrays = [("", observations)]
        if not np.all(np.isfinite(rewards)):
            envs = np.flatnonzero(~np.isfinite(rewards)).tolist()
            raise ValueError(f"Non-finite reward {rewards[envs].tolist()} from env(s) {envs} at timestep {self.num_timesteps}")
        for key, array in arrays:
            if np.issubdtype(array.dtype, np.floating) and not np.all(np.isfinite(array)):
                envs = np.flatnonzero(~np.isfinite(array.reshape(len(array), -1)).all(axis=1)).tolist()
                where = f" (key {key!r})" if key else ""
                raise ValueError(f"Non-finite observation{where} from env(s) {envs} at timestep {self.num_timesteps}")

    def collect_rollouts(
        self,
        env: VecEnv,
        callback: BaseCallback,
        rollout_buffer: RolloutBuffer,
        n_rollout_steps: int,
    ) -> bool:
        """
        Collect experiences with the current options and policies and fill the ``OptionRolloutBuffer``.

        :param env: The training environment
        :param callback: Callback that will be called at each step (and at the beginning and end of the rollout)
        :param rollout_buffer: Buffer to fill with rollouts
        :param n_rollout_steps: Number of experiences to collect per environment
        :return: True if function returned with at least `n_rollout_steps` collected, False if callback terminated
            rollout prematurely.
        """
        assert self._last_obs is not None, "No previous observation was provided"
        assert self._last_options is not None and self._last_etas is not None and self.option_stats is not None
        self.policy.set_training_mode(False)
        n_steps = 0
        rollout_buffer.reset()
        epsilon = self._checked_epsilon()
        self.policy.epsilon.fill_(epsilon)
        if self.use_sde:
            self.policy.reset_noise(env.num_envs)
        callback.on_rollout_start()

        # (the parameters do not change during the rollout: derived tensors are computed once)
        with self.policy.holding_sde_variances():
            while n_steps < n_rollout_steps:
                if self.use_sde and self.sde_sample_freq > 0 and n_steps % self.sde_sample_freq == 0:
                    # Sample new exploration matrices
                    self.policy.reset_noise(env.num_envs)
                episode_starts = np.asarray(self._last_episode_starts, dtype=bool)
                # inference mode, not SB3's no_grad: the same numbers, without autograd's version counters on every op of
                # the step (the rollout's tensors go to the buffer as numpy copies, never into a graph)
                with th.inference_mode():
                    obs_tensor = obs_as_tensor(self._last_obs, self.device)  # type: ignore[arg-type]
                    step = self.policy._act(obs_tensor, self._last_options, episode_starts, epsilon, deterministic=False)
                options, terminations = step.options, step.terminations
                etas = self._deliberation_costs(options, self._last_options, terminations, episode_starts)
                self.option_stats.on_options(options, episode_starts)

                actions = step.actions.cpu().numpy()
                clipped_actions = actions
                if isinstance(self.action_space, spaces.Box):
                    # Clip to avoid out of bound error, as we sample from an unbounded Gaussian distribution (in the
                    # space's shape: the policy's means are flat)
                    actions = actions.reshape((-1, *self.action_space.shape))
                    clipped_actions = np.clip(actions, self.action_space.low, self.action_space.high)

                new_obs, rewards, dones, infos = env.step(clipped_actions)
                self.num_timesteps += env.num_envs
                self._check_finite(new_obs, rewards)

                # Give access to local variables
                callback.update_locals(locals())
                if not callback.on_step():
                    return False

                self._update_info_buffer(infos, dones)
                self.option_stats.on_dones(dones)
                n_steps += 1

                if isinstance(self.action_space, spaces.Discrete):
                    actions = actions.reshape(-1, 1)

                # Bootstrap truncated episodes with the value of arriving in the terminal state with the option in force
                for idx, done in enumerate(dones):
                    if (
                        done
                        and infos[idx].get("terminal_observation") is not None
                        and infos[idx].get("TimeLimit.truncated", False)
                    ):
                        terminal_obs = self.policy.obs_to_tensor(infos[idx]["terminal_observation"])[0]
                        with th.inference_mode():
                            terminal_value = self.policy.continuation_values(terminal_obs, options[idx : idx + 1], epsilon)[0]
                        rewards[idx] += self.gamma * terminal_value.item()

                rollout_buffer.add(
                    self._last_obs,  # type: ignore[arg-type]
                    actions,
                    rewards,
                    self._last_episode_starts,  # type: ignore[arg-type]
                    step.values,
                    step.log_prob,
                    option=options,
                    previous_option=np.where(episode_starts, options, self._last_options),
                    termination=terminations,
                    eta=etas,
                    termination_eta=self._last_etas,
                    termination_prob=step.previous_betas,
                )
                self._last_obs = new_obs  # type: ignore[assignment]
                self._last_episode_starts = dones
                self._last_options = options
                self._last_etas = etas

        with th.inference_mode():
            last_values = self.policy.continuation_values(obs_as_tensor(new_obs, self.device), options, epsilon)  # type: ignore[arg-type]
        rollout_buffer.compute_returns_and_advantage(last_values=last_values, dones=dones)
        buffer = rollout_buffer
        self.option_stats.on_rollout(buffer.options, buffer.terminations, buffer.episode_starts, buffer.termination_probs)

        fixed = self.deliberation_cost_source is None
        self.logger.record("deliberation/eta", self.deliberation_cost if fixed else float(np.mean(rollout_buffer.etas)))
        callback.update_locals(locals())
        callback.on_rollout_end()
        return True

    def train(self) -> None:
        """
        Update the option values, intra-option policies and terminations on the collected rollout: PPO's ``train``
        with the option terms (the termination loss, and the values and policies of the other options with
        ``intra_option_values`` and ``intra_option_policies``).
        """
        if (self.intra_option_policies and self.intra_option_clip == "own") or self.option_weighted_updates is not None:
            # every option's probability of the actions taken, before this update changes the policy
            self.rollout_buffer.old_option_log_probs = self._rollout_option_log_probs()
            if self.num_options > 1:
                self.logger.record(
                    "train/option_agreement",
                    option_agreement(self.rollout_buffer.old_option_log_probs, self.rollout_buffer.options),
                )
        # Switch to train mode (this affects batch norm / dropout)
        self.policy.set_training_mode(True)
        # Update optimizer learning rate
        self._update_learning_rate(self.policy.optimizer)
        # Compute current clip range
        clip_range = None if self.clip_range is None else self.clip_range(self._current_progress_remaining)
        clip_range_vf = None if self.clip_range_vf is None else self.clip_range_vf(self._current_progress_remaining)
        epsilon = float(self.policy.epsilon)

        parameters, one_group = self._parameters_to_clip()
        # the policy loss sums PPO's surrogate over every option (intra-option policies, the multi-update)
        every_option_policy_loss = self.intra_option_policies or self.option_weighted_updates is not None

        entropy_losses, pg_losses, value_losses, clip_fractions = [], [], [], []
        termination_losses, termination_margins, interest_losses = [], [], []

        continue_training = True
        # train for n_epochs epochs
        for epoch in range(self.n_epochs):
            approx_kl_divs = []
            # Do a complete pass on the rollout buffer
            for rollout_data in self.rollout_buffer.get(self.batch_size):
                options = rollout_data.options.long()
                every_log_prob = None  # log pi_w(a_t | s_t) of every option w, when some loss needs it
                if every_option_policy_loss and self.policy.gaussian_actions:
                    # the option in force's log probability read from every option's, which the policy loss takes
                    # the gradient of: the same numbers without a second Gaussian density and its graph
                    heads = self.policy.forward_heads(rollout_data.observations)
                    values = gather_options(heads.option_values, options)
                    every_log_prob = self._every_option_log_prob(heads, rollout_data.actions)
                    log_prob = every_log_prob.detach().gather(1, options.view(-1, 1)).squeeze(1)
                    with th.set_grad_enabled(self.ent_coef != 0.0):  # at 0 only logged
                        entropy = gaussian_entropy(self.policy.in_force_log_std(heads, options), len(options))
                else:
                    values, log_prob, entropy, heads = self.policy.evaluate_actions(
                        rollout_data.observations, rollout_data.actions, options
                    )
                # Normalize advantage
                advantages = rollout_data.advantages
                # the advantages' scale, computed once for the policy loss and the termination loss that use it
                advantage_scale = None
                if (self.normalize_advantage or self.normalize_termination_advantage) and len(advantages) > 1:
                    advantage_scale = advantages.std() + 1e-8
                if self.normalize_advantage and len(advantages) > 1:
                    advantages = (advantages - advantages.mean()) / advantage_scale

                # ratio between old and new policy, should be one at the first iteration
                log_ratio = log_prob - rollout_data.old_log_prob
                ratio = th.exp(log_ratio)

                option_weights = None  # the option-weighted multi-update's weights of every option
                if every_option_policy_loss:
                    if every_log_prob is None:
                        every_log_prob = self._every_option_log_prob(heads, rollout_data.actions)
                    if self.option_weighted_updates is not None:
                        option_weights = self._option_weights(heads, rollout_data, options, epsilon)
                    policy_loss = self._intra_option_policy_loss(
                        every_log_prob, rollout_data.old_log_prob, options, advantages, clip_range,
                        rollout_data.old_option_log_probs, option_weights,
                    )  # fmt: skip
                elif clip_range is None:  # A2OC: the plain policy gradient
                    policy_loss = -(advantages * ratio).mean()
                else:
                    # clipped surrogate loss
                    policy_loss_1 = advantages * ratio
                    policy_loss_2 = advantages * th.clamp(ratio, 1 - clip_range, 1 + clip_range)
                    policy_loss = -th.min(policy_loss_1, policy_loss_2).mean()
                clip_fraction = 0.0 if clip_range is None else th.mean((th.abs(ratio - 1) > clip_range).float()).item()
                # Logging
                pg_losses.append(policy_loss.item())
                clip_fractions.append(clip_fraction)

                if clip_range_vf is None:
                    # No clipping
                    values_pred = values
                else:
                    # Clip the difference between old and new value
                    values_pred = rollout_data.old_values + th.clamp(
                        values - rollout_data.old_values, -clip_range_vf, clip_range_vf
                    )
                # Value loss of the option in force, using the TD(gae_lambda) target
                if option_weights is None:
                    value_loss = F.mse_loss(rollout_data.returns, values_pred)
                else:
                    errors = (rollout_data.returns.unsqueeze(1) - heads.option_values).pow(2)
                    value_loss = (option_weights * errors).sum(dim=1).mean()
                if self.intra_option_values:
                    value_loss = value_loss + self._other_options_value_loss(
                        heads, rollout_data, options, log_prob, every_log_prob
                    )
                value_losses.append(value_loss.item())

                # Entropy loss favor exploration
                entropy_loss = -th.mean(entropy)
                entropy_losses.append(entropy_loss.item())

                if self.num_options > 1:
                    termination_loss, termination_margin = self._termination_loss(heads, rollout_data, epsilon)
                    if self.normalize_termination_advantage and len(advantages) > 1:
                        termination_loss = termination_loss / advantage_scale
                    termination_losses.append(termination_loss.item())
                else:
                    # One option: ending it chooses it again, so the terminations have nothing to learn, and their
                    # gradient would only reach the layers they share with the policy (one option would then not be PPO)
                    termination_loss, termination_margin = 0.0, 0.0
                    termination_losses.append(0.0)
                termination_margins.append(termination_margin)
                interest_loss: th.Tensor | float = 0.0
                if heads.interest is not None and self.num_options > 1:
                    # in return units as the termination margin, so normalised with it
                    interest_loss = self._interest_loss(heads, rollout_data, epsilon)
                    if self.normalize_termination_advantage and len(advantages) > 1:
                        interest_loss = interest_loss / advantage_scale
                    interest_losses.append(interest_loss.item())

                loss = policy_loss
                if self.ent_coef != 0.0:
                    # at 0 the entropy's term adds exact zeros to the gradients: left out, the same update without
                    # its backward pass
                    loss = loss + self.ent_coef * entropy_loss
                loss = loss + self.vf_coef * value_loss + self.termination_coef * termination_loss + interest_loss

                # Calculate approximate form of reverse KL Divergence for early stopping
                # see issue #417: https://github.com/DLR-RM/stable-baselines3/issues/417
                # and discussion in PR #419: https://github.com/DLR-RM/stable-baselines3/pull/419
                # and Schulman blog: http://joschu.net/blog/kl-approx.html
                with th.no_grad():
                    approx_kl_div = th.mean((ratio - 1) - log_ratio).item()
                    approx_kl_divs.append(approx_kl_div)

                if self.target_kl is not None and approx_kl_div > 1.5 * self.target_kl:
                    continue_training = False
                    if self.verbose >= 1:
                        print(f"Early stopping at step {epoch} due to reaching max kl: {approx_kl_div:.2f}")
                    break

                # Optimization step
                self.policy.optimizer.zero_grad()
                loss.backward()
                # Clip grad norm
                clip_grad_norm(parameters, self.max_grad_norm, one_group)
                self.policy.optimizer.step()

            self._n_updates += 1
            if not continue_training:
                break

        explained_var = explained_variance(self.rollout_buffer.values.flatten(), self.rollout_buffer.returns.flatten())

        # Logs (fmean: np.mean turns each list into an array first, ~40 us of a ~2.5 ms A2OC update)
        self.logger.record("train/entropy_loss", fmean(entropy_losses))
        self.logger.record("train/policy_gradient_loss", fmean(pg_losses))
        self.logger.record("train/value_loss", fmean(value_losses))
        self.logger.record("train/termination_loss", fmean(termination_losses))
        self.logger.record("train/termination_advantage", fmean(termination_margins))
        if interest_losses:
            self.logger.record("train/interest_loss", fmean(interest_losses))
        self.logger.record("train/approx_kl", fmean(approx_kl_divs))
        self.logger.record("train/clip_fraction", fmean(clip_fractions))
        self.logger.record("train/loss", loss.item())
        self.logger.record("train/explained_variance", explained_var)
        self.logger.record("train/epsilon", epsilon)
        if hasattr(self.policy, "log_std"):
            self.logger.record("train/std", th.exp(self.policy.log_std).mean().item())

        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        if clip_range is not None:
            self.logger.record("train/clip_range", clip_range)
        if clip_range_vf is not None:
            self.logger.record("train/clip_range_vf", clip_range_vf)

    def _parameters_to_clip(self) -> tuple[list[th.nn.Parameter], bool]:
        """
        :return: The policy's parameters, whose gradient norm ``train`` clips: listed at the first update of each call to
            ``learn`` and again if the policy object was replaced (``policy.parameters()`` walks every module: ~50 us,
            2% of an update of the A2OC form), and whether they share a device and a dtype (``clip_grad_norm``'s fast
            path)
        """
        if self._clipped_parameters is None or self._clipped_parameters[0] is not self.policy:
            parameters = list(self.policy.parameters())
            self._clipped_parameters = (self.policy, parameters, forms_one_group(parameters))
        return self._clipped_parameters[1], self._clipped_parameters[2]

    def _termination_loss(self, heads: OptionHeads, rollout_data: Any, epsilon: float) -> tuple[th.Tensor, float]:
        """
        The termination term in the indices of the stored samples. Row ``t`` holds ``s_t`` and the option
        ``w_{t-1}`` in force before it, which may end at ``s_t``: the loss is
        ``beta_{w_{t-1}}(s_t) * stopgrad(Q_Omega(s_t, w_{t-1}) - V_Omega(s_t) + eta_{t-1})``, the class docstring's
        term of ``w_t`` at ``s_{t+1}`` one row later. Rows that start an episode (no option was in force) are masked.

        :return: The loss, and the mean margin ``Q - V + eta`` of the rows (logged as ``train/termination_advantage``)
        """
        previous_options = rollout_data.previous_options.long()
        masks = rollout_data.termination_masks
        betas = gather_options(heads.termination_probs, previous_options)
        with th.no_grad():
            state_values = self.policy.option_state_value(heads.option_values, epsilon, heads.interest)
            # detached: gather_options picks by indexing, one op, where the differentiable gather takes four
            in_force = gather_options(heads.option_values.detach(), previous_options)
            margins = (in_force - state_values + rollout_data.termination_etas) * masks
            n_valid = masks.sum().clamp(min=1.0)
        return (betas * margins).sum() / n_valid, (margins.sum() / n_valid).item()

    def _interest_loss(self, heads: OptionHeads, rollout_data: Any, epsilon: float) -> th.Tensor:
        """
        The interest functions' policy-gradient term (Khetarpal et al. 2020, the interest function gradient theorem):
        where an option is chosen at ``s_t``, at an episode start or with the probability ``beta_{w_{t-1}}(s_t)`` that
        the option in force ends, the interest ascends ``sum_w pi_I(w | s_t) Q_Omega(s_t, w)`` (values and
        terminations held fixed): options become interested where they are worth more than the choice's average.

        :return: The loss, averaged over the rows
        """
        option_values = heads.option_values.detach()
        weights = self._choice_probability(heads, rollout_data)
        probs = self.policy.option_choice_probs(option_values, epsilon, heads.interest)
        return -(weights * (probs * option_values).sum(dim=1)).mean()

    @staticmethod
    def _choice_probability(heads: OptionHeads, rollout_data: Any) -> th.Tensor:
        """
        :return: The probability that an option is chosen at each row's ``s_t``: ``beta_{w_{t-1}}(s_t)`` of the option in
            force before it, 1 at an episode start (a masked row, where no option was in force); constant, shape (batch,)
        """
        with th.no_grad():
            betas = gather_options(heads.termination_probs.detach(), rollout_data.previous_options.long())
            return th.where(rollout_data.termination_masks > 0, betas, th.ones_like(betas))

    def _every_option_log_prob(self, heads: OptionHeads, actions: th.Tensor) -> th.Tensor:
        """``log pi_w(a_t | s_t)`` of every option ``w``, shape (batch, num_options)."""
        if self.policy.discrete_actions or self.policy.gaussian_actions:
            log_std = self.policy.log_std if self.policy.gaussian_actions else None
            return every_option_log_prob(heads.action_params, actions, log_std, heads.latent_sde, heads.sde_log_std)
        rows = actions.shape[0]  # MultiDiscrete and MultiBinary actions: one distribution per option
        return th.stack(
            [
                self.policy.action_distribution(heads, th.full((rows,), k, dtype=th.long, device=actions.device)).log_prob(
                    actions
                )
                for k in range(self.num_options)
            ],
            dim=1,
        )

    @staticmethod
    def _intra_option_policy_loss(
        log_probs: th.Tensor,
        old_log_prob: th.Tensor,
        options: th.Tensor,
        advantages: th.Tensor,
        clip_range: float | None,
        old_option_log_probs: th.Tensor | None = None,
        option_weights: th.Tensor | None = None,
    ) -> th.Tensor:
        """
        PPO's surrogate for every option on each transition, normalised by the options' agreement weights (see
        ``intra_option_policies`` and ``intra_option_clip``), or weighted by ``option_weights``.

        Without ``old_option_log_probs`` (``intra_option_clip="behaviour"``): ``-sum_w min(r_w A, clip(r_w) A) /
        sum_w rho_w`` with ``r_w = pi_w(a | s) / pi_{w_t, old}(a | s)`` and ``rho_w = min(1, pi_w(a | s) / pi_{w_t}(a | s))``
        (constant). With them (``"own"``): ``-sum_w rho_w min(q_w A, clip(q_w) A) / sum_w rho_w`` with
        ``q_w = pi_w(a | s) / pi_{w, old}(a | s)`` and ``rho_w = min(1, pi_{w, old}(a | s) / pi_{w_t, old}(a | s))``.

        :param log_probs: ``log pi_w(a_t | s_t)`` of every option, shape (batch, num_options)
        :param old_log_prob: ``log pi_{w_t}(a_t | s_t)`` when the action was taken, shape (batch,)
        :param options: The option in force at each row
        :param advantages: The (normalised) advantages
        :param clip_range: PPO's clip range (None: the plain policy gradient, A2OC)
        :param old_option_log_probs: ``log pi_{w, old}(a_t | s_t)`` of every option before the update, shape
            (batch, num_options); the option in force takes ``old_log_prob``, so that its term is PPO's exactly
        :param option_weights: With ``option_weighted_updates``: each option's weight (:meth:`_option_weights`, needs
            ``old_option_log_probs``), ``-sum_w weight_w min(q_w A, clip(q_w) A)`` without normalisation
        """
        in_force = options.view(-1, 1)
        if old_option_log_probs is None:
            ratios = th.exp(log_probs - old_log_prob.unsqueeze(1))
            with th.no_grad():
                weights = th.exp(log_probs - log_probs.gather(1, in_force)).clamp(max=1.0)
        else:
            old = OptionCritic._old_log_probs(old_option_log_probs, old_log_prob, options)
            if option_weights is None:
                weights = th.exp(old - old_log_prob.detach().unsqueeze(1)).clamp(max=1.0)
            else:
                weights = option_weights.detach()
            # where an option's weight underflows to 0 its term is 0: keep its ratio finite (0 * inf is NaN), and bound
            # the others' (an option's tail density can move by more than exp(88) in one update)
            log_ratios = th.where(weights > 0, log_probs - old, th.zeros_like(log_probs)).clamp(max=20.0)
            ratios = th.exp(log_ratios)
        advantages = advantages.unsqueeze(1)
        surrogate = advantages * ratios
        if clip_range is not None:
            surrogate = th.min(surrogate, advantages * th.clamp(ratios, 1 - clip_range, 1 + clip_range))
        if old_option_log_probs is not None:
            surrogate = weights * surrogate
        if option_weights is not None:
            return -surrogate.sum(dim=1).mean()
        return -(surrogate.sum(dim=1) / weights.sum(dim=1)).mean()

    @staticmethod
    def _old_log_probs(old_option_log_probs: th.Tensor, old_log_prob: th.Tensor, options: th.Tensor) -> th.Tensor:
        """
        :return: ``log pi_{w, old}(a_t | s_t)`` of every option before the update, the option in force's from the
            rollout (``old_log_prob``), so that its term is PPO's exactly; constant, shape (batch, num_options)
        """
        # (the buffer's probabilities are float32; a float64 action space gives float64 log probabilities)
        in_force = old_log_prob.detach().view(-1, 1).to(old_option_log_probs.dtype)
        return old_option_log_probs.detach().scatter(1, options.view(-1, 1), in_force)

    def _option_weights(self, heads: OptionHeads, rollout_data: Any, options: th.Tensor, epsilon: float) -> th.Tensor:
        """
        The option-weighted multi-update's weight of every option on each transition (see ``option_weighted_updates``).

        :return: Shape (batch, num_options), constant
        """
        assert self.option_weighted_updates is not None and rollout_data.old_option_log_probs is not None
        with th.no_grad():
            interest = None if heads.interest is None else heads.interest.detach()
            choice = self.policy.option_choice_probs(heads.option_values.detach(), epsilon, interest)
            beta = self._choice_probability(heads, rollout_data).unsqueeze(1)
            stays = F.one_hot(rollout_data.previous_options.long(), self.num_options).to(choice.dtype)
            in_force = beta * choice + (1.0 - beta) * stays
            old = self._old_log_probs(rollout_data.old_option_log_probs, rollout_data.old_log_prob, options)
            likelihood = th.exp(old - old.gather(1, options.view(-1, 1))).clamp(max=1.0)
            own = F.one_hot(options, self.num_options).to(choice.dtype)
            mixing = self.option_weighted_updates
            return mixing * in_force * likelihood + (1.0 - mixing) * own

    def _rollout_option_log_probs(self) -> np.ndarray:
        """
        ``log pi_w(a_t | s_t)`` of every option for every step of the collected rollout, under the current policy, in
        the rollout buffer's layout: shape (n_steps, n_envs, num_options), or (n_steps * n_envs, num_options) once
        ``get`` has flattened the buffer (``train`` called again on the same rollout).
        """
        buffer = self.rollout_buffer
        rows = buffer.buffer_size * buffer.n_envs
        lead = 1 if buffer.generator_ready else 2  # leading (step, env) axes of the stored arrays

        def flat(array: np.ndarray) -> np.ndarray:
            return array.reshape(rows, *array.shape[lead:])

        if isinstance(buffer.observations, dict):
            observations: Any = {key: flat(value) for key, value in buffer.observations.items()}
        else:
            observations = flat(buffer.observations)
        actions = flat(buffer.actions)
        chunk = rows if self.batch_size is None else max(self.batch_size, 1024)
        log_probs = []
        self.policy.set_training_mode(False)
        with th.no_grad():
            for start in range(0, rows, chunk):
                part = slice(start, start + chunk)
                obs = (
                    {key: value[part] for key, value in observations.items()}
                    if isinstance(observations, dict)
                    else observations[part]
                )
                heads = self.policy.forward_heads(obs_as_tensor(obs, self.device))
                log_probs.append(self._every_option_log_prob(heads, th.as_tensor(actions[part], device=self.device)))
        layout = (rows,) if buffer.generator_ready else (buffer.buffer_size, buffer.n_envs)
        return th.cat(log_probs).cpu().numpy().reshape(*layout, self.num_options)

    def _other_options_value_loss(
        self,
        heads: Any,
        rollout_data: Any,
        options: th.Tensor,
        log_prob: th.Tensor,
        every_log_prob: th.Tensor | None = None,
    ) -> th.Tensor:
        """
        ``sum_{w != w_t} rho_w (G_t - Q_Omega(s_t, w))^2``, averaged over the (transition, option) pairs, with
        ``rho_w = min(1, pi_w(a_t | s_t) / pi_{w_t}(a_t | s_t))``, a constant (see ``intra_option_values``).

        :param every_log_prob: ``log pi_w(a_t | s_t)`` of every option if the policy loss computed it already
        """
        if self.num_options == 1:
            return th.zeros((), device=heads.option_values.device)
        others = th.ones_like(heads.option_values, dtype=th.bool).scatter_(1, options.view(-1, 1), False)
        with th.no_grad():
            log_probs = self._every_option_log_prob(heads, rollout_data.actions) if every_log_prob is None else every_log_prob
            weights = th.exp(log_probs - log_prob.detach().unsqueeze(1)).clamp(max=1.0) * others
        errors = (rollout_data.returns.unsqueeze(1) - heads.option_values).pow(2)
        return (weights * errors).sum() / others.sum()

    def dump_logs(self, iteration: int = 0) -> None:
        """Write the option statistics along with SB3's usual rollout and time entries."""
        if self.option_stats is not None:
            for key, value in self.option_stats.summary().items():
                self.logger.record(key, value)
            self.option_stats.reset_counters()
        super().dump_logs(iteration)

    def learn(
        self: SelfOptionCritic,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 1,
        tb_log_name: str = "OptionCritic",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfOptionCritic:
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )

    @classmethod
    def load(  # type: ignore[override]
        cls: type[SelfOptionCritic],
        path: str | pathlib.Path | io.BufferedIOBase,
        env: GymEnv | None = None,
        device: th.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        **kwargs: Any,
    ) -> SelfOptionCritic:
        model = super().load(path, env, device, custom_objects, print_system_info, force_reset, **kwargs)
        if "epsilon" in kwargs or "epsilon" in (custom_objects or {}):
            # set_parameters brought back the saved policy's epsilon: an override must reach predict too, not only
            # the next rollout (the value the next rollout will use, at the saved progress)
            model.policy.epsilon.fill_(model._checked_epsilon())
        return model

    def set_parameters(
        self,
        load_path_or_dict: str | dict[str, dict],
        exact_match: bool = True,
        device: th.device | str = "auto",
    ) -> None:
        params = load_path_or_dict
        if not isinstance(params, dict):
            _, params, _ = load_from_zip_file(load_path_or_dict, device=device, load_data=False)
        if isinstance(params.get("policy.optimizer"), dict):
            params = {**params, "policy.optimizer": _one_group_if_unscaled(params["policy.optimizer"], self.policy.optimizer)}
        super().set_parameters(params, exact_match, device)
        # A loaded optimizer state brings the saved groups' implementation (foreach or fused, as the saved model was
        # built): keep the one this model was built with
        optimizer = self.policy.optimizer
        for group in optimizer.param_groups:
            for key in ("foreach", "fused"):
                if key in group:
                    group[key] = optimizer.defaults.get(key)
            if group.get("fused"):
                # the fused kernel takes its step counts on the parameters' device (the foreach loop keeps them on CPU)
                for param in group["params"]:
                    step = optimizer.state.get(param, {}).get("step")
                    if isinstance(step, th.Tensor) and step.device != param.device:
                        optimizer.state[param]["step"] = step.to(device=param.device, dtype=th.float32)

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "option_stats", "deliberation_cost_source", "_clipped_parameters"]
