"""
Train, evaluate, save and load an OptionCritic on CartPole-v1 with the flexible deliberation cost, then run it with
the stateful predict loop. This is the configuration of suite defaults' CartPole-v1 flexible run
(benchmarks/zoo_suite.py, seed 0).

    python examples/quickstart.py

SB3_OPTIONS_EXAMPLE_TIMESTEPS shortens the budget (the tests use 256), SB3_OPTIONS_EXAMPLE_OUTPUT says where the
model is saved (default: the current directory).
"""

import os
from pathlib import Path

import numpy as np
import torch as th
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

from sb3_options import DeliberationCostCallback, OptionCritic

TIMESTEPS = int(os.environ.get("SB3_OPTIONS_EXAMPLE_TIMESTEPS", 100_000))
OUTPUT = Path(os.environ.get("SB3_OPTIONS_EXAMPLE_OUTPUT", "."))

# One torch thread: for networks this small more threads only contend for the cores (several times slower on a busy
# machine)
th.set_num_threads(1)

# Train: PPO-style updates (the defaults) on 4 options; the callback sets eta = 1 / (1 + kappa) per env
env = make_vec_env("CartPole-v1", n_envs=1, seed=0)
model = OptionCritic("MlpPolicy", env, num_options=4, seed=0)
print(f"training {TIMESTEPS} steps on CartPole-v1 (about two minutes on one core)...", flush=True)
model.learn(total_timesteps=TIMESTEPS, callback=DeliberationCostCallback())

# Evaluate on other seeds; evaluate_policy carries the options across steps through predict's `state`
eval_env = make_vec_env("CartPole-v1", n_envs=1, seed=10_000)
mean_return, std_return = evaluate_policy(model, eval_env, n_eval_episodes=10, deterministic=True)
print(f"deterministic evaluation: {mean_return:.1f} +/- {std_return:.1f}")

# Save and load (the flexible cost's kappa is saved too, so a resumed run continues it)
model.save(OUTPUT / "option_critic_cartpole")
del model
model = OptionCritic.load(OUTPUT / "option_critic_cartpole")

# The stateful predict loop: `options` holds the active option of each env, as RecurrentPPO's state holds its LSTM
# state; pass it back with `episode_start` so that a new option is chosen only at terminations and new episodes
obs = eval_env.reset()
options, episode_starts = None, [True]
episode_return, episode_options = 0.0, []
while True:
    actions, options = model.predict(obs, state=options, episode_start=episode_starts, deterministic=True)
    episode_options.append(int(options[0]))
    obs, rewards, episode_starts, infos = eval_env.step(actions)
    episode_return += float(rewards[0])
    if episode_starts[0]:
        break
switches = np.count_nonzero(np.diff(episode_options))
print(f"one episode: return {episode_return:.0f}, {len(episode_options)} steps, {switches} option switches")
print(f"options used: {sorted(set(episode_options))}")
