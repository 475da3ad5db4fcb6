"""The option-weighted multi-update (``option_weighted_updates``): its weights on scripted transitions, and its limits."""

import math
from types import SimpleNamespace

import gymnasium as gym
import pytest
import torch as th

from sb3_options import OptionCritic
from sb3_options.common.type_aliases import OptionHeads

SMALL = dict(n_steps=32, batch_size=32, n_epochs=2, num_options=2, policy_kwargs=dict(net_arch=[16]))


def test_weights_are_the_probability_of_each_option_in_force_times_the_likelihood_ratio():
    model = OptionCritic("MlpPolicy", "CartPole-v1", option_weighted_updates=0.5, seed=0, **SMALL)
    heads = OptionHeads(
        option_values=th.tensor([[1.0, 0.0], [1.0, 0.0]]),  # greedy choice: option 0
        termination_probs=th.tensor([[0.5, 0.5], [0.1, 0.25]]),
        action_params=th.zeros(2, 2, 2),
    )
    # row 0 starts an episode (the choice is certain) in option 0; row 1 continues option 1 (beta 0.25), in force there
    data = SimpleNamespace(
        previous_options=th.tensor([0, 1]),
        termination_masks=th.tensor([0.0, 1.0]),
        old_log_prob=th.log(th.tensor([0.5, 0.2])),
        old_option_log_probs=th.log(th.tensor([[0.5, 0.25], [0.4, 0.2]])),
    )
    weights = model._option_weights(heads, data, th.tensor([0, 1]), epsilon=0.0)
    # row 0: P = (1, 0); likelihood (1, 0.5). Row 1: P = 0.25 * (1, 0) + 0.75 * (0, 1) = (0.25, 0.75); likelihood
    # min(1, 0.4 / 0.2) = 1 for option 0, 1 for the option in force
    expected = th.tensor([[0.5 * 1.0 + 0.5, 0.0], [0.5 * 0.25, 0.5 * 0.75 + 0.5]])
    assert th.allclose(weights, expected)


def test_mixing_zero_is_the_option_critic_update_of_the_option_in_force():
    def trained(**kwargs) -> list[th.Tensor]:
        model = OptionCritic("MlpPolicy", gym.make("CartPole-v1"), seed=0, device="cpu", **{**SMALL, **kwargs})
        model.learn(64)
        return [p.detach().clone() for p in model.policy.parameters()]

    plain_update = dict(intra_option_policies=False, intra_option_values=False)
    for weighted, plain in zip(trained(option_weighted_updates=0.0), trained(**plain_update), strict=True):
        assert th.allclose(weighted, plain, atol=1e-5)


def test_every_option_learns_from_each_transition():
    model = OptionCritic("MlpPolicy", "Pendulum-v1", option_weighted_updates=1.0, epsilon=0.5, seed=0, **SMALL)
    before = model.policy.action_net.weight.detach().clone().view(2, 1, -1)
    model.learn(64)
    after = model.policy.action_net.weight.detach().view(2, 1, -1)
    assert all(not th.equal(after[k], before[k]) for k in range(2))
    assert all(math.isfinite(model.logger.name_to_value[key]) for key in ("train/value_loss", "train/policy_gradient_loss"))


def test_bad_settings_name_the_parameter():
    with pytest.raises(ValueError, match="option_weighted_updates"):
        OptionCritic("MlpPolicy", "CartPole-v1", option_weighted_updates=1.5)
    with pytest.raises(ValueError, match="intra_option_policies=False"):
        OptionCritic("MlpPolicy", "CartPole-v1", option_weighted_updates=0.5, intra_option_policies=True)
    with pytest.raises(ValueError, match="clip_range_vf=None"):
        OptionCritic("MlpPolicy", "CartPole-v1", option_weighted_updates=0.5, clip_range_vf=0.2)
