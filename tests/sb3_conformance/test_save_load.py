"""
OptionCritic against the cases of Stable-Baselines3 2.9's ``tests/test_save_load.py`` (on-policy cases only).

The replay-buffer, SAC entropy-coefficient, DQN q-net / target-network and gSDE cases have no on-policy counterpart
and are left out, as are the tests of ``save_util.open_path`` alone, which do not involve an algorithm.
"""

import base64
import io
import json
import tempfile
import warnings
import zipfile
from collections import OrderedDict
from copy import deepcopy

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.envs import FakeImageEnv, IdentityEnv, IdentityEnvBox
from stable_baselines3.common.utils import ConstantSchedule, FloatSchedule, get_device
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_options import OptionCritic
from sb3_options.option_critic.policies import OptionCriticCnnPolicy, OptionCriticPolicy

KWARGS = dict(n_steps=32, batch_size=32, n_epochs=1, num_options=2, learning_rate=1e-3)
ENVS = {"box": lambda: IdentityEnvBox(-10, 10), "discrete": lambda: IdentityEnv(10)}


def _observations(env: DummyVecEnv, n: int = 10) -> np.ndarray:
    env.reset()
    return np.concatenate([env.step([env.action_space.sample()])[0] for _ in range(n)], axis=0)


def _assert_same_policy_params(expected: dict, actual: dict) -> None:
    assert expected.keys() == actual.keys()
    for key in expected:
        th.testing.assert_close(expected[key].cpu(), actual[key].cpu(), rtol=0, atol=0)


@pytest.mark.parametrize("action_space", ["box", "discrete"])
def test_save_load(tmp_path, action_space):
    """save / load, get_parameters / set_parameters and their error cases."""
    env = DummyVecEnv([ENVS[action_space]])
    model = OptionCritic("MlpPolicy", env, policy_kwargs=dict(net_arch=[16]), seed=0, verbose=1, **KWARGS)
    model.learn(total_timesteps=64)
    observations = _observations(env)

    original_params = deepcopy(model.get_parameters())
    assert set(original_params) == {"policy", "policy.optimizer"}

    # An object the model does not have
    invalid_object_params = deepcopy(original_params)
    invalid_object_params["I_should_not_be_a_valid_object"] = "and_I_am_an_invalid_tensor"
    with pytest.raises(ValueError):
        model.set_parameters(invalid_object_params, exact_match=True)
    with pytest.raises(ValueError):
        model.set_parameters(invalid_object_params, exact_match=False)

    # A missing object, caught by exact_match
    missing_object_params = dict(list(original_params.items())[:-1])
    with pytest.raises(ValueError):
        model.set_parameters(missing_object_params, exact_match=True)

    # A tensor missing inside a state-dict, caught by torch's strict load_state_dict
    missing_tensor_params = {name: dict(list(params.items())[:-1]) for name, params in original_params.items()}
    with pytest.raises(RuntimeError):
        model.set_parameters(missing_tensor_params, exact_match=True)

    # Random values for every policy tensor but the last one of the state-dict (optimizer left as it is)
    random_params = {}
    for name, params in original_params.items():
        if "optim" in name:
            random_params[name] = params
        else:
            random_params[name] = OrderedDict((key, th.rand_like(value)) for key, value in list(params.items())[:-1])
    model.set_parameters(random_params, exact_match=False)
    new_params = model.get_parameters()
    last_key = list(original_params["policy"])[-1]
    for key, value in original_params["policy"].items():
        if key == last_key:
            assert th.allclose(value, new_params["policy"][key]), "Parameter changed although it was not loaded"
        else:
            assert not th.allclose(value, new_params["policy"][key]), f"Parameter {key} did not change"

    params = deepcopy(new_params)
    selected_actions, selected_options = model.predict(observations, deterministic=True)
    model.save(tmp_path / "test_save.zip")
    del model

    # "cuda" falls back to the CPU where there is no GPU, as get_device does
    for device in ["auto", "cpu", "cuda"]:
        model = OptionCritic.load(str(tmp_path / "test_save.zip"), env=env, device=device)
        assert model.device.type == get_device(device).type
        assert model.policy.device.type == get_device(device).type
        loaded_params = model.get_parameters()
        for tensor in loaded_params["policy"].values():
            assert tensor.device.type == get_device(device).type
        _assert_same_policy_params(params["policy"], loaded_params["policy"])

        new_actions, new_options = model.predict(observations, deterministic=True)
        assert np.allclose(selected_actions, new_actions, 1e-4)
        np.testing.assert_array_equal(selected_options, new_options)
        model.learn(total_timesteps=32)
        del model


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_save_load_compiled_policy(tmp_path):
    """Loading after compiling the policy (GH#2137): the saved keys must not gain an ``_orig_mod.`` prefix."""
    model = OptionCritic("MlpPolicy", DummyVecEnv([ENVS["box"]]), policy_kwargs=dict(net_arch=[16]), **KWARGS)
    params = deepcopy(model.get_parameters()["policy"])
    model.save(tmp_path / "test_save.zip")
    model = OptionCritic.load(tmp_path / "test_save.zip")
    model.policy = th.compile(model.policy)
    model.save(tmp_path / "test_save.zip")
    reloaded = OptionCritic.load(tmp_path / "test_save.zip")
    _assert_same_policy_params(params, reloaded.get_parameters()["policy"])


