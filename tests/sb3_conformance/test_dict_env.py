"""
OptionCritic against the on-policy cases of Stable-Baselines3 2.9's ``tests/test_dict_env.py``: MultiInputPolicy on
Dict observations (image + vector + discrete, channel first and last), a goal env, the equivalence of a Dict with one
vector and its flattened Box, several processes, VecFrameStack and VecNormalize on Dict observations, and the errors
for MlpPolicy / CnnPolicy on a Dict and for nested Dicts.

Left out: the off-policy models and the check of VecNormalize's image space (no algorithm involved).
"""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3.common.env_checker import check_env
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.envs import BitFlippingEnv, SimpleMultiObsEnv
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecFrameStack, VecNormalize

from sb3_options import OptionCritic
from sb3_options.common.buffers import DictOptionRolloutBuffer

SMALL = dict(n_steps=32, batch_size=32, n_epochs=1, num_options=2)
SMALL_POLICY = dict(net_arch=[16], features_extractor_kwargs=dict(cnn_output_dim=16))


class DummyDictEnv(gym.Env):
    """Random Dict observations (image, vector, discrete, optionally a nested Dict), zero reward."""

    metadata = {"render_modes": ["human"]}

    def __init__(self, use_discrete_actions=False, channel_last=False, nested_dict_obs=False, vec_only=False):
        super().__init__()
        if use_discrete_actions:
            self.action_space = spaces.Discrete(3)
        else:
            self.action_space = spaces.Box(low=-1, high=1, shape=(2,), dtype=np.float32)
        obs_shape = (36, 36, 1) if channel_last else (1, 36, 36)
        if vec_only:
            # For the comparison with MlpPolicy on the flattened observation
            self.observation_space = spaces.Dict({"vec": spaces.Box(low=-1, high=1, shape=(2,), dtype=np.float32)})
        else:
            self.observation_space = spaces.Dict(
                {
                    "img": spaces.Box(low=0, high=255, shape=obs_shape, dtype=np.uint8),
                    "vec": spaces.Box(low=-1, high=1, shape=(2,), dtype=np.float32),
                    "discrete": spaces.Discrete(4),
                }
            )
        if nested_dict_obs:
            self.observation_space.spaces["nested-dict"] = spaces.Dict({"nested-dict-discrete": spaces.Discrete(4)})

    def seed(self, seed=None):
        if seed is not None:
            self.observation_space.seed(seed)

    def step(self, action):
        return self.observation_space.sample(), 0.0, False, False, {}

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self.observation_space.seed(seed)
        return self.observation_space.sample(), {}

    def render(self):
        pass


@pytest.mark.parametrize("channel_last", [True, False])
@pytest.mark.parametrize("nested_dict_obs", [True, False])
def test_env(channel_last, nested_dict_obs):
    # The env used below is a valid gymnasium env
    env = DummyDictEnv(use_discrete_actions=True, channel_last=channel_last, nested_dict_obs=nested_dict_obs)
    if nested_dict_obs:
        with pytest.warns(UserWarning, match=r"Nested observation spaces are not supported"):
            check_env(env)
    else:
        check_env(env)


@pytest.mark.parametrize("policy", ["MlpPolicy", "CnnPolicy"])
def test_policy_hint(policy):
    # Common mistake: a Dict observation needs MultiInputPolicy
    with pytest.raises(ValueError, match="MultiInputPolicy"):
        OptionCritic(policy, BitFlippingEnv(n_bits=4))


def test_goal_env():
    env = BitFlippingEnv(n_bits=4)
    model = OptionCritic("MultiInputPolicy", env, seed=0, **SMALL).learn(128)
    assert isinstance(model.rollout_buffer, DictOptionRolloutBuffer)
    assert set(model.rollout_buffer.observations) == {"observation", "achieved_goal", "desired_goal"}
    episode_rewards, episode_lengths = evaluate_policy(model, model.get_env(), n_eval_episodes=3, return_episode_rewards=True)
    assert len(episode_rewards) == 3 and all(1 <= length <= 4 for length in episode_lengths)


@pytest.mark.parametrize("use_discrete_actions", [True, False])
def test_consistency(use_discrete_actions):
    """A Dict holding one vector and its flattened Box give the same networks, hence the same actions."""
    dict_env = DummyDictEnv(use_discrete_actions=use_discrete_actions, vec_only=True)
    dict_env.seed(10)
    dict_env = gym.wrappers.TimeLimit(dict_env, 100)
    env = gym.wrappers.FlattenObservation(dict_env)
    obs, _ = dict_env.reset()

    kwargs = dict(gamma=0.5, seed=1, **SMALL, policy_kwargs=dict(net_arch=[8, 8]))
    dict_model = OptionCritic("MultiInputPolicy", dict_env, **kwargs)
    action_before_learning_1, _ = dict_model.predict(obs, deterministic=True)
    dict_model.learn(total_timesteps=64)

    normal_model = OptionCritic("MlpPolicy", env, **kwargs)
    action_before_learning_2, _ = normal_model.predict(obs["vec"], deterministic=True)
    normal_model.learn(total_timesteps=64)

    action_1, _ = dict_model.predict(obs, deterministic=True)
    action_2, _ = normal_model.predict(obs["vec"], deterministic=True)
    assert np.allclose(action_before_learning_1, action_before_learning_2)
    assert np.allclose(action_1, action_2)
    q_1 = dict_model.policy.option_values({"vec": obs["vec"][None]})
    assert np.allclose(q_1, normal_model.policy.option_values(obs["vec"][None]), atol=1e-6)


