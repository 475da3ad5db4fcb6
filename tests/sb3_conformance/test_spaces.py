"""
OptionCritic against the cases of Stable-Baselines3 2.9's ``tests/test_spaces.py``: observation spaces (Discrete,
MultiDiscrete, MultiBinary, Box of several shapes and dtypes, Dict) and action spaces (Discrete, Box of any shape,
MultiDiscrete, MultiBinary). As in SB3, a MultiBinary or MultiDiscrete action space of more than one dimension is
refused with a ``TypeError`` naming the space (to be flattened).
"""

from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.spaces.space import Space
from stable_baselines3.common.env_checker import check_env
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.envs import FakeImageEnv
from stable_baselines3.common.evaluation import evaluate_policy

from sb3_options import OptionCritic

BOX_SPACE_FLOAT64 = spaces.Box(low=-1, high=1, shape=(2,), dtype=np.float64)
BOX_SPACE_FLOAT32 = spaces.Box(low=-1, high=1, shape=(2,), dtype=np.float32)
KWARGS = dict(n_steps=32, batch_size=32, n_epochs=1, num_options=2, policy_kwargs=dict(net_arch=[12]))


@dataclass
class DummyEnv(gym.Env):
    observation_space: Space
    action_space: Space

    def step(self, action):
        return self.observation_space.sample(), 0.0, False, False, {}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            super().reset(seed=seed)
            self.observation_space.seed(seed)
        return self.observation_space.sample(), {}


class DummyMultidimensionalAction(DummyEnv):
    def __init__(self):
        super().__init__(BOX_SPACE_FLOAT32, spaces.Box(low=-1, high=1, shape=(2, 2), dtype=np.float32))


class DummyMultiBinary(DummyEnv):
    def __init__(self, n):
        super().__init__(spaces.MultiBinary(n), BOX_SPACE_FLOAT32)


class DummyMultiDiscreteSpace(DummyEnv):
    def __init__(self, nvec):
        super().__init__(spaces.MultiDiscrete(nvec), BOX_SPACE_FLOAT32)


@pytest.mark.parametrize(
    "env", [DummyMultiDiscreteSpace([4, 3]), DummyMultiBinary(8), DummyMultiBinary((3, 2)), DummyMultidimensionalAction()]
)
def test_env(env):
    check_env(env, skip_render_check=True)


@pytest.mark.parametrize(
    "env_factory", [lambda: DummyMultiDiscreteSpace([4, 3]), lambda: DummyMultiBinary(8), lambda: DummyMultiBinary((3, 2))]
)
@pytest.mark.parametrize("action_space", ["box", "discrete"])
def test_identity_spaces(env_factory, action_space):
    """MultiDiscrete and MultiBinary observations, with Box and Discrete actions."""
    env = env_factory()
    if action_space == "discrete":
        env.action_space = spaces.Discrete(4)
    env = gym.wrappers.TimeLimit(env, max_episode_steps=16)

    model = OptionCritic("MlpPolicy", env, gamma=0.5, seed=1, **KWARGS)
    model.learn(total_timesteps=64)
    assert model.num_timesteps == 64
    _, lengths = evaluate_policy(model, env, n_eval_episodes=2, warn=False, return_episode_rewards=True)
    assert lengths == [16, 16]


@pytest.mark.parametrize("env", ["Pendulum-v1", "CartPole-v1"])
def test_action_spaces(env):
    model = OptionCritic("MlpPolicy", env, **KWARGS)
    assert isinstance(model.action_space, (spaces.Box, spaces.Discrete))


# As SB3's policies: action spaces of several dimensions that are not a Box are refused, naming the space
@pytest.mark.parametrize(
    "action_space, match",
    [
        (spaces.MultiBinary([2, 3]), r"MultiBinary.*flatten"),
        (spaces.MultiDiscrete([[3, 2], [2, 2]]), r"MultiDiscrete.*one-dimensional"),
    ],
    ids=["multibinary-2d", "multidiscrete-2d"],
)
def test_unsupported_action_spaces(action_space, match):
    env = DummyEnv(BOX_SPACE_FLOAT32, action_space)
    with pytest.raises(TypeError, match=match):
        OptionCritic("MlpPolicy", env, **KWARGS)


@pytest.mark.parametrize(
    "action_space",
    [
        spaces.Box(low=-1, high=1, shape=(2, 2), dtype=np.float32),
        spaces.Box(low=-1, high=1, shape=(1, 3, 2), dtype=np.float32),
        spaces.MultiDiscrete([3, 2]),
        spaces.MultiBinary(4),
    ],
    ids=["box-2x2", "box-1x3x2", "multidiscrete", "multibinary"],
)
@pytest.mark.parametrize("intra_option", [False, True])
def test_action_spaces_of_several_dimensions(action_space, intra_option):
    # the env asserts that every action it gets has the space's shape and lies in it (the Box after clipping)
    class CheckedEnv(DummyEnv):
        def step(self, action):
            assert np.shape(action) == self.action_space.shape and self.action_space.contains(
                np.asarray(action, dtype=self.action_space.dtype)
            ), action
            return super().step(action)

    env = gym.wrappers.TimeLimit(CheckedEnv(BOX_SPACE_FLOAT32, action_space), max_episode_steps=16)
    keys = dict(intra_option_policies=True, intra_option_values=True, intra_option_clip="own") if intra_option else {}
    model = OptionCritic("MlpPolicy", env, seed=0, **KWARGS, **keys).learn(64)
    actions, options = model.predict(np.zeros((3, 2), dtype=np.float32))
    assert actions.shape == (3, *action_space.shape) and options.shape == (3,)
    _, lengths = evaluate_policy(model, env, n_eval_episodes=2, warn=False, return_episode_rewards=True)
    assert lengths == [16, 16]