def test_set_env(tmp_path):
    env = DummyVecEnv([ENVS["box"]])
    env2 = DummyVecEnv([ENVS["box"]])
    env3 = ENVS["box"]()
    env4 = DummyVecEnv([ENVS["box"] for _ in range(2)])

    model = OptionCritic("MlpPolicy", env, policy_kwargs=dict(net_arch=[16]), seed=0, **KWARGS)
    model.learn(total_timesteps=32)

    model.set_env(env2, force_reset=True)
    # The last observation is discarded
    assert model._last_obs is None
    model.learn(total_timesteps=32, reset_num_timesteps=True)
    assert model.num_timesteps == 32

    # A gym.Env gets wrapped
    model.set_env(env3)
    model.learn(total_timesteps=32)

    # set_env keeps the number of envs
    with pytest.raises(AssertionError):
        model.set_env(env4)

    model.set_env(model.get_env(), force_reset=False)
    assert model._last_obs is not None
    model.learn(total_timesteps=32, reset_num_timesteps=False)
    assert model.num_timesteps == 2 * 32

    current_env = model.get_env()
    model.save(tmp_path / "test_save.zip")
    del model
    # The env kept its state: no reset, and the timestep counter goes on
    model = OptionCritic.load(tmp_path / "test_save.zip", env=current_env, force_reset=False)
    assert model._last_obs is not None
    model.learn(total_timesteps=32, reset_num_timesteps=False)
    assert model.num_timesteps == 3 * 32

    del model
    # Another env: reset, but the timestep counter is kept
    model = OptionCritic.load(tmp_path / "test_save.zip", env=env3, force_reset=True)
    assert model._last_obs is None
    model.learn(total_timesteps=32, reset_num_timesteps=False)
    assert model.num_timesteps == 3 * 32

    del model
    # Another number of envs
    model = OptionCritic.load(tmp_path / "test_save.zip", env=env4)
    assert model.n_envs == 2
    model.learn(total_timesteps=64)
    assert model.num_timesteps == 64


def test_exclude_include_saved_params(tmp_path):
    env = DummyVecEnv([ENVS["box"]])
    # verbose=2 is not the default
    model = OptionCritic("MlpPolicy", env, policy_kwargs=dict(net_arch=[16]), verbose=2, **KWARGS)

    model.save(tmp_path / "test_save", exclude=["verbose"])
    del model
    model = OptionCritic.load(str(tmp_path / "test_save.zip"))
    assert model.verbose != 2

    model.verbose = 2
    # include has priority over exclude
    model.save(tmp_path / "test_save", exclude=["verbose"], include=["verbose"])
    del model
    custom_objects = dict(learning_rate=2e-5, dummy=1.0)
    model = OptionCritic.load(str(tmp_path / "test_save.zip"), custom_objects=custom_objects, print_system_info=True)
    assert model.verbose == 2
    assert model.learning_rate == custom_objects["learning_rate"]
    # Only attributes that exist are replaced
    assert not hasattr(model, "dummy")


