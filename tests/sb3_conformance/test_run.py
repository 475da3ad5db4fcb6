"""
OptionCritic against the on-policy cases of Stable-Baselines3 2.9's ``tests/test_run.py`` (A2C / PPO runs, advantage
normalisation, value clipping, several envs, the rollout-size warnings), plus the ways of calling ``learn``.

The off-policy cases (DDPG / TD3 / SAC / DQN, train_freq, action noise, n_critics) are left out.
"""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, CheckpointCallback, EvalCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from sb3_options import DeliberationCostCallback, OptionCritic

# A2OC: one epoch on the whole rollout, no clipping, Monte-Carlo returns; the counterpart of SB3's A2C
A2OC = dict(n_epochs=1, batch_size=None, gae_lambda=1.0, clip_range=None, normalize_advantage=False)
SMALL = dict(num_options=2, policy_kwargs=dict(net_arch=[16]))


class CountingCallback(BaseCallback):
    def __init__(self):
        super().__init__()
        self.steps = 0
        self.rollouts = 0

    def _on_step(self) -> bool:
        self.steps += 1
        return True

    def _on_rollout_end(self) -> None:
        self.rollouts += 1


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Pendulum-v1"])
def test_a2oc(env_id):
    model = OptionCritic("MlpPolicy", env_id, n_steps=16, seed=0, verbose=1, **A2OC, **SMALL)
    model.learn(total_timesteps=64)
    assert model.num_timesteps == 64
    # One gradient step per rollout
    assert model._n_updates == 4
    assert "train/clip_range" not in model.logger.name_to_value
    assert np.isfinite(model.logger.name_to_value["train/loss"])


@pytest.mark.parametrize("config", [A2OC, dict(n_epochs=2, batch_size=32)], ids=["a2oc", "ppoc"])
@pytest.mark.parametrize("normalize_advantage", [False, True])
def test_advantage_normalization(config, normalize_advantage):
    model = OptionCritic(
        "MlpPolicy", "CartPole-v1", n_steps=64, seed=0, **{**config, "normalize_advantage": normalize_advantage}, **SMALL
    )
    model.learn(64)
    assert model.num_timesteps == 64
    assert np.isfinite(model.logger.name_to_value["train/loss"])


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Pendulum-v1"])
@pytest.mark.parametrize("clip_range_vf", [None, 0.2, -0.2])
def test_ppoc(env_id, clip_range_vf):
    kwargs = dict(n_steps=64, batch_size=32, n_epochs=2, seed=0, verbose=1, clip_range_vf=clip_range_vf, **SMALL)
    if clip_range_vf is not None and clip_range_vf < 0:
        # PPO asserts; OptionCritic validates with ValueError, naming the parameter
        with pytest.raises((AssertionError, ValueError), match="clip_range_vf"):
            OptionCritic("MlpPolicy", env_id, **kwargs)
        return
    model = OptionCritic("MlpPolicy", env_id, **kwargs)
    model.learn(total_timesteps=128)
    logged = model.logger.name_to_value
    assert logged["train/clip_range"] == pytest.approx(0.2)
    if clip_range_vf is None:
        assert "train/clip_range_vf" not in logged
    else:
        assert logged["train/clip_range_vf"] == pytest.approx(clip_range_vf)
    # Two epochs per rollout, two rollouts
    assert model._n_updates == 4


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Pendulum-v1"])
def test_multi_env_with_timeouts(env_id):
    """Several envs and truncated episodes (the code that bootstraps timeouts runs)."""

    def make_env():
        return gym.wrappers.TimeLimit(gym.make(env_id), 10)

    env = make_vec_env(make_env, n_envs=2, seed=0)
    model = OptionCritic("MlpPolicy", env, n_steps=16, batch_size=16, n_epochs=1, seed=0, **SMALL)
    model.learn(total_timesteps=64)
    assert model.num_timesteps == 64
    assert model.n_envs == 2
    # Episodes of 10 steps at most: every env ended at least one episode in its 32 steps
    assert len(model.ep_info_buffer) >= 2
    assert all(info["l"] <= 10 for info in model.ep_info_buffer)


@pytest.mark.parametrize(
    "make_env",
    [
        lambda: "CartPole-v1",
        lambda: gym.make("CartPole-v1"),
        lambda: DummyVecEnv([lambda: gym.make("CartPole-v1")] * 2),
        lambda: VecNormalize(DummyVecEnv([lambda: gym.make("CartPole-v1")])),
    ],
    ids=["env-id", "gym-env", "dummy-vec-env", "vec-normalize"],
)
def test_env_types(make_env):
    model = OptionCritic("MlpPolicy", make_env(), n_steps=16, batch_size=16, n_epochs=1, seed=0, **SMALL)
    model.learn(total_timesteps=32)
    assert model.num_timesteps == 32


