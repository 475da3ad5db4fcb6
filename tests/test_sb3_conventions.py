"""SB3 habits that carry over from PPO: the keywords, load checks, errors and warnings SB3 users know."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from sb3_options import OptionCritic


class LinearExtractor(BaseFeaturesExtractor):
    """A features extractor with parameters, to see which heads train it."""

    def __init__(self, observation_space: spaces.Box, features_dim: int = 8):
        super().__init__(observation_space, features_dim)
        self.linear = th.nn.Linear(int(np.prod(observation_space.shape)), features_dim)

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return th.tanh(self.linear(observations))


def test_separate_features_extractors_as_actor_critic_policy():
    kwargs = dict(features_extractor_class=LinearExtractor, share_features_extractor=False, net_arch=dict(pi=[8], vf=[8]))
    model = OptionCritic("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16, policy_kwargs=kwargs, seed=0)
    policy = model.policy
    assert policy.vf_features_extractor is not policy.features_extractor
    obs = th.as_tensor(np.random.default_rng(0).normal(size=(5, 4)), dtype=th.float32)
    policy.forward_heads(obs).option_values.sum().backward()
    # The option values train their own extractor only; the terminations and policies share the other one
    assert policy.features_extractor.linear.weight.grad is None
    assert policy.vf_features_extractor.linear.weight.grad.abs().sum() > 0
    policy.zero_grad()
    policy.forward_heads(obs).action_params.sum().backward()
    assert policy.features_extractor.linear.weight.grad.abs().sum() > 0
    assert policy.vf_features_extractor.linear.weight.grad is None
    # Shared (the default): one extractor, no second one registered
    shared = OptionCritic("MlpPolicy", "CartPole-v1", policy_kwargs=dict(features_extractor_class=LinearExtractor))
    assert shared.policy.share_features_extractor and not hasattr(shared.policy, "vf_features_extractor")
    with pytest.raises(ValueError, match="share_features_extractor=False and shared_net_arch"):
        OptionCritic("MlpPolicy", "CartPole-v1", policy_kwargs=dict(share_features_extractor=False, shared_net_arch=[8]))


def test_load_with_the_policy_kwargs_it_was_built_with(tmp_path):
    kwargs = dict(net_arch=dict(pi=[16], vf=[16]), share_features_extractor=True)
    model = OptionCritic("MlpPolicy", "CartPole-v1", num_options=3, n_steps=16, batch_size=16, policy_kwargs=kwargs)
    assert model.policy_kwargs == kwargs  # num_options is the algorithm's, not injected into the policy's kwargs
    model.save(tmp_path / "model")
    loaded = OptionCritic.load(tmp_path / "model", policy_kwargs=kwargs)
    assert loaded.policy.num_options == 3
    with pytest.raises(ValueError, match="do not equal the stored policy kwargs"):
        OptionCritic.load(tmp_path / "model", policy_kwargs=dict(net_arch=dict(pi=[32], vf=[32])))


def test_predict_rejects_a_gymnasium_reset_tuple():
    model = OptionCritic("MlpPolicy", "CartPole-v1", n_steps=16, batch_size=16)
    env = gym.make("CartPole-v1")
    with pytest.raises(ValueError, match="mixing Gym API with SB3 VecEnv API"):
        model.predict(env.reset(seed=0))
    action, options = model.predict(env.reset(seed=0)[0])
    assert env.action_space.contains(int(action)) and options.shape == (1,)


def test_pre_1_8_net_arch_is_converted_with_a_warning():
    with pytest.warns(UserWarning, match="net_arch=dict"):
        old = OptionCritic("MlpPolicy", "CartPole-v1", policy_kwargs=dict(net_arch=[dict(pi=[16], vf=[8])]))
    assert old.policy.net_arch == dict(pi=[16], vf=[8])
    assert old.policy.mlp_extractor.latent_dim_pi == 16 and old.policy.mlp_extractor.latent_dim_vf == 8


def test_minibatch_larger_than_the_rollout_warns_and_trains():
    env = make_vec_env("CartPole-v1", n_envs=2, seed=0)
    with pytest.warns(UserWarning, match="truncated mini-batch of size 10"):
        model = OptionCritic("MlpPolicy", env, n_steps=5, seed=0)  # batch_size 64 > 2 * 5, as PPO(n_steps=5)
    model.learn(20)
    assert model._n_updates == 2 * model.n_epochs  # one (whole-rollout) mini-batch per epoch, two rollouts