def test_save_load_env_cnn(tmp_path):
    """Loading with an env that needs a CnnPolicy (wrapping and observation-space check)."""
    env = FakeImageEnv(screen_height=40, screen_width=40, n_channels=2, discrete=False)
    kwargs = dict(policy_kwargs=dict(net_arch=[16], features_extractor_kwargs=dict(features_dim=16)), **KWARGS)
    model = OptionCritic("CnnPolicy", env, seed=0, **kwargs).learn(32)
    model.save(tmp_path / "test_save")
    loaded = OptionCritic.load(str(tmp_path / "test_save.zip"), env=env, **kwargs)
    assert isinstance(loaded.policy, OptionCriticCnnPolicy)
    loaded.learn(32)
    assert loaded.num_timesteps == 32


def test_load_env_none_and_another_env(tmp_path):
    env = DummyVecEnv([lambda: gym.make("Pendulum-v1")])
    model = OptionCritic("MlpPolicy", env, policy_kwargs=dict(net_arch=[16]), seed=0, **KWARGS)
    model.learn(32)
    obs = env.reset()
    actions, options = model.predict(obs, deterministic=True)
    model.save(tmp_path / "model.zip")

    # Without an env: enough to predict
    loaded = OptionCritic.load(tmp_path / "model.zip")
    assert loaded.get_env() is None
    loaded_actions, loaded_options = loaded.predict(obs, deterministic=True)
    np.testing.assert_allclose(actions, loaded_actions)
    np.testing.assert_array_equal(options, loaded_options)
    # An env set later is used for learning
    loaded.set_env(env)
    loaded.learn(32, reset_num_timesteps=False)
    assert loaded.num_timesteps == 64

    # An env whose spaces differ is refused
    with pytest.raises(ValueError, match="Observation spaces do not match"):
        OptionCritic.load(tmp_path / "model.zip", env=gym.make("CartPole-v1"))
    # As are policy_kwargs other than the stored ones
    with pytest.raises(ValueError, match="policy kwargs do not equal"):
        OptionCritic.load(tmp_path / "model.zip", policy_kwargs=dict(net_arch=[32]))


def test_save_load_file_like(tmp_path):
    env = DummyVecEnv([ENVS["discrete"]])
    model = OptionCritic("MlpPolicy", env, policy_kwargs=dict(net_arch=[16]), seed=0, **KWARGS).learn(32)
    observations = _observations(env)
    actions, _ = model.predict(observations, deterministic=True)

    buffer = io.BytesIO()
    model.save(buffer)
    assert not buffer.closed and buffer.tell() > 0
    buffer.seek(0)
    loaded = OptionCritic.load(buffer, device="cpu")
    _assert_same_policy_params(model.get_parameters()["policy"], loaded.get_parameters()["policy"])
    np.testing.assert_array_equal(actions, loaded.predict(observations, deterministic=True)[0])

    policy_buffer = io.BytesIO()
    model.policy.save(policy_buffer)
    policy_buffer.seek(0)
    policy = OptionCriticPolicy.load(policy_buffer, device="cpu")
    np.testing.assert_array_equal(actions, policy.predict(observations, deterministic=True)[0])


@pytest.mark.parametrize("policy_str, env_name", [("MlpPolicy", "box"), ("MlpPolicy", "discrete"), ("CnnPolicy", "image")])
def test_save_load_policy(tmp_path, policy_str, env_name):
    """Saving and loading the policy alone."""
    kwargs = dict(policy_kwargs=dict(net_arch=[16]), **KWARGS)
    if env_name == "image":
        kwargs["policy_kwargs"]["features_extractor_kwargs"] = dict(features_dim=16)
        env = DummyVecEnv([lambda: FakeImageEnv(screen_height=40, screen_width=40, n_channels=2, discrete=False)])
    else:
        env = DummyVecEnv([ENVS[env_name]])
    model = OptionCritic(policy_str, env, seed=0, verbose=1, **kwargs)
    model.learn(total_timesteps=32)
    observations = _observations(env)

    policy = model.policy
    policy_class = policy.__class__
    params = deepcopy(policy.state_dict())
    policy.load_state_dict({name: th.rand_like(param) for name, param in params.items()})
    new_params = policy.state_dict()
    for key in params:
        assert not th.allclose(params[key], new_params[key]), f"Parameter {key} did not change"
    params = deepcopy(new_params)

    selected_actions, selected_options = policy.predict(observations, deterministic=True)
    policy.save(tmp_path / "policy.pkl")
    del policy

    policy = policy_class.load(tmp_path / "policy.pkl")
    assert type(policy) is policy_class
    _assert_same_policy_params(params, policy.state_dict())
    new_actions, new_options = policy.predict(observations, deterministic=True)
    assert np.allclose(selected_actions, new_actions, 1e-4)
    np.testing.assert_array_equal(selected_options, new_options)


