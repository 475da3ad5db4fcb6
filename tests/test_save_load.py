"""Save / load / resume behave as for PPO, and the deliberation-cost state survives them."""

import re

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.env_util import make_vec_env

from sb3_options import DeliberationCostCallback, OptionCritic

KWARGS = dict(n_steps=32, batch_size=32, n_epochs=2, num_options=3, policy_kwargs=dict(net_arch=[16]))


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Pendulum-v1"])
def test_save_load_gives_identical_predictions(tmp_path, env_id):
    env = make_vec_env(env_id, n_envs=2, seed=0)
    model = OptionCritic("MlpPolicy", env, seed=0, epsilon=0.2, **KWARGS)
    model.learn(128, callback=DeliberationCostCallback())
    obs = env.reset()
    actions, options = model.predict(obs, deterministic=True)
    model.save(tmp_path / "model.zip")

    loaded = OptionCritic.load(tmp_path / "model.zip", env=env)
    loaded_actions, loaded_options = loaded.predict(obs, deterministic=True)
    np.testing.assert_array_equal(actions, loaded_actions)
    np.testing.assert_array_equal(options, loaded_options)
    # Stateful predictions agree step after step too
    state = options
    loaded_state = loaded_options
    for _ in range(5):
        a1, state = model.predict(obs, state=state, episode_start=np.zeros(2, dtype=bool), deterministic=True)
        a2, loaded_state = loaded.predict(obs, state=loaded_state, episode_start=np.zeros(2, dtype=bool), deterministic=True)
        np.testing.assert_array_equal(a1, a2)
        np.testing.assert_array_equal(state, loaded_state)
        obs, *_ = env.step(a1)

    params, loaded_params = model.get_parameters(), loaded.get_parameters()
    assert params.keys() == loaded_params.keys()
    for name in params["policy"]:
        th.testing.assert_close(params["policy"][name], loaded_params["policy"][name])
    assert float(loaded.policy.epsilon) == pytest.approx(0.2)
    assert loaded.num_options == 3 and loaded.num_timesteps == model.num_timesteps


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Pendulum-v1"])
@pytest.mark.parametrize("mode", ["original", "fixed", "flexible"])
def test_same_seed_gives_identical_parameters(env_id, mode):
    def train() -> tuple[dict, dict]:
        cost = 0.05 if mode == "fixed" else 0.0
        model = OptionCritic("MlpPolicy", make_vec_env(env_id, n_envs=2, seed=3), seed=3, deliberation_cost=cost, **KWARGS)
        model.learn(192, callback=DeliberationCostCallback() if mode == "flexible" else None)
        return model.get_parameters()["policy"], model.option_stats.summary()

    (params_a, stats_a), (params_b, stats_b) = train(), train()
    for name in params_a:
        th.testing.assert_close(params_a[name], params_b[name], rtol=0, atol=0)
    assert stats_a == stats_b


def test_resume_continues_counters_and_deliberation_state(tmp_path):
    env = make_vec_env("CartPole-v1", n_envs=2, seed=0)
    model = OptionCritic("MlpPolicy", env, seed=0, epsilon=lambda progress: 0.5 * progress, **KWARGS)
    model.learn(128, callback=DeliberationCostCallback(kappa_rule="literal"))
    kappa = model.deliberation.kappa.copy()
    assert kappa.sum() > 0
    model.save(tmp_path / "model.zip")

    loaded = OptionCritic.load(tmp_path / "model.zip", env=env)
    np.testing.assert_array_equal(loaded.deliberation.kappa, kappa)
    callback = DeliberationCostCallback(kappa_rule="literal")
    loaded.learn(128, callback=callback, reset_num_timesteps=False)
    assert loaded.num_timesteps == 256
    assert callback.cost is loaded.deliberation
    assert np.all(loaded.deliberation.kappa >= kappa)  # literal: kappa never decreases, so it continued

    # A different configuration starts from zero (documented rule)
    other = DeliberationCostCallback(kappa_rule="duration")
    loaded.learn(32, callback=other, reset_num_timesteps=False)
    assert other.cost.kappa_rule == "duration"


