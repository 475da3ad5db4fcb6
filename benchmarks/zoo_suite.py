"""
The paper's experiments and the deliberation-cost sensitivity study, run through RL Zoo's own entry point
(``python -m rl_zoo3.train``) with the shipped hyperparameter files: what is benchmarked is what users get. SB3's
PPO and A2C run through the same entry point with the zoo's own hyperparameters and the same budget.

    python benchmarks/zoo_suite.py --suite table1 --env CartPole-v1 --variants original flexible --seeds 0 1 2
    python benchmarks/zoo_suite.py --suite sensitivity --env FourRooms-v0 --seeds 0 1 2 3 4
    python benchmarks/zoo_suite.py --list

Suites (the variants of each, with why each was run, are data: ``benchmarks/suites/{suite}.yml``, one entry per
variant as in the zoo's hyperparameter files; a new candidate is a new entry there):

- ``table1``: the paper's protocol (Section 5.1): ``-conf option_critic_paper.yml`` (its learning rates) and its episode
  budgets (CartPole-v1 1700 episodes, LunarLander-v3 2000), original option-critic and flexible deliberation cost;
  ``ppo`` and ``a2c`` (the zoo's hyperparameters) on the same episode budget.
- ``table1_tuned``: the same protocol (episode budgets) with the default ``option_critic.yml``, whose CartPole and
  LunarLander entries come from the Optuna studies of ``benchmarks/tune.py``: ``flexible`` (the entry as shipped
  when the run was made, its tuned callback included; each result file records it), ``original`` (the entry with
  no deliberation cost) and ``one_option`` (the entry with ``num_options=1``: the price of options). Its PPO and A2C
  rows are table1's (the same protocol).
- ``steps``: the tuned entry (``flexible``) against PPO's zoo entry (``ppo``) at a fixed step budget (CartPole-v1 150k,
  LunarLander-v3 300k), seed for seed.
- ``mujoco``: HalfCheetah-v5 and Ant-v5 on the shipped entries at their 1M steps: ``flexible``, ``original``,
  ``one_option``, ``ppo_entry`` (PPO on the entry's hyperparameters and network shape) and the intra-option /
  normalisation candidate. Their VecNormalize statistics are checkpointed with each model (SB3's CheckpointCallback,
  ``save_vecnormalize``) and a run cut off resumes with them.
- ``candidates``: the candidate entries of ``benchmarks/tuning/`` (one hyperparameter file each, its reason in its
  header; an env runs the files that have an entry for it), with the flexible cost (variant = the file's name) and
  without a cost (``{name}_original``), on the budget of the env's other results: the paper's episodes on CartPole-v1
  and LunarLander-v3 (Table 1's protocol), 1M steps on HalfCheetah-v5 and Ant-v5.
- ``defaults``: do the defaults learn? ``benchmarks/defaults.yml`` names only the policy and the budget (Acrobot-v1
  and CartPole-v1 100k steps, HalfCheetah-v5 200k; Pendulum-v1 100k with the zoo's PPO hyperparameters for both), so
  the zoo builds OptionCritic (``flexible``: with ``DeliberationCostCallback()``; ``flexible_without_keys`` with the
  three intra-option keys off, ``flexible_keys`` with them written out) and PPO with their constructor defaults;
  ``random`` evaluates uniform actions (nothing trained).
- ``fallback_tuning``: the fallback entry (PPO's zoo entry with the option defaults, as a user's own env gets it) on
  the paper's CartPole-v1, LunarLander-v3 and HalfCheetah-v5, against PPO's zoo entry, on PPO's budget (``conf:
  fallback``, whatever option_critic.yml has for the env): where a change to the fallback's option settings is chosen,
  so that ``own_env`` stays held out.
- ``sensitivity`` (the default ``option_critic.yml``; for CartPole-v1 and LunarLander-v3 the paper file, whose entries
  are what the defaults were when the study ran): fixed deliberation costs 0 (the original option-critic),
  0.001, 0.01, 0.1 and 1 against the flexible cost with each kappa rule (duration, reselect, literal), on a step
  budget (--list shows them).

One run = one zoo training process (one torch thread). The runs form a job list (seed x variant) that an executor
works through: ``--executor inline`` (default) one after the other in this process; ``--executor local --workers N``
N at a time on this machine, ``--executor slurm`` as SLURM jobs (``--slurm-partition``, ``--timeout-min``), both
through submitit (its local executor here, its SLURM executor on a cluster: the same jobs, the same resume), logs
under benchmarks/runs/zoo/submitit/. Finished runs (their JSON exists) are skipped; a run cut off
continues from the zoo's last checkpoint (``--save-freq``; ``-i`` with the remaining budget; the deliberation-cost
state travels in the model), its episodes past that checkpoint dropped. Writes, under
benchmarks/results/zoo/{suite}/{env}/: ``{variant}_seed{seed}.json`` (deterministic evaluation over 10 episodes,
training summary) and ``{variant}_seed{seed}_episodes.csv`` (every training episode: return, length, option
switches and, for option-critic, the steps in each option). ``python benchmarks/report.py`` turns them into the
tables and figures.
"""

import argparse
import ast
import copy
import csv
import functools
import json
import os
import shutil
import subprocess
import sys
import time
import warnings
import zipfile
from pathlib import Path

import numpy as np

from zoo_plugin.fallback import policy_kwargs_keywords, policy_kwargs_text, ppo_zoo_entry

ROOT = Path(__file__).parents[1]
RESULTS = Path(__file__).parent / "results" / "zoo"
RUNS = Path(__file__).parent / "runs" / "zoo"

# Section 5.1 of the paper: episodes per run.
PAPER_EPISODES = {"CartPole-v1": 1700, "LunarLander-v3": 2000}
# Sensitivity study budgets: CartPole the paper's 1700 episodes (at its learning rate 100k steps were 49 updates, too
# few for the terminations to move: every cost gave options of 4-6 steps); LunarLander 300k steps (ours, about a
# quarter of the paper's episodes); Four-Rooms the entry's 2000 episodes.
SENSITIVITY_STEPS = {"LunarLander-v3": 300_000}
SENSITIVITY_EPISODES = {"CartPole-v1": 1700, "FourRooms-v0": 2000}
SENSITIVITY_ENVS = ("CartPole-v1", "LunarLander-v3", "FourRooms-v0")
STEP_BUDGETS = {"CartPole-v1": 150_000, "LunarLander-v3": 300_000}  # suite "steps"
MUJOCO_STEPS = {"HalfCheetah-v5": 1_000_000, "Ant-v5": 1_000_000}  # suite "mujoco": the entries' n_timesteps
# suite "candidates": entries the shipped ones were chosen from (or are being compared with), one file each
TUNING = Path(__file__).parent / "tuning"
# suite "defaults": OptionCritic and PPO with their constructor defaults (benchmarks/defaults.yml), and a random policy
DEFAULTS_CONF = str(Path(__file__).parent / "defaults.yml")
SUITE_FILES = Path(__file__).parent / "suites"  # the variants of each suite, one file each (variants)
DEFAULTS_ENVS = ("CartPole-v1", "HalfCheetah-v5", "Pendulum-v1", "Acrobot-v1")
SUITES = (
    "table1", "table1_tuned", "steps", "sensitivity", "options", "mujoco", "candidates", "defaults", "own_env",
    "fallback_tuning",
)  # fmt: skip
# suite "own_env": environments that option_critic.yml has no entry for (nothing tuned on them), on PPO's zoo budget:
# OptionCritic through the zoo plugin's fallback entry (PPO's entry with the option defaults) against PPO's zoo entry
OWN_ENVS = ("Acrobot-v1", "Pendulum-v1", "Hopper-v5", "Swimmer-v5", "MountainCarContinuous-v0", "LunarLanderContinuous-v3")
# suite "fallback_tuning": the fallback entry on envs where the option settings are chosen (the paper's), against PPO's
FALLBACK_TUNING_ENVS = ("CartPole-v1", "LunarLander-v3", "HalfCheetah-v5")
FALLBACK_SUITES = ("own_env", "fallback_tuning")  # suites of the fallback entry against PPO's zoo entry
# a variant's conf: the zoo plugin's fallback entry for the env even where option_critic.yml has one of its own
# (fallback_of), written next to the run's attempts
FALLBACK = "fallback"
PPO_ZOO = "ppo_zoo"  # a variant's conf: PPO's own zoo entry for the env id (or for its latest other version, as the fallback)
# the final evaluation's episodes where a suite asks for more than --eval-episodes' 10
EVAL_EPISODES = {"own_env": 20, "fallback_tuning": 20}
OPTIONS_ENVS = ("FourRooms-v0",)  # suite "options": the option structure of the default entry, variant by variant
RECOVERY_WINDOW, RECOVERY_SLACK = 50, 1.25  # Four-Rooms recovery after the goal moves (Run.four_rooms_structure)
# recovery to one bar for every run (recovery_to_fixed_level): the mean steps within twice the optimum, about the
# entry's level before the goal moves; RECOVERY_SLACK's bar is each run's own level, stricter the better a run learnt
FIXED_RECOVERY_LEVEL = 2.0
ROOM_PURITY_EPISODES = 20  # greedy Four-Rooms episodes (from random starts) that room purity pools
SUITE_ENVS = {
    "table1": tuple(PAPER_EPISODES),
    "table1_tuned": tuple(PAPER_EPISODES),
    "steps": tuple(STEP_BUDGETS),
    "sensitivity": SENSITIVITY_ENVS,
    "options": OPTIONS_ENVS,
    "mujoco": tuple(MUJOCO_STEPS),
    "candidates": (*MUJOCO_STEPS, *PAPER_EPISODES),
    "defaults": DEFAULTS_ENVS,
    "own_env": OWN_ENVS,
    "fallback_tuning": FALLBACK_TUNING_ENVS,
}
# Figure 1 on Four-Rooms (suite options): the fixed cost it compares with and the slower termination learning rate, in
# the names of its variants (fixed_0.02, {cost}_tls0.25), which benchmarks/figures.py draws
FOUR_ROOMS_FIXED_COST, FOUR_ROOMS_SLOW_TERMINATIONS = 0.02, 0.25
PAPER_CONF = "option_critic_paper.yml"  # the paper's protocol, shipped with sb3-options (-conf takes its bare name)
MAX_EPISODE_STEPS = {"CartPole-v1": 500, "LunarLander-v3": 1000, "FourRooms-v0": 1000}
# Runs on a VecNormalize entry keep their checkpoints here (SB3's CheckpointCallback with the statistics next to each
# model: the zoo's own checkpoints leave them out, and a run resumed with fresh statistics would learn something else)
CHECKPOINTS = "checkpoints"
# PPO's zoo entry for LunarLander collects 16 x 1024 steps a rollout: about 10 updates in the paper's 2000 episodes. On
# an episode budget it gets the rollout shape (n_envs, n_steps) of the option-critic entry instead; the rest stays the zoo's.
MATCHED_ROLLOUT = {("ppo", "LunarLander-v3")}
ENTRY = "entry"  # a variant's flexible: the flexible cost as the hyperparameter file's entry configures it
DONE = "steps.txt"  # written when an attempt's zoo process returned normally: the steps it trained
CODE = "code.json"  # written when an attempt starts: the code it trains with (code_version())
# Sensitivity variants that are the very runs of Table 1 (both run the paper file's CartPole entry, with the same
# budget, cost and callbacks): trained and stored once, under table1.
TABLE1_TWINS = {("CartPole-v1", "fixed_0"): "original", ("CartPole-v1", "flexible_duration"): "flexible"}
# a variant's conf: PPO on the option_critic entry's own hyperparameters (ppo_entry()), written next to the run's attempts
PPO_ENTRY = "ppo_entry"


