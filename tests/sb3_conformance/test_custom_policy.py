"""
OptionCritic against the on-policy cases of Stable-Baselines3 2.9's ``tests/test_custom_policy.py``: ``net_arch``
as a list or ``dict(pi=..., vf=...)`` (and the pre-1.8 list-of-dict form, with its warning), ``activation_fn``,
``optimizer_class`` / ``optimizer_kwargs`` (AdamW, RMSprop, SB3's RMSpropTFLike), a custom
``features_extractor_class``, plus OptionCritic's own policy keywords (``shared_net_arch``, ``termination_lr_scale``,
``log_std_init``, ``ortho_init``).

Left out: the off-policy ``net_arch`` forms (``qf``), DQN, and ``create_mlp`` (no algorithm involved).
"""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
import torch.nn as nn
from gymnasium import spaces
from stable_baselines3.common.sb2_compat.rmsprop_tf_like import RMSpropTFLike
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from sb3_options import OptionCritic

SMALL = dict(n_steps=32, batch_size=32, n_epochs=1, num_options=2)


def _linear_sizes(module: nn.Module) -> list[tuple[int, int]]:
    return [(layer.in_features, layer.out_features) for layer in module.modules() if isinstance(layer, nn.Linear)]


@pytest.mark.parametrize(
    "net_arch, pi_layers, vf_layers",
    [
        ([], [], []),
        ([4], [(4, 4)], [(4, 4)]),
        ([4, 4], [(4, 4), (4, 4)], [(4, 4), (4, 4)]),
        (dict(vf=[16], pi=[8]), [(4, 8)], [(4, 16)]),
        (dict(vf=[8, 4], pi=[8]), [(4, 8)], [(4, 8), (8, 4)]),
        (dict(vf=[8], pi=[8, 4]), [(4, 8), (8, 4)], [(4, 8)]),
        (dict(pi=[8]), [(4, 8)], []),
    ],
)
def test_flexible_mlp(net_arch, pi_layers, vf_layers):
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, policy_kwargs=dict(net_arch=net_arch), **SMALL)
    extractor = model.policy.mlp_extractor
    assert _linear_sizes(extractor.policy_net) == pi_layers
    assert _linear_sizes(extractor.value_net) == vf_layers
    # The heads sit on the latents: Q_Omega on the value one, terminations and intra-option policies on the policy one
    latent_pi = pi_layers[-1][1] if pi_layers else 4
    latent_vf = vf_layers[-1][1] if vf_layers else 4
    assert model.policy.option_value_net.in_features == latent_vf
    assert model.policy.termination_net.in_features == model.policy.action_net.in_features == latent_pi
    model.learn(64)
    assert model._n_updates == 2


@pytest.mark.parametrize("net_arch", [[dict(vf=[8])], [dict(vf=[8], pi=[4])]])
def test_flexible_mlp_old_format(net_arch):
    # The pre-1.8 list holding a dict still works, with a warning
    with pytest.warns(UserWarning, match="net_arch=dict"):
        model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, policy_kwargs=dict(net_arch=net_arch), **SMALL)
    assert model.policy.net_arch == net_arch[0]
    assert model.policy.mlp_extractor.latent_dim_vf == 8
    assert model.policy.mlp_extractor.latent_dim_pi == net_arch[0].get("pi", [4])[-1]
    model.learn(64)


@pytest.mark.parametrize("activation_fn", [nn.ReLU, nn.ELU])
def test_activation_fn(activation_fn):
    model = OptionCritic(
        "MlpPolicy", "Pendulum-v1", seed=0, policy_kwargs=dict(net_arch=[8], activation_fn=activation_fn), **SMALL
    )
    extractor = model.policy.mlp_extractor
    for net in (extractor.policy_net, extractor.value_net):
        assert any(isinstance(module, activation_fn) for module in net)
        assert not any(isinstance(module, nn.Tanh) for module in net)
    model.learn(64)