def test_set_env_and_load_with_another_number_of_envs(tmp_path):
    model = OptionCritic("MlpPolicy", make_vec_env("CartPole-v1", n_envs=2, seed=0), seed=0, **KWARGS)
    model.learn(64, callback=DeliberationCostCallback())
    model.set_env(make_vec_env("CartPole-v1", n_envs=2, seed=1))
    model.learn(64, reset_num_timesteps=False, callback=DeliberationCostCallback())
    assert model.num_timesteps == 128
    with pytest.raises((ValueError, AssertionError)):
        model.set_env(make_vec_env("Pendulum-v1", n_envs=2))
    model.save(tmp_path / "model.zip")
    # As with PPO, load() accepts another number of envs; per-env state (options, kappa) starts afresh
    loaded = OptionCritic.load(tmp_path / "model.zip", env=make_vec_env("CartPole-v1", n_envs=3, seed=2))
    callback = DeliberationCostCallback()
    loaded.learn(96, reset_num_timesteps=False, callback=callback)
    assert loaded.n_envs == 3 and callback.kappa.shape == (3,) and loaded.rollout_buffer.options.size == 32 * 3


def test_truncated_or_foreign_file_gives_a_clear_error(tmp_path):
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, **KWARGS)
    path = tmp_path / "model.zip"
    model.save(path)
    truncated = tmp_path / "truncated.zip"
    truncated.write_bytes(path.read_bytes()[:200])
    with pytest.raises(ValueError, match="truncated.zip"):
        OptionCritic.load(truncated)
    foreign = tmp_path / "foreign.zip"
    foreign.write_text("not a model")
    with pytest.raises(ValueError, match="foreign.zip"):
        OptionCritic.load(foreign)


def test_load_with_overrides_keeps_schedules(tmp_path):
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, **KWARGS)
    model.save(tmp_path / "model.zip")
    loaded = OptionCritic.load(tmp_path / "model.zip", env=model.get_env(), epsilon=0.3, clip_range=0.1)
    assert loaded.epsilon(1.0) == pytest.approx(0.3) and loaded.clip_range(0.5) == pytest.approx(0.1)
    loaded.learn(32)
    with pytest.raises(ValueError, match="epsilon"):
        OptionCritic.load(tmp_path / "model.zip", epsilon=2.0)


@pytest.mark.parametrize("how", ["kwargs", "custom_objects"])
def test_epsilon_given_to_load_reaches_predict(tmp_path, how):
    # the saved policy's epsilon buffer comes back with the parameters: the override must replace it, not only the
    # algorithm's schedule that the next rollout reads
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, epsilon=0.05, **KWARGS)
    model.save(tmp_path / "model.zip")
    override = {"epsilon": 0.5} if how == "kwargs" else {"custom_objects": {"epsilon": 0.5}}
    loaded = OptionCritic.load(tmp_path / "model.zip", **override)
    assert float(loaded.policy.epsilon) == pytest.approx(0.5)
    # without an override the saved value stays
    assert float(OptionCritic.load(tmp_path / "model.zip").policy.epsilon) == pytest.approx(0.05)


def test_model_saved_past_its_budget_loads_and_continues_with_an_epsilon_schedule(tmp_path):
    # 64 steps of rollouts for a budget of 48: the saved progress is 1 - 64/48 < 0, where a linear epsilon is negative;
    # loading with the schedule given again (as the zoo's -i does) and continuing must work, the first rollout of the
    # new learn reading its own progress (1.0 after a reset, as the learning rate restarts)
    schedule = lambda progress: 0.2 * progress  # noqa: E731
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, epsilon=schedule, **KWARGS).learn(48)
    assert model._current_progress_remaining < 0
    model.save(tmp_path / "model.zip")
    loaded = OptionCritic.load(tmp_path / "model.zip", env=model.get_env(), epsilon=schedule)
    assert float(loaded.policy.epsilon) == 0.0  # the schedule at the end of training, not below it
    seen = []
    loaded.learn(32, callback=lambda _locals, _globals: seen.append(float(loaded.policy.epsilon)) or True)
    assert seen[0] == pytest.approx(0.2)
    # continuing the counter (32 steps so far): the first rollout reads 1 - 32 / (32 + 32)
    seen.clear()
    loaded.learn(
        32, reset_num_timesteps=False, callback=lambda _locals, _globals: seen.append(float(loaded.policy.epsilon)) or True
    )
    assert seen[0] == pytest.approx(0.1)