def variants(suite: str, env_id: str | None = None) -> dict[str, dict]:
    """
    The variants of ``suite`` as its file ``benchmarks/suites/{suite}.yml`` writes them: name -> spec (fresh dicts, which
    ``Run`` edits). A variant names its ``algo`` (``option_critic``, ``ppo``, ``a2c`` or ``random``) and may set:

    - ``flexible``: the flexible deliberation cost, ``entry`` (the hyperparameter file's own ``DeliberationCostCallback``
      arguments) or a kappa rule; none when absent;
    - ``params``: zoo ``-params`` on top of the entry; ``policy_kwargs``: keys set on top of the entry's policy_kwargs;
      ``cost``: ``DeliberationCostCallback`` arguments on top of the entry's;
    - ``conf``: the hyperparameter file, a bare name for the zoo (``option_critic_paper.yml``), a path in the
      repository, ``ppo_entry`` (PPO on the option_critic entry's hyperparameters), ``ppo_zoo`` (PPO's zoo entry) or
      ``fallback`` (the zoo plugin's fallback entry, even for an env that option_critic.yml has an entry for);
      ``tuning_file``: a file of benchmarks/tuning/ as its conf (the variant exists where the file does);
    - ``steps``: a step cap; ``lr_schedule: constant``; ``separate_networks: true`` (the entry's trunk copied into each
      head, PPO's network shape);
    - ``envs``: the envs of the suite it runs on (all when absent); ``env_id`` narrows the table to them;
    - ``callbacks``: more zoo callbacks (``{class path: kwargs}``), after the harness's own; benchmarks/ is on the
      training process's path, so that a benchmark-only callback (``seeded_interest.SeededRoomInterest``) is found.

    ``pins`` set ``params`` or ``policy_kwargs`` under a list of variants on one env (the entry's settings from before it
    changed, for the variants measured on it); ``each_tuning_file`` gives variants for each file of benchmarks/tuning/
    with an entry for ``env_id``, named with ``{name}`` the file's, before the others.

    :param suite: One of ``SUITES``
    :param env_id: The env the variants are for (None: every variant, without pins)
    :return: Variant name -> spec: ``algo``, ``flexible``, ``params`` and the other keys it sets
    """
    import yaml

    path = SUITE_FILES / f"{suite}.yml"
    data = yaml.safe_load(path.read_text())
    table = {}
    for tuning_file in sorted(TUNING.glob("*.yml")) if "each_tuning_file" in data else []:
        if env_id is None or env_id in yaml.safe_load(tuning_file.read_text()):
            for pattern, spec in data["each_tuning_file"].items():
                name = pattern.format(name=tuning_file.stem)
                table[name] = _variant_spec(path, name, {**spec, "conf": str(tuning_file)})
    for name, spec in data["variants"].items():
        if env_id is not None and env_id not in spec.get("envs", [env_id]):
            continue
        if "tuning_file" in spec and not (TUNING / spec["tuning_file"]).exists():
            continue
        table[name] = _variant_spec(path, name, spec)
    for pin in data.get("pins", []) if env_id is not None else []:
        if pin["env"] != env_id:
            continue
        for name in pin["variants"]:
            if name not in table:
                raise ValueError(f"{path}: the pin on {env_id} names {name!r}, which is no variant of the suite on it")
            if "params" in pin:
                table[name]["params"] = {**pin["params"], **table[name]["params"]}
            if "policy_kwargs" in pin:
                table[name]["policy_kwargs"] = {**pin["policy_kwargs"], **table[name].get("policy_kwargs", {})}
    return table


#: What a variant of a suite file may set besides its algo (variants)
VARIANT_KEYS = (
    "flexible", "params", "policy_kwargs", "cost", "conf", "tuning_file", "steps", "lr_schedule", "separate_networks", "envs",
    "callbacks",
)  # fmt: skip


def _variant_spec(path: Path, name: str, spec: dict) -> dict:
    """A variant of a suite file as ``Run`` reads it: ``algo``, ``flexible``, ``params``, then what it sets."""
    unknown = set(spec) - {"algo", *VARIANT_KEYS}
    if "algo" not in spec or unknown:
        raise ValueError(f"{path}: variant {name!r} needs an algo and may set {VARIANT_KEYS}, got {sorted(spec)}")
    table = {"algo": spec["algo"], "flexible": spec.get("flexible"), "params": dict(spec.get("params") or {})}
    for key, value in spec.items():
        if key == "tuning_file":
            table["conf"] = str(TUNING / value)
        elif key == "conf" and "/" in value:  # a path in the repository (the zoo finds a bare name in hyperparams/)
            table["conf"] = str(ROOT / value)
        elif key not in ("algo", "flexible", "params", "envs"):
            table[key] = copy.deepcopy(value)
    return table


def budget(suite: str, env_id: str) -> tuple[int, int | None]:
    """(steps passed as -n, episodes or None)."""
    if suite == "steps":
        return STEP_BUDGETS[env_id], None
    if suite == "mujoco" or (suite == "candidates" and env_id in MUJOCO_STEPS):
        return MUJOCO_STEPS[env_id], None
    if suite == "defaults":
        return int(entry_of(env_id, DEFAULTS_CONF)["n_timesteps"]), None
    if suite == "own_env":
        return int(float(entry_of(env_id, None)["n_timesteps"])), None
    if suite == "fallback_tuning":
        return int(float(fallback_of(env_id)["n_timesteps"])), None
    paper_protocol = suite.startswith("table1") or suite == "candidates"
    episodes = PAPER_EPISODES.get(env_id) if paper_protocol else SENSITIVITY_EPISODES.get(env_id)  # options too
    if episodes is not None:
        return episodes * MAX_EPISODE_STEPS[env_id], episodes
    return SENSITIVITY_STEPS[env_id], None


