"""
OptionCritic against the on-policy cases of Stable-Baselines3 2.9's ``tests/test_cnn.py``: CnnPolicy on image envs
(FakeImageEnv, channel last and first), the automatic VecTransposeImage and its ``skip``, image-like inputs with
``normalize_images=False``, save / load of a CNN model with equal predictions, and the sharing of the features
extractor between the heads (``share_features_extractor``).

Left out: the target networks of the off-policy models and ``is_image_space`` (no algorithm involved).
"""

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.envs import FakeImageEnv
from stable_baselines3.common.torch_layers import NatureCNN
from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack, VecNormalize, VecTransposeImage, is_vecenv_wrapped

from sb3_options import OptionCritic

SMALL = dict(n_steps=32, batch_size=32, n_epochs=1, num_options=2)


@pytest.mark.parametrize("discrete", [True, False])
@pytest.mark.parametrize("share_features_extractor", [True, False])
def test_cnn(tmp_path, discrete, share_features_extractor):
    # Fake grayscale, lower resolution than Atari's 84x84: the network adapts to it
    env = FakeImageEnv(screen_height=40, screen_width=40, n_channels=1, discrete=discrete)
    policy_kwargs = dict(share_features_extractor=share_features_extractor, features_extractor_kwargs=dict(features_dim=32))
    model = OptionCritic("CnnPolicy", env, seed=0, policy_kwargs=policy_kwargs, **SMALL).learn(96)

    # FakeImageEnv is channel last by default and gets wrapped
    assert is_vecenv_wrapped(model.get_env(), VecTransposeImage)
    assert isinstance(model.policy.features_extractor, NatureCNN)
    assert model.observation_space.shape == (1, 40, 40)

    obs, _ = env.reset()
    # Stochastic predict with channel-last input
    for _ in range(10):
        assert env.action_space.contains(model.predict(obs, deterministic=False)[0])
    action, _ = model.predict(obs, deterministic=True)
    # A batch of channel-last observations gets the same action for the same image
    batch_actions, options = model.predict(np.stack([obs, obs]), deterministic=True)
    assert np.allclose(batch_actions[0], action) and np.allclose(batch_actions[1], action) and options.shape == (2,)

    model.save(tmp_path / "cnn_model.zip")
    del model
    model = OptionCritic.load(tmp_path / "cnn_model.zip")
    assert model.policy.share_features_extractor is share_features_extractor
    # The prediction is the same after loading
    assert np.allclose(action, model.predict(obs, deterministic=True)[0])


def test_vec_transpose_skip():
    # Fake grayscale with frameskip, channel first
    env = FakeImageEnv(screen_height=41, screen_width=40, n_channels=10, discrete=True, channel_first=True)
    env = DummyVecEnv([lambda: env])
    # Stack 5 frames: (50, 41, 40), which the heuristic would take for channel last
    env = VecFrameStack(env, 5, channels_order="first")
    obs_shape_before = env.reset().shape
    assert not np.allclose(obs_shape_before, VecTransposeImage(env).reset().shape)
    env = VecTransposeImage(env, skip=True)
    assert np.allclose(obs_shape_before, env.reset().shape)

    model = OptionCritic(
        "CnnPolicy", env, seed=1, policy_kwargs=dict(features_extractor_kwargs=dict(features_dim=32)), **SMALL
    )
    model.learn(64)
    assert model.observation_space.shape == (50, 41, 40)
    assert model.policy.features_extractor.cnn[0].in_channels == 50
    obs = env.reset()
    actions, options = model.predict(obs, deterministic=True)
    assert actions.shape == (1,) and options.shape == (1,)


def test_channel_first_env(tmp_path):
    # A CxHxW env is used as it is, without the transposing wrapper; a wrong layout would fail in the convolutions
    env = FakeImageEnv(screen_height=40, screen_width=40, n_channels=1, discrete=True, channel_first=True)
    model = OptionCritic("CnnPolicy", env, seed=0, **{**SMALL, "n_steps": 50, "batch_size": 50}).learn(100)
    assert not is_vecenv_wrapped(model.get_env(), VecTransposeImage)
    obs, _ = env.reset()
    action, _ = model.predict(obs, deterministic=True)

    model.save(tmp_path / "cnn_model.zip")
    del model
    model = OptionCritic.load(tmp_path / "cnn_model.zip")
    assert np.allclose(action, model.predict(obs, deterministic=True)[0])