def test_model_saved_with_the_termination_head_in_its_own_group_loads_and_continues_alike(tmp_path):
    """Before the termination head joined the others' parameter group at the same learning rate, the optimizer had
    two groups (the head's two tensors in the second): such a file loads into one group and trains on as the file
    saved with one group does."""
    from stable_baselines3.common.save_util import load_from_zip_file, save_to_zip_file

    env = make_vec_env("Pendulum-v1", n_envs=2, seed=0)
    model = OptionCritic("MlpPolicy", env, seed=0, **KWARGS)
    model.learn(64)
    assert len(model.policy.optimizer.param_groups) == 1
    model.save(tmp_path / "one_group.zip")
    data, params, variables = load_from_zip_file(tmp_path / "one_group.zip")
    (group,) = params["policy.optimizer"]["param_groups"]
    two_groups = [{**group, "params": group["params"][:-2]}, {**group, "params": group["params"][-2:]}]
    params["policy.optimizer"] = {**params["policy.optimizer"], "param_groups": two_groups}
    # what the earlier layout was: the termination head's parameters alone in the second group
    termination = list(model.policy.termination_net.parameters())
    others = [p for p in model.policy.parameters() if all(p is not q for q in termination)]
    earlier = th.optim.Adam([{"params": others, "lr_scale": 1.0}, {"params": termination, "lr_scale": 1.0}])
    earlier.load_state_dict(params["policy.optimizer"])
    save_to_zip_file(tmp_path / "two_groups.zip", data=data, params=params, pytorch_variables=variables)

    continued = []
    for name in ("one_group", "two_groups"):
        loaded = OptionCritic.load(tmp_path / f"{name}.zip", env=env, seed=1)
        assert len(loaded.policy.optimizer.param_groups) == 1
        loaded.learn(64, reset_num_timesteps=False)
        continued.append(loaded)
    for key, value in continued[0].policy.state_dict().items():
        th.testing.assert_close(continued[1].policy.state_dict()[key], value, rtol=0, atol=0)
    state_a, state_b = (m.policy.optimizer.state_dict()["state"] for m in continued)
    for index, entry in state_a.items():
        for key, value in entry.items():
            th.testing.assert_close(state_b[index][key], value, rtol=0, atol=0)


#: What every model saved by sb3-options 0.1.0 carries of the keywords removed since: their values that changed nothing
NEUTRAL_ALGORITHM = {"option_diversity_coef": 0.0}
NEUTRAL_POLICY = {"option_value_init": None, "option_value_init_per_input": False, "constant_actions": False}
NEUTRAL_COST = {"relative_to": None, "gap_momentum": 0.9, "gap_scale": 1.0, "gap_updates": 0}


def _saved_as_by_0_1_0(model: OptionCritic, path, algorithm: dict, policy: dict, cost: dict) -> None:
    """Save ``model`` to ``path`` with the removed keywords in its data, as sb3-options 0.1.0 wrote them."""
    import copy

    from stable_baselines3.common.save_util import load_from_zip_file, save_to_zip_file

    model.save(path)
    data, params, variables = load_from_zip_file(path)
    deliberation = copy.deepcopy(data["deliberation"])
    deliberation.__dict__.update(cost)  # pickled from __dict__, as 0.1.0's state was
    data = {**data, **algorithm, "policy_kwargs": {**data["policy_kwargs"], **policy}, "deliberation": deliberation}
    save_to_zip_file(path, data=data, params=params, pytorch_variables=variables)