def entry_of(env_id: str, conf: str | None) -> dict:
    """
    The option_critic entry of ``env_id`` in ``conf`` (the default file when None; for an env it has no entry for,
    the entry the zoo plugin builds from PPO's, as the zoo trains it).
    """
    import yaml

    if conf is not None and Path(conf).name in (FALLBACK, f"{FALLBACK}.yml"):  # the variant's, or written from it
        return fallback_of(env_id)
    entries = yaml.safe_load((ROOT / "hyperparams" / (conf or "option_critic.yml")).read_text())
    if conf is None and env_id not in entries:
        from zoo_plugin.fallback import fallback_entry

        entry, _ = fallback_entry(env_id, entries["default"])
        if entry is not None:
            return entry
    return entries[env_id]


def fallback_of(env_id: str) -> dict:
    """The zoo plugin's fallback entry for ``env_id`` (PPO's entry with the option defaults), even with an entry of ours."""
    import yaml

    from zoo_plugin.fallback import fallback_entry

    entry, _ = fallback_entry(env_id, yaml.safe_load((ROOT / "hyperparams" / "option_critic.yml").read_text())["default"])
    if entry is None:
        raise ValueError(f"the zoo's PPO file has no entry for {env_id}: there is no fallback entry for it")
    return entry


def entry_deliberation_kwargs(env_id: str, conf: str | None) -> dict:
    """The ``DeliberationCostCallback`` arguments of the option_critic entry (``{}`` for the callback's defaults)."""
    entry = entry_of(env_id, conf)
    callbacks = entry.get("callback")
    for item in callbacks if isinstance(callbacks, list) else [callbacks]:
        if item == "sb3_options.DeliberationCostCallback":
            return {}
        if isinstance(item, dict) and "sb3_options.DeliberationCostCallback" in item:
            return dict(item["sb3_options.DeliberationCostCallback"] or {})
    raise ValueError(f"the {env_id} entry of {conf or 'option_critic.yml'} has no DeliberationCostCallback: {callbacks!r}")


def ppo_entry(env_id: str) -> dict:
    """
    The default option_critic entry of ``env_id`` as a PPO entry: the same rollout, optimisation and network, without
    what only OptionCritic takes (its constructor and policy arguments that PPO's and ActorCriticPolicy's lack),
    without the deliberation-cost callback, and with SB3's optimizer. Values stay in the YAML's form (``lin_`` strings,
    policy_kwargs as a string).
    """
    import inspect

    from stable_baselines3 import PPO
    from stable_baselines3.common.policies import ActorCriticPolicy

    from sb3_options import OptionCritic
    from sb3_options.option_critic.policies import OptionCriticPolicy

    def own(cls: type, base: type) -> set[str]:
        return set(inspect.signature(cls.__init__).parameters) - set(inspect.signature(base.__init__).parameters)

    entry = {key: value for key, value in entry_of(env_id, None).items() if key not in own(OptionCritic, PPO) | {"callback"}}
    if "policy_kwargs" in entry:
        # the optimizer implementation an entry names is the one OptionCritic's results were measured with: PPO keeps
        # SB3's (Adam, eps 1e-5, torch's loop, whose numbers foreach gives)
        drop = own(OptionCriticPolicy, ActorCriticPolicy) | {"optimizer_kwargs"}
        entry["policy_kwargs"] = edit_policy_kwargs(separate_networks(entry["policy_kwargs"]), drop=drop)
        if entry["policy_kwargs"] == "dict()":  # only option keywords (LunarLander's termination_init): PPO's defaults
            del entry["policy_kwargs"]
    return entry


def separate_networks(policy_kwargs: str) -> str:
    """
    An entry's ``policy_kwargs`` with its shared trunk (``shared_net_arch``) made the first layers of separate policy
    and value networks, as PPO's heads share no layers (SB3 >= 1.8): networks of the same shape, nothing shared.
    """
    keywords = policy_kwargs_keywords(policy_kwargs)
    if "shared_net_arch" not in keywords:
        return policy_kwargs
    trunk = literal(keywords["shared_net_arch"])
    heads = literal(keywords["net_arch"]) if "net_arch" in keywords else dict(pi=[64, 64], vf=[64, 64])
    heads = dict(pi=heads, vf=heads) if isinstance(heads, list) else heads
    folded = {head: list(trunk) + list(heads.get(head, [])) for head in ("pi", "vf")}
    return edit_policy_kwargs(policy_kwargs, drop={"shared_net_arch"}, net_arch=folded)


def literal(expr: ast.expr):
    """The value of a literal expression of a policy_kwargs string, ``dict(key=...)`` calls included."""
    if isinstance(expr, ast.Call) and getattr(expr.func, "id", None) == "dict" and not expr.args:
        return {keyword.arg: literal(keyword.value) for keyword in expr.keywords}
    return ast.literal_eval(expr)


def edit_policy_kwargs(text: str | None, drop: set[str] = frozenset(), **values) -> str:
    """An entry's ``policy_kwargs`` string without the keys ``drop`` and with ``values`` set (literals)."""
    keywords = {key: value for key, value in policy_kwargs_keywords(text or "dict()").items() if key not in drop}
    keywords.update({key: ast.parse(repr(value), mode="eval").body for key, value in values.items()})
    return policy_kwargs_text(keywords)


def code_version() -> dict:
    """
    The commit of the code a run measured (sb3_options, zoo_plugin and the hyperparameter files of this checkout) and
    whether it had uncommitted changes: finished runs are skipped, so a result file may be older than the code.
    """

    def git(*args: str) -> str:
        done = subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True, check=False)
        return done.stdout.strip() if done.returncode == 0 else ""

    watched = ("sb3_options", "zoo_plugin", "hyperparams", "benchmarks/defaults.yml", "benchmarks/tuning")
    modified = git("status", "--porcelain", "--", *watched)
    return {"commit": git("rev-parse", "HEAD") or None, "modified": bool(modified)}


def clean_code_version() -> dict | None:
    """:return: :func:`code_version` of this checkout's commit without changes, None outside a git checkout"""
    current = code_version()
    return None if current["commit"] is None else {**current, "modified": False}


def stale_results(paths: list[Path]) -> list[Path]:
    """The trained results among ``paths`` whose recorded code is not this checkout's clean commit."""
    clean = clean_code_version()
    if clean is None:  # not a git checkout: nothing to compare with
        return []
    results = [(path, json.loads(path.read_text())) for path in paths]
    return [path for path, result in results if result.get("algo") != "random" and result.get("code") != clean]


def conf_name(conf: str | None) -> str:
    """How a result file names the hyperparameter file of its run: "default", a bare name, or a path in the repository."""
    if conf is None:
        return "default"
    return str(Path(conf).relative_to(ROOT)) if Path(conf).is_absolute() and Path(conf).is_relative_to(ROOT) else conf


def trained_as(suite: str, env_id: str, variant: str) -> tuple[str, str]:
    """The (suite, variant) whose run gives ``variant``'s results: itself, or its Table 1 twin."""
    if suite == "sensitivity" and (env_id, variant) in TABLE1_TWINS:
        return "table1", TABLE1_TWINS[(env_id, variant)]
    return suite, variant


def several_options(row: dict) -> bool:
    """Whether a run had more than one option: with one, ending it chooses it again, so its terminations mean nothing."""
    return len(row["train_option_shares"]) > 1


def episodes_to_level(lengths: np.ndarray, start: int, optimum: float, level: float) -> int | None:
    """
    :param lengths: Steps to the goal of each training episode of a Four-Rooms run
    :param start: The episode the goal moved at
    :param optimum: The optimal expected steps to the new goal
    :param level: The bar, in multiples of ``optimum``
    :return: Episodes from ``start`` until the mean steps over the next RECOVERY_WINDOW episodes is within ``level``
        times ``optimum`` (None: never)
    """
    for episode in range(start, len(lengths) - RECOVERY_WINDOW + 1):
        if lengths[episode : episode + RECOVERY_WINDOW].mean() / optimum <= level:
            return episode - start
    return None


@functools.cache
def _four_rooms_optimum(goal: tuple[int, int]) -> float:
    """The optimal expected steps to ``goal`` on the default Four-Rooms, solved once per goal (a few ms each)."""
    from sb3_options.envs.four_rooms import FourRoomsEnv

    return FourRoomsEnv().optimal_expected_steps(goal=goal)


