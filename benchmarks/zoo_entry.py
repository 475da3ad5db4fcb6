"""A zoo hyperparameter entry (hyperparams/option_critic.yml) as constructor arguments, for the scripts that build
the model themselves instead of running ``rl_zoo3.train`` (they must train exactly what the zoo would)."""

from pathlib import Path

import yaml
from rl_zoo3.utils import linear_schedule

ROOT = Path(__file__).parents[1]
CONF = ROOT / "hyperparams" / "option_critic.yml"
# OptionCritic's own keys: what PPO does not take when it is run on an option-critic entry
OPTION_KEYS = ("num_options", "epsilon", "termination_coef", "deliberation_cost")


def hyperparameters(env_id: str, variant: str = "flexible", conf: Path = CONF) -> tuple[dict, int, bool, dict]:
    """
    The zoo entry of ``env_id`` in ``conf``.

    :param variant: "ppo" drops the option keys
    :return: constructor kwargs (``lin_`` schedules still as strings: see ``with_schedules``), n_envs, normalize,
        env_kwargs
    """
    entry = dict(yaml.safe_load(conf.read_text())[env_id])
    for key in ("n_timesteps", "callback", "policy"):
        entry.pop(key, None)
    n_envs, normalize, env_kwargs = entry.pop("n_envs", 1), entry.pop("normalize", False), entry.pop("env_kwargs", {})
    if "policy_kwargs" in entry:
        entry["policy_kwargs"] = eval(entry["policy_kwargs"])  # the zoo's own convention for this field
    if variant == "ppo":
        entry = {key: value for key, value in entry.items() if key not in OPTION_KEYS}
        if "shared_net_arch" in entry.get("policy_kwargs", {}):
            entry["policy_kwargs"] = ppo_net_arch(entry["policy_kwargs"])
    return entry, n_envs, normalize, env_kwargs


def ppo_net_arch(policy_kwargs: dict) -> dict:
    """
    PPO's policy has no layers shared by its heads (SB3 >= 1.8): an option-critic trunk ``shared_net_arch`` becomes the
    first layers of PPO's separate policy and value networks, so both learners get networks of the same shape.
    """
    kwargs = dict(policy_kwargs)
    shared = list(kwargs.pop("shared_net_arch"))
    net_arch = kwargs.get("net_arch", dict(pi=[64, 64], vf=[64, 64]))
    if isinstance(net_arch, list):
        net_arch = dict(pi=net_arch, vf=net_arch)
    kwargs["net_arch"] = dict(pi=shared + list(net_arch.get("pi", [])), vf=shared + list(net_arch.get("vf", [])))
    return kwargs


def with_schedules(kwargs: dict) -> dict:
    """The zoo's ``lin_<value>`` strings as linear schedules."""
    kwargs = dict(kwargs)
    for key in ("learning_rate", "clip_range"):
        if isinstance(kwargs.get(key), str) and kwargs[key].startswith("lin_"):
            kwargs[key] = linear_schedule(float(kwargs[key][len("lin_") :]))
    return kwargs
