"""
Optuna sampler and converter of OptionCritic hyperparameters for ``python -m rl_zoo3.train -optimize``.

In the style of ``rl_zoo3/hyperparams_opt.py``: the sampler draws raw parameters (``trial.params``), the converter
turns them into constructor arguments; ``ExperimentManager.load_trial`` applies the converter to replay a trial
(``--storage ... --study-name ... --trial-id N``). The PPO part of the search space is the zoo's PPO one (with
minibatches of at least 32, never larger than the rollout); the option-critic part is the number of options, the
exploration rate of the policy over options and the weight of the termination loss; for ``Box`` actions, also the
initial log-std of the intra-option policies.

Whether the deliberation cost is flexible, fixed or none is not searched: it is the ``callback:`` /
``deliberation_cost`` of the hyperparameter file or of ``-params``, used as is by every trial.
"""

from typing import TYPE_CHECKING, Any

from torch import nn

if TYPE_CHECKING:
    import optuna

NET_ARCH = {
    "tiny": dict(pi=[64], vf=[64]),
    "small": dict(pi=[64, 64], vf=[64, 64]),
    "medium": dict(pi=[256, 256], vf=[256, 256]),
}
ACTIVATION_FN = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU, "leaky_relu": nn.LeakyReLU}


def convert_option_critic_params(sampled_params: dict[str, Any]) -> dict[str, Any]:
    """
    :param sampled_params: Raw parameters, as drawn by :func:`sample_option_critic_params` (``trial.params``)
    :return: Keyword arguments of :class:`~sb3_options.OptionCritic`
    """
    hyperparams = dict(sampled_params)
    policy_kwargs: dict[str, Any] = {}

    hyperparams["gamma"] = 1 - hyperparams.pop("one_minus_gamma")
    hyperparams["gae_lambda"] = 1 - hyperparams.pop("one_minus_gae_lambda")
    for name in ("n_steps", "batch_size"):
        if f"{name}_pow" in hyperparams:
            hyperparams[name] = 2 ** hyperparams.pop(f"{name}_pow")
    if "batch_size" in hyperparams and "n_steps" in hyperparams:
        # A minibatch never exceeds the rollout (n_steps * n_envs >= n_steps), which OptionCritic would reject.
        hyperparams["batch_size"] = min(hyperparams["batch_size"], hyperparams["n_steps"])
    if "net_arch" in hyperparams:
        policy_kwargs["net_arch"] = NET_ARCH[hyperparams.pop("net_arch")]
    if "activation_fn" in hyperparams:
        policy_kwargs["activation_fn"] = ACTIVATION_FN[hyperparams.pop("activation_fn")]
    if "log_std_init" in hyperparams:
        policy_kwargs["log_std_init"] = hyperparams.pop("log_std_init")
    if policy_kwargs:
        hyperparams["policy_kwargs"] = policy_kwargs
    return hyperparams


def sample_option_critic_params(
    trial: "optuna.Trial", n_actions: int, n_envs: int, additional_args: dict[str, Any]
) -> dict[str, Any]:
    """
    Sampler for OptionCritic hyperparameters (same signature as the zoo's samplers).

    :param trial: Optuna trial
    :param n_actions: Dimension of a ``Box`` action space (0 for discrete actions)
    :param n_envs: Number of environments
    :param additional_args: Unused (off-policy specific in the zoo)
    :return: Keyword arguments of :class:`~sb3_options.OptionCritic`
    """
    # From 2**5=32 to 2**10=1024, capped by the rollout size
    batch_size_pow = trial.suggest_int("batch_size_pow", 5, 10)
    # From 2**5=32 to 2**11=2048
    n_steps_pow = trial.suggest_int("n_steps_pow", 5, 11)
    one_minus_gamma = trial.suggest_float("one_minus_gamma", 0.0001, 0.03, log=True)
    one_minus_gae_lambda = trial.suggest_float("one_minus_gae_lambda", 0.0001, 0.1, log=True)
    learning_rate = trial.suggest_float("learning_rate", 1e-5, 0.002, log=True)
    ent_coef = trial.suggest_float("ent_coef", 0.00000001, 0.1, log=True)
    clip_range = trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3, 0.4])
    n_epochs = trial.suggest_categorical("n_epochs", [1, 5, 10, 20])
    max_grad_norm = trial.suggest_float("max_grad_norm", 0.3, 2)
    net_arch = trial.suggest_categorical("net_arch", ["tiny", "small", "medium"])
    activation_fn = trial.suggest_categorical("activation_fn", ["tanh", "relu"])
    # Option-critic
    num_options = trial.suggest_categorical("num_options", [2, 4, 8])
    epsilon = trial.suggest_float("epsilon", 0.005, 0.2, log=True)
    termination_coef = trial.suggest_float("termination_coef", 0.1, 10.0, log=True)

    sampled_params = {
        "n_steps_pow": n_steps_pow,
        "batch_size_pow": batch_size_pow,
        "one_minus_gamma": one_minus_gamma,
        "one_minus_gae_lambda": one_minus_gae_lambda,
        "learning_rate": learning_rate,
        "ent_coef": ent_coef,
        "clip_range": clip_range,
        "n_epochs": n_epochs,
        "max_grad_norm": max_grad_norm,
        "net_arch": net_arch,
        "activation_fn": activation_fn,
        "num_options": num_options,
        "epsilon": epsilon,
        "termination_coef": termination_coef,
    }
    if n_actions > 0:
        sampled_params["log_std_init"] = trial.suggest_float("log_std_init", -3.0, 0.0)

    hyperparams = convert_option_critic_params(sampled_params)
    # Display true values
    trial.set_user_attr("gamma", hyperparams["gamma"])
    trial.set_user_attr("n_steps", hyperparams["n_steps"])
    trial.set_user_attr("batch_size", hyperparams["batch_size"])
    return hyperparams