def recovery_to_fixed_level(row: dict, folder: Path) -> int | None:
    """
    :param row: A Four-Rooms result of suite options whose goal moved (``goal_change_episode``)
    :param folder: The folder of its result file, beside which its episodes file lies
    :return: Episodes after the goal moved until the mean steps are within FIXED_RECOVERY_LEVEL times the optimum for
        the new goal (``eval_goal``, the goal training ended with): one bar for every run, where
        ``train_recovery_episodes`` measures each run against its own level before the change
    """
    episodes = folder / f"{row['variant']}_seed{row['seed']}_episodes.csv"
    return _episodes_to_fixed_level(episodes, row["goal_change_episode"], tuple(row["eval_goal"]))


@functools.cache
def _episodes_to_fixed_level(episodes: Path, change: int, goal: tuple[int, int]) -> int | None:
    """:func:`recovery_to_fixed_level` of one episodes file, read once a process (RESULTS.md's table and its figure
    both ask)."""
    with episodes.open() as file:
        lengths = np.array([float(episode["length"]) for episode in csv.DictReader(file)])
    return episodes_to_level(lengths, change, _four_rooms_optimum(goal), FIXED_RECOVERY_LEVEL)


def suite_results(results: Path, suite: str, env_id: str) -> list[dict]:
    """
    The result files of ``suite`` on ``env_id`` under ``results`` (the zoo folder). The sensitivity study's Table 1
    twins come from table1, named as in the study and restricted to the seeds the study ran.
    """
    rows = [json.loads(path.read_text()) for path in sorted((results / suite / env_id).glob("*.json"))]
    twins = {twin: variant for (twin_env, variant), twin in TABLE1_TWINS.items() if twin_env == env_id}
    if suite == "sensitivity" and rows and twins:
        seeds = {row["seed"] for row in rows}
        rows += [
            {**row, "suite": suite, "variant": twins[row["variant"]], "stored_as": f"table1/{row['variant']}"}
            for row in suite_results(results, "table1", env_id)
            if row["variant"] in twins and row["seed"] in seeds
        ]
    return rows


def read_monitor(folder: Path) -> tuple[float | None, list[dict]]:
    """
    The zoo's Monitor files of one attempt: the time the first env started (None without files) and the episodes in
    the order they ended, with their wall time.
    """
    starts, rows = [], []
    for path in sorted(folder.glob("*.monitor.csv")):
        with path.open() as file:
            starts.append(t_start := json.loads(file.readline()[1:])["t_start"])
            rows += [
                {"return": float(r["r"]), "length": int(r["l"]), "wall": t_start + float(r["t"])} for r in csv.DictReader(file)
            ]
    return min(starts, default=None), sorted(rows, key=lambda row: row["wall"])


def read_recorder(path: Path) -> list[dict]:
    """Episodes written by ``OptionEpisodeRecorder`` (timestep counted from the attempt's start)."""
    if not path.exists():
        return []
    with path.open() as file:
        return [
            {
                "timestep": int(r["timestep"]),
                "return": float(r["return"]),
                "length": int(r["length"]),
                "switches": int(r["switches"]),
                # the goal of Four-Rooms, which moves during training (recorders since the goal column)
                "goal": ast.literal_eval(r["goal"]) if r.get("goal") else None,
                # steps in each option (recorders since the option-structure columns; absent in older files)
                "option_steps": [int(r[key]) for key in sorted((k for k in r if k.startswith("option_")), key=_option_index)],
            }
            for r in csv.DictReader(file)
        ]


def _option_index(column: str) -> int:
    return int(column.split("_")[1])


def zoo_entry(algo: str, env_id: str, conf: str | None) -> dict:
    """The hyperparameter entry the zoo trains ``algo`` on ``env_id`` with (ours for option_critic, the zoo's otherwise)."""
    import rl_zoo3
    import yaml

    if conf is not None and Path(conf).is_absolute():  # a benchmark's file, or one written for the run (ppo_entry)
        if Path(conf).name == f"{PPO_ZOO}.yml":
            return ppo_zoo_entry(env_id)[1]
        if Path(conf).name == f"{FALLBACK}.yml":
            return fallback_of(env_id)
        return ppo_entry(env_id) if Path(conf).name == "ppo_entry.yml" else yaml.safe_load(Path(conf).read_text())[env_id]
    if algo in ("option_critic", "random"):
        return entry_of(env_id, conf)  # the fallback entry for an env without one, as the zoo plugin builds it
    folder = Path(rl_zoo3.__file__).parent / "hyperparams"
    return yaml.safe_load((folder / (conf or f"{algo}.yml")).read_text())[env_id]


def zoo_n_envs(algo: str, env_id: str, conf: str | None, params: dict) -> int:
    """n_envs the zoo will use: ``params`` (-params) over the entry."""
    return int(params["n_envs"]) if "n_envs" in params else int(zoo_entry(algo, env_id, conf).get("n_envs", 1))


def vecnormalize_of(model_path: Path, env_id: str) -> Path:
    """
    The VecNormalize statistics saved with a model: ``rl_model_vecnormalize_{n}_steps.pkl`` next to a checkpoint of
    SB3's CheckpointCallback, ``{env_id}/vecnormalize.pkl`` next to the zoo's final model.
    """
    if model_path.name.startswith("rl_model_"):
        return model_path.with_name(model_path.name.replace("rl_model_", "rl_model_vecnormalize_").replace(".zip", ".pkl"))
    return model_path.parent / env_id / "vecnormalize.pkl"


def matched_rollout(algo: str, env_id: str) -> dict:
    """The -params giving ``algo`` the option-critic paper entry's rollout shape on ``env_id`` (if it is matched)."""
    import yaml

    if (algo, env_id) not in MATCHED_ROLLOUT:
        return {}
    entry = yaml.safe_load((ROOT / "hyperparams" / PAPER_CONF).read_text())[env_id]
    return {"n_envs": int(entry.get("n_envs", 1)), "n_steps": int(entry["n_steps"])}


def result_name(job: dict) -> str:
    return f"{job['variant']}_seed{job['seed']}.json"


def readable(path: Path) -> bool:
    """A model file that a kill during its save did not leave truncated."""
    return path.exists() and zipfile.is_zipfile(path)


class RandomPolicy:
    """Uniform actions, with the ``predict`` signature of ``evaluate_policy``: the floor of suite defaults."""

    def __init__(self, action_space, seed: int):
        self.action_space = action_space
        self.action_space.seed(seed)

    def predict(self, obs, state=None, episode_start=None, deterministic=False):
        return np.array([self.action_space.sample() for _ in range(len(obs))]), None


def load(algo: str, path: Path):
    from stable_baselines3 import A2C, PPO

    from sb3_options import OptionCritic

    return {"option_critic": OptionCritic, "ppo": PPO, "a2c": A2C}[algo].load(path, device="cpu")


