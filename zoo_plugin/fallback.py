"""
The entry ``option_critic`` trains with on an environment that ``option_critic.yml`` has no entry for.

The zoo's own PPO file is tuned for far more environments than ours. For an env id without an ``option_critic`` entry,
the entry is PPO's zoo entry for that id (or, for a versioned id such as ``Hopper-v5`` that PPO names only in another
version, its entry for the latest version it names, said so): its number of envs, normalisation, rollout, learning rate,
network, gSDE and budget. What OptionCritic cannot take (policy keywords of SB3's ``ActorCriticPolicy`` only) is
dropped, with a line that says so, and the option settings of ``option_critic.yml``'s ``default:`` entry are added
(:data:`OPTION_KEYS`). ``default:`` itself serves only where PPO's file has no entry for the id (PPO's own
``default`` and ``atari`` entries are not entries for it). ``-params`` still overrides everything.
"""

import ast
import contextlib
import inspect
import os
import re
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType
from typing import Any

from zoo_plugin.module_proxy import ModuleWith

#: OptionCritic's own constructor keywords: the option settings every shipped entry writes in full
OPTION_KEYS = (
    "num_options",
    "epsilon",
    "termination_coef",
    "deliberation_cost",
    "intra_option_policies",
    "intra_option_values",
    "normalize_termination_advantage",
    "intra_option_clip",
)
#: OptionCriticPolicy's option keywords that every shipped entry writes in its policy_kwargs
POLICY_OPTION_KEYS = ("termination_init", "termination_lr_scale", "deterministic_terminations")
#: DeliberationCostCallback's arguments that every shipped entry writes
DELIBERATION_KEYS = ("kappa_rule", "schedule", "scale", "smoothing")
DELIBERATION_CALLBACK = "sb3_options.DeliberationCostCallback"

#: Keys of a zoo entry that the zoo itself consumes (not constructor keywords)
ZOO_KEYS = frozenset(
    {
        "n_timesteps",
        "policy",
        "n_envs",
        "normalize",
        "normalize_kwargs",
        "env_wrapper",
        "vec_env_wrapper",
        "frame_stack",
        "callback",
        "env_kwargs",
        "eval_env_kwargs",
        "monitor_kwargs",
    }
)
_VERSIONED = re.compile(r"^(?P<name>.+)-v(?P<version>\d+)$")


def ppo_hyperparams() -> dict[str, dict]:
    """The entries of the zoo's own PPO file (``rl_zoo3/hyperparams/ppo.yml``)."""
    import rl_zoo3
    import yaml

    return yaml.safe_load((Path(rl_zoo3.__file__).parent / "hyperparams" / "ppo.yml").read_text())


def ppo_source(env_id: str, ppo_entries: dict[str, dict]) -> str | None:
    """
    The env id whose PPO entry serves ``env_id``: itself, else the latest other version of the same name (``Hopper-v4``
    for ``Hopper-v5``), else None. PPO's ``default`` and ``atari`` entries are not entries for any env id.

    :param env_id: The environment id asked for
    :param ppo_entries: The entries of PPO's zoo file
    """
    if env_id in ppo_entries and env_id not in ("default", "atari"):
        return env_id
    match = _VERSIONED.match(env_id)
    if match is None:
        return None
    versions = []
    for other in ppo_entries:
        found = _VERSIONED.match(other)
        if found is not None and found["name"] == match["name"]:
            versions.append((int(found["version"]), other))
    return max(versions)[1] if versions else None


def ppo_zoo_entry(env_id: str) -> tuple[str, dict]:
    """
    :return: PPO's zoo entry that serves ``env_id`` (:func:`ppo_source`), and the env id it is written for
    :raises ValueError: where the zoo's PPO file has no entry for ``env_id`` nor for another version of it
    """
    entries = ppo_hyperparams()
    source = ppo_source(env_id, entries)
    if source is None:
        raise ValueError(f"the zoo's PPO file has no entry for {env_id} (nor for another version of it)")
    return source, entries[source]


def policy_kwargs_keywords(text: str) -> dict[str, ast.expr]:
    """The keywords of an entry's ``policy_kwargs: "dict(...)"`` string, as expressions."""
    call = ast.parse(text, mode="eval").body
    if not (isinstance(call, ast.Call) and getattr(call.func, "id", None) == "dict" and not call.args):
        raise ValueError(f"policy_kwargs must be written dict(key=value, ...), got {text!r}")
    return {keyword.arg: keyword.value for keyword in call.keywords}


def policy_kwargs_text(keywords: dict[str, ast.expr]) -> str:
    """An entry's ``policy_kwargs`` string of these keywords (expressions), in their order."""
    call = ast.Call(func=ast.Name("dict"), args=[], keywords=[ast.keyword(key, value) for key, value in keywords.items()])
    return ast.unparse(call)


