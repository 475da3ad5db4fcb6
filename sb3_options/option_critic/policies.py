"""Option-critic policies: option values, terminations and intra-option policies over all options in one forward."""

import contextlib
import inspect
import warnings
from collections.abc import Iterator
from functools import partial
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.torch_layers import (
    BaseFeaturesExtractor,
    CombinedExtractor,
    FlattenExtractor,
    MlpExtractor,
    NatureCNN,
    create_mlp,
)
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from stable_baselines3.common.utils import get_device
from torch import nn

try:  # the devices whose fused optimizer kernels this torch has (CPU's since torch 2.4)
    from torch.optim.optimizer import _get_fused_kernels_supported_devices
except ImportError:  # pragma: no cover - torch without the helper

    def _get_fused_kernels_supported_devices() -> list[str]:
        return ["cuda"]


from sb3_options.common.distributions import (
    AnyIntraOptionDistribution,
    BernoulliIntraOption,
    IntraOptionDistribution,
    MultiCategoricalIntraOption,
    sde_log_std,
    sde_variances,
)
from sb3_options.common.type_aliases import OptionEvaluation, OptionHeads, OptionStep
from sb3_options.common.utils import (
    check_bool,
    check_finite_float,
    drop_removed_keywords,
    gather_options,
    numpy_to_device,
    random_options,
    row_indices,
    row_numbers,
)

SUPPORTED_ACTION_SPACES = (spaces.Discrete, spaces.Box, spaces.MultiDiscrete, spaces.MultiBinary)
#: The ways deterministic predictions end options (``OptionCriticPolicy(deterministic_terminations=...)``)
DETERMINISTIC_TERMINATIONS = ("threshold", "median", "sample")
#: Keywords removed after sb3-options 0.1.0, each with its value that changed nothing (every policy 0.1.0 saved has it)
REMOVED_POLICY_KEYWORDS = {"option_value_init": None, "option_value_init_per_input": False, "constant_actions": False}


def check_layer_sizes(name: str, sizes: list[int] | None) -> list[int]:
    """
    :param name: Parameter name, for the error message
    :param sizes: Hidden layer sizes, or None for none
    :return: The sizes as a list of ints
    """
    if sizes is None:
        return []
    if not isinstance(sizes, (list, tuple)) or not all(
        isinstance(size, (int, np.integer)) and not isinstance(size, bool) and size >= 1 for size in sizes
    ):
        raise ValueError(f"{name} must be a list of layer sizes (integers >= 1), got {sizes!r}")
    return [int(size) for size in sizes]


def check_action_space(owner: str, action_space: spaces.Space) -> None:
    """
    :param owner: Who asks (named in the error)
    :param action_space: Discrete, Box of any shape, or one-dimensional MultiDiscrete / MultiBinary (as SB3's
        policies: a MultiBinary of several dimensions is to be flattened)
    """
    if not isinstance(action_space, SUPPORTED_ACTION_SPACES):
        raise TypeError(
            f"{owner} does not support the action space {action_space}: supported are Discrete, Box, MultiDiscrete and "
            "MultiBinary"
        )
    if isinstance(action_space, spaces.MultiBinary) and not isinstance(action_space.n, (int, np.integer)):
        raise TypeError(f"MultiBinary action spaces must be one-dimensional, got {action_space}: flatten it")
    if isinstance(action_space, spaces.MultiDiscrete) and action_space.nvec.ndim != 1:
        raise TypeError(f"MultiDiscrete action spaces must be one-dimensional, got nvec {action_space.nvec.tolist()}")


def scale_learning_rates(optimizer: th.optim.Optimizer) -> None:
    """
    Multiply each parameter group's learning rate by its ``lr_scale`` (after SB3 set them all to the schedule's value).

    :param optimizer: An optimizer whose groups may carry an ``lr_scale`` entry
    """
    for group in optimizer.param_groups:
        group["lr"] = group["lr"] * group.get("lr_scale", 1.0)


def with_fast_optimizer_default(
    optimizer_class: type[th.optim.Optimizer], optimizer_kwargs: dict[str, Any], device: th.device | str = "cpu"
) -> dict[str, Any]:
    """
    The fastest of torch's implementations of the optimizer unless the kwargs choose one: ``fused=True`` where the
    optimizer has a fused kernel for ``device`` (Adam, AdamW, SGD, Adagrad on CPU and CUDA), else ``foreach=True``.
    torch runs the per-tensor loop on CPU unless told; its foreach kernels give the loop's numbers in about 2/3 of the
    time, the fused kernel the same update in one pass over each tensor (about 40% of foreach's time for an update
    of a small MLP policy; its float rounding differs in the last bits, so a training's numbers are not the loop's).
    Setting ``foreach``, ``fused=True`` or ``differentiable=True`` in the kwargs leaves the choice to them
    (``fused=False``: foreach).

    :param optimizer_class: The optimizer class
    :param optimizer_kwargs: The keyword arguments given for it (not modified)
    :param device: The device of the parameters it will update
    :return: The keyword arguments to build it with
    """
    try:
        accepted = inspect.signature(optimizer_class).parameters
    except (TypeError, ValueError):  # a callable without a readable signature
        accepted = {}
    if "foreach" in optimizer_kwargs or any(optimizer_kwargs.get(key) for key in ("fused", "differentiable")):
        return dict(optimizer_kwargs)
    fused_here = th.device(device).type in _get_fused_kernels_supported_devices()
    if "fused" in accepted and "fused" not in optimizer_kwargs and fused_here:
        return {**optimizer_kwargs, "fused": True}
    if "foreach" in accepted:
        return {**optimizer_kwargs, "foreach": True}
    return dict(optimizer_kwargs)


def _set_training_flag(module: nn.Module, mode: bool) -> None:
    """``module.train(mode)`` for modules that keep nn.Module's ``train``, without its per-module overhead."""
    module.__dict__["training"] = mode
    for child in module._modules.values():
        if child is None:
            continue
        if type(child).train is nn.Module.train:
            _set_training_flag(child, mode)
        else:
            child.train(mode)