class Run:
    """One (suite, env, variant, seed): its attempts live in benchmarks/runs/zoo/.../attempt_{k}."""

    def __init__(self, suite: str, env_id: str, variant: str, seed: int, save_freq: int, results: Path, runs: Path):
        self.suite, self.env_id, self.variant, self.seed, self.save_freq = suite, env_id, variant, seed, save_freq
        self.spec = variants(suite, env_id)[variant]
        if suite == "table1":
            self.spec["params"] = {**self.spec["params"], **matched_rollout(self.spec["algo"], env_id)}
        if suite == "sensitivity" and env_id in PAPER_EPISODES:
            # The study ran on the default entries while they were the paper's; the paper file keeps them so, now that
            # the default CartPole and LunarLander entries are tuned
            self.spec["conf"] = PAPER_CONF
        if self.spec.get("separate_networks") or self.spec.get("policy_kwargs"):
            text = entry_of(env_id, self.spec.get("conf")).get("policy_kwargs")
            if self.spec.get("separate_networks"):  # the trunk copied into each head (PPO's shape)
                text = separate_networks(text)
            if self.spec.get("policy_kwargs"):  # the variant's keys set on top
                text = edit_policy_kwargs(text, **self.spec["policy_kwargs"])
            self.spec["params"] = {**self.spec["params"], "policy_kwargs": text}
        if self.spec.get("lr_schedule") == "constant":
            rate = entry_of(env_id, self.spec.get("conf"))["learning_rate"]
            rate = float(rate.split("_")[1]) if isinstance(rate, str) else float(rate)
            self.spec["params"] = {**self.spec["params"], "learning_rate": rate}
        self.run_dir = runs / suite / env_id / f"{variant}_seed{seed}"
        self.progress = False  # the zoo's progress bar on the training (a terminal's, not a log file's)
        self.on_ppo_entry = self.spec.get("conf") == PPO_ENTRY  # PPO on the option_critic entry's hyperparameters
        if self.on_ppo_entry:
            self.spec["conf"] = str(self.run_dir / "ppo_entry.yml")
        self.on_fallback = self.spec.get("conf") == FALLBACK  # the fallback entry, whatever option_critic.yml has
        if self.on_fallback:
            self.spec["conf"] = str(self.run_dir / f"{FALLBACK}.yml")
        self.on_ppo_zoo = self.spec.get("conf") == PPO_ZOO  # PPO's zoo entry: the zoo's file, or its other version's
        if self.on_ppo_zoo:
            self.spec["conf"] = None if ppo_zoo_entry(env_id)[0] == env_id else str(self.run_dir / f"{PPO_ZOO}.yml")
        self.deliberation_kwargs = None  # the flexible cost's arguments, recorded in the result file
        if self.spec["flexible"] == ENTRY:  # with the variant's own changes (cost) on top
            self.deliberation_kwargs = {
                **entry_deliberation_kwargs(env_id, self.spec.get("conf")),
                **self.spec.get("cost", {}),
            }
        elif self.spec["flexible"] is not None:
            self.deliberation_kwargs = {"kappa_rule": self.spec["flexible"]}
        # the entry the zoo trains with (a file written for the run, ppo_entry, is the entry it is written from)
        self.entry = zoo_entry(self.spec["algo"], env_id, self.spec.get("conf"))
        self.normalize = bool(self.entry.get("normalize", False))
        self.out_dir = results / suite / env_id
        self.result_path = self.out_dir / result_name(dict(variant=variant, seed=seed))
        self.steps, self.episodes = budget(suite, env_id)
        if self.spec.get("steps"):  # the variant's own step cap: the zoo's -n, over which lin_ schedules decay
            self.steps = min(self.steps, int(self.spec["steps"]))

    def conf_label(self) -> str:
        """How the result file names the run's hyperparameters: a file written for the run by what it holds."""
        for written, label in ((self.on_ppo_entry, PPO_ENTRY), (self.on_ppo_zoo, PPO_ZOO), (self.on_fallback, FALLBACK)):
            if written:
                return label
        return conf_name(self.spec.get("conf"))

    def attempt_dirs(self) -> list[Path]:
        return sorted(self.run_dir.glob("attempt_*"), key=lambda p: int(p.name.split("_")[1]))

    def attempts_code(self) -> list[dict | None]:
        """:return: The code each attempt trained with (:func:`code_version`; None for an attempt that did not record it)"""
        return [json.loads((a / CODE).read_text()) if (a / CODE).exists() else None for a in self.attempt_dirs()]

    def save_path(self, attempt: Path) -> Path | None:
        found = sorted((attempt / self.spec["algo"]).glob(f"{self.env_id}_*"))
        return found[-1] if found else None

    def resumable(self, model_path: Path) -> bool:
        """A readable model, with its VecNormalize statistics where the entry normalizes (saved after the model)."""
        return readable(model_path) and (not self.normalize or vecnormalize_of(model_path, self.env_id).exists())

    def complete(self, attempt: Path) -> bool:
        """Whether the zoo process of ``attempt`` returned normally (``steps.txt`` is written only then)."""
        return (attempt / DONE).exists()

    def history(self) -> tuple[list[dict], int, Path | None, bool]:
        """
        Episodes kept from earlier attempts, the steps they cover, the model to continue from (or to evaluate) and
        whether the last attempt ended normally.

        An attempt cut off continues from its last readable checkpoint; a final model without the marker (the zoo
        saves one when interrupted by Ctrl-C) counts as a checkpoint. Four-Rooms runs restart instead of resuming: the
        env counts episodes itself to move the goal, and a fresh env would move it at the wrong episode.
        """
        episodes, offset, model_path, complete = [], 0, None, False
        for attempt in self.attempt_dirs():
            folder = self.save_path(attempt)
            complete = folder is not None and self.complete(attempt)
            if not complete and self.env_id == "FourRooms-v0":
                episodes, offset, model_path = [], 0, None
                continue
            if folder is None:
                continue
            final = folder / f"{self.env_id}.zip"
            if complete:
                cut_steps, cut_wall, last = int((attempt / DONE).read_text()), float("inf"), final
            else:
                checkpoints = [*folder.glob("rl_model_*_steps.zip"), *(attempt / CHECKPOINTS).glob("rl_model_*_steps.zip")]
                candidates = [final, *sorted(checkpoints, key=lambda p: -int(p.stem.split("_")[2]))]
                candidates = [p for p in candidates if self.resumable(p)]
                if not candidates:
                    continue  # nothing to continue from: this attempt is lost, the next one restarts from here
                last = candidates[0]
                cut_wall = last.stat().st_mtime
                cut_steps = int(load(self.spec["algo"], last).num_timesteps) if last == final else int(last.stem.split("_")[2])
            if self.spec["algo"] == "option_critic":  # the recorder: exact timesteps and the option switches
                rows = [row for row in read_recorder(attempt / "episodes.csv") if row["timestep"] <= cut_steps]
            else:  # the zoo's Monitor files; timestep = steps of the episodes ended so far (exact for one env)
                rows = [row for row in read_monitor(folder)[1] if row["wall"] <= cut_wall]
                for row, ended in zip(rows, np.cumsum([row["length"] for row in rows]), strict=True):
                    row["timestep"], row["switches"] = int(ended), ""
            for row in rows:
                row["timestep"] += offset
            episodes += rows
            offset += cut_steps
            model_path = last
        return episodes, offset, model_path, complete

    def train_seconds(self) -> float:
        """Wall time of all attempts (work redone after a cut included), from their Monitor files."""
        seconds = 0.0
        for attempt in self.attempt_dirs():
            folder = self.save_path(attempt)
            t_start, episodes = read_monitor(folder) if folder is not None else (None, [])
            seconds += episodes[-1]["wall"] - t_start if episodes else 0.0
        return seconds

    def callbacks(self, attempt: Path, remaining_episodes: int | None) -> list:
        episodes_csv = attempt / "episodes.csv"
        n_envs = zoo_n_envs(self.spec["algo"], self.env_id, self.spec.get("conf"), self.spec["params"])
        callbacks: list = []
        if self.normalize:  # instead of the zoo's checkpoints (--save-freq -1), which have no VecNormalize statistics
            checkpoint = dict(save_freq=max(self.save_freq // n_envs, 1), save_path=str(attempt / CHECKPOINTS))
            checkpoint["save_vecnormalize"] = True
            callbacks.append({"stable_baselines3.common.callbacks.CheckpointCallback": checkpoint})
        if self.deliberation_kwargs is not None:
            callbacks.append({"sb3_options.DeliberationCostCallback": self.deliberation_kwargs})
        if self.spec["algo"] == "option_critic":
            recorder = {"csv_path": str(episodes_csv)}
            if self.env_id == "FourRooms-v0":
                recorder["info_keys"] = ["goal"]
            callbacks.append({"sb3_options.OptionEpisodeRecorder": recorder})
        if remaining_episodes is not None:
            # SB3's StopTrainingOnMaxEpisodes counts episodes per env; the extra episodes of the last step are dropped
            per_env = -(-remaining_episodes // n_envs)
            stop = "stable_baselines3.common.callbacks.StopTrainingOnMaxEpisodes"
            callbacks.append({stop: {"max_episodes": per_env}})
        return callbacks + list(self.spec.get("callbacks", []))

    def train(self) -> None:
        episodes, steps_done, checkpoint, complete = self.history()
        remaining_steps = self.steps - steps_done
        remaining_episodes = None if self.episodes is None else self.episodes - len(episodes)
        if complete or remaining_steps <= 0 or (remaining_episodes is not None and remaining_episodes <= 0):
            return
        attempt = self.run_dir / f"attempt_{len(self.attempt_dirs())}"
        attempt.mkdir(parents=True)
        (attempt / CODE).write_text(json.dumps(code_version()))
        if self.spec.get("conf") is not None and Path(self.spec["conf"]).parent == self.run_dir:
            import yaml

            # a file written for the run (ppo_entry, ppo_zoo, fallback): the entry zoo_entry gave for it
            Path(self.spec["conf"]).write_text(yaml.safe_dump({self.env_id: self.entry}, sort_keys=False))
        params = dict(self.spec["params"])
        if self.spec["algo"] == "option_critic" or remaining_episodes is not None or self.normalize:
            params["callback"] = self.callbacks(attempt, remaining_episodes)
        command = [
            sys.executable, "-m", "rl_zoo3.train", "--algo", self.spec["algo"], "--env", self.env_id,
            "--seed", str(self.seed), "-n", str(remaining_steps), "-f", str(attempt), "--num-threads", "1",
            "--eval-freq", "-1", "--save-freq", str(-1 if self.normalize else self.save_freq), "--verbose", "0",
        ]  # fmt: skip
        if self.spec.get("conf"):
            command += ["-conf", self.spec["conf"]]
        if self.progress:
            command += ["--progress"]
        if checkpoint is not None and self.normalize and checkpoint.name.startswith("rl_model_"):
            # the zoo reads the statistics of -i X.zip from X's folder/{env}/vecnormalize.pkl
            resume = attempt / "resume"
            (resume / self.env_id).mkdir(parents=True)
            shutil.copy(checkpoint, resume / checkpoint.name)
            shutil.copy(vecnormalize_of(checkpoint, self.env_id), resume / self.env_id / "vecnormalize.pkl")
            checkpoint = resume / checkpoint.name
        if checkpoint is not None:
            command += ["-i", str(checkpoint)]
        if params:
            command += ["-params", *(f"{key}:{value!r}" for key, value in params.items())]
        print(f"[{time.strftime('%X')}] {self.suite} {self.env_id} {self.variant} seed {self.seed}: "
              f"{steps_done} steps, {len(episodes)} episodes done", flush=True)  # fmt: skip
        env = {**os.environ, "PYTHONWARNINGS": "ignore::DeprecationWarning"}
        if self.spec.get("callbacks"):  # benchmark-only callbacks live in this folder
            env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(Path(__file__).parent), os.environ.get("PYTHONPATH")]))
        subprocess.run(command, check=True, cwd=attempt, env=env)
        final = self.save_path(attempt) / f"{self.env_id}.zip"
        (attempt / DONE).write_text(str(load(self.spec["algo"], final).num_timesteps))  # the attempt ended normally

    def eval_env(self, checkpoint: Path, episodes: list[dict]):
        """The evaluation env: its own seed, the final VecNormalize statistics frozen, Four-Rooms' final goal."""
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.vec_env import VecNormalize

        env_kwargs = dict(self.entry.get("env_kwargs", {}))
        final_goal = episodes[-1].get("goal") if episodes else None
        if final_goal is not None:  # Four-Rooms: evaluated on the goal training ended with, which no longer moves
            env_kwargs.update(goal=final_goal, goal_change_episodes=None)
        env = make_vec_env(self.env_id, n_envs=1, seed=10_000 + self.seed, env_kwargs=env_kwargs)
        if self.normalize:  # the statistics training ended with, frozen; returns in the env's own units
            env = VecNormalize.load(str(vecnormalize_of(checkpoint, self.env_id)), env)
            env.training, env.norm_reward = False, False
        return env

    def deterministic_episodes(self, model, env, n_episodes: int) -> dict:
        """
        ``n_episodes`` deterministic episodes (SB3's ``evaluate_policy``), counting the option of each step (the
        state ``predict`` returned) for option-critic models.
        """
        from stable_baselines3.common.evaluation import evaluate_policy

        option_steps = np.zeros(getattr(model, "num_options", 1), dtype=np.int64)
        options_per_episode: list[int] = []
        episode_options: set[int] = set()

        def count_options(local_vars: dict, _) -> None:  # one env
            if self.spec["algo"] == "option_critic":
                states = local_vars["states"]  # (options, survival) with deterministic_terminations="median"
                option = int((states[0] if isinstance(states, tuple) else states)[local_vars["i"]])
                option_steps[option] += 1
                episode_options.add(option)
                if local_vars["done"]:
                    options_per_episode.append(len(episode_options))
                    episode_options.clear()

        returns, lengths = evaluate_policy(
            model, env, n_eval_episodes=n_episodes, deterministic=True, return_episode_rewards=True, callback=count_options
        )
        return dict(returns=returns, lengths=lengths, option_steps=option_steps, options_per_episode=options_per_episode)

    @staticmethod
    def stochastic_episodes(model, env, n_episodes: int) -> dict:
        """``n_episodes`` episodes of the stochastic policy (``deterministic=False``), as training acts."""
        from stable_baselines3.common.evaluation import evaluate_policy

        model.set_random_seed(10_000)  # the policy's own draws (torch), as numpy's are seeded by the caller
        returns, lengths = evaluate_policy(
            model, env, n_eval_episodes=n_episodes, deterministic=False, return_episode_rewards=True
        )
        return dict(returns=returns, lengths=lengths)

    def termination_rules(
        self, model, checkpoint: Path, episodes: list[dict], n_episodes: int, evaluated: dict | None = None
    ) -> dict:
        """
        The deterministic evaluation under each of the policy's ``deterministic_terminations`` rules, on the same
        evaluation env (numpy's generator seeded for the ``"sample"`` rule's draws).

        :param evaluated: Episodes of :meth:`deterministic_episodes` already run under some rules (seeded the same
            way), reused instead of being run again
        """
        from sb3_options.common.statistics import option_structure
        from sb3_options.option_critic.policies import DETERMINISTIC_TERMINATIONS

        own_rule = model.policy.deterministic_terminations
        rules = {}
        for rule in DETERMINISTIC_TERMINATIONS:
            if evaluated is not None and rule in evaluated:
                run = evaluated[rule]
            else:
                model.policy.deterministic_terminations = rule
                np.random.seed(10_000 + self.seed)
                run = self.deterministic_episodes(model, self.eval_env(checkpoint, episodes), n_episodes)
            structure = option_structure(run["option_steps"])
            rules[rule] = {
                "eval_mean": float(np.mean(run["returns"])),
                "eval_std": float(np.std(run["returns"])),
                "eval_returns": [float(r) for r in run["returns"]],
                "eval_lengths": [int(n) for n in run["lengths"]],
                "eval_option_shares": [round(share, 4) for share in structure["shares"]],
                "eval_live_options": structure["live_options"],
                "eval_options_per_episode": float(np.mean(run["options_per_episode"])),
            }
        model.policy.deterministic_terminations = own_rule
        return rules

    def evaluate(self, n_episodes: int) -> None:
        import torch as th

        from sb3_options.common.statistics import option_structure

        th.set_num_threads(1)
        episodes, steps, checkpoint, _ = self.history()
        assert checkpoint is not None, f"{self.run_dir}: nothing trained"
        if self.episodes is not None:
            episodes = episodes[: self.episodes]  # several envs can end episodes in the step that reaches the budget
        model = load(self.spec["algo"], checkpoint)
        final_goal = episodes[-1].get("goal") if episodes else None
        env = self.eval_env(checkpoint, episodes)
        np.random.seed(10_000 + self.seed)  # as termination_rules seeds each rule, so that it reuses this evaluation
        run = self.deterministic_episodes(model, env, n_episodes)
        returns, lengths, eval_option_steps = run["returns"], run["lengths"], run["option_steps"]
        options_per_episode = run["options_per_episode"]
        self.out_dir.mkdir(parents=True, exist_ok=True)
        episodes_csv = self.out_dir / f"{self.variant}_seed{self.seed}_episodes.csv"
        # the steps of each option in each episode where the recorder counted them (every episode of the run)
        options = len(episodes[0]["option_steps"]) if episodes and all(row.get("option_steps") for row in episodes) else 0
        with episodes_csv.open("w", newline="") as file:
            writer = csv.writer(file)
            writer.writerow(["timestep", "return", "length", "switches", *(f"option_{k}" for k in range(options))])
            writer.writerows(
                [row["timestep"], row["return"], row["length"], row["switches"], *(row["option_steps"] if options else [])]
                for row in episodes
            )
        train_returns = np.array([row["return"] for row in episodes])
        result = {
            "suite": self.suite,
            "env": self.env_id,
            "variant": self.variant,
            "algo": self.spec["algo"],
            "seed": self.seed,
            "timesteps": steps,
            "train_episodes": len(episodes),
            "train_average_return": float(train_returns.mean()),
            "eval_mean": float(np.mean(returns)),
            "eval_std": float(np.std(returns)),
            "eval_returns": [float(r) for r in returns],
            "eval_lengths": [int(n) for n in lengths],
            "attempts": len(self.attempt_dirs()),
            "train_wall_seconds": round(self.train_seconds(), 1),
            "zoo_params": {key: repr(value) for key, value in self.spec["params"].items()},
            "zoo_conf": self.conf_label(),
            "normalize": self.normalize,
            # training ends with finite weights (OptionCritic stops at the first non-finite reward or observation, so
            # a non-finite weight shows up there or here)
            "parameters_finite": bool(all(th.isfinite(p.detach()).all() for p in model.policy.parameters())),
            "max_abs_parameter": round(float(max(p.detach().abs().max() for p in model.policy.parameters())), 4),
            "kappa_rule": None if self.deliberation_kwargs is None else self.deliberation_kwargs.get("kappa_rule", "duration"),
            "code": code_version(),
            # the code of the attempts that trained it (a result scored from an earlier run's folder records that
            # run's: "code" is the code that evaluated it)
            "trained_code": self.attempts_code(),
        }
        train_option_steps = [row.get("option_steps") for row in episodes]
        if self.spec["algo"] == "option_critic" and train_option_steps and all(train_option_steps):
            for where, counts in (("train", np.sum(train_option_steps, axis=0)), ("eval", eval_option_steps)):
                structure = option_structure(counts)
                result[f"{where}_option_shares"] = [round(share, 4) for share in structure["shares"]]
                result[f"{where}_option_entropy"] = round(structure["entropy"], 4)
                result[f"{where}_live_options"] = structure["live_options"]
        if self.suite in ("table1_tuned", "steps", "options", "candidates", "mujoco", *FALLBACK_SUITES):  # entries change
            result["deliberation_kwargs"] = self.deliberation_kwargs
            if self.spec["algo"] == "option_critic" or self.on_ppo_entry or self.on_ppo_zoo:
                result["entry"] = {key: repr(value) for key, value in self.entry.items()}
        if self.suite in FALLBACK_SUITES:  # what a user's evaluation gets in either mode, and the training speed
            result["train_steps_per_second"] = round(steps / result["train_wall_seconds"], 1) if steps else None
            np.random.seed(10_000 + self.seed)
            stochastic = self.stochastic_episodes(model, self.eval_env(checkpoint, episodes), n_episodes)
            result["eval_stochastic_mean"] = float(np.mean(stochastic["returns"]))
            result["eval_stochastic_std"] = float(np.std(stochastic["returns"]))
            result["eval_stochastic_returns"] = [float(r) for r in stochastic["returns"]]
        if episodes and episodes[0]["switches"] != "":
            switches = np.array([row["switches"] for row in episodes], dtype=float)
            lengths_train = np.array([row["length"] for row in episodes], dtype=float)
            result["train_switches_per_episode"] = float(switches.mean())
            result["train_mean_option_duration"] = float(lengths_train.sum() / (switches.sum() + len(episodes)))
        if self.spec["algo"] == "option_critic":
            result["deterministic_terminations"] = model.policy.deterministic_terminations
            own = {model.policy.deterministic_terminations: run}
            result["eval_termination_rules"] = self.termination_rules(model, checkpoint, episodes, n_episodes, own)
        if self.env_id == "FourRooms-v0":  # the goal moves after 1000 episodes (the env's default)
            lengths_train = [row["length"] for row in episodes]
            result["train_steps_before_change"] = float(np.mean(lengths_train[900:1000]))
            result["train_steps_end"] = float(np.mean(lengths_train[-100:]))
            if final_goal is not None and self.spec["algo"] == "option_critic":
                result["eval_options_per_episode"] = float(np.mean(options_per_episode))
                result.update(self.four_rooms_structure(model, env.envs[0].unwrapped, episodes, eval_option_steps))
        self.result_path.write_text(json.dumps(result, indent=2) + "\n")
        print(json.dumps({k: v for k, v in result.items() if not isinstance(v, (list, dict))}), flush=True)

    def add_termination_rules(self, n_episodes: int) -> bool:
        """
        Add ``eval_termination_rules`` to a finished option-critic result that lacks it, from the final model in its
        runs folder (training and the result's other fields untouched; the code that evaluated is recorded).

        :return: Whether the result file was changed
        """
        result = json.loads(self.result_path.read_text())
        if result.get("algo") != "option_critic" or "eval_termination_rules" in result:
            return False
        episodes, _, checkpoint, complete = self.history()
        if checkpoint is None or not complete:
            print(f"{self.result_path.name}: no final model under {self.run_dir}, left as it is", flush=True)
            return False
        if self.episodes is not None:
            episodes = episodes[: self.episodes]
        model = load(self.spec["algo"], checkpoint)
        rules = self.termination_rules(model, checkpoint, episodes, n_episodes)
        own = model.policy.deterministic_terminations
        if not np.allclose(rules[own]["eval_returns"], result["eval_returns"]):
            found, stored = rules[own]["eval_mean"], result["eval_mean"]
            raise RuntimeError(f"{self.result_path}: rule {own!r} now evaluates {found}, the result says {stored}")
        result.update(deterministic_terminations=own, eval_termination_rules=rules, eval_termination_rules_code=code_version())
        self.result_path.write_text(json.dumps(result, indent=2) + "\n")
        summary = {rule: (round(row["eval_mean"], 1), row["eval_live_options"]) for rule, row in rules.items()}
        print(f"{self.result_path.name}: (evaluation, live options) per rule {summary}", flush=True)
        return True

    def evaluate_random(self, n_episodes: int) -> None:
        """Suite defaults' floor: uniform actions on the evaluation env of the trained variants, nothing trained."""
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.evaluation import evaluate_policy

        env = make_vec_env(self.env_id, n_envs=1, seed=10_000 + self.seed, env_kwargs=self.entry.get("env_kwargs"))
        returns, lengths = evaluate_policy(
            RandomPolicy(env.action_space, self.seed), env, n_eval_episodes=n_episodes, return_episode_rewards=True
        )
        self.out_dir.mkdir(parents=True, exist_ok=True)
        result = dict(suite=self.suite, env=self.env_id, variant=self.variant, algo="random", seed=self.seed, timesteps=0)
        result.update(eval_mean=float(np.mean(returns)), eval_std=float(np.std(returns)))
        result.update(eval_returns=[float(r) for r in returns], eval_lengths=[int(n) for n in lengths])
        self.result_path.write_text(json.dumps(result, indent=2) + "\n")
        print(json.dumps({k: v for k, v in result.items() if not isinstance(v, list)}), flush=True)

    @staticmethod
    def four_rooms_structure(model, four_rooms, episodes: list[dict], eval_option_steps: np.ndarray) -> dict:
        """
        Figure 2's quantities for one Four-Rooms run: where the options terminate (the map of each, and how much more
        the options live in evaluation terminate at the doorways than elsewhere, the goal left out), one greedy
        trajectory, and how many episodes training took to recover after the goal moved: from the change, episodes
        until the mean steps to goal over the next RECOVERY_WINDOW episodes, relative to the optimum for the new
        goal, is back within RECOVERY_SLACK of what it was over the 100 episodes before the change (relative to the
        optimum for the old goal). None when it never gets back.
        """
        import gymnasium as gym

        from sb3_options.common.statistics import live_options, option_structure
        from sb3_options.envs.option_structure import greedy_trajectories
        from sb3_options.plots.option_maps import bottleneck_termination_ratio, room_purity, termination_maps_from_model

        goal = tuple(four_rooms.goal)
        maps = termination_maps_from_model(model, four_rooms)
        live = live_options(option_structure(eval_option_steps)["shares"])
        # greedy episodes from ROOM_PURITY_EPISODES starts, for the room purity of the live options; the first is drawn
        trajectories = greedy_trajectories(
            model, gym.make("FourRooms-v0", goal=goal, goal_change_episodes=None), ROOM_PURITY_EPISODES
        )
        trajectory = trajectories[0]

        def rounded(maps: np.ndarray) -> list:
            return [[[None if np.isnan(p) else round(float(p), 4) for p in row] for row in m] for m in maps]

        structure = {
            "eval_goal": list(goal),
            "doorway_termination_ratio": bottleneck_termination_ratio(maps, four_rooms.doorways, live, exclude=[goal]),
            "doorway_termination_ratio_all": bottleneck_termination_ratio(maps, four_rooms.doorways, exclude=[goal]),
            "eval_room_purity": room_purity(trajectories, four_rooms.rooms, live),
            "termination_maps": rounded(maps),
            "greedy_trajectory": [[int(cell[0]), int(cell[1]), int(option)] for cell, option in trajectory],
        }
        if getattr(model.policy, "interest_functions", False):
            structure["interest_maps"] = rounded(termination_maps_from_model(model, four_rooms, head="interest"))
        goals = [tuple(row["goal"]) for row in episodes]
        change = next((i for i, g in enumerate(goals) if g != goals[0]), None)
        if change is not None and change >= 100:
            lengths = np.array([row["length"] for row in episodes], dtype=float)
            before = lengths[change - 100 : change].mean() / four_rooms.optimal_expected_steps(goal=goals[0])
            optimum_after = four_rooms.optimal_expected_steps(goal=goals[change])
            structure["goal_change_episode"] = change
            structure["train_recovery_episodes"] = episodes_to_level(lengths, change, optimum_after, RECOVERY_SLACK * before)
        return structure