@pytest.mark.parametrize(
    "optimizer_class, optimizer_kwargs",
    [
        (th.optim.AdamW, None),
        (th.optim.AdamW, dict(weight_decay=0.0)),
        (th.optim.RMSprop, dict(alpha=0.99, eps=1e-5, weight_decay=0)),
        (RMSpropTFLike, None),
    ],
)
@pytest.mark.parametrize("env_id", ["CartPole-v1", "Pendulum-v1"])
def test_custom_optimizer(env_id, optimizer_class, optimizer_kwargs):
    policy_kwargs = dict(optimizer_class=optimizer_class, optimizer_kwargs=optimizer_kwargs, net_arch=[16])
    model = OptionCritic("MlpPolicy", env_id, seed=0, learning_rate=7e-4, policy_kwargs=policy_kwargs, **SMALL)
    optimizer = model.policy.optimizer
    assert type(optimizer) is optimizer_class
    for key, value in (optimizer_kwargs or {}).items():
        assert all(group[key] == value for group in optimizer.param_groups)
    before = [param.detach().clone() for param in model.policy.parameters()]
    model.learn(64)
    assert all(group["lr"] == pytest.approx(7e-4) for group in optimizer.param_groups)
    assert any(not th.equal(old, new) for old, new in zip(before, model.policy.parameters(), strict=True))


def test_adam_default_eps():
    # As ActorCriticPolicy: Adam without optimizer_kwargs gets eps=1e-5, given kwargs are left as they are
    assert OptionCritic("MlpPolicy", "CartPole-v1").policy.optimizer.defaults["eps"] == 1e-5
    policy_kwargs = dict(optimizer_kwargs=dict(betas=(0.8, 0.9)))
    optimizer = OptionCritic("MlpPolicy", "CartPole-v1", policy_kwargs=policy_kwargs).policy.optimizer
    assert optimizer.defaults["betas"] == (0.8, 0.9) and optimizer.defaults["eps"] == 1e-8


class CustomExtractor(BaseFeaturesExtractor):
    """A features extractor with a keyword and parameters of its own."""

    def __init__(self, observation_space: spaces.Box, features_dim: int = 8, hidden: int = 16):
        super().__init__(observation_space, features_dim)
        self.net = nn.Sequential(
            nn.Linear(int(np.prod(observation_space.shape)), hidden), nn.ReLU(), nn.Linear(hidden, features_dim)
        )

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return self.net(observations)


@pytest.mark.parametrize("share_features_extractor", [True, False])
def test_custom_features_extractor(tmp_path, share_features_extractor):
    policy_kwargs = dict(
        features_extractor_class=CustomExtractor,
        features_extractor_kwargs=dict(features_dim=6, hidden=12),
        share_features_extractor=share_features_extractor,
        net_arch=dict(pi=[8], vf=[8]),
    )
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, policy_kwargs=policy_kwargs, **SMALL)
    policy = model.policy
    assert isinstance(policy.features_extractor, CustomExtractor) and policy.features_dim == 6
    assert _linear_sizes(policy.features_extractor) == [(4, 12), (12, 6)]
    assert hasattr(policy, "vf_features_extractor") is not share_features_extractor
    before = [param.detach().clone() for param in policy.features_extractor.parameters()]
    model.learn(64)
    assert any(not th.equal(old, new) for old, new in zip(before, policy.features_extractor.parameters(), strict=True))
    # The custom extractor comes back on load
    obs = np.zeros(4, dtype=np.float32)
    model.save(tmp_path / "model")
    loaded = OptionCritic.load(tmp_path / "model")
    assert isinstance(loaded.policy.features_extractor, CustomExtractor)
    assert np.allclose(loaded.policy.option_values(obs[None]), policy.option_values(obs[None]))