def option_settings(default_entry: dict[str, Any]) -> tuple[dict[str, Any], dict[str, ast.expr]]:
    """
    The option settings of ``option_critic.yml``'s ``default:`` entry: its OptionCritic keywords and callback, and the
    option keywords of its policy_kwargs (as expressions).
    """
    settings = {key: default_entry[key] for key in (*OPTION_KEYS, "callback") if key in default_entry}
    policy = policy_kwargs_keywords(default_entry.get("policy_kwargs", "dict()"))
    return settings, {key: value for key, value in policy.items() if key in POLICY_OPTION_KEYS}


def fallback_entry(env_id: str, default_entry: dict[str, Any], ppo_entries: dict[str, dict] | None = None):
    """
    The ``option_critic`` entry for an env id that ``option_critic.yml`` has no entry for, built from PPO's.

    :param env_id: The environment id
    :param default_entry: ``option_critic.yml``'s ``default:`` entry (its option settings are added)
    :param ppo_entries: PPO's zoo entries (default: the installed zoo's file)
    :return: ``(entry, lines)``, the entry and what to tell the user about it; ``(None, [])`` where PPO's file has no
        entry for the id either (the zoo then uses ``default:``)
    """
    from sb3_options import OptionCritic
    from sb3_options.option_critic.policies import OptionCriticPolicy

    ppo_entries = ppo_hyperparams() if ppo_entries is None else ppo_entries
    source = ppo_source(env_id, ppo_entries)
    if source is None:
        return None, []
    ppo_entry = dict(ppo_entries[source])
    accepted = set(inspect.signature(OptionCritic.__init__).parameters) | ZOO_KEYS
    dropped = [key for key in ppo_entry if key not in accepted]
    entry = {key: value for key, value in ppo_entry.items() if key in accepted and key != "callback"}
    if ppo_entry.get("callback"):
        dropped.append("callback")  # PPO's own callbacks: the deliberation cost's callback takes their place
    options, policy_options = option_settings(default_entry)
    policy = policy_kwargs_keywords(entry.get("policy_kwargs", "dict()"))
    policy_accepted = set(inspect.signature(OptionCriticPolicy.__init__).parameters)
    dropped += [f"policy_kwargs {key}" for key in policy if key not in policy_accepted]
    policy = {key: value for key, value in policy.items() if key in policy_accepted}
    entry.update(options)
    entry["policy_kwargs"] = policy_kwargs_text({**policy, **policy_options})
    named = env_id if source == env_id else f"{source} (the zoo's PPO file has no {env_id} entry)"
    lines = [f"Using PPO's hyperparameters for {named} with the option defaults of option_critic.yml's default entry"]
    if dropped:
        lines.append(f"Left out of PPO's entry (OptionCritic does not take them): {', '.join(dropped)}")
    return entry, lines


@contextlib.contextmanager
def with_fallback_entry(manager: Any, module: ModuleType) -> Iterator[None]:
    """
    While ``manager.read_hyperparameters()`` runs: where its file is the shipped ``option_critic.yml`` and has no entry
    for the env, the zoo finds :func:`fallback_entry`'s there (and prints what it is); an Atari env gets a clear error.

    :param manager: The zoo's ExperimentManager (algo ``option_critic``)
    :param module: ``rl_zoo3.exp_manager``, whose ``yaml`` reads the file
    """
    import yaml

    from zoo_plugin import hyperparams_path

    env_id = manager.env_name.gym_id
    config = str(manager.config)
    if not os.path.isfile(config) or os.path.realpath(config) != os.path.realpath(hyperparams_path()):
        yield  # the user's own file, or the paper's: as the zoo reads it
        return
    entries = yaml.safe_load(Path(config).read_text())
    if env_id in entries:
        yield
        return
    if manager._is_atari:
        raise ValueError(
            f"option_critic has no hyperparameters for the Atari env {env_id}: option_critic.yml has no 'atari' entry and "
            "PPO's Atari entry (AtariWrapper, frame stacking, CnnPolicy) is not carried over; write an entry in a file of "
            "your own and pass it with -conf (docs/zoo.md, 'Your own environment')"
        )
    entry, lines = fallback_entry(env_id, entries["default"])
    if entry is None:
        yield  # PPO has no entry either: the zoo uses our default entry
        return
    for line in lines:
        print(line)
    previous = module.yaml
    # yaml as the zoo sees it while it reads our file: safe_load adds the one entry
    module.yaml = ModuleWith(yaml, safe_load=lambda stream: {**yaml.safe_load(stream), env_id: entry})
    try:
        yield
    finally:
        module.yaml = previous
