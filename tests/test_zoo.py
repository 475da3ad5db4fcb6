"""
RL Zoo integration (zoo_plugin): the literal ``python -m rl_zoo3.<command> --algo option_critic`` commands end to end
in a temporary directory outside the repository, with tiny budgets, and the pieces in-process.

In-process tests import rl_zoo3 through the ``zoo`` fixture only: rl_zoo3 replaces gymnasium's ``TimeLimit`` when
imported, which the fixture undoes so that the other test modules sharing a worker never see it.
"""

import argparse
import json
import os
import pickle
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

import zoo_plugin
from sb3_options import DeliberationCostCallback, OptionCritic
from zoo_plugin.fallback import OPTION_KEYS

# Box2D's SWIG bindings warn on import (LunarLander-v3)
pytestmark = pytest.mark.filterwarnings("ignore:builtin type .* has no __module__ attribute:DeprecationWarning")

REPO = Path(__file__).resolve().parents[1]
PTH_FILE = REPO / "sb3_options_zoo.pth"
# One env, small rollouts, one thread: every run below takes a few seconds on 2 shared cores.
SMALL = ["--num-threads", "1", "--seed", "0", "-params", "n_envs:1", "n_steps:64", "batch_size:32", "n_epochs:2"]
PAPER = {  # Section 5.1: learning rate, episodes x maximum episode length
    "CartPole-v1": (1e-4, 1700 * 500),
    "LunarLander-v3": (7e-4, 2000 * 1000),
    "Ant-v5": (1e-4, 4000 * 1000),
    "HalfCheetah-v5": (1e-4, 1000 * 1000),
}