def jobs(suite: str, env_id: str, names: list[str], seeds: list[int]) -> list[dict]:
    """The runs of a command, as (suite, env, variant, seed) jobs: a study variant stored under Table 1 is its twin."""
    listed = []
    for seed in seeds:
        for variant in names:
            stored_suite, trained = trained_as(suite, env_id, variant)
            listed.append(dict(suite=stored_suite, env_id=env_id, variant=trained, seed=seed))
    return listed


def run_job(
    job: dict, save_freq: int, results: Path, runs: Path, eval_episodes: int, budget_override: dict, progress: bool = False
) -> str:
    """Train (or resume) and evaluate one job; skipped when its result exists. Picklable, for the executors."""
    run = Run(job["suite"], job["env_id"], job["variant"], job["seed"], save_freq, results, runs)
    run.progress = progress
    run.steps = budget_override.get("steps") or run.steps
    run.episodes = budget_override.get("episodes") or run.episodes
    if not run.result_path.exists():
        if run.spec["algo"] == "random":
            run.evaluate_random(eval_episodes)
        else:
            run.train()
            run.evaluate(eval_episodes)
    return str(run.result_path)


def job_label(job: dict) -> str:
    return f"{job['suite']} {job['env_id']} {job['variant']} seed {job['seed']}"