def test_set_parameters_from_a_saved_file(tmp_path):
    """set_parameters takes the path of a saved model (or a file object) as well as a dict, in place."""
    env = DummyVecEnv([ENVS["discrete"]])
    trained = OptionCritic("MlpPolicy", env, policy_kwargs=dict(net_arch=[16]), seed=0, **KWARGS).learn(64)
    trained.save(tmp_path / "trained.zip")
    observations = _observations(env)
    expected_actions, expected_options = trained.predict(observations, deterministic=True)

    for source in (
        tmp_path / "trained.zip",
        str(tmp_path / "trained.zip"),
        io.BytesIO((tmp_path / "trained.zip").read_bytes()),
    ):
        fresh = OptionCritic("MlpPolicy", env, policy_kwargs=dict(net_arch=[16]), seed=1, **KWARGS)
        policy = fresh.policy
        fresh.set_parameters(source, exact_match=True)
        assert fresh.policy is policy
        _assert_same_policy_params(trained.get_parameters()["policy"], fresh.get_parameters()["policy"])
        actions, options = fresh.predict(observations, deterministic=True)
        np.testing.assert_array_equal(expected_actions, actions)
        np.testing.assert_array_equal(expected_options, options)

    # The parameters of a model built for other spaces do not fit
    OptionCritic("MlpPolicy", DummyVecEnv([ENVS["box"]]), policy_kwargs=dict(net_arch=[16]), **KWARGS).save(tmp_path / "box")
    with pytest.raises(RuntimeError, match="size mismatch"):
        fresh.set_parameters(tmp_path / "box.zip", exact_match=True)


def test_load_with_missing_or_unexpected_keys(tmp_path):
    """Policy state-dicts that do not match the policy are refused, with torch's missing / unexpected keys."""
    model = OptionCritic("MlpPolicy", DummyVecEnv([ENVS["box"]]), policy_kwargs=dict(net_arch=[16]), **KWARGS)
    params = model.get_parameters()

    unexpected = deepcopy(params)
    unexpected["policy"]["not_a_parameter"] = th.zeros(1)
    with pytest.raises(RuntimeError, match="Unexpected key"):
        model.set_parameters(unexpected, exact_match=True)
    missing = deepcopy(params)
    del missing["policy"]["action_net.weight"]
    with pytest.raises(RuntimeError, match="Missing key"):
        model.set_parameters(missing, exact_match=True)
    # Without exact_match, the keys given are loaded and the others kept
    before = deepcopy(model.policy.action_net.weight)
    missing["policy"]["action_net.bias"] = th.ones_like(missing["policy"]["action_net.bias"])
    model.set_parameters(missing, exact_match=False)
    assert th.equal(model.policy.action_net.weight, before)
    assert th.equal(model.policy.action_net.bias, th.ones_like(model.policy.action_net.bias))

    # A saved model whose policy has a tensor more than the rebuilt one does not load silently
    model.policy.register_buffer("extra_buffer", th.zeros(3))
    model.save(tmp_path / "extra.zip")
    with pytest.raises(RuntimeError, match="Unexpected key"):
        OptionCritic.load(tmp_path / "extra.zip")


def test_load_invalid_object(tmp_path):
    """A stored object that cannot be deserialized gives a warning that names custom_objects (GH#1122)."""
    path = tmp_path / "option_critic_pendulum.zip"
    OptionCritic("MlpPolicy", "Pendulum-v1", n_steps=32, batch_size=32, learning_rate=lambda _: 1.0).save(path)

    with zipfile.ZipFile(path, mode="r") as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    json_data = json.loads(members["data"].decode())
    serialization = json_data["learning_rate"][":serialized:"]
    corrupted = base64.b64decode(serialization.encode()).replace(b"CodeType", b"CodeTyps")
    json_data["learning_rate"][":serialized:"] = base64.b64encode(corrupted).decode()
    members["data"] = json.dumps(json_data, indent=4).encode()
    with zipfile.ZipFile(path, mode="w") as archive:
        for name, content in members.items():
            archive.writestr(name, content)

    with pytest.warns(UserWarning, match=r"custom_objects"):
        OptionCritic.load(path)
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        loaded = OptionCritic.load(path, custom_objects=dict(learning_rate=lambda _: 1.0))
    assert len(record) == 0, [str(warning.message) for warning in record]
    assert loaded.learning_rate(0.5) == 1.0


