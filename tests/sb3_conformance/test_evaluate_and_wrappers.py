"""
OptionCritic against the cases of Stable-Baselines3 2.9 that run an algorithm through ``evaluate_policy`` and the
VecEnv wrappers: ``tests/test_utils.py`` (the automatic Monitor wrap, ``evaluate_policy`` with
``return_episode_rewards``, a callback, the ``warn`` flag, Monitor-wrapped and unwrapped envs, several eval envs),
``tests/test_vec_normalize.py`` (training on VecNormalize, its statistics saved and loaded with the model, ``set_env``
and ``get_vec_normalize_env``), ``tests/test_vec_monitor.py`` (VecMonitor: no Monitor warning), ``tests/test_vec_envs.py``
(VecFrameStack; DummyVecEnv and SubprocVecEnv with the ``fork`` and ``forkserver`` start methods) and
``tests/test_vec_check_nan.py`` (VecCheckNan around training).

Left out: the cases of those files that involve no algorithm (the wrappers on their own, the running statistics,
``make_atari_env``), HER and the off-policy normalisation, and the video recorder.
"""

import multiprocessing
import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import (
    DummyVecEnv,
    SubprocVecEnv,
    VecCheckNan,
    VecFrameStack,
    VecMonitor,
    VecNormalize,
    unwrap_vec_normalize,
)

from sb3_options import OptionCritic

SMALL = dict(n_steps=32, batch_size=32, n_epochs=1, num_options=2, policy_kwargs=dict(net_arch=[16]))


class ZeroRewardWrapper(gym.RewardWrapper):
    def reward(self, reward):
        return reward * 0


class AlwaysDoneWrapper(gym.Wrapper):
    """Pretends that every step ends an episode (the Monitor underneath knows better)."""

    def __init__(self, env):
        super().__init__(env)
        self.last_obs = None
        self.needs_reset = True

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.needs_reset = terminated or truncated
        self.last_obs = obs
        return obs, reward, True, truncated, info

    def reset(self, **kwargs):
        info = {}
        if self.needs_reset:
            obs, info = self.env.reset(**kwargs)
            self.last_obs = obs
            self.needs_reset = False
        return self.last_obs, info


class NanAfterEnv(gym.Env):
    """A one-dimensional observation that turns NaN at the given step."""

    def __init__(self, nan_step: int = 20):
        super().__init__()
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(1,), dtype=np.float32)
        self.action_space = spaces.Discrete(2)
        self.nan_step = nan_step
        self.steps = 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return np.zeros(1, dtype=np.float32), {}

    def step(self, action):
        self.steps += 1
        value = np.nan if self.steps >= self.nan_step else float(action)
        return np.full(1, value, dtype=np.float32), 0.0, False, self.steps % 10 == 0, {}


def test_env_auto_monitor_wrap():
    env = gym.make("Pendulum-v1")
    assert OptionCritic("MlpPolicy", env).env.env_is_wrapped(Monitor)[0] is True
    assert OptionCritic("MlpPolicy", Monitor(env)).env.env_is_wrapped(Monitor)[0] is True
    assert OptionCritic("MlpPolicy", "Pendulum-v1").env.env_is_wrapped(Monitor)[0] is True


