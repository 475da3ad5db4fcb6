"""gSDE (``use_sde``) for the Gaussian intra-option policies: SB3's state-dependent noise, a matrix per option."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.distributions import StateDependentNoiseDistribution
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_options import OptionCritic
from sb3_options.common.distributions import IntraOptionDistribution, every_option_log_prob, sde_log_std
from sb3_options.option_critic.policies import OptionCriticPolicy

SMALL = dict(n_steps=16, batch_size=32, n_epochs=2, num_options=3, policy_kwargs=dict(net_arch=[16]))


def test_one_options_distribution_is_sb3s_state_dependent_noise():
    generator = th.Generator().manual_seed(0)
    rows, latent_dim, action_dim = 32, 5, 2
    means = th.randn(rows, action_dim, generator=generator)
    latent = th.randn(rows, latent_dim, generator=generator)
    log_std = th.randn(latent_dim, action_dim, generator=generator) * 0.5
    actions = th.randn(rows, action_dim, generator=generator)
    reference = StateDependentNoiseDistribution(action_dim, full_std=True).proba_distribution(means, log_std, latent)
    ours = IntraOptionDistribution(means, sde_log_std(latent, log_std.unsqueeze(0))[:, 0])
    assert th.allclose(ours.log_prob(actions), reference.log_prob(actions), atol=1e-5)
    assert th.allclose(ours.entropy(), reference.entropy(), atol=1e-5)
    # SB3's noise of one exploration matrix: latent @ E
    th.manual_seed(0)
    reference.sample_weights(log_std)
    noise = latent @ reference.exploration_mat
    sampled = IntraOptionDistribution(means, ours.log_std, noise).sample()
    assert th.allclose(sampled, means + reference.get_noise(latent))


def test_every_option_log_prob_is_each_options_distribution():
    generator = th.Generator().manual_seed(1)
    rows, options, latent_dim, action_dim = 16, 3, 4, 2
    params = th.randn(rows, options, action_dim, generator=generator, requires_grad=True)
    log_std = th.randn(options, latent_dim, action_dim, generator=generator, requires_grad=True)
    latent = th.randn(rows, latent_dim, generator=generator)
    actions = th.randn(rows, action_dim, generator=generator)
    every = every_option_log_prob(params, actions, log_std, latent)
    grads = th.autograd.grad(every.sum(), (params, log_std))
    per_option = th.stack(
        [
            IntraOptionDistribution(params[:, k], sde_log_std(latent, log_std[k : k + 1])[:, 0]).log_prob(actions)
            for k in range(options)
        ],
        dim=1,
    )
    assert th.allclose(every, per_option, atol=1e-5)
    for grad, reference in zip(grads, th.autograd.grad(per_option.sum(), (params, log_std)), strict=True):
        assert th.allclose(grad, reference, atol=1e-5)


def test_noise_is_held_between_resamples_and_per_option():
    policy = OptionCriticPolicy(
        gym.spaces.Box(-1, 1, (3,)), gym.spaces.Box(-1, 1, (2,)), lambda _: 1e-3, num_options=2, use_sde=True
    )
    assert policy.log_std.shape == (2, 64, 2)
    th.manual_seed(0)
    policy.reset_noise(4)
    obs = th.as_tensor(np.random.default_rng(0).uniform(-1, 1, (4, 3)), dtype=th.float32)
    options = th.tensor([0, 0, 1, 1])
    with th.no_grad():
        heads = policy.forward_heads(obs)
        first = policy.action_distribution(heads, options, with_noise=True).sample()
        again = policy.action_distribution(heads, options, with_noise=True).sample()
        other = policy.action_distribution(heads, 1 - options, with_noise=True).sample()
        policy.reset_noise(4)
        resampled = policy.action_distribution(heads, options, with_noise=True).sample()
    assert th.equal(first, again)  # the same matrices, the same actions
    assert not th.allclose(first, other) and not th.allclose(first, resampled)
    # the log std of an option's actions is the matrix's: sqrt(sum latent^2 std^2)
    variance = (heads.latent_sde.pow(2) @ th.exp(2 * policy.log_std[0].detach()))[0]
    distribution = policy.action_distribution(heads, th.zeros(4, dtype=th.long))
    assert th.allclose(distribution.log_std[0], 0.5 * th.log(variance + 1e-6))


@pytest.mark.parametrize("sample_freq, resets", [(-1, 1), (4, 3)])
def test_rollouts_resample_the_matrices_every_sde_sample_freq_steps(sample_freq, resets, monkeypatch):
    model = OptionCritic(
        "MlpPolicy",
        "Pendulum-v1",
        use_sde=True,
        sde_sample_freq=sample_freq,
        seed=0,
        **{**SMALL, "n_steps": 8, "batch_size": 8},
    )
    calls = []
    original = model.policy.reset_noise
    monkeypatch.setattr(model.policy, "reset_noise", lambda n_envs=1: calls.append(n_envs) or original(n_envs))
    model.learn(8)
    assert calls == [1] * resets  # at the rollout's start, then at steps 0 and 4


def test_training_saving_and_loading_with_gsde(tmp_path):
    env = DummyVecEnv([lambda: gym.make("Pendulum-v1")] * 2)
    model = OptionCritic("MlpPolicy", env, use_sde=True, sde_sample_freq=4, intra_option_policies=True, seed=0, **SMALL)
    before = model.policy.log_std.detach().clone()
    model.learn(64)
    assert model.policy.log_std.shape == (3, 16, 1) and not th.equal(model.policy.log_std, before)
    assert all(th.isfinite(p).all() for p in model.policy.parameters())
    model.save(tmp_path / "model")
    loaded = OptionCritic.load(tmp_path / "model", env=env)
    assert loaded.use_sde and loaded.sde_sample_freq == 4 and loaded.policy.use_sde
    obs = env.reset()
    assert np.array_equal(model.predict(obs, deterministic=True)[0], loaded.predict(obs, deterministic=True)[0])
    loaded.learn(32, reset_num_timesteps=False)


def test_gsde_needs_box_actions():
    with pytest.raises(ValueError, match="continuous actions"):
        OptionCritic("MlpPolicy", "CartPole-v1", use_sde=True)
    with pytest.raises(ValueError, match="use_sde=True"):
        OptionCriticPolicy(gym.spaces.Box(-1, 1, (3,)), gym.spaces.Discrete(2), lambda _: 1e-3, use_sde=True)
    with pytest.raises(TypeError, match="use_sde must be True or False"):
        OptionCritic("MlpPolicy", "Pendulum-v1", use_sde="yes")
    with pytest.raises(ValueError, match=r"OptionCritic\(use_sde=...\)"):
        OptionCritic("MlpPolicy", "Pendulum-v1", policy_kwargs=dict(use_sde=True))


def test_heads_carry_every_options_log_std_once_for_both_log_probabilities():
    policy = OptionCriticPolicy(
        gym.spaces.Box(-1, 1, (3,)), gym.spaces.Box(-1, 1, (2,)), lambda _: 1e-3, num_options=3, use_sde=True
    )
    obs = th.as_tensor(np.random.default_rng(1).uniform(-1, 1, (8, 3)), dtype=th.float32)
    actions = th.as_tensor(np.random.default_rng(2).normal(size=(8, 2)), dtype=th.float32)
    options = th.tensor([0, 1, 2, 0, 1, 2, 0, 1])
    heads = policy.forward_heads(obs)
    assert th.equal(heads.sde_log_std, sde_log_std(heads.latent_sde, policy.log_std))
    every = every_option_log_prob(heads.action_params, actions, policy.log_std, heads.latent_sde, heads.sde_log_std)
    in_force = policy.action_distribution(heads, options).log_prob(actions)
    # the option in force's distribution and every option's log probabilities agree to the bit
    assert th.equal(every.gather(1, options.view(-1, 1)).squeeze(1), in_force)
