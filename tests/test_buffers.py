"""OptionRolloutBuffer against a plain reference implementation (property-based, several envs)."""

import numpy as np
import torch as th
from gymnasium import spaces
from hypothesis import given, settings
from hypothesis import strategies as st

from sb3_options.common.buffers import DictOptionRolloutBuffer, OptionRolloutBuffer


def reference_gae(rewards, values, starts, last_values, last_dones, gamma, lam):
    """Per env, backwards: delta_t = r_t + gamma * V_{t+1} * (1 - done_{t+1}) - V_t."""
    n_steps, n_envs = rewards.shape
    advantages = np.zeros_like(rewards)
    for env in range(n_envs):
        running = 0.0
        for t in reversed(range(n_steps)):
            if t == n_steps - 1:
                next_value, next_live = last_values[env], 1.0 - last_dones[env]
            else:
                next_value, next_live = values[t + 1, env], 1.0 - starts[t + 1, env]
            delta = rewards[t, env] + gamma * next_value * next_live - values[t, env]
            running = delta + gamma * lam * next_live * running
            advantages[t, env] = running
    return advantages, advantages + values


@settings(max_examples=40, deadline=None)
@given(
    n_steps=st.integers(1, 12),
    n_envs=st.integers(1, 4),
    gamma=st.floats(0.0, 1.0),
    lam=st.floats(0.0, 1.0),
    seed=st.integers(0, 2**31 - 1),
)
def test_returns_and_advantages_match_reference(n_steps, n_envs, gamma, lam, seed):
    rng = np.random.default_rng(seed)
    num_options = 3
    buffer = OptionRolloutBuffer(
        n_steps, spaces.Box(-1, 1, (2,)), spaces.Discrete(2), device="cpu", gamma=gamma, gae_lambda=lam, n_envs=n_envs
    )
    rewards = rng.normal(size=(n_steps, n_envs)).astype(np.float32)
    values = rng.normal(size=(n_steps, n_envs)).astype(np.float32)
    starts = rng.random((n_steps, n_envs)) < 0.3
    options = rng.integers(num_options, size=(n_steps, n_envs))
    for t in range(n_steps):
        buffer.add(
            np.full((n_envs, 2), t, dtype=np.float32),
            rng.integers(2, size=(n_envs, 1)),
            rewards[t],
            starts[t],
            th.as_tensor(values[t]),
            th.zeros(n_envs),
            option=options[t],
            previous_option=options[t - 1] if t else options[0],
            termination=rng.random(n_envs) < 0.5,
            eta=np.full(n_envs, 0.5),
            termination_eta=np.full(n_envs, 0.25),
        )
    last_values = rng.normal(size=n_envs).astype(np.float32)
    last_dones = rng.random(n_envs) < 0.3
    buffer.compute_returns_and_advantage(th.as_tensor(last_values), last_dones)
    advantages, returns = reference_gae(rewards, values, starts.astype(np.float32), last_values, last_dones, gamma, lam)
    np.testing.assert_allclose(buffer.advantages, advantages, rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(buffer.returns, returns, rtol=1e-4, atol=1e-4)

    # Minibatches keep each sample's fields together: observation (step), option, and termination mask
    seen = 0
    for batch in buffer.get(batch_size=max(1, n_steps * n_envs // 3)):
        steps = batch.observations[:, 0].long().numpy()
        for step, option, previous, mask, eta in zip(
            steps,
            batch.options.numpy(),
            batch.previous_options.numpy(),
            batch.termination_masks.numpy(),
            batch.termination_etas.numpy(),
            strict=True,
        ):
            assert option in options[step]
            assert mask in (0.0, 1.0)
            assert eta == 0.25
            if step:
                assert previous in options[step - 1]
        seen += len(steps)
    assert seen == n_steps * n_envs


def test_termination_mask_is_one_minus_episode_start():
    buffer = OptionRolloutBuffer(3, spaces.Box(-1, 1, (1,)), spaces.Discrete(2), device="cpu", n_envs=2)
    starts = np.array([[1, 0], [0, 1], [0, 0]], dtype=bool)
    for t in range(3):
        buffer.add(
            np.array([[t * 2.0], [t * 2.0 + 1]], dtype=np.float32),
            np.zeros((2, 1)),
            np.zeros(2),
            starts[t],
            th.zeros(2),
            th.zeros(2),
            option=np.array([0, 1]),
            previous_option=np.array([0, 1]),
            termination=np.zeros(2),
            eta=np.zeros(2),
            termination_eta=np.zeros(2),
        )
    buffer.compute_returns_and_advantage(th.zeros(2), np.zeros(2, dtype=bool))
    batch = next(buffer.get())
    codes = batch.observations[:, 0].long().numpy()  # 2 * step + env
    mask = dict(zip(codes, batch.termination_masks.numpy(), strict=True))
    assert mask == {0: 0.0, 1: 1.0, 2: 1.0, 3: 0.0, 4: 1.0, 5: 1.0}
    options = dict(zip(codes, batch.options.numpy(), strict=True))
    assert all(options[code] == code % 2 for code in codes)


def test_dict_buffer_samples_carry_option_fields():
    space = spaces.Dict({"a": spaces.Box(-1, 1, (2,)), "b": spaces.Discrete(3)})
    buffer = DictOptionRolloutBuffer(2, space, spaces.Box(-1, 1, (1,)), device="cpu", n_envs=1)
    for t in range(2):
        buffer.add(
            {"a": np.zeros((1, 2), dtype=np.float32), "b": np.array([[t]])},
            np.zeros((1, 1)),
            np.zeros(1),
            np.array([t == 0]),
            th.zeros(1),
            th.zeros(1),
            option=np.array([t]),
            previous_option=np.array([0]),
            termination=np.array([1.0]),
            eta=np.zeros(1),
            termination_eta=np.ones(1),
        )
    buffer.compute_returns_and_advantage(th.zeros(1), np.zeros(1, dtype=bool))
    batch = next(buffer.get())
    assert set(batch.observations) == {"a", "b"}
    assert sorted(batch.options.tolist()) == [0, 1] and batch.termination_etas.tolist() == [1.0, 1.0]