def test_learn_callbacks():
    model = OptionCritic("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, n_epochs=1, seed=0, **SMALL)
    model.learn(total_timesteps=32, callback=None)
    assert model.num_timesteps == 32

    counting = CountingCallback()
    model.learn(total_timesteps=32, callback=counting)
    assert (counting.steps, counting.rollouts) == (32, 2)

    counting_in_list = CountingCallback()
    model.learn(total_timesteps=32, callback=[counting_in_list, DeliberationCostCallback()])
    assert counting_in_list.steps == 32
    counting_in_list = CountingCallback()
    model.learn(total_timesteps=32, callback=CallbackList([counting_in_list]))
    assert counting_in_list.steps == 32


def test_learn_with_eval_and_checkpoint_callbacks(tmp_path):
    model = OptionCritic("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, n_epochs=1, seed=0, **SMALL)
    eval_env = gym.wrappers.TimeLimit(gym.make("CartPole-v1"), 20)
    eval_callback = EvalCallback(eval_env, n_eval_episodes=2, eval_freq=16, log_path=str(tmp_path), warn=False)
    checkpoint = CheckpointCallback(save_freq=32, save_path=str(tmp_path), name_prefix="oc")
    model.learn(total_timesteps=32, callback=[eval_callback, checkpoint])
    assert eval_callback.evaluations_timesteps == [16, 32]
    assert all(len(results) == 2 for results in eval_callback.evaluations_results)
    assert (tmp_path / "oc_32_steps.zip").exists()
    OptionCritic.load(tmp_path / "oc_32_steps.zip")


def test_learn_twice_without_reset_num_timesteps():
    model = OptionCritic("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, n_epochs=1, seed=0, **SMALL)
    model.learn(total_timesteps=32)
    last_obs = model._last_obs.copy()
    model.learn(total_timesteps=32, reset_num_timesteps=False)
    assert model.num_timesteps == 64
    assert model._n_updates == 4
    model.learn(total_timesteps=32, reset_num_timesteps=True)
    assert model.num_timesteps == 32
    assert last_obs.shape == model._last_obs.shape


def test_learn_stops_when_a_callback_returns_false():
    class StopAt(BaseCallback):
        def _on_step(self) -> bool:
            return self.num_timesteps < 20

    model = OptionCritic("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, n_epochs=1, seed=0, **SMALL)
    model.learn(total_timesteps=64, callback=StopAt())
    assert model.num_timesteps == 20


def test_progress_bar():
    model = OptionCritic("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, n_epochs=1, seed=0, **SMALL)
    model.learn(total_timesteps=32, progress_bar=True)
    assert model.num_timesteps == 32


def test_rollout_of_one_step_with_advantage_normalization_is_refused():
    # A rollout of one step: advantage normalisation would give NaN
    with pytest.raises(ValueError, match="n_steps \\* n_envs must be greater than 1 with normalize_advantage=True"):
        OptionCritic("MlpPolicy", "Pendulum-v1", n_steps=1, **SMALL)


def test_batch_size_of_one_with_advantage_normalization_is_refused():
    with pytest.raises(ValueError, match="batch_size must be greater than 1 with normalize_advantage=True"):
        OptionCritic("MlpPolicy", "Pendulum-v1", n_steps=4, batch_size=1, normalize_advantage=True, **SMALL)


def test_batch_size_of_one_without_advantage_normalization():
    model = OptionCritic("MlpPolicy", "Pendulum-v1", n_steps=1, batch_size=1, normalize_advantage=False, **SMALL)
    model.learn(4)
    assert model.num_timesteps == 4


def test_truncated_mini_batch_warning():
    # A truncated mini-batch of size 1: advantage normalisation is skipped for it rather than giving NaN
    with pytest.warns(UserWarning, match=r"there will be a truncated mini-batch of size 1"):
        model = OptionCritic("MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=63, n_epochs=2, verbose=1, seed=0, **SMALL)
    model.learn(64)
    loss = model.logger.name_to_value["train/loss"]
    assert loss > 0
    assert not np.isnan(loss)


def test_recommend_cpu_warning():
    model = OptionCritic("MlpPolicy", "Pendulum-v1", n_steps=64, **SMALL)
    # Pretend to be on the GPU
    model.device = th.device("cuda")
    with pytest.warns(UserWarning, match=r"You are trying to run OptionCritic on the GPU"):
        model._maybe_recommend_cpu()