def test_a_model_saved_by_0_1_0_loads_where_the_removed_keywords_have_their_neutral_values(tmp_path):
    env = make_vec_env("CartPole-v1", n_envs=2, seed=0)
    model = OptionCritic("MlpPolicy", env, seed=0, **KWARGS)
    model.learn(64, callback=DeliberationCostCallback(scale=0.5))
    _saved_as_by_0_1_0(model, tmp_path / "old.zip", NEUTRAL_ALGORITHM, NEUTRAL_POLICY, NEUTRAL_COST)

    loaded = OptionCritic.load(tmp_path / "old.zip", env=env)
    assert "option_diversity_coef" not in vars(loaded) and loaded.policy_kwargs == model.policy_kwargs
    assert vars(loaded.deliberation).keys() == vars(model.deliberation).keys()
    assert loaded.deliberation.config() == model.deliberation.config()
    obs = env.reset()
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])
    loaded.learn(64, callback=DeliberationCostCallback(scale=0.5), reset_num_timesteps=False)  # resumes its kappa
    loaded.save(tmp_path / "again.zip")  # and is saved without them
    from stable_baselines3.common.save_util import load_from_zip_file

    data, _, _ = load_from_zip_file(tmp_path / "again.zip")
    assert "option_diversity_coef" not in data and set(NEUTRAL_POLICY).isdisjoint(data["policy_kwargs"])
    assert set(NEUTRAL_COST).isdisjoint(vars(data["deliberation"]))


@pytest.mark.parametrize(
    "algorithm, policy, cost, named",
    [
        ({"option_diversity_coef": 0.05}, {}, {}, "OptionCritic(option_diversity_coef=0.05)"),
        ({}, {"option_value_init": 1.0}, {}, "OptionCriticPolicy(option_value_init=1.0)"),
        ({}, {"option_value_init_per_input": True}, {}, "OptionCriticPolicy(option_value_init_per_input=True)"),
        ({}, {"constant_actions": True}, {}, "OptionCriticPolicy(constant_actions=True)"),
        ({}, {}, {"relative_to": "option_gap", "gap_scale": 0.03}, "DeliberationCostCallback(relative_to='option_gap')"),
    ],
)
def test_a_model_saved_with_a_removed_keyword_fails_to_load_naming_it(tmp_path, algorithm, policy, cost, named):
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, **KWARGS)
    model.learn(64, callback=DeliberationCostCallback())
    removed = {**NEUTRAL_ALGORITHM, **algorithm}, {**NEUTRAL_POLICY, **policy}, {**NEUTRAL_COST, **cost}
    _saved_as_by_0_1_0(model, tmp_path / "old.zip", *removed)
    release = r", which sb3-options removed after 0\.1\.0: load it with sb3-options 0\.1\.0"
    with pytest.raises(ValueError, match=f"saved with {re.escape(named)}{release}"):
        OptionCritic.load(tmp_path / "old.zip")


def test_a_policy_saved_by_0_1_0_loads_at_the_neutral_values_and_not_at_others(tmp_path):
    from sb3_options.option_critic.policies import OptionCriticPolicy

    policy = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, **KWARGS).policy
    policy.save(tmp_path / "policy.pt")
    saved = th.load(tmp_path / "policy.pt", weights_only=False)
    th.save({**saved, "data": {**saved["data"], **NEUTRAL_POLICY}}, tmp_path / "old.pt")
    loaded = OptionCriticPolicy.load(tmp_path / "old.pt")
    obs = np.zeros((1, 4), dtype=np.float32)
    np.testing.assert_array_equal(loaded.option_values(obs), policy.option_values(obs))
    th.save({**saved, "data": {**saved["data"], **NEUTRAL_POLICY, "constant_actions": True}}, tmp_path / "constant.pt")
    with pytest.raises(ValueError, match=r"OptionCriticPolicy\(constant_actions=True\), which sb3-options removed"):
        OptionCriticPolicy.load(tmp_path / "constant.pt")


def test_building_with_a_removed_keyword_is_a_type_error():
    with pytest.raises(TypeError, match="unexpected keyword argument 'option_diversity_coef'"):
        OptionCritic("MlpPolicy", "CartPole-v1", option_diversity_coef=0.0)
    for keyword, value in NEUTRAL_POLICY.items():  # given, even at the value that changed nothing
        with pytest.raises(TypeError, match=f"unexpected keyword argument '{keyword}': sb3-options removed it after 0.1.0"):
            OptionCritic("MlpPolicy", "CartPole-v1", policy_kwargs={keyword: value})


def test_the_version_is_the_packages():
    from pathlib import Path

    import sb3_options

    pyproject = (Path(__file__).parents[1] / "pyproject.toml").read_text()
    assert re.search(r'^version = "(.*)"$', pyproject, re.MULTILINE).group(1) == sb3_options.__version__ == "0.3.0"
