"""
Optuna sampler and converter of OptionCritic hyperparameters for ``python -m rl_zoo3.train -optimize``.

In the style of ``rl_zoo3/hyperparams_opt.py``: the sampler draws raw parameters (``trial.params``), the converter
turns them into constructor arguments; ``ExperimentManager.load_trial`` applies the converter to replay a trial
(``--storage ... --study-name ... --trial-id N``).

The search space: PPO's (learning rate and its schedule, n_steps, batch_size, n_epochs, gamma, gae_lambda, ent_coef,
clip_range, max_grad_norm, network and activation), the networks including one trunk shared by every head
(``shared_*``), and the option-critic part: number of options, exploration rate of the policy over options and its
schedule, weight of the termination loss and learning rate of the termination head. For ``Box`` actions, the
initial log-std of the intra-option policies. When the entry's ``callback:`` is the flexible deliberation cost
(``DeliberationCostCallback``), each trial also draws its ``kappa_rule`` and ``scale``
(:func:`sample_deliberation_params`, applied to the trial's callback by the zoo plugin).

Held: the keys given with ``-params`` (``rl_zoo3.train -optimize -params num_options:4 epsilon:0.05``). The zoo
itself would overwrite them with the trial's draw; the plugin tells the sampler to leave them out
(:data:`SAMPLED_FOR`), so a study can search part of the space around an entry, and the study's recorded command says
which part. ``-params callback:...`` holds the flexible cost's parameters too.

Not searched: ``n_envs``. The zoo builds the trial's envs before it calls the sampler, so a sampled ``n_envs`` could
not take effect; sweep it with one study per value (``-params n_envs:8``). Each trial records the worker that ran it
(``trial.user_attrs["worker"]``: host and process id), which is how a study shared by many machines is audited.
"""

import os
import socket
from collections.abc import Collection
from typing import TYPE_CHECKING, Any

from torch import nn

if TYPE_CHECKING:
    import optuna

#: Net architectures: ``net_arch`` (policy and value latents), and ``shared_net_arch`` (a trunk under every head)
NET_ARCH: dict[str, dict[str, Any]] = {
    "tiny": dict(net_arch=dict(pi=[64], vf=[64])),
    "small": dict(net_arch=dict(pi=[64, 64], vf=[64, 64])),
    "medium": dict(net_arch=dict(pi=[256, 256], vf=[256, 256])),
    "shared_small": dict(shared_net_arch=[64, 64], net_arch=dict(pi=[], vf=[])),
    "shared_medium": dict(shared_net_arch=[256, 256], net_arch=dict(pi=[], vf=[])),
}
ACTIVATION_FN = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU, "leaky_relu": nn.LeakyReLU}
KAPPA_RULES = ("duration", "reselect", "literal")
#: Raw parameters of the deliberation-cost callback: they go to the callback, not to OptionCritic
DELIBERATION_PARAMS = {"kappa_rule": "kappa_rule", "flexible_scale": "scale"}


#: The raw parameters drawn for each keyword argument of OptionCritic (what ``-params KEY:...`` holds)
SAMPLED_FOR: dict[str, tuple[str, ...]] = {
    "n_steps": ("n_steps_pow",),
    "batch_size": ("batch_size_pow",),
    "gamma": ("one_minus_gamma",),
    "gae_lambda": ("one_minus_gae_lambda",),
    "learning_rate": ("learning_rate", "lr_schedule"),
    "ent_coef": ("ent_coef",),
    "clip_range": ("clip_range",),
    "n_epochs": ("n_epochs",),
    "max_grad_norm": ("max_grad_norm",),
    "policy_kwargs": ("net_arch", "activation_fn", "log_std_init", "termination_lr_scale"),
    "num_options": ("num_options",),
    "epsilon": ("epsilon", "epsilon_schedule"),
    "termination_coef": ("termination_coef",),
}


def _schedule(schedule: str, initial_value: float) -> Any:
    """A constant, or the zoo's linear schedule (picklable, as the zoo's ``lin_`` values are)."""
    if schedule == "constant":
        return initial_value
    if schedule == "linear":
        from rl_zoo3.utils import linear_schedule

        return linear_schedule(initial_value)
    raise ValueError(f"Unknown schedule {schedule!r}: accepted are 'constant' and 'linear'")