def test_shared_net_arch():
    # One trunk under every head (as Bacon et al.), with linear heads on it
    policy_kwargs = dict(shared_net_arch=[16, 8], net_arch=dict(pi=[], vf=[]))
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, policy_kwargs=policy_kwargs, **SMALL)
    policy = model.policy
    assert _linear_sizes(policy.shared_net) == [(4, 16), (16, 8)]
    assert policy.option_value_net.in_features == policy.termination_net.in_features == policy.action_net.in_features == 8
    # Every head trains the trunk
    obs = th.as_tensor(np.random.default_rng(0).normal(size=(5, 4)), dtype=th.float32)
    for head in ("option_values", "termination_probs", "action_params"):
        policy.zero_grad()
        getattr(policy.forward_heads(obs), head).sum().backward()
        assert policy.shared_net[0].weight.grad.abs().sum() > 0, head
    model.learn(64)
    # With per-head layers under the trunk too
    model = OptionCritic(
        "MlpPolicy", "CartPole-v1", policy_kwargs=dict(shared_net_arch=[16], net_arch=dict(pi=[8], vf=[4])), **SMALL
    )
    assert model.policy.mlp_extractor.latent_dim_pi == 8 and model.policy.mlp_extractor.latent_dim_vf == 4
    assert _linear_sizes(model.policy.mlp_extractor.policy_net) == [(16, 8)]


@pytest.mark.parametrize("shared_net_arch", [[0], [4.0], "64", [True]])
def test_shared_net_arch_is_checked(shared_net_arch):
    with pytest.raises(ValueError, match="shared_net_arch must be a list of layer sizes"):
        OptionCritic("MlpPolicy", "CartPole-v1", policy_kwargs=dict(shared_net_arch=shared_net_arch))


def test_termination_lr_scale():
    model = OptionCritic(
        "MlpPolicy", "CartPole-v1", seed=0, learning_rate=1e-3, policy_kwargs=dict(termination_lr_scale=0.1), **SMALL
    )
    groups = model.policy.optimizer.param_groups
    termination_params = {id(param) for param in model.policy.termination_net.parameters()}
    assert {id(param) for param in groups[1]["params"]} == termination_params
    model.learn(64)
    # The learning-rate schedule is applied to both groups, the termination head's scaled
    assert groups[0]["lr"] == pytest.approx(1e-3) and groups[1]["lr"] == pytest.approx(1e-4)
    # A zero scale freezes the termination head
    frozen = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, policy_kwargs=dict(termination_lr_scale=0.0), **SMALL)
    before = [param.detach().clone() for param in frozen.policy.termination_net.parameters()]
    frozen.learn(64)
    assert all(th.equal(old, new) for old, new in zip(before, frozen.policy.termination_net.parameters(), strict=True))


def test_log_std_init_and_ortho_init():
    model = OptionCritic("MlpPolicy", "Pendulum-v1", policy_kwargs=dict(log_std_init=-0.5), **SMALL)
    assert model.policy.log_std.shape == (2, 1) and th.allclose(model.policy.log_std, th.full((2, 1), -0.5))
    # Without the orthogonal initialisation, the output layers keep PyTorch's default (not the 0.01 gain)
    seeded = dict(seed=0, policy_kwargs=dict(net_arch=[8]), **SMALL)
    ortho = OptionCritic("MlpPolicy", "CartPole-v1", **seeded)
    plain = OptionCritic("MlpPolicy", "CartPole-v1", **{**seeded, "policy_kwargs": dict(net_arch=[8], ortho_init=False)})
    assert ortho.policy.action_net.weight.abs().max() < 0.05 < plain.policy.action_net.weight.abs().max()
    assert th.all(ortho.policy.action_net.bias == 0) and not th.all(plain.policy.action_net.bias == 0)


def test_num_options_in_policy_kwargs():
    # num_options belongs to the algorithm; the same value in policy_kwargs is accepted, another one refused
    model = OptionCritic("MlpPolicy", "CartPole-v1", num_options=3, policy_kwargs=dict(num_options=3))
    assert model.policy.num_options == 3 and model.policy.option_value_net.out_features == 3
    with pytest.raises(ValueError, match="num_options=3 and policy_kwargs"):
        OptionCritic("MlpPolicy", "CartPole-v1", num_options=3, policy_kwargs=dict(num_options=2))


def test_custom_policy_class():
    # A policy class (not its alias) is accepted, as in SB3
    from sb3_options.option_critic.policies import OptionCriticPolicy

    class SmallPolicy(OptionCriticPolicy):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **{**kwargs, "net_arch": [4]})

    model = OptionCritic(SmallPolicy, gym.make("CartPole-v1"), seed=0, **SMALL).learn(32)
    assert type(model.policy) is SmallPolicy and model.policy.mlp_extractor.latent_dim_pi == 4
