"""
OptionCritic against the on-policy cases of Stable-Baselines3 2.9's ``tests/test_identity.py``: learning the identity
(IdentityEnv with Discrete actions, IdentityEnvBox with Box actions) on a small budget, checked with
``evaluate_policy(..., reward_threshold=90)`` as in SB3.

The budgets are smaller than SB3's (384 / 512 steps instead of 1200 / 1000). Measured: OptionCritic scores 100 / 100
at these budgets (Discrete on seeds 0-5, Box on seeds 0-3), while the same runs with a zero learning rate score 25
(Discrete, seed 0; 0-48 on other seeds) and 49 (Box), so a learner that does not learn fails the threshold.
MultiDiscrete and MultiBinary actions (IdentityEnvMultiDiscrete / IdentityEnvMultiBinary) learn the identity at 2048
steps (seed 0: 100.0 and 94.35 over 20 deterministic episodes; 512 steps give 38.9 and 40.9).

Left out: DQN and the off-policy continuous models (SAC / TD3 / DDPG, action noise).
"""

import numpy as np
import pytest
from stable_baselines3.common.envs import IdentityEnv, IdentityEnvBox, IdentityEnvMultiBinary, IdentityEnvMultiDiscrete
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_options import OptionCritic

DIM = 4
DISCRETE = dict(gamma=0.4, learning_rate=0.002, n_steps=64, batch_size=32, n_epochs=4, seed=0)
CONTINUOUS = dict(gamma=0.95, learning_rate=1e-3, n_steps=64, batch_size=32, n_epochs=4, seed=0)


def _eval_env(make_env) -> DummyVecEnv:
    # Ten envs side by side: the 20 evaluation episodes take 200 predict calls instead of 2000
    return DummyVecEnv([make_env] * 10)


def test_discrete():
    env = DummyVecEnv([lambda: IdentityEnv(DIM)])
    model = OptionCritic("MlpPolicy", env, **DISCRETE).learn(384)
    evaluate_policy(model, _eval_env(lambda: IdentityEnv(DIM)), n_eval_episodes=20, reward_threshold=90, warn=False)
    obs = env.envs[0].reset()[0]
    assert np.shape(model.predict(obs)[0]) == np.shape(obs)


def test_continuous():
    env = IdentityEnvBox(eps=0.5)
    model = OptionCritic("MlpPolicy", env, **CONTINUOUS).learn(512)
    evaluate_policy(model, _eval_env(lambda: IdentityEnvBox(eps=0.5)), n_eval_episodes=20, reward_threshold=90, warn=False)
    obs, _ = env.reset()
    assert np.shape(model.predict(obs)[0]) == np.shape(obs)


@pytest.mark.parametrize(
    "make_env, kwargs",
    [
        (lambda: IdentityEnv(DIM), DISCRETE),
        (lambda: IdentityEnvBox(eps=0.5), CONTINUOUS),
        (lambda: IdentityEnvMultiDiscrete(DIM), DISCRETE),
        (lambda: IdentityEnvMultiBinary(DIM), DISCRETE),
    ],
    ids=["discrete", "continuous", "multidiscrete", "multibinary"],
)
def test_the_threshold_needs_learning(make_env, kwargs):
    # The same run with a zero learning rate stays well under the threshold: the tests above measure learning
    model = OptionCritic("MlpPolicy", DummyVecEnv([make_env]), **{**kwargs, "learning_rate": 0.0}).learn(kwargs["n_steps"])
    mean_reward, _ = evaluate_policy(model, _eval_env(make_env), n_eval_episodes=20, warn=False)
    assert mean_reward < 60
    with pytest.raises(AssertionError, match="Mean reward below threshold"):
        evaluate_policy(model, _eval_env(make_env), n_eval_episodes=20, reward_threshold=90, warn=False)


@pytest.mark.parametrize(
    "make_env",
    [lambda: IdentityEnvMultiDiscrete(DIM), lambda: IdentityEnvMultiBinary(DIM)],
    ids=["multidiscrete", "multibinary"],
)
def test_multidiscrete_and_multibinary(make_env):
    model = OptionCritic("MlpPolicy", DummyVecEnv([make_env]), **DISCRETE).learn(2048)
    evaluate_policy(model, _eval_env(make_env), n_eval_episodes=20, reward_threshold=90, warn=False)