@pytest.mark.parametrize("normalize_images", [True, False])
def test_image_like_input(normalize_images):
    """Image-like (3D) inputs that are not images (here normalised by VecNormalize) need ``normalize_images=False``."""
    env = FakeImageEnv(screen_height=36, screen_width=36, n_channels=1, channel_first=True, discrete=True)
    vec_env = VecNormalize(DummyVecEnv([lambda: env]))
    kwargs = dict(
        policy_kwargs=dict(normalize_images=normalize_images, features_extractor_kwargs=dict(features_dim=32)),
        seed=1,
        **SMALL,
    )
    if normalize_images:
        with pytest.raises(AssertionError, match="You should use NatureCNN only with images"):
            OptionCritic("CnnPolicy", vec_env, **kwargs).learn(64)
    else:
        model = OptionCritic("CnnPolicy", vec_env, **kwargs).learn(64)
        assert not model.policy.normalize_images
        assert model.rollout_buffer.observations.dtype == np.float32 and model.rollout_buffer.observations.min() < 0


def _snapshot(module: th.nn.Module) -> list[th.Tensor]:
    return [param.detach().clone() for param in module.parameters()]


def _changed(before: list[th.Tensor], module: th.nn.Module) -> bool:
    return any(not th.allclose(old, new) for old, new in zip(before, module.parameters(), strict=True))


@pytest.mark.parametrize("share_features_extractor", [True, False])
def test_features_extractor_sharing(share_features_extractor):
    env = FakeImageEnv(screen_height=36, screen_width=36, n_channels=1, discrete=True)
    policy_kwargs = dict(share_features_extractor=share_features_extractor, features_extractor_kwargs=dict(features_dim=8))
    model = OptionCritic("CnnPolicy", env, seed=0, learning_rate=1e-3, policy_kwargs=policy_kwargs, **SMALL)
    policy = model.policy
    obs = th.as_tensor(np.stack([env.observation_space.sample() for _ in range(4)])).permute(0, 3, 1, 2)

    if share_features_extractor:
        # One CNN under every head: the option values train it as the terminations and intra-option policies do
        assert not hasattr(policy, "vf_features_extractor")
        assert sum(isinstance(module, NatureCNN) for module in policy.modules()) == 1
        policy.forward_heads(obs).option_values.sum().backward()
        assert policy.features_extractor.linear[0].weight.grad.abs().sum() > 0
    else:
        # As ActorCriticPolicy(share_features_extractor=False): the option values read a CNN of their own
        assert policy.vf_features_extractor is not policy.features_extractor
        assert sum(isinstance(module, NatureCNN) for module in policy.modules()) == 2
        policy.forward_heads(obs).option_values.sum().backward()
        assert policy.features_extractor.linear[0].weight.grad is None
        assert policy.vf_features_extractor.linear[0].weight.grad.abs().sum() > 0
        policy.zero_grad()
        heads = policy.forward_heads(obs)
        (heads.termination_probs.sum() + heads.action_params.sum()).backward()
        assert policy.vf_features_extractor.linear[0].weight.grad is None
        vf_before = _snapshot(policy.vf_features_extractor)
    policy.zero_grad()

    before = _snapshot(policy.features_extractor)
    model.learn(64)
    # Training updates every extractor in use
    assert _changed(before, policy.features_extractor)
    if not share_features_extractor:
        assert _changed(vf_before, policy.vf_features_extractor)
        # Same initial weights would be a copy, not a separate network
        assert not all(
            th.allclose(a, b)
            for a, b in zip(policy.features_extractor.parameters(), policy.vf_features_extractor.parameters(), strict=True)
        )
