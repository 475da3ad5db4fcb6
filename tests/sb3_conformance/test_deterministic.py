"""
OptionCritic against the cases of Stable-Baselines3 2.9's ``tests/test_deterministic.py``: with the same seed, the
same learned parameters, then the same stochastic actions, options and rewards.
"""

import numpy as np
import pytest
import torch as th

from sb3_options import DeliberationCostCallback, OptionCritic

N_STEPS_TRAINING = 192
SEED = 0
KWARGS = dict(n_steps=64, batch_size=32, n_epochs=2, num_options=2, policy_kwargs=dict(net_arch=[32]))


def _train_and_run(env_id: str, seed: int, flexible: bool = False) -> tuple[dict, list, list, list]:
    model = OptionCritic("MlpPolicy", env_id, seed=seed, **KWARGS)
    model.learn(N_STEPS_TRAINING, callback=DeliberationCostCallback() if flexible else None)
    env = model.get_env()
    obs = env.reset()
    state, episode_start = None, np.ones(env.num_envs, dtype=bool)
    actions, options, rewards = [], [], []
    for _ in range(50):
        action, state = model.predict(obs, state=state, episode_start=episode_start, deterministic=False)
        obs, reward, episode_start, _ = env.step(action)
        actions.append(action)
        options.append(state)
        rewards.append(reward)
    return model.get_parameters()["policy"], actions, options, rewards


@pytest.mark.parametrize("env_id", ["Pendulum-v1", "CartPole-v1"])
def test_deterministic_training_common(env_id):
    runs = [_train_and_run(env_id, SEED) for _ in range(2)]
    (params_0, actions_0, options_0, rewards_0), (params_1, actions_1, options_1, rewards_1) = runs
    for key in params_0:
        th.testing.assert_close(params_0[key], params_1[key], rtol=0, atol=0)
    np.testing.assert_array_equal(np.concatenate(actions_0), np.concatenate(actions_1))
    np.testing.assert_array_equal(np.concatenate(options_0), np.concatenate(options_1))
    np.testing.assert_array_equal(np.concatenate(rewards_0), np.concatenate(rewards_1))


def test_deterministic_training_flexible_deliberation_cost():
    (params_0, actions_0, _, _), (params_1, actions_1, _, _) = [_train_and_run("CartPole-v1", SEED, True) for _ in range(2)]
    for key in params_0:
        th.testing.assert_close(params_0[key], params_1[key], rtol=0, atol=0)
    np.testing.assert_array_equal(np.concatenate(actions_0), np.concatenate(actions_1))


def test_another_seed_gives_other_results():
    """The counterpart of the cases above: they would pass trivially if the seed had no effect."""
    params_0, actions_0, _, _ = _train_and_run("Pendulum-v1", SEED)
    params_1, actions_1, _, _ = _train_and_run("Pendulum-v1", SEED + 1)
    assert any(not th.equal(params_0[key], params_1[key]) for key in params_0)
    assert not np.array_equal(np.concatenate(actions_0), np.concatenate(actions_1))