def convert_option_critic_params(sampled_params: dict[str, Any]) -> dict[str, Any]:
    """
    :param sampled_params: Raw parameters, as drawn by :func:`sample_option_critic_params` (``trial.params``)
    :return: Keyword arguments of :class:`~sb3_options.OptionCritic`; when the trial drew deliberation-cost
        parameters, also ``callback`` (the flexible cost with them), so that replaying a trial with ``--trial-id``
        trains what the trial trained
    """
    hyperparams = dict(sampled_params)
    policy_kwargs: dict[str, Any] = {}

    for name in ("gamma", "gae_lambda"):
        if f"one_minus_{name}" in hyperparams:
            hyperparams[name] = 1 - hyperparams.pop(f"one_minus_{name}")
    for name in ("n_steps", "batch_size"):
        if f"{name}_pow" in hyperparams:
            hyperparams[name] = 2 ** hyperparams.pop(f"{name}_pow")
    if "lr_schedule" in hyperparams:
        hyperparams["learning_rate"] = _schedule(hyperparams.pop("lr_schedule"), hyperparams["learning_rate"])
    if "epsilon_schedule" in hyperparams:
        hyperparams["epsilon"] = _schedule(hyperparams.pop("epsilon_schedule"), hyperparams["epsilon"])
    if "net_arch" in hyperparams:
        policy_kwargs.update(NET_ARCH[hyperparams.pop("net_arch")])
    if "activation_fn" in hyperparams:
        policy_kwargs["activation_fn"] = ACTIVATION_FN[hyperparams.pop("activation_fn")]
    for name in ("log_std_init", "termination_lr_scale"):
        if name in hyperparams:
            policy_kwargs[name] = hyperparams.pop(name)
    if policy_kwargs:
        hyperparams["policy_kwargs"] = policy_kwargs
    deliberation = {DELIBERATION_PARAMS[key]: hyperparams.pop(key) for key in list(hyperparams) if key in DELIBERATION_PARAMS}
    if deliberation:
        hyperparams["callback"] = [{"sb3_options.DeliberationCostCallback": deliberation}]
    return hyperparams


def sample_deliberation_params(trial: "optuna.Trial") -> dict[str, Any]:
    """
    The flexible deliberation cost's parameters of a trial: ``kappa_rule`` and ``scale`` (``eta = scale / (1 + kappa)``,
    in reward units).

    :param trial: Optuna trial
    :return: Keyword arguments of :class:`~sb3_options.DeliberationCostCallback`
    """
    sampled = {
        "kappa_rule": trial.suggest_categorical("kappa_rule", list(KAPPA_RULES)),
        "flexible_scale": trial.suggest_float("flexible_scale", 0.01, 3.0, log=True),
    }
    return {DELIBERATION_PARAMS[key]: value for key, value in sampled.items()}


def sample_option_critic_params(
    trial: "optuna.Trial",
    n_actions: int,
    n_envs: int,
    additional_args: dict[str, Any],
    held: Collection[str] = (),
) -> dict[str, Any]:
    """
    Sampler for OptionCritic hyperparameters (same signature as the zoo's samplers).

    :param trial: Optuna trial
    :param n_actions: Dimension of a ``Box`` action space (0 for discrete actions)
    :param n_envs: Number of environments
    :param additional_args: Unused (off-policy specific in the zoo)
    :param held: Keyword arguments of OptionCritic not to draw (the trial keeps the entry's value): keys of
        :data:`SAMPLED_FOR`
    :return: Keyword arguments of :class:`~sb3_options.OptionCritic`
    """
    trial.set_user_attr("worker", f"{socket.gethostname()}:{os.getpid()}")
    unknown = sorted(set(held) - set(SAMPLED_FOR))
    if unknown:
        raise ValueError(f"held={unknown}: the sampler draws only {sorted(SAMPLED_FOR)}")
    skipped = {raw for key in held for raw in SAMPLED_FOR[key]}
    if n_actions == 0:
        skipped.add("log_std_init")
    suggestions = {
        # From 2**5=32 to 2**10=1024; a mini-batch larger than the rollout is the whole rollout, as in PPO
        "batch_size_pow": lambda name: trial.suggest_int(name, 5, 10),
        # From 2**3=8 to 2**11=2048 steps per env
        "n_steps_pow": lambda name: trial.suggest_int(name, 3, 11),
        "one_minus_gamma": lambda name: trial.suggest_float(name, 0.0001, 0.03, log=True),
        "one_minus_gae_lambda": lambda name: trial.suggest_float(name, 0.0001, 0.3, log=True),
        "learning_rate": lambda name: trial.suggest_float(name, 1e-5, 0.003, log=True),
        "lr_schedule": lambda name: trial.suggest_categorical(name, ["constant", "linear"]),
        "ent_coef": lambda name: trial.suggest_float(name, 0.00000001, 0.1, log=True),
        "clip_range": lambda name: trial.suggest_categorical(name, [0.1, 0.2, 0.3, 0.4]),
        "n_epochs": lambda name: trial.suggest_categorical(name, [1, 5, 10, 20]),
        "max_grad_norm": lambda name: trial.suggest_float(name, 0.3, 2),
        "net_arch": lambda name: trial.suggest_categorical(name, list(NET_ARCH)),
        "activation_fn": lambda name: trial.suggest_categorical(name, ["tanh", "relu"]),
        # Option-critic
        "num_options": lambda name: trial.suggest_categorical(name, [2, 4, 8]),
        "epsilon": lambda name: trial.suggest_float(name, 0.005, 0.2, log=True),
        "epsilon_schedule": lambda name: trial.suggest_categorical(name, ["constant", "linear"]),
        "termination_coef": lambda name: trial.suggest_float(name, 0.1, 10.0, log=True),
        "termination_lr_scale": lambda name: trial.suggest_float(name, 0.1, 10.0, log=True),
        # Box actions only
        "log_std_init": lambda name: trial.suggest_float(name, -3.0, 0.0),
    }
    sampled_params = {name: suggest(name) for name, suggest in suggestions.items() if name not in skipped}

    hyperparams = convert_option_critic_params(sampled_params)
    # Display true values
    for key in ("gamma", "n_steps", "batch_size"):
        if key in hyperparams:
            trial.set_user_attr(key, hyperparams[key])
    return hyperparams