@pytest.mark.parametrize("direct_policy", [False, True])
def test_evaluate_policy(direct_policy):
    n_steps_per_episode, n_eval_episodes = 50, 2
    model = OptionCritic("MlpPolicy", gym.make("Pendulum-v1", max_episode_steps=n_steps_per_episode), seed=0, **SMALL)
    policy = model.policy if direct_policy else model
    calls = []

    def dummy_callback(locals_, _globals):
        calls.append(1)
        assert "observations" in locals_ and "new_observations" in locals_
        assert locals_["new_observations"] is not locals_["observations"]
        assert not np.allclose(locals_["new_observations"], locals_["observations"])
        # The state evaluate_policy carries between steps is the option in force in each env
        states = locals_["states"]
        assert states.shape == (1,) and 0 <= states[0] < model.num_options

    _, episode_lengths = evaluate_policy(
        policy,
        model.get_env(),
        n_eval_episodes,
        deterministic=True,
        render=False,
        callback=dummy_callback,
        reward_threshold=None,
        return_episode_rewards=True,
    )
    assert episode_lengths == [n_steps_per_episode] * n_eval_episodes
    assert len(calls) == n_steps_per_episode * n_eval_episodes

    # Reaching a mean reward of zero is impossible with the Pendulum env
    with pytest.raises(AssertionError, match="Mean reward below threshold"):
        evaluate_policy(policy, model.get_env(), n_eval_episodes, reward_threshold=0.0)

    episode_rewards, _ = evaluate_policy(policy, model.get_env(), n_eval_episodes, return_episode_rewards=True)
    assert len(episode_rewards) == n_eval_episodes and all(reward < 0 for reward in episode_rewards)
    mean_reward, std_reward = evaluate_policy(policy, model.get_env(), n_eval_episodes)
    assert mean_reward < 0 and std_reward >= 0

    # A warning when the env has no Monitor, none with warn=False
    eval_env = gym.make("Pendulum-v1", max_episode_steps=n_steps_per_episode)
    with pytest.warns(UserWarning, match="Monitor"):
        evaluate_policy(policy, eval_env, n_eval_episodes)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        evaluate_policy(policy, eval_env, n_eval_episodes, warn=False)


