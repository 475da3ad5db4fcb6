"""
Do the defaults learn? OptionCritic built with only the policy and the environment (plus the flexible deliberation
cost callback), against SB3's PPO with its defaults and a uniformly random policy, same budget, same seeds, no
observation or reward normalisation. One result file per (env, preset, agent, seed); finished ones are skipped.

``--preset zoo`` applies RL Zoo's PPO hyperparameters for that environment to both OptionCritic and PPO instead of
the defaults (Pendulum-v1: 4 envs, n_steps 1024, gamma 0.9, lr 1e-3; without gSDE).

    python benchmarks/defaults_check.py --env CartPole-v1 --timesteps 50000
    python benchmarks/defaults_check.py --env Pendulum-v1 --timesteps 100000 --preset zoo
    python benchmarks/defaults_check.py --env HalfCheetah-v5 --timesteps 200000 --seeds 0 1
"""

import argparse
import json
import time
import warnings
from pathlib import Path

import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

from sb3_options import DeliberationCostCallback, OptionCritic

RESULTS = Path(__file__).parent / "results" / "defaults"
AGENTS = ("option_critic_flexible", "option_critic_original", "ppo", "random")
PRESETS = {
    "defaults": {},
    "zoo": {
        "Pendulum-v1": dict(n_envs=4, n_steps=1024, gae_lambda=0.95, gamma=0.9, n_epochs=10, learning_rate=1e-3),
    },
}


class RandomAgent:
    """Uniform actions, with the ``predict`` signature ``evaluate_policy`` expects."""

    def __init__(self, env, seed: int):
        self.action_space = env.action_space
        self.action_space.seed(seed)
        self.n_envs = env.num_envs

    def predict(self, obs, state=None, episode_start=None, deterministic=False):
        return np.array([self.action_space.sample() for _ in range(self.n_envs)]), None


def run(env_id: str, preset: str, agent: str, seed: int, timesteps: int, n_eval_episodes: int) -> dict:
    hyperparams = dict(PRESETS[preset].get(env_id, {}) if preset != "defaults" else {})
    n_envs = hyperparams.pop("n_envs", 1)
    env = make_vec_env(env_id, n_envs=n_envs, seed=seed)
    start = time.time()
    if agent == "random":
        model, steps = RandomAgent(env, seed), 0
    else:
        algo = PPO if agent == "ppo" else OptionCritic
        model = algo("MlpPolicy", env, seed=seed, **hyperparams)
        callback = DeliberationCostCallback() if agent == "option_critic_flexible" else None
        model.learn(timesteps, callback=callback)
        steps = model.num_timesteps
    eval_env = make_vec_env(env_id, n_envs=1, seed=10_000 + seed)
    mean, std = evaluate_policy(model, eval_env, n_eval_episodes=n_eval_episodes, deterministic=agent != "random")
    return {
        "env": env_id,
        "agent": agent,
        "preset": preset,
        "hyperparams": {key: str(value) for key, value in PRESETS[preset].get(env_id, {}).items()},
        "seed": seed,
        "timesteps": steps,
        "eval_mean": float(mean),
        "eval_std": float(std),
        "n_eval_episodes": n_eval_episodes,
        "seconds": time.time() - start,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="Pendulum-v1")
    parser.add_argument("--agents", nargs="+", choices=AGENTS, default=["random", "option_critic_flexible", "ppo"])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--timesteps", type=int, default=100_000)
    parser.add_argument("--n-eval-episodes", type=int, default=10)
    parser.add_argument("--preset", choices=sorted(PRESETS), default="defaults")
    args = parser.parse_args()
    th.set_num_threads(1)  # one core per run: two runs share this 2-core machine
    if args.preset != "defaults" and args.env not in PRESETS[args.preset]:
        parser.error(f"preset {args.preset!r} has no entry for {args.env}: known {sorted(PRESETS[args.preset])}")
    warnings.filterwarnings("ignore", message=".*settotalmass.*")
    folder = RESULTS / args.env if args.preset == "defaults" else RESULTS / f"{args.env}-{args.preset}"
    folder.mkdir(parents=True, exist_ok=True)
    for seed in args.seeds:
        for agent in args.agents:
            path = folder / f"{agent}_seed{seed}.json"
            if not path.exists():
                result = run(args.env, args.preset, agent, seed, args.timesteps, args.n_eval_episodes)
                path.write_text(json.dumps(result, indent=2) + "\n")
    print(f"{args.env} ({args.preset}), {args.timesteps} steps, deterministic evaluation, {args.n_eval_episodes} episodes")
    for agent in args.agents:
        rows = [json.loads((folder / f"{agent}_seed{seed}.json").read_text()) for seed in args.seeds]
        means = [row["eval_mean"] for row in rows]
        print(
            f"  {agent:24s} {np.mean(means):9.1f} +/- {np.std(means):7.1f} over seeds  " + " ".join(f"{m:.0f}" for m in means)
        )


if __name__ == "__main__":
    main()