class OptionCriticPolicy(BasePolicy):
    """
    Policy of the option-critic architecture (Bacon et al. 2017).

    Shared features (an SB3 features extractor, then the hidden layers ``shared_net_arch`` that every head shares,
    then :class:`MlpExtractor`'s separate policy and value layers), then three heads computed for all options in one
    batched forward:

    - option values ``Q_Omega(s, .)`` (on the value latent),
    - terminations ``beta(s, .)``, sigmoid (on the policy latent),
    - intra-option policies ``pi_w(a | s)``: Categorical logits for ``Discrete`` actions, Gaussian means with a
      state-independent log-std per option for ``Box`` actions (on the policy latent).

    The policy over options is epsilon-greedy over ``Q_Omega`` (or, with ``option_temperature``, epsilon-soft over a
    Boltzmann policy ``softmax(Q_Omega / T)``); the current ``epsilon`` is a buffer of the module (saved with its
    parameters) so that ``predict`` explores as training did when ``deterministic=False``.

    :param observation_space: Observation space
    :param action_space: Action space (``Discrete`` or ``Box``)
    :param lr_schedule: Learning rate schedule
    :param num_options: Number of options
    :param epsilon: Initial exploration rate of the policy over options, in [0, 1]
    :param option_temperature: ``None`` (default): the policy over options is greedy with probability ``1 - epsilon``.
        A positive number ``T``: it draws from ``softmax(Q_Omega(s, .) / T)`` instead (``T`` in the units of the option
        values: a gap of ``T`` between two options is a factor ``e`` between their probabilities), and ``V_Omega`` is
        that policy's value. Deterministic choices stay greedy
    :param net_arch: Hidden layers, as for SB3's ``ActorCriticPolicy`` (a list shared by the policy and value
        latents, or ``dict(pi=[...], vf=[...])``); ``[]`` gives linear heads on the features
    :param shared_net_arch: Hidden layers shared by all heads, before ``net_arch`` (e.g. ``[64, 64]`` with
        ``net_arch=dict(pi=[], vf=[])`` for one trunk under the option values, terminations and intra-option policies,
        as in Bacon et al.); ``None`` or ``[]``: none, the policy and value latents are separate networks as in PPO
    :param activation_fn: Activation function
    :param ortho_init: Whether to use orthogonal initialisation
    :param log_std_init: Initial log standard deviation of the Gaussian intra-option policies
    :param features_extractor_class: Features extractor to use
    :param features_extractor_kwargs: Keyword arguments to pass to the features extractor
    :param share_features_extractor: If True (default), one features extractor under every head; if False, as in
        SB3's ``ActorCriticPolicy``, the option values get their own (the terminations and intra-option policies share
        the other). Needs ``shared_net_arch`` empty, since a shared trunk would join the two again
    :param normalize_images: Whether to normalize images or not, dividing by 255.0
    :param optimizer_class: The optimizer to use, ``th.optim.Adam`` by default
    :param optimizer_kwargs: Additional keyword arguments, excluding the learning rate, to pass to the optimizer
        (``fused=True``, or ``foreach=True`` where the optimizer has no fused kernel, is added unless they set
        ``foreach``, ``fused`` or ``differentiable``: see :func:`with_fast_optimizer_default`)
    :param termination_lr_scale: Learning rate of the termination head relative to the other parameters (its own
        parameter group when not 1, so that it holds for Adam too, where a loss coefficient would be normalised away)
    :param termination_init: Initial termination probability in (0, 1): the termination head's bias starts at its
        logit (with ``ortho_init`` its weights start near 0, so ``beta(s) ~ termination_init`` everywhere). ``None``
        (default): the bias is initialised like the other layers' (``beta ~ 0.5`` with ``ortho_init``)
    :param detach_terminations: If True, the termination head reads the policy latent detached, so that the
        termination loss trains that head alone and not the layers it shares with the intra-option policies (below it,
        the policy network and any shared trunk learn from the policy and value losses only). False (default): the
        termination gradient reaches them too, as in Bacon et al.
    :param deterministic_terminations: How deterministic predictions (``predict(deterministic=True)``, evaluation)
        end options; the option choice stays greedy and the action the mode either way. ``"threshold"`` (default):
        where ``beta > 0.5``, the mode of each step's Bernoulli draw (an option whose ``beta`` stays below 0.5 never
        ends). ``"median"``: at the median of the option's termination time, the first step where the probability
        that it would have ended since it was chosen, ``1 - prod_k (1 - beta_k)``, exceeds 0.5 (the same as
        ``"threshold"`` on its first step; ``predict``'s state is then ``(options, survival)``, the second the
        probability ``prod_k (1 - beta_k)``). ``"sample"``: drawn as in training (seeded by numpy's global generator,
        like the rest of the option draws). Also an attribute, to evaluate a loaded model another way
    :param use_sde: Generalized state-dependent exploration (gSDE, ``Box`` actions only; set by the algorithm's
        ``use_sde``): each option explores with the noise ``latent @ E_w`` of its own exploration matrix ``E_w``
        (resampled by :meth:`reset_noise`) instead of independent draws, and ``log_std`` is that matrix's, shape
        (num_options, latent_dim, action_dim), as in SB3's ``StateDependentNoiseDistribution(full_std=True)``
    :param interest_functions: Interest functions (Khetarpal et al. 2020): a head ``I_w(s)`` in (0, 1) per option (a
        sigmoid on the policy latent, starting at 0.5 everywhere), and options chosen by ``pi_I(w | s)`` proportional
        to ``I_w(s) pi_Omega(w | s)``, the policy over options above reweighted by the interest (deterministic choices:
        its mode). ``V_Omega`` is then the value of ``pi_I``, and the algorithm trains the interest by its
        policy-gradient term (``OptionCritic``'s interest loss). With epsilon-greedy choices the interest can only
        move the ``epsilon`` share between the non-greedy options: ``option_temperature`` gives it a soft policy
        to reweight
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Schedule,
        num_options: int = 4,
        epsilon: float = 0.05,
        option_temperature: float | None = None,
        net_arch: list[int] | dict[str, list[int]] | None = None,
        shared_net_arch: list[int] | None = None,
        activation_fn: type[nn.Module] = nn.Tanh,
        ortho_init: bool = True,
        log_std_init: float = 0.0,
        features_extractor_class: type[BaseFeaturesExtractor] = FlattenExtractor,
        features_extractor_kwargs: dict[str, Any] | None = None,
        share_features_extractor: bool = True,
        normalize_images: bool = True,
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
        termination_lr_scale: float = 1.0,
        termination_init: float | None = None,
        detach_terminations: bool = False,
        deterministic_terminations: str = "threshold",
        use_sde: bool = False,
        interest_functions: bool = False,
    ):
        check_action_space("OptionCriticPolicy", action_space)
        if check_bool("use_sde", use_sde) and not isinstance(action_space, spaces.Box):
            raise ValueError(f"use_sde=True (gSDE) needs Box actions, got the action space {action_space}")
        if isinstance(num_options, bool) or not isinstance(num_options, (int, np.integer)) or num_options < 1:
            raise ValueError(f"num_options must be an integer >= 1, got {num_options!r}")
        if optimizer_kwargs is None:
            optimizer_kwargs = {}
            # Small values to avoid NaN in Adam optimizer, as in SB3's ActorCriticPolicy
            if optimizer_class == th.optim.Adam:
                optimizer_kwargs["eps"] = 1e-5
        super().__init__(
            observation_space,
            action_space,
            features_extractor_class,
            features_extractor_kwargs,
            optimizer_class=optimizer_class,
            optimizer_kwargs=optimizer_kwargs,
            normalize_images=normalize_images,
        )
        if isinstance(net_arch, list) and len(net_arch) > 0 and isinstance(net_arch[0], dict):
            warnings.warn(
                "As shared layers in the mlp_extractor are removed since SB3 v1.8.0, you should now pass directly a "
                "dictionary and not a list (net_arch=dict(pi=..., vf=...) instead of net_arch=[dict(pi=..., vf=...)]); "
                "for layers shared by every head, use shared_net_arch"
            )
            net_arch = net_arch[0]
        if net_arch is None:
            net_arch = [] if features_extractor_class == NatureCNN else dict(pi=[64, 64], vf=[64, 64])
        self.share_features_extractor = bool(share_features_extractor)
        if not self.share_features_extractor and shared_net_arch:
            raise ValueError(
                f"share_features_extractor=False and shared_net_arch={shared_net_arch!r} contradict each other: a trunk "
                "shared by every head sits on one features extractor; set shared_net_arch=None or share it"
            )
        self.num_options = int(num_options)
        self.net_arch = net_arch
        self.shared_net_arch = check_layer_sizes("shared_net_arch", shared_net_arch)
        self.activation_fn = activation_fn
        self.ortho_init = ortho_init
        self.log_std_init = log_std_init
        self.termination_lr_scale = check_finite_float("termination_lr_scale", termination_lr_scale, low=0.0)
        if termination_init is not None:
            termination_init = check_finite_float("termination_init", termination_init, low=0.0)
            if not 0.0 < termination_init < 1.0:
                raise ValueError(f"termination_init must be in (0, 1) or None, got {termination_init:g}")
        self.termination_init = termination_init
        self.detach_terminations = check_bool("detach_terminations", detach_terminations)
        if option_temperature is not None:
            option_temperature = check_finite_float("option_temperature", option_temperature)
            if not option_temperature > 0.0:
                raise ValueError(f"option_temperature must be > 0, or None (epsilon-greedy), got {option_temperature:g}")
        self.option_temperature = option_temperature
        self.deterministic_terminations = deterministic_terminations
        self.discrete_actions = isinstance(action_space, spaces.Discrete)
        self.gaussian_actions = isinstance(action_space, spaces.Box)
        self.use_sde = bool(use_sde)
        self.interest_functions = check_bool("interest_functions", interest_functions)
        #: gSDE's exploration matrices, shape (n_envs, num_options, latent_dim, action_dim) (:meth:`reset_noise`)
        self.exploration_matrices: th.Tensor | None = None
        self._held_sde_variances: th.Tensor | None = None
        # choices per action dimension (MultiDiscrete only), read by every action_distribution
        self.action_nvec = tuple(int(n) for n in action_space.nvec) if isinstance(action_space, spaces.MultiDiscrete) else None
        # the number of distribution parameters of one option: logits (Discrete, MultiDiscrete, MultiBinary), means (Box)
        if self.discrete_actions:
            self.action_dim = int(action_space.n)
        elif self.action_nvec is not None:
            self.action_dim = sum(self.action_nvec)
        else:
            self.action_dim = int(np.prod(action_space.shape))
        self.register_buffer("epsilon", th.tensor(float(epsilon)))
        self._build(lr_schedule)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            dict(
                num_options=self.num_options,
                epsilon=float(self.epsilon),
                option_temperature=self.option_temperature,
                net_arch=self.net_arch,
                shared_net_arch=self.shared_net_arch,
                activation_fn=self.activation_fn,
                ortho_init=self.ortho_init,
                log_std_init=self.log_std_init,
                lr_schedule=self._dummy_schedule,  # dummy lr schedule, not needed for loading policy alone
                features_extractor_class=self.features_extractor_class,
                features_extractor_kwargs=self.features_extractor_kwargs,
                share_features_extractor=self.share_features_extractor,
                normalize_images=self.normalize_images,
                optimizer_class=self.optimizer_class,
                optimizer_kwargs=self.optimizer_kwargs,
                termination_lr_scale=self.termination_lr_scale,
                termination_init=self.termination_init,
                detach_terminations=self.detach_terminations,
                deterministic_terminations=self.deterministic_terminations,
                use_sde=self.use_sde,
                interest_functions=self.interest_functions,
            )
        )
        return data

    @classmethod
    def load(cls, path: str, device: th.device | str = "auto") -> "OptionCriticPolicy":
        """
        Load a policy saved with :meth:`save`, as SB3's ``BaseModel.load``; the keywords removed since the release that
        saved it are dropped at their neutral values (a policy saved at another value is refused, naming the release).

        :param path: Where the policy was saved
        :param device: Device on which the policy should be loaded
        :return: The policy
        """
        device = get_device(device)
        # not weights_only: the saved constructor arguments hold gymnasium spaces, as in SB3
        saved = th.load(path, map_location=device, weights_only=False)
        model = cls(**drop_removed_keywords("OptionCriticPolicy", saved["data"], REMOVED_POLICY_KEYWORDS))
        model.load_state_dict(saved["state_dict"])
        model.to(device)
        return model

    @property
    def deterministic_terminations(self) -> str:
        """How deterministic predictions end options: ``"threshold"``, ``"median"`` or ``"sample"`` (see the class)."""
        return self._deterministic_terminations

    @deterministic_terminations.setter
    def deterministic_terminations(self, rule: str) -> None:
        if rule not in DETERMINISTIC_TERMINATIONS:
            raise ValueError(f"deterministic_terminations must be one of {list(DETERMINISTIC_TERMINATIONS)}, got {rule!r}")
        self._deterministic_terminations = rule

    @staticmethod
    def _dummy_schedule(_: float) -> float:
        return 0.0

    def _build(self, lr_schedule: Schedule) -> None:
        self.features_extractor = self.make_features_extractor()
        self.features_dim = self.features_extractor.features_dim
        if not self.share_features_extractor:
            # The option values read their own extractor (SB3's vf_features_extractor); registered only then, so that
            # the parameters of models saved with a shared extractor keep their names
            self.vf_features_extractor = self.make_features_extractor()
        # output_dim=-1: hidden layers only, ending in an activation like MlpExtractor's latents
        self.shared_net = nn.Sequential(*create_mlp(self.features_dim, -1, self.shared_net_arch, self.activation_fn))
        self.shared_net.to(self.device)
        shared_dim = self.shared_net_arch[-1] if self.shared_net_arch else self.features_dim
        self.mlp_extractor = MlpExtractor(shared_dim, self.net_arch, self.activation_fn, device=self.device)
        latent_pi, latent_vf = self.mlp_extractor.latent_dim_pi, self.mlp_extractor.latent_dim_vf
        self.option_value_net = nn.Linear(latent_vf, self.num_options)
        self.termination_net = nn.Linear(latent_pi, self.num_options)
        self.action_net = nn.Linear(latent_pi, self.num_options * self.action_dim)
        if self.interest_functions:
            # registered only then, so that the parameters of models without it keep their names and order
            self.interest_net = nn.Linear(latent_pi, self.num_options)
        if self.gaussian_actions:
            shape = (self.num_options, latent_pi, self.action_dim) if self.use_sde else (self.num_options, self.action_dim)
            self.log_std = nn.Parameter(th.full(shape, float(self.log_std_init)))

        if self.ortho_init:
            # Same gains as SB3's ActorCriticPolicy: small output layers keep the initial policy close to uniform.
            gains = {
                self.features_extractor: np.sqrt(2),
                self.shared_net: np.sqrt(2),
                self.mlp_extractor: np.sqrt(2),
                self.action_net: 0.01,
                self.termination_net: 0.01,
                self.option_value_net: 1.0,
            }
            if not self.share_features_extractor:
                gains[self.vf_features_extractor] = np.sqrt(2)
            for module, gain in gains.items():
                module.apply(partial(self.init_weights, gain=gain))
        if self.interest_functions:
            # a uniform start: I_w(s) = 0.5 for every option and state, whatever the initialisation of the others
            nn.init.zeros_(self.interest_net.weight)
            nn.init.zeros_(self.interest_net.bias)
        if self.termination_init is not None:
            with th.no_grad():
                self.termination_net.bias.fill_(float(np.log(self.termination_init / (1.0 - self.termination_init))))
        # The termination head gets its own parameter group when its learning rate is scaled: with Adam, scaling its
        # loss would not change its step size. At the same rate one group (the termination head's parameters last):
        # the optimizer runs its kernels once per group, 4-5% of an A2OC-form update (throughput.py --groups-probe)
        termination_params = list(self.termination_net.parameters())
        termination_ids = {id(p) for p in termination_params}
        other_params = [p for p in self.parameters() if id(p) not in termination_ids]
        if self.termination_lr_scale == 1.0:
            groups = [{"params": other_params + termination_params, "lr_scale": 1.0}]
        else:
            groups = [
                {"params": other_params, "lr_scale": 1.0},
                {"params": termination_params, "lr_scale": self.termination_lr_scale},
            ]
        self.optimizer = self.optimizer_class(  # type: ignore[call-arg]
            groups, lr=lr_schedule(1), **with_fast_optimizer_default(self.optimizer_class, self.optimizer_kwargs, self.device)
        )
        scale_learning_rates(self.optimizer)

    def set_training_mode(self, mode: bool) -> None:
        """
        Put the policy in training or evaluation mode, as ``nn.Module.train(mode)`` does.

        :param mode: if true, set to training mode, else set to evaluation mode
        """
        # nn.Module.train goes through Module.__setattr__ and a children generator for every module: ~70 us on a small
        # MLP policy, paid twice a rollout (a rollout of the A2OC form takes ~9 ms). The same flag set directly, except
        # below a module with its own train()
        if not isinstance(mode, bool):
            raise ValueError(f"training mode is expected to be a boolean, got {mode!r}")
        _set_training_flag(self, mode)

    def _latents(self, obs: PyTorchObs) -> tuple[th.Tensor, th.Tensor]:
        """:return: The policy latent (under the terminations and intra-option policies) and the value latent."""
        features = self.extract_features(obs, self.features_extractor)
        if self.share_features_extractor:
            # An empty trunk is the identity: skip the call (a few microseconds a rollout step)
            return self.mlp_extractor(self.shared_net(features) if self.shared_net_arch else features)
        latent_pi = self.mlp_extractor.forward_actor(features)
        return latent_pi, self.mlp_extractor.forward_critic(self.extract_features(obs, self.vf_features_extractor))

    def _termination_probs(self, latent_pi: th.Tensor) -> th.Tensor:
        return th.sigmoid(self.termination_net(latent_pi.detach() if self.detach_terminations else latent_pi))

    def _interest(self, latent_pi: th.Tensor) -> th.Tensor | None:
        """:return: ``I_w(s)`` of every option (interest functions only, else None)"""
        return th.sigmoid(self.interest_net(latent_pi)) if self.interest_functions else None

    def forward_heads(self, obs: PyTorchObs) -> OptionHeads:
        """
        :param obs: Batch of observations
        :return: Option values, termination probabilities and action parameters for every option
        """
        latent_pi, latent_vf = self._latents(obs)
        # as SB3's gSDE without learn_features: the noise scale does not train the layers below it
        latent_sde = latent_pi.detach() if self.use_sde else None
        return OptionHeads(
            option_values=self.option_value_net(latent_vf),
            termination_probs=self._termination_probs(latent_pi),
            action_params=self.action_net(latent_pi).view(latent_pi.shape[0], self.num_options, self.action_dim),
            latent_sde=latent_sde,
            interest=self._interest(latent_pi),
            # computed once for the option in force's distribution and every option's log probability in an update
            sde_log_std=None if latent_sde is None else sde_log_std(latent_sde, self.log_std, self._rollout_sde_variances()),
        )

    def _rollout_sde_variances(self) -> th.Tensor | None:
        """:return: The gSDE variances held by :meth:`holding_sde_variances` (in its inference mode), else None"""
        return self._held_sde_variances if th.is_inference_mode_enabled() else None

    @contextlib.contextmanager
    def holding_sde_variances(self) -> Iterator[None]:
        """
        With gSDE: compute :func:`sde_variances` of ``log_std`` once for the steps run inside (a rollout, whose
        parameters do not change), where each step would compute them again. The caller guarantees that nothing in it
        changes ``log_std`` (its version counter cannot tell: torch's fused optimizers leave it as it was).
        """
        if not self.use_sde:
            yield
            return
        with th.inference_mode():
            self._held_sde_variances = sde_variances(self.log_std)
        try:
            yield
        finally:
            self._held_sde_variances = None

    def reset_noise(self, n_envs: int = 1) -> None:
        """
        Sample new gSDE exploration matrices, one per env and option, each entry ``N(0, exp(log_std)^2)`` (``use_sde``
        only; SB3's ``ActorCriticPolicy.reset_noise``).

        :param n_envs: Number of envs (rows of later predictions); a batch of another size uses the first env's
        """
        if not self.use_sde:
            raise ValueError("reset_noise() is only available with gSDE (use_sde=True)")
        std = th.exp(self.log_std.detach())
        self.exploration_matrices = th.randn((n_envs, *std.shape), device=std.device) * std

    def _sde_noise(self, latent_sde: th.Tensor, options: th.Tensor) -> th.Tensor:
        """:return: Each row's gSDE noise ``latent @ E_w`` for its option ``w``, shape (batch, action_dim)"""
        rows = latent_sde.shape[0]
        if self.exploration_matrices is None:
            self.reset_noise(rows)
        assert self.exploration_matrices is not None
        matrices = self.exploration_matrices
        env_index = row_indices(rows, latent_sde.device) if matrices.shape[0] == rows else th.zeros_like(options)
        chosen = matrices[env_index, options.long()]
        return th.bmm(latent_sde.unsqueeze(1), chosen).squeeze(1)

    def continuation_values(self, obs: PyTorchObs, options: np.ndarray | th.Tensor, epsilon: float) -> th.Tensor:
        """
        ``U(s, w) = (1 - beta_w(s)) Q_Omega(s, w) + beta_w(s) V_Omega(s)``: the value of arriving in ``s`` with the
        option ``w`` in force, what a rollout bootstraps from at its end and where an episode is truncated.

        :param obs: Observations, batch first
        :param options: Option in force at each row, shape (batch,)
        :param epsilon: Exploration rate of the policy over options
        :return: Shape (batch,)
        """
        # the heads without the action head, which the value does not need
        latent_pi, latent_vf = self._latents(obs)
        option_values = self.option_value_net(latent_vf)
        options = th.as_tensor(options, device=option_values.device)
        beta = gather_options(self._termination_probs(latent_pi), options)
        interest = self._interest(latent_pi)
        state_values = self.option_state_value(option_values, epsilon, interest)
        return (1.0 - beta) * gather_options(option_values, options) + beta * state_values

    def action_distribution(
        self, heads: OptionHeads, options: th.Tensor, with_noise: bool = False
    ) -> AnyIntraOptionDistribution:
        """
        :param heads: Output of :meth:`forward_heads`
        :param options: Option of each row, shape (batch,)
        :param with_noise: With gSDE: give the distribution each row's exploration noise, which its ``sample`` uses
            (only for drawing actions)
        :return: The intra-option policy of each row's own option
        """
        params = gather_options(heads.action_params, options)
        if self.discrete_actions:
            return IntraOptionDistribution(params)
        if self.gaussian_actions:
            noise = None
            if self.use_sde and with_noise:
                assert heads.latent_sde is not None
                noise = self._sde_noise(heads.latent_sde, options)
            return IntraOptionDistribution(params, self.in_force_log_std(heads, options), noise)
        if self.action_nvec is not None:
            return MultiCategoricalIntraOption(params, self.action_nvec)
        return BernoulliIntraOption(params)

    def in_force_log_std(self, heads: OptionHeads, options: th.Tensor) -> th.Tensor:
        """
        :param heads: Output of :meth:`forward_heads`
        :param options: Option of each row, shape (batch,)
        :return: The log standard deviations of each row's option's Gaussian (``Box`` actions only), shape (batch, dim)
        """
        if self.use_sde:
            assert heads.latent_sde is not None
            every_log_std = sde_log_std(heads.latent_sde, self.log_std) if heads.sde_log_std is None else heads.sde_log_std
            return gather_options(every_log_std, options)
        # index_select: its backward is an index_add, cheaper than advanced indexing's accumulating index_put
        return self.log_std.index_select(0, options.long())

    def evaluate_actions(self, obs: PyTorchObs, actions: th.Tensor, options: th.Tensor) -> OptionEvaluation:
        """
        Evaluate actions under the intra-option policies of the options that took them (PPO's ``evaluate_actions``,
        given the options).

        :param obs: Observations, batch first
        :param actions: Actions taken
        :param options: Option in force at each row, shape (batch,)
        :return: ``Q_Omega(s, w)``, ``log pi_w(a | s)`` and the entropy of ``pi_w(. | s)`` of each row's option, and
            the heads of every option
        """
        heads = self.forward_heads(obs)
        distribution = self.action_distribution(heads, options)
        values = gather_options(heads.option_values, options)
        return OptionEvaluation(values, distribution.log_prob(actions), distribution.entropy(), heads)

    def option_choice_probs(
        self, option_values: th.Tensor, epsilon: float | th.Tensor, interest: th.Tensor | None = None
    ) -> th.Tensor:
        """
        The policy over options: ``(1 - eps) [w = argmax Q] + eps / n`` (epsilon-greedy) or ``(1 - eps) softmax(Q / T)
        + eps / n`` (``option_temperature``), and with interest functions that times ``I_w(s)``, normalised (``pi_I``).

        :param option_values: ``Q_Omega(s, .)``, shape (batch, num_options)
        :param epsilon: Exploration rate of the policy over options
        :param interest: ``I_w(s)``, shape (batch, num_options), or None
        :return: Shape (batch, num_options)
        """
        if self.option_temperature is None:
            base = th.nn.functional.one_hot(option_values.argmax(dim=1), self.num_options).to(option_values.dtype)
        else:
            gaps = option_values - option_values.amax(dim=1, keepdim=True)
            base = th.softmax(gaps / self.option_temperature, dim=1)
        probs = th.lerp(base, th.full_like(base, 1.0 / self.num_options), epsilon)
        if interest is None:
            return probs
        weighted = probs * interest
        return weighted / weighted.sum(dim=1, keepdim=True)

    def option_state_value(
        self, option_values: th.Tensor, epsilon: float | th.Tensor, interest: th.Tensor | None = None
    ) -> th.Tensor:
        """
        ``V_Omega(s)`` under the policy over options: ``(1 - eps) max_w Q + eps mean_w Q`` (epsilon-greedy), with
        ``option_temperature`` the softmax-weighted mean of ``Q`` in place of the max; with interest functions the
        mean of ``Q`` under ``pi_I`` (:meth:`option_choice_probs`).

        :param option_values: ``Q_Omega(s, .)``, shape (batch, num_options)
        :param epsilon: Exploration rate of the policy over options
        :param interest: ``I_w(s)``, shape (batch, num_options), or None
        :return: Shape (batch,)
        """
        if interest is not None:
            return (self.option_choice_probs(option_values, epsilon, interest) * option_values).sum(dim=1)
        if self.option_temperature is None:
            # amax, unlike max, computes no indices
            best = option_values.amax(dim=1)
        else:
            # relative to the max: Q / T may overflow where (Q - max) / T only underflows to a probability of 0
            gaps = option_values - option_values.amax(dim=1, keepdim=True)
            best = (th.softmax(gaps / self.option_temperature, dim=1) * option_values).sum(dim=1)
        # lerp(best, mean, eps) = (1 - eps) best + eps mean
        return th.lerp(best, option_values.mean(dim=1), epsilon)

    def select_options(
        self,
        option_values: np.ndarray,
        termination_probs: np.ndarray,
        previous_options: np.ndarray,
        episode_starts: np.ndarray,
        epsilon: float,
        deterministic: bool = False,
        survival: np.ndarray | None = None,
        interest: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """
        Termination draw for the option in force, then a new choice (epsilon-greedy, or epsilon-soft over the
        Boltzmann policy with ``option_temperature``) where it terminated or where an episode starts. Per env: row
        ``i`` only ever uses its own option.

        Done in numpy (seeded by SB3's ``set_random_seed`` like the rest of the rollout) because on a handful of envs
        the per-call overhead of a dozen small torch operations outweighs the work.

        :param option_values: ``Q_Omega(s, .)`` at the current observations, shape (batch, num_options)
        :param termination_probs: ``beta(s, .)`` at the current observations, shape (batch, num_options)
        :param previous_options: Option of each env at the previous step, shape (batch,)
        :param episode_starts: Whether each env's observation starts an episode (a fresh choice, no termination)
        :param epsilon: Exploration rate of the policy over options (ignored when ``deterministic``)
        :param deterministic: Greedy option choice, and terminations by ``deterministic_terminations``
        :param survival: With ``deterministic_terminations="median"``: the probability, before this step, that each
            env's option would still be running since it was chosen (``None``: it was chosen at the previous step)
        :param interest: With interest functions: ``I_w(s)`` at the current observations, shape (batch, num_options);
            new options are then drawn from ``pi_I`` (deterministic: its mode, with ``epsilon``)
        :return: The options in force at the current observations, whether the previous option terminated, and the
            termination probability of the previous option
        """
        batch = option_values.shape[0]
        rows = row_numbers(batch)
        starts = np.asarray(episode_starts, dtype=bool).reshape(batch)
        previous_options = np.asarray(previous_options, dtype=np.int64).reshape(batch)
        beta = termination_probs[rows, previous_options]
        if deterministic:
            rule = self.deterministic_terminations
            if rule == "threshold":
                terminations = beta > 0.5
            elif rule == "median":
                terminations = (1.0 - beta) * (1.0 if survival is None else survival) < 0.5
            else:
                terminations = np.random.random(batch) < beta
            uniform = None
        else:
            uniform = np.random.random((2, batch))
            terminations = uniform[0] < beta
        if interest is not None:
            choices = self._interest_choices(option_values, interest, epsilon, None if uniform is None else uniform[1])
        elif uniform is None:
            choices = option_values.argmax(axis=1)
        else:
            explore = uniform[1] < epsilon
            if self.option_temperature is None:
                preferred = option_values.argmax(axis=1)
            else:
                # Gumbel-max: argmax(Q / T + Gumbel noise) is a draw from softmax(Q / T)
                gaps = option_values - option_values.max(axis=1, keepdims=True)
                noise = np.random.gumbel(size=option_values.shape)
                preferred = (gaps / self.option_temperature + noise).argmax(axis=1)
            choices = np.where(explore, random_options(self.num_options, batch), preferred)
        terminations &= ~starts
        options = np.where(starts | terminations, choices, previous_options)
        return options, terminations, beta

    def _interest_choices(
        self, option_values: np.ndarray, interest: np.ndarray, epsilon: float, uniform: np.ndarray | None
    ) -> np.ndarray:
        """
        :return: Options drawn from ``pi_I`` (:meth:`option_choice_probs`, in numpy) by inverting its cumulative at the
            ``uniform`` draws, or its mode where ``uniform`` is None
        """
        batch, num_options = option_values.shape
        if self.option_temperature is None:
            base = np.zeros_like(option_values)
            base[row_numbers(batch), option_values.argmax(axis=1)] = 1.0
        else:
            gaps = np.exp((option_values - option_values.max(axis=1, keepdims=True)) / self.option_temperature)
            base = gaps / gaps.sum(axis=1, keepdims=True)
        probs = ((1.0 - epsilon) * base + epsilon / num_options) * interest
        if uniform is None:
            return probs.argmax(axis=1)
        cumulative = probs.cumsum(axis=1)
        return np.minimum((cumulative < uniform[:, None] * cumulative[:, -1:]).sum(axis=1), num_options - 1)

    def _act(
        self,
        obs: PyTorchObs,
        previous_options: np.ndarray,
        episode_starts: np.ndarray,
        epsilon: float,
        deterministic: bool,
        survival: np.ndarray | None = None,
    ) -> OptionStep:
        """
        One step of the hierarchy: heads at ``obs``, options (after the termination draws), then actions, with their
        values and log probabilities as SB3's ``ActorCriticPolicy.forward`` returns them (``survival``: see
        :meth:`select_options`).
        """
        heads = self.forward_heads(obs)
        # force: detached, so that the stateless forward also runs with gradients on, as ActorCriticPolicy's does
        option_values = heads.option_values.numpy(force=True)
        options, terminations, previous_betas = self.select_options(
            option_values,
            heads.termination_probs.numpy(force=True),
            previous_options,
            episode_starts,
            epsilon,
            deterministic,
            survival,
            None if heads.interest is None else heads.interest.numpy(force=True),
        )
        # The device of the heads: the policy's ``device`` property walks every parameter, on every step
        device = heads.option_values.device
        option_tensor = numpy_to_device(options, device)
        if heads.option_values.requires_grad:  # the stateless forward with gradients on: values with their graph
            values = gather_options(heads.option_values, option_tensor)
        else:
            # the heads' own values, picked in numpy where a tensor gather costs ~10 us a step
            values = numpy_to_device(option_values[row_numbers(len(options)), options], device)
        distribution = self.action_distribution(heads, option_tensor, with_noise=not deterministic)
        if deterministic:
            actions = distribution.mode()
            log_prob = distribution.log_prob(actions)
        else:
            actions, log_prob = distribution.sample_with_log_prob()
        return OptionStep(heads, options, terminations, previous_betas, distribution, actions, values, log_prob)

    def forward(self, obs: PyTorchObs, deterministic: bool = False) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """
        Stateless use, as ``ActorCriticPolicy.forward``: every row starts an episode, so each gets a new option. Use
        :meth:`predict` with ``state`` to keep options across steps.

        With ``deterministic`` it is plain torch (the greedy option, the mode of its policy), so ``th.jit.trace`` and
        ONNX export take it; the exported graph chooses the option afresh at every call, as at an episode start.

        :param obs: Observations, batch first
        :param deterministic: Greedy option and the mode of its action (else epsilon-greedy and a sampled action)
        :return: The actions, ``Q_Omega(s, w)`` of each row's option (shape (batch, 1)) and the log probability of the
            actions under its policy
        """
        if deterministic:
            heads = self.forward_heads(obs)
            if heads.interest is None:
                options = heads.option_values.argmax(dim=1)
            else:
                options = self.option_choice_probs(heads.option_values, self.epsilon, heads.interest).argmax(dim=1)
            distribution = self.action_distribution(heads, options)
            actions = distribution.mode()
            values, log_prob = gather_options(heads.option_values, options), distribution.log_prob(actions)
        else:
            batch = (next(iter(obs.values())) if isinstance(obs, dict) else obs).shape[0]
            starts = np.ones(batch, dtype=bool)
            step = self._act(obs, np.zeros(batch, dtype=np.int64), starts, float(self.epsilon), deterministic=False)
            actions, values, log_prob = step.actions, step.values, step.log_prob
        return actions.reshape((-1, *self.action_space.shape)), values.view(-1, 1), log_prob  # type: ignore[misc]

    def _predict(self, observation: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        return self(observation, deterministic)[0]

    def predict_values(self, obs: PyTorchObs) -> th.Tensor:
        """
        :param obs: Observations, batch first
        :return: ``V_Omega(s)`` under the policy over options (the current ``epsilon``), shape (batch, 1), as
            ``ActorCriticPolicy.predict_values`` returns the state value
        """
        return self.option_state_value(self.forward_heads(obs).option_values, float(self.epsilon)).view(-1, 1)

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | np.ndarray | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, np.ndarray | tuple[np.ndarray, np.ndarray]]:
        """
        Get the action of each env, carrying the active option of each env in ``state`` (as RecurrentPPO carries
        its LSTM state), so that ``evaluate_policy``, ``EvalCallback`` and the zoo's ``enjoy`` run the options.

        :param observation: The input observation(s)
        :param state: Active option of each env (shape (n_envs,)), or ``None`` to choose new options; with
            ``deterministic_terminations="median"`` the pair ``(options, survival)`` this method returns (an options
            array alone counts as options just chosen)
        :param episode_start: Whether each env starts an episode (a new option is chosen there)
        :param deterministic: Greedy options, terminations by ``deterministic_terminations`` (default: where
            ``beta > 0.5``) and the mode of the action
        :return: The actions and the next ``state``: the active option of each env, and with
            ``deterministic_terminations="median"`` the probability that it would still be running since it was chosen
        """
        self.set_training_mode(False)
        if isinstance(observation, tuple) and len(observation) == 2 and isinstance(observation[1], dict):
            raise ValueError(
                "You have passed a tuple to the predict() function instead of a Numpy array or a Dict. "
                "You are probably mixing Gym API with SB3 VecEnv API: `obs, info = env.reset()` (Gym) "
                "vs `obs = vec_env.reset()` (SB3 VecEnv). "
                "See related issue https://github.com/DLR-RM/stable-baselines3/issues/1694 "
                "and documentation for more information: https://stable-baselines3.readthedocs.io/en/master/guide/vec_envs.html#vecenv-api-vs-gym-api"
            )
        obs_tensor, vectorized_env = self.obs_to_tensor(observation)
        n_envs = (next(iter(obs_tensor.values())) if isinstance(obs_tensor, dict) else obs_tensor).shape[0]
        survival = np.ones(n_envs)
        if state is None:
            previous_options = np.zeros(n_envs, dtype=np.int64)
            starts = np.ones(n_envs, dtype=bool)
        else:
            if isinstance(state, tuple):
                if len(state) != 2:
                    raise ValueError(f"state must be an options array or the pair (options, survival), got {len(state)} items")
                state, survival = state[0], np.asarray(state[1], dtype=np.float64).reshape(n_envs)
                if not np.all((survival >= 0.0) & (survival <= 1.0)):
                    raise ValueError(f"state's survival (its second item) must hold probabilities in [0, 1], got {survival}")
            previous_options = np.asarray(state, dtype=np.int64).reshape(n_envs)
            if previous_options.min() < 0 or previous_options.max() >= self.num_options:
                raise ValueError(f"state must hold option indices in [0, {self.num_options - 1}], got {previous_options}")
            starts = np.zeros(n_envs, dtype=bool) if episode_start is None else np.asarray(episode_start, dtype=bool)
            starts = starts.reshape(n_envs)
        with th.no_grad():
            step = self._act(obs_tensor, previous_options, starts, float(self.epsilon), deterministic, survival)
        options = step.options
        actions = step.actions.cpu().numpy().reshape((-1, *self.action_space.shape))  # type: ignore[misc]
        if isinstance(self.action_space, spaces.Box):
            actions = np.clip(actions, self.action_space.low, self.action_space.high)
        if not vectorized_env:
            actions = actions.squeeze(axis=0)
        if self.deterministic_terminations != "median":
            return actions, options
        # a new option (episode start or termination) has not ended yet; a continuing one survived beta once more
        chosen = starts | step.terminations
        return actions, (options, np.where(chosen, 1.0, survival * (1.0 - step.previous_betas)))

    def _head(self, observation: np.ndarray | dict[str, np.ndarray], name: str) -> np.ndarray:
        """:return: The head ``name`` of :class:`OptionHeads` at a batch of observations, in numpy"""
        obs_tensor, _ = self.obs_to_tensor(observation)
        with th.no_grad():
            return getattr(self.forward_heads(obs_tensor), name).cpu().numpy()

    def termination_probabilities(self, observation: np.ndarray | dict[str, np.ndarray]) -> np.ndarray:
        """
        :param observation: A batch of observations
        :return: ``beta_w(s)`` for every option, shape (batch, num_options)
        """
        return self._head(observation, "termination_probs")

    def interest(self, observation: np.ndarray | dict[str, np.ndarray]) -> np.ndarray:
        """
        :param observation: A batch of observations
        :return: ``I_w(s)`` for every option, shape (batch, num_options) (``interest_functions`` only)
        """
        if not self.interest_functions:
            raise ValueError("interest() needs a policy built with interest_functions=True")
        return self._head(observation, "interest")

    def option_values(self, observation: np.ndarray | dict[str, np.ndarray]) -> np.ndarray:
        """
        :param observation: A batch of observations
        :return: ``Q_Omega(s, w)`` for every option, shape (batch, num_options)
        """
        return self._head(observation, "option_values")


class OptionCriticCnnPolicy(OptionCriticPolicy):
    """:class:`OptionCriticPolicy` with SB3's ``NatureCNN`` features extractor (image observations)."""

    def __init__(self, *args: Any, features_extractor_class: type[BaseFeaturesExtractor] = NatureCNN, **kwargs: Any):
        super().__init__(*args, features_extractor_class=features_extractor_class, **kwargs)


class OptionCriticMultiInputPolicy(OptionCriticPolicy):
    """:class:`OptionCriticPolicy` with SB3's ``CombinedExtractor`` (``Dict`` observations)."""

    def __init__(self, *args: Any, features_extractor_class: type[BaseFeaturesExtractor] = CombinedExtractor, **kwargs: Any):
        super().__init__(*args, features_extractor_class=features_extractor_class, **kwargs)


MlpPolicy = OptionCriticPolicy
CnnPolicy = OptionCriticCnnPolicy
MultiInputPolicy = OptionCriticMultiInputPolicy