@pytest.mark.filterwarnings("error")
def test_no_resource_warning(tmp_path):
    """Files opened by save / load are closed, file objects passed in are left open (GH#1751)."""
    kwargs = dict(n_steps=32, batch_size=32, device="cpu")
    OptionCritic("MlpPolicy", "CartPole-v1", **kwargs).save(tmp_path / "cartpole")
    OptionCritic.load(tmp_path / "cartpole", device="cpu")

    OptionCritic("MlpPolicy", "CartPole-v1", **kwargs).save(str(tmp_path / "cartpole"))
    OptionCritic.load(str(tmp_path / "cartpole"), device="cpu")

    with tempfile.TemporaryFile() as fp:
        OptionCritic("MlpPolicy", "CartPole-v1", **kwargs).save(fp)
        fp.seek(0)
        OptionCritic.load(fp, device="cpu")
        assert not fp.closed


def test_cast_lr_schedule(tmp_path):
    """The learning-rate schedule returns Python floats, before and after loading (GH#1900)."""
    model = OptionCritic("MlpPolicy", "Pendulum-v1", n_steps=32, batch_size=32, learning_rate=lambda t: t * np.sin(1.0))
    assert type(model.lr_schedule(1.0)) is float
    assert np.allclose(model.lr_schedule(0.5), 0.5 * np.sin(1.0))
    model.save(tmp_path / "model.zip")
    model = OptionCritic.load(tmp_path / "model.zip")
    assert type(model.lr_schedule(1.0)) is float
    assert np.allclose(model.lr_schedule(0.5), 0.5 * np.sin(1.0))


def test_save_load_net_arch_none(tmp_path):
    """net_arch=None is replaced by the default architecture, which is what gets saved (GH#1928)."""
    OptionCritic("MlpPolicy", "CartPole-v1", n_steps=32, batch_size=32, policy_kwargs=dict(net_arch=None)).save(
        tmp_path / "model.zip"
    )
    model = OptionCritic.load(tmp_path / "model.zip")
    assert model.policy.net_arch is not None


def test_save_load_backward_compatible(tmp_path):
    """Lambda schedules survive save / load (GH#2115)."""
    env = DummyVecEnv([lambda: IdentityEnvBox(-1, 1)])
    model = OptionCritic(
        "MlpPolicy",
        env,
        n_steps=32,
        batch_size=32,
        learning_rate=lambda _: 0.001,
        clip_range=lambda _: 0.3,
        epsilon=lambda _: 0.1,
    )
    model.learn(total_timesteps=64)
    model.save(tmp_path / "test_schedule_safe.zip")

    model = OptionCritic.load(tmp_path / "test_schedule_safe.zip", env=env)
    assert model.learning_rate(0) == 0.001
    assert model.learning_rate.__name__ == "<lambda>"
    assert isinstance(model.clip_range, FloatSchedule)
    assert model.clip_range.value_schedule(0) == 0.3
    assert isinstance(model.epsilon, FloatSchedule)
    assert model.epsilon.value_schedule(0) == 0.1


def test_save_load_clip_range_portable(tmp_path):
    """Constant schedules are ConstantSchedule objects, not lambda closures, before and after loading (GH#2115)."""
    env = DummyVecEnv([lambda: IdentityEnvBox(-1, 1)])
    model = OptionCritic("MlpPolicy", env, n_epochs=1, n_steps=32, batch_size=32)
    model.learn(total_timesteps=64)

    for current in (model, None):
        if current is None:
            model.save(tmp_path / "test_schedule_safe.zip")
            current = OptionCritic.load(tmp_path / "test_schedule_safe.zip", env=env)
        assert isinstance(current.clip_range, FloatSchedule)
        assert isinstance(current.clip_range.value_schedule, ConstantSchedule)
        assert current.clip_range.value_schedule.val == 0.2
        assert isinstance(current.epsilon, FloatSchedule)
        assert isinstance(current.epsilon.value_schedule, ConstantSchedule)
        assert current.epsilon.value_schedule.val == 0.05