def run(args: list[str], cwd: Path, check: bool = True, **env_vars: str) -> subprocess.CompletedProcess:
    """Run ``sys.executable *args`` in ``cwd``; on an unexpected exit status, fail with the end of its output."""
    env = {name: value for name, value in os.environ.items() if name != "SB3_OPTIONS_ZOO_HOOK"}
    env.update(MPLBACKEND="Agg", OMP_NUM_THREADS="1", **env_vars)
    proc = subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=300)
    if check and proc.returncode != 0:
        pytest.fail(f"{' '.join(args)} exited with {proc.returncode}\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return proc


def logged_values(stdout: str, key: str) -> list[float]:
    """Values of ``key`` in the SB3 logger's stdout tables (e.g. ``eta`` under ``deliberation/``)."""
    values = []
    for line in stdout.splitlines():
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if len(cells) == 2 and cells[0] == key:
            values.append(float(cells[1]))
    return values


@pytest.fixture
def zoo():
    """rl_zoo3 with option_critic registered (hook or not), without its global patch of gymnasium's TimeLimit."""
    import rl_zoo3
    from rl_zoo3.gym_patches import PatchedTimeLimit

    zoo_plugin.register()
    original = PatchedTimeLimit.__bases__[0]
    for module in (gym.wrappers, getattr(gym.wrappers, "common", None), gym.envs.registration):
        if getattr(module, "TimeLimit", None) is PatchedTimeLimit:
            module.TimeLimit = original
    return rl_zoo3


def experiment(tmp_path: Path, env_id: str = "CartPole-v1", **kwargs):
    from rl_zoo3.exp_manager import ExperimentManager

    kwargs.setdefault("eval_freq", -1)
    return ExperimentManager(argparse.Namespace(), "option_critic", env_id, str(tmp_path / "logs"), **kwargs)


def env_available(env_id: str) -> bool:
    try:
        gym.make(env_id).close()
    except gym.error.DependencyNotInstalled:
        return False
    return True


# --- The hook: cheap, idempotent, never raising ---------------------------------------------------------------------


def test_hook_installed_and_cheap(tmp_path):
    script = textwrap.dedent(
        """
        import json, sys
        heavy = {"rl_zoo3", "sb3_options", "torch", "stable_baselines3", "gymnasium", "numpy"}
        print(json.dumps({
            "hook": any(getattr(finder, "_sb3_options_zoo_hook", False) for finder in sys.meta_path),
            "loaded": sorted(name for name in sys.modules if name.split(".")[0] in heavy | {"zoo_plugin"}),
        }))
        """
    )
    proc = run(["-c", script], tmp_path)
    result = json.loads(proc.stdout)
    assert result["hook"], "sb3_options_zoo.pth is not processed: reinstall the package (pip install -e .)"
    assert result["loaded"] == ["zoo_plugin", "zoo_plugin.hook"]
    assert proc.stderr == ""
    # Switched off: nothing in sys.meta_path, and the literal command no longer knows option_critic
    proc = run(["-c", script], tmp_path, SB3_OPTIONS_ZOO_HOOK="0")
    assert not json.loads(proc.stdout)["hook"]


def test_hook_without_rl_zoo3_never_raises(tmp_path):
    """A site dir with the .pth only, then one with zoo_plugin, a fake rl_zoo3 and no sb3_options: no error, ever."""
    bare, full = tmp_path / "bare", tmp_path / "full"
    bare.mkdir()
    shutil.copy(PTH_FILE, bare)
    shutil.copytree(Path(zoo_plugin.__file__).parent, full / "zoo_plugin", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(PTH_FILE, full)
    script = textwrap.dedent(
        f"""
        import site, sys, warnings
        finders = lambda: sum(getattr(f, "_sb3_options_zoo_hook", False) for f in sys.meta_path)
        site.addsitedir({str(bare)!r})  # zoo_plugin not importable: the .pth line must stay silent
        assert finders() == 0
        try:
            import rl_zoo3
        except ImportError:
            print("rl_zoo3 absent")
        site.addsitedir({str(full)!r})
        site.addsitedir({str(full)!r})  # the .pth processed twice
        import zoo_plugin.hook
        zoo_plugin.hook.install()
        assert finders() == 1, finders()
        import json, email.mime.text  # unrelated imports go through untouched
        try:
            import rl_zoo3.utils
        except ImportError:
            print("rl_zoo3.utils absent")
        print("ok")
        """
    )
    proc = run(["-S", "-c", script], tmp_path)
    assert proc.stdout.split() == ["rl_zoo3", "absent", "rl_zoo3.utils", "absent", "ok"]
    assert proc.stderr == ""

    # rl_zoo3 present but registration impossible (no sb3_options on this path): a warning, rl_zoo3 still imports
    fake = full / "rl_zoo3"
    fake.mkdir()
    (fake / "__init__.py").write_text("")
    (fake / "utils.py").write_text("ALGOS = {'ppo': object}\n")
    script = f"import site; site.addsitedir({str(full)!r}); import rl_zoo3.utils; print(sorted(rl_zoo3.utils.ALGOS))"
    proc = run(["-S", "-c", script], tmp_path)
    assert proc.stdout.strip() == "['ppo']"
    assert "RuntimeWarning: sb3-options could not register option_critic with rl_zoo3.utils" in proc.stderr


def test_packaging_ships_hook_and_hyperparams():
    tomllib = pytest.importorskip("tomllib")
    config = tomllib.loads((REPO / "pyproject.toml").read_text())
    force_include = config["tool"]["hatch"]["build"]["targets"]["wheel"]["force-include"]
    assert force_include["sb3_options_zoo.pth"] == "sb3_options_zoo.pth"
    assert force_include["hyperparams/option_critic.yml"] == "zoo_plugin/hyperparams/option_critic.yml"
    assert force_include["hyperparams/option_critic_paper.yml"] == "zoo_plugin/hyperparams/option_critic_paper.yml"
    assert PTH_FILE.read_text().startswith("import ")  # site.py only executes lines that start with "import"
    assert Path(zoo_plugin.hyperparams_path()).is_file()


# --- Registration, in-process ---------------------------------------------------------------------------------------


def test_registration(zoo, tmp_path):
    from rl_zoo3.exp_manager import ExperimentManager
    from rl_zoo3.hyperparams_opt import HYPERPARAMS_CONVERTER, HYPERPARAMS_SAMPLER
    from rl_zoo3.utils import ALGOS

    from zoo_plugin.sampler import convert_option_critic_params, sample_option_critic_params

    zoo_plugin.register()  # twice: harmless
    assert ALGOS["option_critic"] is OptionCritic
    assert HYPERPARAMS_SAMPLER["option_critic"] is sample_option_critic_params
    assert HYPERPARAMS_CONVERTER["option_critic"] is convert_option_critic_params
    init = ExperimentManager.__init__
    assert not hasattr(init.__wrapped__, "__wrapped__"), "ExperimentManager.__init__ wrapped twice"
    assert "FourRooms-v0" in gym.registry
    # Default hyperparameter file for option_critic only; an explicit -conf wins
    assert experiment(tmp_path).config == zoo_plugin.hyperparams_path()
    custom = str(tmp_path / "custom.yml")
    assert experiment(tmp_path, config=custom).config == custom
    # a bare name of a shipped file is that file, unless a local file has that name
    assert experiment(tmp_path, config="option_critic.yml").config == zoo_plugin.hyperparams_path()
    assert ExperimentManager(argparse.Namespace(), "ppo", "CartPole-v1", str(tmp_path)).config.endswith("hyperparams/ppo.yml")


# entries of option_critic.yml tuned or changed away from the paper's settings (option_critic_paper.yml)
TUNED = {"Ant-v5", "CartPole-v1", "LunarLander-v3"}  # LunarLander: its three intra-option keys
ENTRIES = [("option_critic.yml", env_id) for env_id in [*PAPER, "FourRooms-v0"]]
ENTRIES += [("option_critic_paper.yml", env_id) for env_id in PAPER]


def test_paper_file_agrees_with_the_default_where_not_tuned():
    default = yaml.safe_load(Path(zoo_plugin.hyperparams_path()).read_text())
    paper = yaml.safe_load(Path(zoo_plugin.hyperparams_path("option_critic_paper.yml")).read_text())
    assert set(paper) == set(PAPER)
    for env_id in PAPER:
        same = default[env_id] == paper[env_id]
        assert same == (env_id not in TUNED), f"{env_id}: option_critic.yml and option_critic_paper.yml " + (
            "differ: a tuned entry belongs in TUNED" if not same else "agree: drop it from TUNED"
        )


@pytest.mark.parametrize("conf, env_id", ENTRIES)
def test_yaml_entry_builds(zoo, tmp_path, conf, env_id):
    """Each entry goes through the zoo's own preprocessing and builds an OptionCritic (no training)."""
    entries = yaml.safe_load(Path(zoo_plugin.hyperparams_path(conf)).read_text())
    if not env_available(env_id):
        pytest.skip(f"{env_id}: dependency not installed")
    entry = entries[env_id]
    if env_id in PAPER and (conf == "option_critic_paper.yml" or env_id not in TUNED):
        assert (entry["learning_rate"], entry["n_timesteps"]) == PAPER[env_id]
    # the flexible cost, its arguments written out
    assert [list(item) for item in entry["callback"]] == [["sb3_options.DeliberationCostCallback"]]
    learning_rate = entry["learning_rate"]
    if isinstance(learning_rate, str):  # lin_<initial value>
        learning_rate = float(learning_rate.split("_")[1])

    exp = experiment(tmp_path, env_id, config=conf)
    hyperparams, _ = exp.read_hyperparameters()
    hyperparams, _, callbacks, _ = exp._preprocess_hyperparams(hyperparams)
    env = exp.create_envs(exp.n_envs, no_log=True)
    try:
        model = OptionCritic(env=env, **hyperparams)
        assert [type(callback) for callback in callbacks] == [DeliberationCostCallback]
        assert model.learning_rate(1.0) == pytest.approx(learning_rate)
        shape = (model.n_steps, model.batch_size, model.num_options)
        assert shape == (entry["n_steps"], entry["batch_size"], entry["num_options"])
        if isinstance(entry["callback"], list):
            assert callbacks[0].cost_kwargs.items() >= entry["callback"][0]["sb3_options.DeliberationCostCallback"].items()
        assert model.n_envs == entry.get("n_envs", 1)
        assert exp.normalize == entry.get("normalize", False)
        if env_id == "FourRooms-v0":
            assert model.observation_space.shape == (104,)  # one-hot
            assert model.policy.net_arch == [] and not model.policy.ortho_init
    finally:
        env.close()


def test_env_without_an_entry_trains_on_ppos_entry_with_the_option_defaults(zoo, tmp_path, capsys):
    # Pendulum-v1 has no option_critic entry: PPO's zoo entry (its rollout, rate, discount and gSDE), plus the option
    # settings of our default entry
    import rl_zoo3

    ppo = yaml.safe_load((Path(rl_zoo3.__file__).parent / "hyperparams" / "ppo.yml").read_text())["Pendulum-v1"]
    default = yaml.safe_load(Path(zoo_plugin.hyperparams_path()).read_text())["default"]
    exp = experiment(tmp_path, "Pendulum-v1")
    hyperparams, saved = exp.read_hyperparameters()
    printed = capsys.readouterr().out
    assert "Using PPO's hyperparameters for Pendulum-v1 with the option defaults" in printed
    assert "Left out of PPO's entry" not in printed
    assert (saved["use_sde"], saved["sde_sample_freq"]) == (True, 4)  # config.yml shows what ran
    keys = ("n_envs", "n_timesteps", "n_steps", "learning_rate", "gamma", "gae_lambda", "n_epochs", "ent_coef", "use_sde")
    for key in (*keys, "sde_sample_freq"):
        assert hyperparams[key] == ppo[key], key
    for key in OPTION_KEYS:
        assert hyperparams[key] == default[key], key
    hyperparams, _, callbacks, _ = exp._preprocess_hyperparams(hyperparams)
    assert [type(callback) for callback in callbacks] == [DeliberationCostCallback]
    env = exp.create_envs(exp.n_envs, no_log=True)
    try:
        model = OptionCritic(env=env, **hyperparams)
        assert (model.n_envs, model.n_steps, model.gamma, model.use_sde, model.sde_sample_freq) == (4, 1024, 0.9, True, 4)
        assert model.policy.use_sde and model.policy.log_std.shape == (4, 64, 1)
        assert model.intra_option_policies and model.intra_option_values and model.normalize_termination_advantage
        assert model.policy.deterministic_terminations == "threshold"
    finally:
        env.close()


def test_fallback_reads_another_version_of_ppos_entry_and_params_override_it(zoo, tmp_path, capsys):
    exp = experiment(tmp_path, "Walker2d-v5", hyperparams={"n_steps": 64, "num_options": 2})
    hyperparams, _ = exp.read_hyperparameters()
    assert (
        "Using PPO's hyperparameters for Walker2d-v4 (the zoo's PPO file has no Walker2d-v5 entry)" in capsys.readouterr().out
    )
    assert (hyperparams["n_steps"], hyperparams["num_options"], hyperparams["normalize"]) == (64, 2, True)
    assert hyperparams["learning_rate"] == pytest.approx(5.05041e-05)  # Walker2d-v4's


def test_fallback_policy_kwargs_keep_ppos_network_and_add_the_option_keywords():
    from zoo_plugin.fallback import fallback_entry

    ppo = {"Hopper-v4": {"policy": "MlpPolicy", "n_timesteps": 1e6, "use_sde": True, "callback": "x.Y",
                         "policy_kwargs": "dict(log_std_init=-2, full_std=False, activation_fn=nn.ReLU)"}}  # fmt: skip
    default = {"num_options": 3, "policy_kwargs": "dict(termination_init=0.1, net_arch=[8])", "callback": "cb"}
    entry, lines = fallback_entry("Hopper-v5", default, ppo)
    # the default entry's network is not an option setting: PPO's network stays
    assert entry["policy_kwargs"] == "dict(log_std_init=-2, activation_fn=nn.ReLU, termination_init=0.1)"
    assert (entry["num_options"], entry["callback"], entry["use_sde"]) == (3, "cb", True)
    assert lines[1] == "Left out of PPO's entry (OptionCritic does not take them): callback, policy_kwargs full_std"
    assert fallback_entry("Pusher-v5", default, ppo) == (None, [])


@pytest.mark.parametrize(
    "env_id, source",
    [("Acrobot-v1", "Acrobot-v1"), ("Hopper-v5", "Hopper-v4"), ("Hopper-v1", "Hopper-v4"), ("Pusher-v5", None),
     ("default", None), ("atari", None), ("Hopper", None)],
)  # fmt: skip
def test_ppo_source(env_id, source):
    from zoo_plugin.fallback import ppo_source

    entries = {"default": {}, "atari": {}, "Acrobot-v1": {}, "Hopper-v2": {}, "Hopper-v4": {}, "HopperBullet-v0": {}}
    assert ppo_source(env_id, entries) == source


def test_env_without_any_entry_uses_the_default_entry(zoo, tmp_path, capsys):
    # FrozenLake-v1: neither option_critic.yml nor PPO's file has an entry: our default entry, as in the zoo's files
    default = yaml.safe_load(Path(zoo_plugin.hyperparams_path()).read_text())["default"]
    hyperparams, _ = experiment(tmp_path, "FrozenLake-v1").read_hyperparameters()
    assert "Using 'default' hyperparameters" in capsys.readouterr().out
    assert hyperparams == default


def test_own_conf_file_is_read_as_the_zoo_reads_it(zoo, tmp_path):
    conf = tmp_path / "mine.yml"
    conf.write_text(yaml.safe_dump({"default": {"policy": "MlpPolicy", "n_timesteps": 10, "num_options": 3}}))
    hyperparams, _ = experiment(tmp_path, "Pendulum-v1", config=str(conf)).read_hyperparameters()
    assert hyperparams == {"policy": "MlpPolicy", "n_timesteps": 10, "num_options": 3}


def test_atari_env_without_an_entry_gets_a_clear_error(zoo, tmp_path, monkeypatch):
    exp = experiment(tmp_path, "Pendulum-v1")
    monkeypatch.setattr(exp, "_is_atari", True)  # as the zoo finds an ALE env (ale-py is not a dependency)
    with pytest.raises(ValueError, match="no hyperparameters for the Atari env Pendulum-v1.*-conf"):
        exp.read_hyperparameters()


@pytest.mark.parametrize("conf", ["option_critic.yml", "option_critic_paper.yml"])
def test_every_shipped_entry_writes_its_option_settings(conf):
    # so that a changed constructor default changes no shipped entry
    import ast

    from zoo_plugin.fallback import DELIBERATION_CALLBACK, DELIBERATION_KEYS, POLICY_OPTION_KEYS

    for env_id, entry in yaml.safe_load(Path(zoo_plugin.hyperparams_path(conf)).read_text()).items():
        missing = [key for key in OPTION_KEYS if key not in entry]
        call = ast.parse(entry.get("policy_kwargs", "dict()"), mode="eval").body
        missing += [f"policy_kwargs {key}" for key in POLICY_OPTION_KEYS if key not in {k.arg for k in call.keywords}]
        [callback] = entry["callback"]
        missing += [f"callback {key}" for key in DELIBERATION_KEYS if key not in callback[DELIBERATION_CALLBACK]]
        if env_id != "default":  # the optimizer its results were measured with (the default entry takes OptionCritic's)
            [optimizer] = [k.value for k in call.keywords if k.arg == "optimizer_kwargs"] or [ast.Dict()]
            written = {k.arg: ast.literal_eval(k.value) for k in getattr(optimizer, "keywords", [])}
            missing += [] if written == dict(eps=1e-5, foreach=True) else ["policy_kwargs optimizer_kwargs"]
        assert not missing, f"{conf} {env_id}: {missing}"


@pytest.mark.parametrize(
    "params, callback, cost",
    [
        (None, DeliberationCostCallback, 0.0),  # flexible (the default entries)
        ({"callback": None}, None, 0.0),  # original option-critic
        ({"callback": None, "deliberation_cost": 0.02}, None, 0.02),  # fixed
        ({"callback": {"sb3_options.DeliberationCostCallback": dict(kappa_rule="reselect")}}, DeliberationCostCallback, 0.0),
    ],
)
def test_variants_from_params(zoo, tmp_path, params, callback, cost):
    exp = experiment(tmp_path, hyperparams=params)
    hyperparams, _ = exp.read_hyperparameters()
    hyperparams, _, callbacks, _ = exp._preprocess_hyperparams(hyperparams)
    assert [type(cb) for cb in callbacks] == ([] if callback is None else [callback])
    assert hyperparams["deliberation_cost"] == cost
    if params and isinstance(params["callback"], dict):
        assert callbacks[0].cost_kwargs["kappa_rule"] == "reselect"


def test_epsilon_schedules(zoo, tmp_path):
    from zoo_plugin.registration import preprocess_option_critic

    assert preprocess_option_critic({"epsilon": "lin_0.2"})["epsilon"](0.5) == pytest.approx(0.1)
    assert preprocess_option_critic({"epsilon": 0.1})["epsilon"](0.0) == pytest.approx(0.1)
    with pytest.raises(ValueError, match="epsilon"):
        preprocess_option_critic({"epsilon": "exp_0.1"})


def test_unknown_hyperparameter_is_an_error(zoo, tmp_path):
    with pytest.raises(TypeError, match="not_a_param"):
        experiment(tmp_path, hyperparams={"not_a_param": 1}).setup_experiment()
    config = tmp_path / "bad.yml"
    entry = yaml.safe_load(Path(zoo_plugin.hyperparams_path()).read_text())["CartPole-v1"]
    config.write_text(yaml.safe_dump({"CartPole-v1": {**entry, "num_option": 2}}))
    with pytest.raises(TypeError, match="num_option"):
        experiment(tmp_path, config=str(config)).setup_experiment()


def test_sampler_and_converter(zoo):
    import optuna

    from zoo_plugin.sampler import convert_option_critic_params, sample_option_critic_params

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    for n_actions, env_id in [(0, "CartPole-v1")] * 6 + [(1, "Pendulum-v1")] * 2:
        trial = study.ask()
        params = sample_option_critic_params(trial, n_actions, 1, {})
        # what load_trial replays (the zoo's linear schedules compare by their repr, their initial value)
        assert repr(convert_option_critic_params(trial.params)) == repr(params)
        assert ("log_std_init" in params["policy_kwargs"]) == (n_actions > 0)
        assert trial.user_attrs["worker"].endswith(f":{os.getpid()}")
        model = OptionCritic("MlpPolicy", env_id, **params)
        assert model.num_options == params["num_options"]
        shared = params["policy_kwargs"].get("shared_net_arch")
        assert model.policy.shared_net_arch == (shared or [])


def test_sampler_leaves_out_held_keys(zoo):
    import optuna

    from zoo_plugin.sampler import SAMPLED_FOR, sample_option_critic_params

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    trial = study.ask()
    params = sample_option_critic_params(trial, 0, 1, {}, held=["learning_rate", "num_options", "policy_kwargs", "gamma"])
    assert not {"learning_rate", "lr_schedule", "num_options", "net_arch", "termination_lr_scale", "one_minus_gamma"} & set(
        trial.params
    )
    assert not {"learning_rate", "num_options", "policy_kwargs", "gamma"} & set(params)
    assert {"n_steps", "batch_size", "epsilon", "termination_coef", "gae_lambda"} <= set(params)
    # Every sampled key can be held, and holding all of them draws nothing
    trial = study.ask()
    assert sample_option_critic_params(trial, 1, 1, {}, held=list(SAMPLED_FOR)) == {} and trial.params == {}
    with pytest.raises(ValueError, match="n_envs"):
        sample_option_critic_params(study.ask(), 0, 1, {}, held=["n_envs"])


def test_optimize_holds_the_params_keys(zoo, tmp_path):
    """Under ``-optimize`` the keys of ``-params`` keep their values; ``callback`` holds the flexible cost's."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    held = {"num_options": 3, "learning_rate": 1e-3, "n_steps": 16, "callback": "sb3_options.DeliberationCostCallback"}
    for study_name, hyperparams in (("held", held), ("free", {"n_steps": 16})):
        exp = experiment(
            tmp_path, hyperparams=hyperparams, n_timesteps=256, optimize_hyperparameters=True, storage=storage,
            study_name=study_name, n_trials=1, sampler="random", pruner="none", n_evaluations=1, n_eval_episodes=1,
            no_optim_plots=True, verbose=0,
        )  # fmt: skip
        exp.setup_experiment()
        exp.hyperparameters_optimization()
    (held_trial,) = optuna.load_study(study_name="held", storage=storage).trials
    (free_trial,) = optuna.load_study(study_name="free", storage=storage).trials
    assert held_trial.state == free_trial.state == optuna.trial.TrialState.COMPLETE
    assert not {"num_options", "learning_rate", "lr_schedule", "n_steps_pow", "kappa_rule", "flexible_scale"} & set(
        held_trial.params
    )
    assert {"batch_size_pow", "epsilon", "net_arch"} <= set(held_trial.params)
    # Without -params callback, the flexible cost's parameters are drawn; n_steps is held in both
    assert {"num_options", "learning_rate", "kappa_rule", "flexible_scale"} <= set(free_trial.params)
    assert "n_steps_pow" not in free_trial.params


@pytest.mark.parametrize("objective", ["", "train_average_return"])
def test_optimize_records_and_can_optimise_the_training_return(zoo, tmp_path, monkeypatch, objective):
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    monkeypatch.setenv("SB3_OPTIONS_OBJECTIVE", objective)
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    exp = experiment(
        tmp_path, hyperparams={"n_steps": 16}, n_timesteps=512, optimize_hyperparameters=True, storage=storage,
        study_name="s", n_trials=1, sampler="random", pruner="none", n_evaluations=1, n_eval_episodes=2,
        no_optim_plots=True, verbose=0,
    )  # fmt: skip
    exp.setup_experiment()
    exp.hyperparameters_optimization()
    study = optuna.load_study(study_name="s", storage=storage)
    (trial,) = study.trials
    assert trial.user_attrs["train_episodes"] > 0  # CartPole's random episodes last ~20 steps
    recorded = trial.user_attrs["train_average_return"]
    assert recorded > 0 and study.user_attrs["objective"] == (objective or "evaluation")
    # the zoo's objective is the evaluation (2 deterministic episodes), a different number from the training average
    assert (trial.value == recorded) == (objective == "train_average_return")
    # the one intermediate report (at the last step, what the pruner compares) is the objective's number too
    assert study.user_attrs["intermediate_values"] == (objective or "evaluation")
    assert trial.intermediate_values == {1: recorded if objective else trial.value}


def test_a_study_keeps_what_its_trials_report():
    import optuna

    from zoo_plugin.objective import TrainingReturnRecorder, TrainingReturnTrial, intermediate_values

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    fresh = optuna.create_study(direction="maximize")
    assert intermediate_values(fresh, "train_average_return") == "train_average_return"
    assert intermediate_values(fresh, "evaluation") == "train_average_return"  # fixed by the first worker
    # a study whose trials reported (evaluations) before it recorded the choice goes on with evaluations
    older = optuna.create_study(direction="maximize")
    trial = older.ask()
    trial.report(250.0, 1)
    older.tell(trial, 250.0)
    assert intermediate_values(older, "train_average_return") == "evaluation"
    assert older.user_attrs["intermediate_values"] == "evaluation"

    trial = fresh.ask()
    proxy = TrainingReturnTrial(trial)
    recorder = TrainingReturnRecorder(proxy)
    proxy.report(250.0, 1)  # no training episode has ended: no report, so nothing to prune on
    assert trial.number == proxy.number and not fresh.trials[0].intermediate_values
    recorder.locals = {"infos": [{"episode": {"r": -100.0}}, {}, {"episode": {"r": 50.0}}]}
    recorder._on_step()
    proxy.report(250.0, 2)
    assert fresh.trials[0].intermediate_values == {2: -25.0}


def test_unknown_objective_is_an_error(monkeypatch):
    from zoo_plugin.objective import objective_name

    monkeypatch.setenv("SB3_OPTIONS_OBJECTIVE", "eval")
    with pytest.raises(ValueError, match="SB3_OPTIONS_OBJECTIVE='eval': accepted values are evaluation, train_average_return"):
        objective_name()


def test_tuned_callbacks_draw_the_flexible_cost(zoo):
    import optuna

    from zoo_plugin.registration import tuned_callbacks
    from zoo_plugin.sampler import convert_option_critic_params

    trial = optuna.trial.FixedTrial({"kappa_rule": "reselect", "flexible_scale": 0.5})
    name = "sb3_options.DeliberationCostCallback"
    drawn = {"kappa_rule": "reselect", "scale": 0.5}
    assert tuned_callbacks(name, trial) == [{name: drawn}]
    # The entry's other arguments and other callbacks are kept; the draw wins over the entry's own values
    other = {"stable_baselines3.common.callbacks.StopTrainingOnMaxEpisodes": {"max_episodes": 3}}
    entry = [{name: {"smoothing": 0.5, "scale": 2.0}}, other]
    assert tuned_callbacks(entry, trial) == [{name: {"smoothing": 0.5, **drawn}}, other]
    # No flexible cost (original option-critic, fixed cost): nothing drawn, the callbacks as they were
    for callbacks in (None, [], [other]):
        assert tuned_callbacks(callbacks, trial) is callbacks
    # Replaying the trial (--trial-id) trains with the same callback
    params = convert_option_critic_params({"one_minus_gamma": 0.01, "one_minus_gae_lambda": 0.05, **trial.params})
    assert params == {"gamma": 0.99, "gae_lambda": 0.95, "callback": [{name: drawn}]}


# --- The literal zoo commands, end to end ---------------------------------------------------------------------------


def test_train_enjoy_continue_plots(tmp_path):
    base = ["-m", "rl_zoo3.train", "--algo", "option_critic", "--env", "CartPole-v1", "-f", "logs"]
    proc = run([*base, "-n", "500", "--eval-freq", "200", "--eval-episodes", "2", "--save-freq", "256", *SMALL], tmp_path)
    assert f"Loading hyperparameters from: {zoo_plugin.hyperparams_path()}" in proc.stdout
    etas = logged_values(proc.stdout, "eta")
    assert etas and all(0.0 < eta <= 1.0 for eta in etas)  # flexible deliberation cost by default
    run_dir = tmp_path / "logs" / "option_critic" / "CartPole-v1_1"
    model_path = run_dir / "CartPole-v1.zip"
    assert model_path.is_file() and (run_dir / "best_model.zip").is_file()
    assert len(np.load(run_dir / "evaluations.npz")["timesteps"]) == 2
    config = yaml.unsafe_load((run_dir / "CartPole-v1" / "config.yml").read_text())
    entry = yaml.safe_load(Path(zoo_plugin.hyperparams_path()).read_text())["CartPole-v1"]
    assert dict(config)["callback"] == entry["callback"]
    assert "sb3_options.DeliberationCostCallback" in entry["callback"][0]
    # The zoo's checkpoint callback: a loadable model with its timestep counter and deliberation-cost state
    checkpoints = sorted(run_dir.glob("rl_model_*_steps.zip"))
    assert checkpoints, list(run_dir.iterdir())
    checkpoint = OptionCritic.load(checkpoints[0])
    assert checkpoint.num_timesteps >= 256 and checkpoint.deliberation is not None

    proc = run(["-m", "rl_zoo3.enjoy", "--algo", "option_critic", "--env", "CartPole-v1", "-f", "logs/", "--no-render",
                "-n", "50", "--num-threads", "1"], tmp_path)  # fmt: skip
    assert "Loading logs/option_critic/CartPole-v1_1/CartPole-v1.zip" in proc.stdout

    proc = run([*base, "-n", "128", "--eval-freq", "-1", "-i", str(model_path.relative_to(tmp_path)), *SMALL], tmp_path)
    assert "Loading pretrained agent" in proc.stdout
    assert (tmp_path / "logs" / "option_critic" / "CartPole-v1_2" / "CartPole-v1.zip").is_file()

    proc = run(["-m", "rl_zoo3.plots.all_plots", "-a", "option_critic", "-e", "CartPole-v1", "-f", "logs/", "--no-display",
                "-o", "results"], tmp_path)  # fmt: skip
    results = pickle.loads((tmp_path / "results.pkl").read_bytes())
    assert len(results["CartPole-v1"]["OPTION_CRITIC-logs/"]["timesteps"]) == 2
    assert "|CartPole-v1 |" in proc.stdout
    proc = run(["-m", "rl_zoo3.plots.plot_train", "-a", "option_critic", "-e", "CartPole-v1", "-f", "logs/", "-w", "2"],
               tmp_path)  # fmt: skip
    assert "No data available" not in proc.stdout
    # The zoo's plot_train only shows a window; the wrapper writes the figure
    run(["-m", "zoo_plugin.plot_train", "-a", "option_critic", "-e", "CartPole-v1", "-f", "logs/", "-w", "2", "-o",
         "train.png"], tmp_path)  # fmt: skip
    assert (tmp_path / "train.png").stat().st_size > 1000


def test_env_without_an_entry_end_to_end(tmp_path):
    # the literal command on an env without an option_critic entry: PPO's zoo entry with the option defaults, said so
    proc = run(["-m", "rl_zoo3.train", "--algo", "option_critic", "--env", "Pendulum-v1", "-f", "logs", "-n", "256",
                "--eval-freq", "-1", "-params", "n_steps:32", "batch_size:64", "n_epochs:1"], tmp_path)  # fmt: skip
    assert "Using PPO's hyperparameters for Pendulum-v1 with the option defaults" in proc.stdout
    run_dir = tmp_path / "logs" / "option_critic" / "Pendulum-v1_1"
    config = dict(yaml.unsafe_load((run_dir / "Pendulum-v1" / "config.yml").read_text()))
    assert (config["use_sde"], config["n_envs"], config["gamma"], config["n_steps"]) == (True, 4, 0.9, 32)
    model = OptionCritic.load(run_dir / "Pendulum-v1.zip")
    assert model.intra_option_policies and model.intra_option_clip == "own" and model.num_timesteps == 256
    assert model.use_sde and model.sde_sample_freq == 4


def test_wrapper_without_hook_and_fixed_cost(tmp_path):
    proc = run(["-m", "zoo_plugin.train", "--algo", "option_critic", "--env", "CartPole-v1", "-f", "logs", "-n", "128",
                "--eval-freq", "-1", *SMALL, "callback:None", "deliberation_cost:0.02"],
               tmp_path, SB3_OPTIONS_ZOO_HOOK="0")  # fmt: skip
    assert logged_values(proc.stdout, "eta") == [0.02, 0.02]
    assert (tmp_path / "logs" / "option_critic" / "CartPole-v1_1" / "CartPole-v1.zip").is_file()


def test_missing_dependency_names_the_extra(tmp_path):
    script = textwrap.dedent(
        """
        import runpy, sys

        class NotInstalled:  # as if MuJoCo and Box2D were not installed
            def find_spec(self, name, path=None, target=None):
                if name.partition(".")[0] in ("mujoco", "Box2D"):
                    raise ModuleNotFoundError(f"No module named {name!r}", name=name)

        sys.meta_path.insert(0, NotInstalled())
        for env_id in ["HalfCheetah-v5", "LunarLander-v3"]:
            sys.argv = ["train", "--algo", "option_critic", "--env", env_id, "-n", "64", "--eval-freq", "-1"]
            try:
                runpy.run_module("rl_zoo3.train", run_name="__main__")
            except Exception as exc:
                print(type(exc).__name__, exc)
        """
    )
    proc = run(["-c", script], tmp_path)
    assert proc.stdout.count("DependencyNotInstalled") == 2, proc.stdout
    assert 'pip install "sb3-options[mujoco]"' in proc.stdout
    assert 'pip install "sb3-options[box2d]"' in proc.stdout


def test_interest_functions_and_gsde_through_the_zoo(tmp_path):
    # the new keywords as a user passes them to the zoo, on short budgets: the saved models carry them
    policy = "policy_kwargs:dict(net_arch=[], ortho_init=False, interest_functions=True, option_temperature=0.1)"
    proc = run(["-m", "rl_zoo3.train", "--algo", "option_critic", "--env", "FourRooms-v0", "-f", "logs", "-n", "256",
                "--eval-freq", "-1", "--seed", "0", "-params", "n_steps:64", policy], tmp_path)  # fmt: skip
    assert "interest_loss" in proc.stdout
    model = OptionCritic.load(tmp_path / "logs" / "option_critic" / "FourRooms-v0_1" / "FourRooms-v0.zip")
    assert model.policy.interest_functions and model.policy.interest_net.weight.abs().sum() > 0
    run(["-m", "rl_zoo3.train", "--algo", "option_critic", "--env", "Pendulum-v1", "-f", "logs", "-n", "128", "--eval-freq",
         "-1", "-params", "n_steps:32", "batch_size:64", "n_epochs:1", "sde_sample_freq:8"], tmp_path)  # fmt: skip
    model = OptionCritic.load(tmp_path / "logs" / "option_critic" / "Pendulum-v1_1" / "Pendulum-v1.zip")
    assert model.use_sde and model.sde_sample_freq == 8 and model.policy.log_std.dim() == 3
