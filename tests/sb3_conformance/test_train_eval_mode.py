"""
OptionCritic against the on-policy cases of Stable-Baselines3 2.9's ``tests/test_train_eval_mode.py``: with a
features extractor holding BatchNorm and Dropout, training updates the batch-norm statistics, collecting rollouts and
predicting do not, and ``predict`` runs in eval mode. The DQN / TD3 / SAC target-network cases are left out.
"""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
import torch.nn as nn
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.preprocessing import get_flattened_obs_dim
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from sb3_options import OptionCritic

KWARGS = dict(n_steps=64, batch_size=32, n_epochs=1, num_options=2, seed=1)


class FlattenBatchNormDropoutExtractor(BaseFeaturesExtractor):
    """Flattens the observation, then batch normalisation and dropout."""

    def __init__(self, observation_space: gym.Space):
        super().__init__(observation_space, get_flattened_obs_dim(observation_space))
        self.flatten = nn.Flatten()
        self.batch_norm = nn.BatchNorm1d(self._features_dim)
        self.dropout = nn.Dropout(0.5)

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return self.dropout(self.batch_norm(self.flatten(observations)))


POLICY_KWARGS = dict(net_arch=[16, 16], features_extractor_class=FlattenBatchNormDropoutExtractor)


def clone_batch_norm_stats(model: OptionCritic) -> tuple[th.Tensor, th.Tensor]:
    batch_norm = model.policy.features_extractor.batch_norm
    return batch_norm.bias.clone(), batch_norm.running_mean.clone()


class TrainingModeRecorder(BaseCallback):
    """Records ``policy.training`` at every environment step and at the start and end of each rollout."""

    def __init__(self):
        super().__init__()
        self.modes: list[bool] = []

    def _on_rollout_start(self) -> None:
        self.modes.append(self.model.policy.training)

    def _on_step(self) -> bool:
        self.modes.append(self.model.policy.training)
        return True

    def _on_rollout_end(self) -> None:
        self.modes.append(self.model.policy.training)


def test_set_training_mode_toggles_dropout_and_batch_norm():
    model = OptionCritic("MlpPolicy", "CartPole-v1", policy_kwargs=POLICY_KWARGS, **KWARGS)
    extractor = model.policy.features_extractor
    for mode in (True, False, True):
        model.policy.set_training_mode(mode)
        assert model.policy.training is mode
        assert extractor.batch_norm.training is mode and extractor.dropout.training is mode
        assert all(module.training is mode for module in model.policy.modules())


@pytest.mark.parametrize("env_id", ["Pendulum-v1", "CartPole-v1"])
def test_train_with_batch_norm(env_id):
    model = OptionCritic("MlpPolicy", env_id, policy_kwargs=POLICY_KWARGS, **KWARGS)
    bias_before, running_mean_before = clone_batch_norm_stats(model)

    model.learn(total_timesteps=128)

    bias_after, running_mean_after = clone_batch_norm_stats(model)
    assert ~th.isclose(bias_before, bias_after).all()
    assert ~th.isclose(running_mean_before, running_mean_after).all()


@pytest.mark.parametrize("env_id", ["Pendulum-v1", "CartPole-v1"])
def test_collect_rollouts_with_batch_norm(env_id):
    model = OptionCritic("MlpPolicy", env_id, policy_kwargs=POLICY_KWARGS, **KWARGS)
    bias_before, running_mean_before = clone_batch_norm_stats(model)

    _, callback = model._setup_learn(total_timesteps=2 * 64)
    for _ in range(2):
        model.collect_rollouts(model.get_env(), callback, model.rollout_buffer, n_rollout_steps=model.n_steps)

    bias_after, running_mean_after = clone_batch_norm_stats(model)
    assert th.isclose(bias_before, bias_after).all()
    assert th.isclose(running_mean_before, running_mean_after).all()


@pytest.mark.parametrize("env_id", ["Pendulum-v1", "CartPole-v1"])
def test_predict_with_dropout_batch_norm(env_id):
    model = OptionCritic("MlpPolicy", env_id, policy_kwargs=POLICY_KWARGS, verbose=1, **KWARGS)
    model.policy.set_training_mode(True)
    bias_before, running_mean_before = clone_batch_norm_stats(model)

    observation = model.get_env().reset()
    first_prediction, first_options = model.predict(observation, deterministic=True)
    assert not model.policy.training
    for _ in range(5):
        prediction, options = model.predict(observation, deterministic=True)
        np.testing.assert_allclose(first_prediction, prediction)
        np.testing.assert_array_equal(first_options, options)
    # The option-level queries agree between calls too once in eval mode
    np.testing.assert_array_equal(model.policy.option_values(observation), model.policy.option_values(observation))

    bias_after, running_mean_after = clone_batch_norm_stats(model)
    assert th.isclose(bias_before, bias_after).all()
    assert th.isclose(running_mean_before, running_mean_after).all()


def test_training_modes_during_learn():
    """Rollouts are collected in eval mode, training runs in training mode; predict switches to eval mode."""
    model = OptionCritic("MlpPolicy", "CartPole-v1", policy_kwargs=POLICY_KWARGS, **KWARGS)
    recorder = TrainingModeRecorder()
    model.learn(total_timesteps=128, callback=recorder)
    # 2 rollouts of 64 steps, each with its start and end
    assert len(recorder.modes) == 2 * (64 + 2)
    assert not any(recorder.modes)
    # As PPO, learn returns with the policy left in the training mode of its last update
    assert model.policy.training
    model.predict(model.get_env().reset(), deterministic=True)
    assert not model.policy.training