@pytest.mark.parametrize("n_envs", [1, 2, 5, 7])
def test_evaluate_vector_env(n_envs):
    # The number of episodes evaluated is the one asked for, whatever the number of envs
    n_eval_episodes = 6
    env = make_vec_env("CartPole-v1", n_envs, seed=0)
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, **SMALL)
    dones = []

    def count_callback(locals_, _globals):
        if locals_["done"]:
            dones.append(locals_["i"])

    episode_rewards, episode_lengths = evaluate_policy(
        model, env, n_eval_episodes, callback=count_callback, return_episode_rewards=True
    )
    assert len(dones) == n_eval_episodes == len(episode_rewards)
    # Each env contributes its share: (n_eval_episodes + i) // n_envs episodes
    assert sorted(dones) == sorted(i for i in range(n_envs) for _ in range((n_eval_episodes + i) // n_envs))
    assert episode_rewards == [float(length) for length in episode_lengths]  # CartPole: one point per step


@pytest.mark.parametrize("vec_env_class", [None, DummyVecEnv, SubprocVecEnv])
def test_evaluate_policy_monitors(vec_env_class):
    n_eval_episodes, n_envs, env_id = 3, 2, "CartPole-v1"
    model = OptionCritic("MlpPolicy", env_id, seed=0, **{**SMALL, "policy_kwargs": dict(net_arch=[])})

    def make_eval_env(with_monitor, wrapper_class=gym.Wrapper):
        # With or without a Monitor at the root, and another wrapper above it
        if vec_env_class is None:
            env = gym.make(env_id)
            if with_monitor:
                env = Monitor(env)
            return wrapper_class(env)
        if with_monitor:
            env_fns = [lambda: wrapper_class(Monitor(gym.make(env_id)))] * n_envs
        else:
            env_fns = [lambda: wrapper_class(gym.make(env_id))] * n_envs
        if vec_env_class is SubprocVecEnv:
            return SubprocVecEnv(env_fns, start_method="fork")
        return vec_env_class(env_fns)

    def evaluate(with_monitor, wrapper_class=gym.Wrapper, **kwargs):
        eval_env = make_eval_env(with_monitor, wrapper_class)
        try:
            with np.errstate(all="raise"):  # as SB3's np.seterr(all="raise"): no floating-point error on the way
                return evaluate_policy(model, eval_env, n_eval_episodes, return_episode_rewards=True, **kwargs)
        finally:
            eval_env.close()

    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        rewards, lengths = evaluate(with_monitor=True)
    assert len(rewards) == n_eval_episodes and rewards == [float(length) for length in lengths]
    # A warning without Monitor
    with pytest.warns(UserWarning, match="Monitor"):
        evaluate(with_monitor=False)

    # Without Monitor, the wrapper's zero rewards are what is counted; with it, the true ones
    rewards, _ = evaluate(with_monitor=False, wrapper_class=ZeroRewardWrapper, warn=False)
    assert rewards == [0.0] * n_eval_episodes, "ZeroRewardWrapper wrapper for testing did not work"
    rewards, _ = evaluate(with_monitor=True, wrapper_class=ZeroRewardWrapper)
    assert all(reward > 0.0 for reward in rewards), "evaluate_policy did not get reward from Monitor"

    # The same for the ends of episodes: the wrapper's one-step episodes, or the Monitor's true ones
    _, lengths = evaluate(with_monitor=False, wrapper_class=AlwaysDoneWrapper, warn=False)
    assert lengths == [1] * n_eval_episodes, "AlwaysDoneWrapper did not fix episode lengths to one"
    _, lengths = evaluate(with_monitor=True, wrapper_class=AlwaysDoneWrapper)
    assert all(length > 1 for length in lengths), "evaluate_policy did not get episode lengths from Monitor"


def test_vec_normalize_training_and_save_load(tmp_path):
    env = VecNormalize(make_vec_env("Pendulum-v1", n_envs=2, seed=0), norm_obs=True, norm_reward=True, clip_obs=10.0)
    model = OptionCritic("MlpPolicy", env, seed=0, **SMALL)
    assert model.get_vec_normalize_env() is env
    model.learn(128)
    # The policy saw normalised observations and rewards (Pendulum's raw rewards reach -16)
    assert env.obs_rms.count > 128 and env.ret_rms.count > 0
    assert np.abs(env.get_original_reward()).max() > 1.0 >= np.abs(env.normalize_reward(env.get_original_reward())).max()
    assert np.abs(model.rollout_buffer.observations).max() <= 10.0

    model.save(tmp_path / "model")
    env.save(tmp_path / "vec_normalize.pkl")
    eval_env = VecNormalize.load(str(tmp_path / "vec_normalize.pkl"), make_vec_env("Pendulum-v1", n_envs=2, seed=1))
    eval_env.training, eval_env.norm_reward = False, False
    loaded = OptionCritic.load(tmp_path / "model", env=eval_env)
    assert loaded.get_vec_normalize_env() is eval_env
    for attr in ("mean", "var", "count"):
        assert np.allclose(getattr(eval_env.obs_rms, attr), getattr(env.obs_rms, attr))
        assert np.allclose(getattr(eval_env.ret_rms, attr), getattr(env.ret_rms, attr))
    # Same statistics and weights: the same actions on the same raw observations
    raw_obs = env.get_original_obs()
    assert np.allclose(eval_env.normalize_obs(raw_obs), env.normalize_obs(raw_obs))
    assert np.allclose(
        model.predict(env.normalize_obs(raw_obs), deterministic=True)[0],
        loaded.predict(eval_env.normalize_obs(raw_obs), deterministic=True)[0],
    )
    # The statistics stay put while evaluating (training=False)
    count = eval_env.obs_rms.count
    evaluate_policy(loaded, eval_env, n_eval_episodes=2, warn=False)
    assert eval_env.obs_rms.count == count


def test_vec_normalize_set_env():
    # As test_offpolicy_normalization, for an on-policy model: get_vec_normalize_env follows set_env
    env = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]), clip_obs=10.0, clip_reward=10.0)
    eval_env = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]), training=False, norm_reward=False)
    model = OptionCritic("MlpPolicy", env, seed=0, **SMALL)
    assert model.get_vec_normalize_env() is env
    model.set_env(eval_env)
    assert model.get_vec_normalize_env() is eval_env
    model.learn(total_timesteps=10)
    assert eval_env.obs_rms.count == 1e-4  # training=False: untouched
    model.set_env(env)
    model.learn(total_timesteps=64)
    assert isinstance(model.get_vec_normalize_env(), VecNormalize) and env.obs_rms.count > 64
    # Under another wrapper, it is still found
    stacked = VecFrameStack(VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")])), 1)
    assert isinstance(unwrap_vec_normalize(stacked), VecNormalize)
    assert OptionCritic("MlpPolicy", stacked).get_vec_normalize_env() is unwrap_vec_normalize(stacked)


def test_vec_frame_stack(tmp_path):
    env = VecFrameStack(make_vec_env("CartPole-v1", n_envs=2, seed=0), n_stack=4)
    model = OptionCritic("MlpPolicy", env, seed=0, **SMALL)
    assert model.observation_space.shape == (16,)
    model.learn(128)
    obs = env.reset()
    # The last frame of the stack is the current observation, the first three are zeros after a reset
    assert np.all(obs[:, :12] == 0) and not np.all(obs[:, 12:] == 0)
    actions, options = model.predict(obs, deterministic=True)
    assert actions.shape == (2,) and options.shape == (2,)
    model.save(tmp_path / "model")
    loaded = OptionCritic.load(tmp_path / "model", env=env)
    assert np.array_equal(loaded.predict(obs, deterministic=True)[0], actions)
    mean_reward, _ = evaluate_policy(loaded, env, n_eval_episodes=2)
    assert mean_reward >= 8  # CartPole lasts at least 8 steps


def test_vec_monitor():
    env = DummyVecEnv([lambda: gym.make("CartPole-v1")])
    env.seed(seed=0)
    monitor_env = VecMonitor(env)
    model = OptionCritic("MlpPolicy", monitor_env, seed=0, verbose=1, **SMALL)
    model.learn(total_timesteps=256)
    # The episode statistics came from VecMonitor
    assert len(model.ep_info_buffer) > 0 and all(info["r"] == info["l"] for info in model.ep_info_buffer)
    # No warning: VecMonitor counts as a Monitor
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rewards, lengths = evaluate_policy(model, monitor_env, n_eval_episodes=3, return_episode_rewards=True)
    assert rewards == [float(length) for length in lengths]


def test_vec_check_nan():
    # A clean env: VecCheckNan checks the actions OptionCritic sends as well as the observations, and finds nothing
    model = OptionCritic(
        "MlpPolicy", VecCheckNan(make_vec_env("Pendulum-v1", n_envs=2, seed=0), raise_exception=True), **SMALL
    )
    model.learn(64)
    # A NaN observation is caught by VecCheckNan, at the step it appears
    env = VecCheckNan(DummyVecEnv([lambda: NanAfterEnv(nan_step=15)]), raise_exception=True)
    model = OptionCritic("MlpPolicy", env, seed=0, **SMALL)
    with pytest.raises(ValueError, match="found nan in observations"):
        model.learn(64)
    assert model.num_timesteps == 14
    # With warnings only, OptionCritic's own check stops it before it reaches the rollout buffer
    env = VecCheckNan(DummyVecEnv([lambda: NanAfterEnv(nan_step=15)]), warn_once=True)
    model = OptionCritic("MlpPolicy", env, seed=0, **SMALL)
    with pytest.warns(UserWarning, match="found nan in observations"):
        with pytest.raises(ValueError, match="Non-finite observation from env"):
            model.learn(64)


def _learned_parameters(env) -> list[th.Tensor]:
    try:
        model = OptionCritic("MlpPolicy", env, seed=0, **{**SMALL, "n_steps": 16, "batch_size": 16})
        model.learn(64)
        assert model.num_timesteps == 64 and model._n_updates == 2
        return [param.detach().clone() for param in model.policy.parameters()]
    finally:
        env.close()


@pytest.mark.parametrize("start_method", ["fork", "forkserver"])
def test_subproc_vec_env(start_method):
    if start_method not in multiprocessing.get_all_start_methods():
        pytest.skip(f"{start_method} is not available here")
    env = make_vec_env("CartPole-v1", n_envs=2, vec_env_cls=SubprocVecEnv, vec_env_kwargs=dict(start_method=start_method))
    assert isinstance(env, SubprocVecEnv) and env.num_envs == 2
    subproc = _learned_parameters(env)
    # The same seed on a DummyVecEnv: the same envs, rollouts and updates, so the same weights
    dummy = _learned_parameters(make_vec_env("CartPole-v1", n_envs=2))
    for param, other in zip(subproc, dummy, strict=True):
        assert th.equal(param, other)
