"""OptionRolloutBuffer against a plain reference implementation (property-based, several envs)."""

import numpy as np
import pytest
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
    log_probs = rng.normal(size=(n_steps, n_envs)).astype(np.float32)
    termination_etas = rng.random((n_steps, n_envs)).astype(np.float32)
    for t in range(n_steps):
        buffer.add(
            np.stack([np.full(n_envs, t), np.arange(n_envs)], axis=1).astype(np.float32),  # (step, env) of the sample
            rng.integers(2, size=(n_envs, 1)),
            rewards[t],
            starts[t],
            th.as_tensor(values[t]),
            th.as_tensor(log_probs[t]),
            option=options[t],
            previous_option=options[t - 1] if t else options[0],
            termination=rng.random(n_envs) < 0.5,
            eta=np.full(n_envs, 0.5),
            termination_eta=termination_etas[t],
        )
    last_values = rng.normal(size=n_envs).astype(np.float32)
    last_dones = rng.random(n_envs) < 0.3
    buffer.compute_returns_and_advantage(th.as_tensor(last_values), last_dones)
    advantages, returns = reference_gae(rewards, values, starts.astype(np.float32), last_values, last_dones, gamma, lam)
    np.testing.assert_allclose(buffer.advantages, advantages, rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(buffer.returns, returns, rtol=1e-4, atol=1e-4)
    stored_advantages, stored_returns = buffer.advantages.copy(), buffer.returns.copy()

    # Minibatches keep each sample's fields together, exactly as stored (the per-sample scalars are packed for sampling)
    seen = []
    for _ in range(2):  # a second epoch samples the same stored rollout again
        for batch in buffer.get(batch_size=max(1, n_steps * n_envs // 3)):
            for row in range(len(batch.options)):
                t, env = batch.observations[row].long().tolist()
                expected = dict(
                    old_values=values[t, env],
                    old_log_prob=log_probs[t, env],
                    advantages=stored_advantages[t, env],
                    returns=stored_returns[t, env],
                    options=options[t, env],
                    previous_options=options[t - 1, env] if t else options[0, env],
                    termination_etas=termination_etas[t, env],
                    termination_masks=1.0 - starts[t, env],
                )
                assert {key: getattr(batch, key)[row].item() for key in expected} == pytest.approx(expected, rel=0, abs=0)
                assert batch.options.dtype == th.int64 and batch.old_values.is_contiguous()
                seen.append((t, env))
    assert sorted(seen) == sorted([(t, env) for t in range(n_steps) for env in range(n_envs)] * 2)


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