@pytest.mark.parametrize("use_discrete_actions", [True, False])
@pytest.mark.parametrize("channel_last", [False, True])
def test_dict_spaces(use_discrete_actions, channel_last):
    # 40-step episodes: the run bootstraps truncated episodes from Dict terminal observations
    env = gym.wrappers.TimeLimit(DummyDictEnv(use_discrete_actions=use_discrete_actions, channel_last=channel_last), 40)
    model = OptionCritic("MultiInputPolicy", env, gamma=0.5, seed=1, **SMALL, policy_kwargs=SMALL_POLICY)
    model.learn(total_timesteps=64)
    assert [info["l"] for info in model.ep_info_buffer] == [40]
    # The image went through a CNN (transposed to channel first when it came channel last), the rest was flattened
    extractors = model.policy.features_extractor.extractors
    assert set(extractors) == {"img", "vec", "discrete"}
    assert model.policy.features_dim == 16 + 2 + 4
    assert model.observation_space["img"].shape == (1, 36, 36)
    rewards, lengths = evaluate_policy(model, env, n_eval_episodes=2, warn=False, return_episode_rewards=True)
    assert lengths == [40, 40] and rewards == [0.0, 0.0]


def _make_dict_env():
    return gym.wrappers.TimeLimit(DummyDictEnv(use_discrete_actions=True, channel_last=False), 50)


def test_multiprocessing():
    env = make_vec_env(_make_dict_env, n_envs=2, vec_env_cls=SubprocVecEnv, vec_env_kwargs=dict(start_method="fork"))
    try:
        model = OptionCritic("MultiInputPolicy", env, gamma=0.5, seed=1, **SMALL, policy_kwargs=SMALL_POLICY)
        model.learn(total_timesteps=128)
        assert model.num_timesteps == 128
        assert model.rollout_buffer.observations["img"].shape == (2 * 32, 1, 36, 36)  # flattened for the updates
        # 64 steps in each env of 50-step episodes: each env finished one, reported through the pipes
        assert [info["l"] for info in model.ep_info_buffer] == [50, 50]
    finally:
        env.close()


@pytest.mark.parametrize("use_discrete_actions", [True, False])
@pytest.mark.parametrize("channel_last", [False, True])
def test_dict_vec_framestack(use_discrete_actions, channel_last):
    channels_order = {"vec": None, "img": "last" if channel_last else "first"}
    env = DummyVecEnv(
        [lambda: SimpleMultiObsEnv(random_start=True, discrete_actions=use_discrete_actions, channel_last=channel_last)]
    )
    env = VecFrameStack(env, n_stack=3, channels_order=channels_order)
    policy_kwargs = dict(net_arch=[8], features_extractor_kwargs=dict(cnn_output_dim=8))
    model = OptionCritic("MultiInputPolicy", env, gamma=0.5, seed=1, **SMALL, policy_kwargs=policy_kwargs)
    model.learn(total_timesteps=64)
    # Three frames of each key reached the policy (the image channel first)
    assert model.observation_space["vec"].shape == (15,)
    assert model.observation_space["img"].shape == (3, 64, 64)
    assert model.rollout_buffer.observations["vec"].shape == (32, 15)  # flattened for the updates
    evaluate_policy(model, env, n_eval_episodes=2, warn=False)


@pytest.mark.parametrize("use_discrete_actions", [True, False])
def test_vec_normalize(use_discrete_actions):
    env = DummyVecEnv([lambda: gym.wrappers.TimeLimit(DummyDictEnv(use_discrete_actions=use_discrete_actions), 40)])
    env = VecNormalize(env, norm_obs_keys=["vec"])
    model = OptionCritic("MultiInputPolicy", env, gamma=0.5, seed=1, **SMALL, policy_kwargs=SMALL_POLICY)
    model.learn(total_timesteps=64)
    assert model.get_vec_normalize_env() is env
    # Only "vec" was normalised: its statistics grew, the image stayed uint8 for the CNN
    assert set(env.obs_rms) == {"vec"} and env.obs_rms["vec"].count > 64
    assert model.rollout_buffer.observations["img"].max() > 1.0
    evaluate_policy(model, env, n_eval_episodes=2, warn=False)


def test_dict_nested():
    # Nested Dict observation spaces are refused with a clear error
    with pytest.raises(NotImplementedError):
        OptionCritic("MultiInputPolicy", DummyDictEnv(nested_dict_obs=True), seed=1)
    with pytest.raises(NotImplementedError):
        DummyVecEnv([lambda: DummyDictEnv(nested_dict_obs=True)])