def result_summary(path: Path) -> str:
    """:return: One line of a result file: average training return, evaluation, live options (what a log shows)"""
    result = json.loads(path.read_text())
    line = f"train average return {result['train_average_return']:.1f}, evaluation {result['eval_mean']:.1f}"
    if result.get("eval_live_options") is not None:
        line += f", live options {result['train_live_options']} in training / {result['eval_live_options']} in evaluation"
    return line


def execute(pending: list[dict], args: argparse.Namespace) -> None:
    """Run the jobs with the executor asked for: inline, or through submitit (local workers, or SLURM)."""
    job_args = (args.save_freq, args.results, args.runs, args.eval_episodes, {"steps": args.steps, "episodes": args.episodes})
    if args.executor == "inline":
        progress = sys.stdout.isatty() if args.progress is None else args.progress
        for job in pending:
            run_job(job, *job_args, progress=progress)
        return
    sys.path.insert(0, str(Path(__file__).parent))
    from executor import make_executor  # the executor benchmarks/tune.py starts its workers with

    executor = make_executor(
        args.executor,
        args.runs / "submitit",
        name="zoo_suite",
        timeout_min=args.timeout_min,
        slurm_partition=args.slurm_partition,
    )
    if args.executor == "slurm":
        submitted = executor.map_array(run_job, pending, *([value] * len(pending) for value in job_args))
        print(f"submitted {len(submitted)} SLURM jobs: {submitted[0].job_id.split('_')[0]}", flush=True)
        return
    running: list = []
    failed: list = []
    finished = 0

    def collect(done: tuple) -> None:
        nonlocal finished
        job, handle, started = done
        running.remove(done)
        finished += 1
        minutes = (time.time() - started) / 60
        if handle.exception() is not None:
            failed.append(job)
            print(f"[{time.strftime('%X')}] failed  {job_label(job)} after {minutes:.1f} min ({finished}/{len(pending)}); "
                  f"log: {handle.paths.stderr}", flush=True)  # fmt: skip
        else:
            print(f"[{time.strftime('%X')}] done    {job_label(job)} in {minutes:.1f} min ({finished}/{len(pending)}): "
                  f"{result_summary(Path(handle.result()))}", flush=True)  # fmt: skip

    def wait_until_at_most(jobs_left: int) -> None:
        while len(running) > jobs_left:
            time.sleep(1.0)
            for done in [item for item in running if item[1].done()]:
                collect(done)

    for job in pending:  # at most --workers at a time: submitit's local executor starts every job it is given
        wait_until_at_most(args.workers - 1)
        running.append((job, executor.submit(run_job, job, *job_args), time.time()))
        print(f"[{time.strftime('%X')}] started {job_label(job)} (log: {running[-1][1].paths.stdout})", flush=True)
    wait_until_at_most(0)
    if failed:
        raise SystemExit(f"{len(failed)} job(s) failed (logs under {args.runs / 'submitit'}): {failed}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--suite", choices=SUITES, default="table1")
    parser.add_argument("--env", default="CartPole-v1", choices=sorted({env for envs in SUITE_ENVS.values() for env in envs}))
    parser.add_argument("--variants", nargs="+", help="default: every variant of the suite")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--save-freq", type=int, default=50_000, help="steps between the zoo's checkpoints")
    parser.add_argument(
        "--eval-episodes", type=int, help="final evaluation's episodes (default 10; more where EVAL_EPISODES says)"
    )
    parser.add_argument("--results", type=Path, default=RESULTS, help="folder of the result files")
    parser.add_argument("--runs", type=Path, default=RUNS, help="folder of the zoo's logs and checkpoints")
    parser.add_argument("--steps", type=int, help="override the step budget (smoke tests)")
    parser.add_argument("--episodes", type=int, help="override the episode budget (smoke tests)")
    parser.add_argument("--list", action="store_true", help="print the variants and budgets, run nothing")
    parser.add_argument("--executor", choices=("inline", "local", "slurm"), default="inline", help="how the jobs run")
    parser.add_argument("--workers", type=int, default=2, help="jobs at a time with --executor local (one per core)")
    parser.add_argument("--timeout-min", type=int, default=24 * 60, help="a job's time limit (submitit executors)")
    parser.add_argument("--slurm-partition", help="with --executor slurm")
    parser.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="the zoo's progress bar on each training, with --executor inline (default: when the output is a terminal; "
        "with an episode budget its total is the step cap); the local executor prints a line as each job starts and "
        "ends instead",
    )
    parser.add_argument(
        "--termination-rules",
        action="store_true",
        help="train nothing: add the evaluation under each deterministic_terminations rule to finished option-critic "
        "results that lack it, from the final models under --runs",
    )
    args = parser.parse_args()
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    if args.list:
        for suite in SUITES:
            for env_id in SUITE_ENVS[suite]:
                steps, episodes = budget(suite, env_id)
                limit = f"{episodes} episodes" if episodes else f"{steps} steps"
                print(f"{suite:12s} {env_id:15s} {limit:15s} {' '.join(variants(suite, env_id))}")
        return
    if (args.steps or args.episodes) and (args.results == RESULTS or args.runs == RUNS):
        parser.error("--steps/--episodes (smoke runs) need --results and --runs outside the benchmark's folders")
    args.results, args.runs = args.results.resolve(), args.runs.resolve()  # the zoo runs in the attempt's folder
    if args.eval_episodes is None:
        args.eval_episodes = EVAL_EPISODES.get(args.suite, 10)
    known = list(variants(args.suite, args.env))
    names = args.variants or known
    unknown = sorted(set(names) - set(known))
    if unknown:
        parser.error(f"--variants: unknown {unknown} for suite {args.suite}; accepted: {known}")
    if args.env not in SUITE_ENVS[args.suite]:
        parser.error(f"--env: suite {args.suite} covers {list(SUITE_ENVS[args.suite])}")
    if args.workers < 1:
        parser.error(f"--workers must be a positive integer, got {args.workers}")
    listed = jobs(args.suite, args.env, names, args.seeds)
    paths = [args.results / job["suite"] / job["env_id"] / result_name(job) for job in listed]
    if args.termination_rules:
        for job, path in zip(listed, paths, strict=True):
            if path.exists():
                run = Run(job["suite"], job["env_id"], job["variant"], job["seed"], args.save_freq, args.results, args.runs)
                run.add_termination_rules(args.eval_episodes)
        return
    pending = [job for job, path in zip(listed, paths, strict=True) if not path.exists()]
    print(f"{len(listed)} jobs, {len(listed) - len(pending)} finished, {len(pending)} to run ({args.executor})", flush=True)
    stale = stale_results([path for path in paths if path.exists()])
    if stale:
        print(
            f"{len(stale)} finished result(s) measured with other code than this checkout's (another commit, uncommitted "
            "changes, or before result files recorded it); delete a result file and its runs folder to remeasure it: "
            + ", ".join(str(path.relative_to(args.results)) for path in stale),
            flush=True,
        )
    keys = ("suite", "env_id", "variant", "seed")
    other = runs_on_other_code([Run(*(job[key] for key in keys), args.save_freq, args.results, args.runs) for job in pending])
    if other:
        print(
            f"{len(other)} run(s) to run hold attempts trained with other code than this checkout's (or that did not "
            "record it), which they continue from or score as they are: delete a runs folder to train from scratch: "
            + ", ".join(str(run.run_dir.relative_to(args.runs)) for run in other),
            flush=True,
        )
    execute(pending, args)


def runs_on_other_code(runs: list["Run"]) -> list["Run"]:
    """The runs whose folder holds attempts trained with other code than this checkout's clean commit."""
    clean = clean_code_version()
    if clean is None:
        return []
    return [run for run in runs if any(code != clean for code in run.attempts_code())]


if __name__ == "__main__":
    main()
