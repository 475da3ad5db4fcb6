"""Every option's log probability in one pass: the same numbers, and the same training, as one distribution each."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th

from sb3_options import OptionCritic
from sb3_options.common.distributions import IntraOptionDistribution, every_option_log_prob


def one_distribution_per_option(self, heads, actions):
    """The form before: the intra-option distribution of each option in turn."""
    rows = actions.shape[0]
    options = [th.full((rows,), k, dtype=th.long, device=actions.device) for k in range(self.num_options)]
    return th.stack([self.policy.action_distribution(heads, k).log_prob(actions) for k in options], dim=1)


@pytest.mark.parametrize("gaussian", [False, True])
def test_values_and_gradients_are_those_of_one_distribution_per_option(gaussian):
    generator = th.Generator().manual_seed(0)
    rows, options, dim = 64, 4, 3
    params = th.randn(rows, options, dim, generator=generator, requires_grad=True)
    log_std = th.randn(options, dim, generator=generator, requires_grad=True) if gaussian else None
    actions = th.randn(rows, dim, generator=generator) if gaussian else th.randint(dim, (rows,), generator=generator)
    upstream = th.randn(rows, options, generator=generator)

    def per_option():
        stacked = []
        for k in range(options):
            index = th.full((rows,), k, dtype=th.long)
            picked = params[th.arange(rows), index]
            stds = None if log_std is None else log_std.index_select(0, index)
            stacked.append(IntraOptionDistribution(picked, stds).log_prob(actions))
        return th.stack(stacked, dim=1)

    results = []
    for form in (per_option, lambda: every_option_log_prob(params, actions, log_std)):
        for tensor in (params, log_std):
            if tensor is not None:
                tensor.grad = None
        values = form()
        (values * upstream).sum().backward()
        results.append([values.detach(), params.grad] + ([log_std.grad] if gaussian else []))
    for before, after in zip(*results, strict=True):
        assert th.equal(before, after)  # bit for bit


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Pendulum-v1"])
def test_training_with_the_intra_option_keys_is_unchanged(env_id, monkeypatch):
    def trained() -> list[th.Tensor]:
        kwargs = dict(n_steps=64, batch_size=32, n_epochs=2, intra_option_policies=True, intra_option_values=True)
        model = OptionCritic("MlpPolicy", gym.make(env_id), seed=0, intra_option_clip="own", device="cpu", **kwargs)
        model.learn(128)
        return [p.detach().clone() for p in model.policy.parameters()]

    vectorised = trained()
    monkeypatch.setattr(OptionCritic, "_every_option_log_prob", one_distribution_per_option)
    before = trained()
    assert all(th.equal(a, b) for a, b in zip(vectorised, before, strict=True))
    assert not all(np.allclose(a, 0) for a in before)
