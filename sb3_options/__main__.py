"""
Train an OptionCritic on one environment and print its deterministic evaluation.

    python -m sb3_options                       # CartPole-v1, flexible deliberation cost, 100k steps
    python -m sb3_options --env Pendulum-v1 --timesteps 50000 --variant original
"""

import argparse
import time

import gymnasium as gym
import torch as th
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy

from sb3_options import DeliberationCostCallback, OptionCritic
from sb3_options.envs.extras import missing_extra_hint

VARIANTS = ("flexible", "original", "fixed")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m sb3_options", description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="CartPole-v1", help="gymnasium environment id (default: CartPole-v1)")
    parser.add_argument("--timesteps", type=int, default=100_000, help="training budget in env steps (default: 100000)")
    parser.add_argument(
        "--variant",
        choices=VARIANTS,
        default="flexible",
        help="flexible: eta = 1/(1+kappa) (default); original: no deliberation cost; fixed: eta = --cost",
    )
    parser.add_argument("--cost", type=float, default=0.02, help="deliberation cost of the fixed variant (default: 0.02)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--n-eval-episodes", type=int, default=10)
    parser.add_argument("--save", default=None, help="where to save the trained model (.zip), optional")
    parser.add_argument("--no-progress-bar", action="store_true")
    parser.add_argument(
        "--num-threads", type=int, default=1, help="torch threads (default: 1, the fastest for small networks on CPU)"
    )
    args = parser.parse_args(argv)
    if args.timesteps < 1:
        parser.error(f"--timesteps must be >= 1, got {args.timesteps}")
    if args.num_threads < 1:
        parser.error(f"--num-threads must be >= 1, got {args.num_threads}")
    th.set_num_threads(args.num_threads)

    try:
        env = make_vec_env(args.env, n_envs=1, seed=args.seed)
    except gym.error.DependencyNotInstalled as error:
        parser.error(f"--env {args.env}: {error}. {missing_extra_hint(args.env) or ''}".strip())
    except gym.error.Error as error:
        parser.error(f"--env {args.env}: {error}")
    model = OptionCritic("MlpPolicy", env, seed=args.seed, deliberation_cost=args.cost if args.variant == "fixed" else 0.0)
    callback = DeliberationCostCallback() if args.variant == "flexible" else None
    start = time.time()
    model.learn(args.timesteps, callback=callback, progress_bar=not args.no_progress_bar)
    elapsed = time.time() - start
    eval_env = make_vec_env(args.env, n_envs=1, seed=args.seed + 10_000)
    mean, std = evaluate_policy(model, eval_env, n_eval_episodes=args.n_eval_episodes, deterministic=True)
    stats = model.option_stats.summary() if model.option_stats is not None else {}
    print(f"OptionCritic ({args.variant}) on {args.env}: {model.num_timesteps} steps in {elapsed:.0f} s")
    print(f"deterministic evaluation over {args.n_eval_episodes} episodes: {mean:.1f} +/- {std:.1f}")
    if "options/mean_duration" in stats:
        print(f"mean option duration: {stats['options/mean_duration']:.1f} steps")
    if args.save:
        model.save(args.save)
        print(f"saved to {args.save}")


if __name__ == "__main__":
    main()
