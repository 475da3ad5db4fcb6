"""Interest functions (``policy_kwargs=dict(interest_functions=True)``): the choice pi_I, its value and its gradient."""

from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
import torch as th

from sb3_options import DeliberationCostCallback, OptionCritic
from sb3_options.common.type_aliases import OptionHeads
from sb3_options.option_critic.policies import OptionCriticPolicy

SMALL = dict(n_steps=32, batch_size=32, n_epochs=2, num_options=3, policy_kwargs=dict(net_arch=[16]))


def policy(**kwargs) -> OptionCriticPolicy:
    return OptionCriticPolicy(
        gym.spaces.Box(-1, 1, (3,)), gym.spaces.Discrete(2), lambda _: 1e-3, num_options=3, interest_functions=True, **kwargs
    )


@pytest.mark.parametrize("temperature", [None, 0.5])
def test_choice_is_the_policy_over_options_times_the_interest(temperature):
    chooser = policy(option_temperature=temperature)
    values = th.tensor([[1.0, 0.0, -1.0], [0.0, 2.0, 0.5]])
    plain = chooser.option_choice_probs(values, 0.3)
    # a uniform interest changes nothing; the value is then the policy's own
    assert th.allclose(chooser.option_choice_probs(values, 0.3, th.full((2, 3), 0.4)), plain)
    assert th.allclose(chooser.option_state_value(values, 0.3, th.full((2, 3), 0.4)), chooser.option_state_value(values, 0.3))
    interest = th.tensor([[0.01, 0.5, 0.9], [0.2, 0.2, 0.9]])
    probs = chooser.option_choice_probs(values, 0.3, interest)
    expected = plain * interest / (plain * interest).sum(dim=1, keepdim=True)
    assert th.allclose(probs, expected) and th.allclose(probs.sum(dim=1), th.ones(2))
    # the rollout's numpy draws follow the same probabilities, and deterministic choices take their mode
    rows = 40_000
    np.random.seed(0)
    options, _, _ = chooser.select_options(
        values.repeat(rows // 2, 1).numpy(), np.full((rows, 3), 0.5), np.zeros(rows), np.ones(rows, dtype=bool), 0.3,
        interest=interest.repeat(rows // 2, 1).numpy(),
    )  # fmt: skip
    for row in range(2):
        frequencies = np.bincount(options[row::2], minlength=3) / (rows // 2)
        assert np.allclose(frequencies, probs[row].numpy(), atol=0.015)
    greedy, _, _ = chooser.select_options(
        values.numpy(), np.full((2, 3), 0.5), np.zeros(2), np.ones(2, dtype=bool), 0.3, True, interest=interest.numpy()
    )
    assert np.array_equal(greedy, probs.argmax(dim=1).numpy())


def test_interest_gradient_raises_the_interest_of_the_better_option_where_options_are_chosen():
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, **{**SMALL, "policy_kwargs": dict(interest_functions=True,
                         option_temperature=1.0, net_arch=[16])})  # fmt: skip
    logits = th.zeros(3, 3, requires_grad=True)
    heads = OptionHeads(
        option_values=th.tensor([[1.0, 0.0, 0.0]] * 3),
        termination_probs=th.tensor([[0.5, 0.5, 0.5], [0.0, 0.0, 0.0], [0.5, 0.5, 0.5]]),
        action_params=th.zeros(3, 3, 2),
        interest=th.sigmoid(logits),
    )
    # row 0: an episode start (mask 0, the choice is certain); row 1: the option in force cannot end (beta 0);
    # row 2: it ends with probability 0.5
    data = SimpleNamespace(previous_options=th.tensor([0, 0, 0]), termination_masks=th.tensor([0.0, 1.0, 1.0]))
    model._interest_loss(heads, data, 0.0).backward()
    grad = logits.grad
    assert (grad[[0, 2], 0] < 0).all() and (grad[[0, 2], 1:] > 0).all()  # descending the loss raises option 0's
    assert th.equal(grad[1], th.zeros(3))
    assert th.allclose(grad[0], 2 * grad[2])  # weighted by the probability that a choice happens


def test_trains_saves_and_loads_with_interest_functions(tmp_path):
    kwargs = dict(interest_functions=True, option_temperature=0.2, net_arch=[16])
    model = OptionCritic("MlpPolicy", "Pendulum-v1", seed=0, **{**SMALL, "policy_kwargs": kwargs})
    before = model.policy.interest_net.weight.detach().clone()
    model.learn(64, callback=DeliberationCostCallback())
    assert not th.equal(model.policy.interest_net.weight, before)
    assert np.isfinite(model.logger.name_to_value["train/interest_loss"])
    model.save(tmp_path / "model")
    loaded = OptionCritic.load(tmp_path / "model")
    obs = model.env.reset()
    for deterministic in (True, False):
        th.manual_seed(0), np.random.seed(0)
        first = model.predict(obs, deterministic=deterministic)
        th.manual_seed(0), np.random.seed(0)
        second = loaded.predict(obs, deterministic=deterministic)
        assert np.array_equal(first[0], second[0]) and np.array_equal(first[1], second[1])


def test_without_interest_functions_the_policy_has_no_interest_head():
    model = OptionCritic("MlpPolicy", "CartPole-v1", seed=0, **SMALL)
    assert not hasattr(model.policy, "interest_net")
    heads = model.policy.forward_heads(th.zeros(2, 4))
    assert heads.interest is None
    with pytest.raises(TypeError, match="interest_functions must be True or False"):
        policy_kwargs = {**SMALL["policy_kwargs"], "interest_functions": "yes"}
        OptionCritic("MlpPolicy", "CartPole-v1", **{**SMALL, "policy_kwargs": policy_kwargs})