def test_discrete_obs_space():
    env = _make_env_safe("Taxi-v3", n_envs=2, seed=0)
    model = OptionCritic("MlpPolicy", env, seed=0, **{**KWARGS, "n_steps": 32, "batch_size": 64})
    model.learn(128)
    assert model.num_timesteps == 128


@pytest.mark.parametrize(
    "obs_space",
    [
        BOX_SPACE_FLOAT32,
        BOX_SPACE_FLOAT64,
        spaces.Dict({"a": BOX_SPACE_FLOAT32, "b": BOX_SPACE_FLOAT32}),
        spaces.Dict({"a": BOX_SPACE_FLOAT32, "b": BOX_SPACE_FLOAT64}),
    ],
)
@pytest.mark.parametrize("action_space", [BOX_SPACE_FLOAT32, BOX_SPACE_FLOAT64])
def test_float64_action_space(obs_space, action_space):
    env = gym.wrappers.TimeLimit(DummyEnv(obs_space, action_space), max_episode_steps=200)
    policy = "MultiInputPolicy" if isinstance(env.observation_space, spaces.Dict) else "MlpPolicy"
    model = OptionCritic(policy, env, seed=0, **KWARGS)
    model.learn(32)
    initial_obs, _ = env.reset(seed=0)
    action, _ = model.predict(initial_obs, deterministic=False)
    assert action.dtype == env.action_space.dtype


@pytest.mark.parametrize(
    "obs_space",
    [
        spaces.Box(-1, 1, shape=(1,), dtype=np.float32),
        spaces.Box(-1, 1, shape=(5,), dtype=np.float32),
        spaces.Box(-1, 1, shape=(3, 4), dtype=np.float32),
        spaces.Box(-1, 1, shape=(2, 3, 2), dtype=np.float64),
        spaces.Box(0, 10, shape=(3,), dtype=np.int64),
    ],
    ids=["1", "5", "3x4", "2x3x2-float64", "int64"],
)
def test_box_observation_shapes(obs_space):
    """Box observations of any shape are flattened by MlpPolicy."""
    env = gym.wrappers.TimeLimit(DummyEnv(obs_space, spaces.Discrete(3)), max_episode_steps=20)
    model = OptionCritic("MlpPolicy", env, seed=0, **KWARGS)
    assert model.policy.features_dim == int(np.prod(obs_space.shape))
    model.learn(32)
    # The buffer is flattened to (n_steps * n_envs, *obs_shape) once train() has read it, as SB3's RolloutBuffer
    assert model.rollout_buffer.observations.shape == (32, *obs_space.shape)
    obs, _ = env.reset(seed=0)
    assert env.action_space.contains(model.predict(obs)[0])


@pytest.mark.parametrize("channel_first", [False, True])
@pytest.mark.parametrize("discrete", [False, True])
def test_image_observations(channel_first, discrete):
    env = FakeImageEnv(screen_height=40, screen_width=40, n_channels=1, discrete=discrete, channel_first=channel_first)
    policy_kwargs = dict(net_arch=[12], features_extractor_kwargs=dict(features_dim=8))
    model = OptionCritic("CnnPolicy", env, seed=0, **{**KWARGS, "policy_kwargs": policy_kwargs})
    model.learn(32)
    assert model.num_timesteps == 32
    obs, _ = env.reset(seed=0)
    assert env.action_space.contains(model.predict(obs, deterministic=True)[0])


@pytest.mark.parametrize("n", [2, 5])
def test_discrete_action_sizes(n):
    env = gym.wrappers.TimeLimit(DummyEnv(BOX_SPACE_FLOAT32, spaces.Discrete(n)), max_episode_steps=20)
    model = OptionCritic("MlpPolicy", env, seed=0, **KWARGS)
    model.learn(32)
    actions = model.rollout_buffer.actions
    assert actions.shape == (32, 1)
    assert set(np.unique(actions).astype(int)) <= set(range(n))


def test_unsupported_observation_space():
    env = DummyEnv(spaces.Tuple([BOX_SPACE_FLOAT32, BOX_SPACE_FLOAT32]), spaces.Discrete(2))
    # PPO raises NotImplementedError from its preprocessing; OptionCritic checks its spaces first
    with pytest.raises(TypeError, match="Tuple"):
        OptionCritic("MlpPolicy", env, **KWARGS)


def _make_env_safe(env_id, **kwargs):
    try:
        return make_vec_env(env_id, **kwargs)
    except gym.error.DeprecatedEnv:
        # Taxi-v3 is deprecated from gymnasium 1.3.0
        fallback_map = {"Taxi-v3": "Taxi-v4"}
        if env_id in fallback_map:
            return make_vec_env(fallback_map[env_id], **kwargs)
        raise
