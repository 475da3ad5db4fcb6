"""
MuJoCo at 1,000,000 steps (issue: continuous control that wins): the option-critic with the flexible deliberation
cost, the original option-critic and SB3's PPO, trained by the same code with the same hyperparameters (the shipped
RL Zoo entry; PPO gets every key it shares with OptionCritic), the same ``VecNormalize`` and the same seeds.

    python benchmarks/mujoco_1m.py --env HalfCheetah-v5 --variant flexible --seed 0
    python benchmarks/mujoco_1m.py --env Ant-v5 --variant ppo --seed 1

Every run is resumable: a finished run (its JSON exists) is skipped, a run cut off continues from its last
checkpoint in benchmarks/runs/mujoco/ (model, VecNormalize statistics, deliberation-cost state, timestep counter).
Writes, under benchmarks/results/mujoco/{env}/:

- ``{variant}_seed{seed}.json``: deterministic evaluation over 10 episodes (returns, lengths, and for the options
  their mean duration, switches per episode and the share of steps of each option), training summary, wall time;
- ``{variant}_seed{seed}_episodes.csv``: one row per training episode (timestep, return, length, option switches);
- ``{variant}_seed{seed}_rollouts.csv``: one row per rollout (timestep, wall seconds, steps of each option).
"""

import argparse
import csv
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from sb3_options import DeliberationCostCallback, OptionCritic
from sb3_options.common.resume import NORMALIZE, resumable_learn

sys.path.insert(0, str(Path(__file__).parent))
from zoo_entry import CONF, hyperparameters, with_schedules  # noqa: E402

ROOT = Path(__file__).parents[1]
RESULTS = Path(__file__).parent / "results" / "mujoco"
RUNS = Path(__file__).parent / "runs" / "mujoco"
VARIANTS = ("flexible", "original", "ppo")


def truncate_csv(path: Path, timestep: int) -> None:
    """Drop the rows written after ``timestep``: a resumed run redoes them from its checkpoint."""
    if not path.exists():
        return
    with path.open() as file:
        rows = list(csv.reader(file))
    kept = [rows[0]] + [row for row in rows[1:] if int(row[0]) <= timestep]
    with path.open("w", newline="") as file:
        csv.writer(file).writerows(kept)


def append_rows(path: Path, header: list[str], rows: list[list]) -> None:
    new = not path.exists()
    with path.open("a", newline="") as file:
        writer = csv.writer(file)
        if new:
            writer.writerow(header)
        writer.writerows(rows)


class TrainingRecorder(BaseCallback):
    """
    Per training episode: return, length and option switches; per rollout: cumulative wall time and the steps of each
    option. Works for PPO too (no option columns then). Rows past the checkpoint a run resumes from are dropped.
    """

    def __init__(self, episodes_csv: Path, rollouts_csv: Path):
        super().__init__()
        self.episodes_csv, self.rollouts_csv = episodes_csv, rollouts_csv
        self.wall_offset = 0.0

    @property
    def has_options(self) -> bool:
        return isinstance(self.model, OptionCritic)

    def _on_training_start(self) -> None:
        truncate_csv(self.episodes_csv, self.num_timesteps)
        truncate_csv(self.rollouts_csv, self.num_timesteps)
        if self.rollouts_csv.exists():
            with self.rollouts_csv.open() as file:
                rows = list(csv.DictReader(file))
            self.wall_offset = float(rows[-1]["wall_seconds"]) if rows else 0.0
        self.start = time.time()

    def _on_step(self) -> bool:
        rows = []
        for idx, info in enumerate(self.locals["infos"]):
            episode = info.get("episode")
            if episode is not None and self.locals["dones"][idx]:
                switches = int(self.model.option_stats.current_switches[idx]) if self.has_options else ""
                rows.append([self.num_timesteps, float(episode["r"]), int(episode["l"]), switches])
        if rows:
            append_rows(self.episodes_csv, ["timestep", "return", "length", "switches"], rows)
        return True

    def _on_rollout_end(self) -> None:
        wall = self.wall_offset + time.time() - self.start
        if self.has_options:
            usage = np.bincount(self.model.rollout_buffer.options.ravel().astype(np.int64), minlength=self.model.num_options)
            header = ["timestep", "wall_seconds", *(f"steps_option_{k}" for k in range(len(usage)))]
            row = [self.num_timesteps, round(wall, 2), *usage.tolist()]
        else:
            header, row = ["timestep", "wall_seconds"], [self.num_timesteps, round(wall, 2)]
        append_rows(self.rollouts_csv, header, [row])


def evaluate(model: BaseAlgorithm, env: VecEnv, n_episodes: int) -> dict:
    """
    Deterministic evaluation that also counts the options: greedy option choice, termination when beta > 0.5.

    :return: Returns and lengths per episode, and for an OptionCritic the switches per episode and steps per option
    """
    returns, lengths, switches, usage = [], [], [], np.zeros(getattr(model, "num_options", 1), dtype=np.int64)
    obs = env.reset()
    state, starts = None, np.ones(env.num_envs, dtype=bool)
    current_switches, previous = 0, None
    while len(returns) < n_episodes:
        actions, state = model.predict(obs, state=state, episode_start=starts, deterministic=True)
        if isinstance(model, OptionCritic):
            option = int(state[0])
            usage[option] += 1
            current_switches += int(previous is not None and not starts[0] and option != previous)
            previous = option
        obs, _, dones, infos = env.step(actions)
        starts = dones
        if dones[0]:
            returns.append(float(infos[0]["episode"]["r"]))
            lengths.append(int(infos[0]["episode"]["l"]))
            switches.append(current_switches)
            current_switches, previous = 0, None
    result = {"eval_returns": returns, "eval_lengths": lengths}
    if isinstance(model, OptionCritic):
        result["eval_switches_per_episode"] = switches
        result["eval_mean_option_duration"] = float(np.sum(lengths) / (np.sum(switches) + len(lengths)))
        result["eval_option_share"] = (usage / usage.sum()).round(4).tolist()
    return result


def training_summary(episodes_csv: Path, rollouts_csv: Path) -> dict:
    with episodes_csv.open() as file:
        episodes = list(csv.DictReader(file))
    with rollouts_csv.open() as file:
        rollouts = list(csv.DictReader(file))
    returns = np.array([float(row["return"]) for row in episodes])
    summary = {
        "train_episodes": len(episodes),
        "train_average_return": float(returns.mean()),  # the paper's Table 1 quantity
        "train_last100_return": float(returns[-100:].mean()),
        "wall_seconds": float(rollouts[-1]["wall_seconds"]),
    }
    if episodes and episodes[0]["switches"] != "":
        last = episodes[-100:]
        lengths = np.array([int(row["length"]) for row in last])
        switches = np.array([int(row["switches"]) for row in last])
        summary["train_last100_switches_per_episode"] = float(switches.mean())
        summary["train_last100_mean_option_duration"] = float(lengths.sum() / (switches.sum() + len(last)))
        steps = np.array([[int(row[key]) for key in row if key.startswith("steps_option_")] for row in rollouts]).sum(axis=0)
        summary["train_option_share"] = (steps / steps.sum()).round(4).tolist()
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="HalfCheetah-v5", choices=["HalfCheetah-v5", "Ant-v5"])
    parser.add_argument("--variant", default="flexible", choices=VARIANTS)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timesteps", type=int, default=1_000_000)
    parser.add_argument("--save-freq", type=int, default=50_000)
    parser.add_argument("--eval-episodes", type=int, default=10)
    parser.add_argument("--results", type=Path, default=RESULTS, help="folder of the result files")
    parser.add_argument("--runs", type=Path, default=RUNS, help="folder of the checkpoints")
    parser.add_argument("--conf", type=Path, default=CONF, help="zoo hyperparameter file (default: the shipped one)")
    args = parser.parse_args()
    th.set_num_threads(1)  # one core per run: two runs share this 2-core machine
    warnings.filterwarnings("ignore", category=DeprecationWarning)

    out_dir = args.results / args.env
    out_dir.mkdir(parents=True, exist_ok=True)
    name = f"{args.variant}_seed{args.seed}"
    result_path = out_dir / f"{name}.json"
    if result_path.exists():
        print(f"{result_path} exists: skipped")
        return
    kwargs, n_envs, normalize, env_kwargs = hyperparameters(args.env, args.variant, args.conf)
    algo = PPO if args.variant == "ppo" else OptionCritic
    run_dir = args.runs / f"{args.env}_{name}"
    episodes_csv, rollouts_csv = out_dir / f"{name}_episodes.csv", out_dir / f"{name}_rollouts.csv"

    def make_env() -> VecEnv:
        return make_vec_env(args.env, n_envs=n_envs, seed=args.seed, env_kwargs=env_kwargs)

    def build(env: VecEnv) -> BaseAlgorithm:
        return algo("MlpPolicy", VecNormalize(env) if normalize else env, seed=args.seed, **with_schedules(kwargs))

    def callbacks() -> list[BaseCallback]:
        recorder = TrainingRecorder(episodes_csv, rollouts_csv)
        return [DeliberationCostCallback(), recorder] if args.variant == "flexible" else [recorder]

    model, _ = resumable_learn(algo, build, make_env, args.timesteps, run_dir, args.save_freq, callbacks=callbacks)
    eval_env = make_vec_env(args.env, n_envs=1, seed=10_000 + args.seed, env_kwargs=env_kwargs)
    if normalize:
        eval_env = VecNormalize.load(str(run_dir / NORMALIZE), eval_env)
        eval_env.training, eval_env.norm_reward = False, False
    evaluation = evaluate(model, eval_env, args.eval_episodes)
    result = {
        "env": args.env,
        "variant": args.variant,
        "seed": args.seed,
        "timesteps": model.num_timesteps,
        "eval_mean": float(np.mean(evaluation["eval_returns"])),
        "eval_std": float(np.std(evaluation["eval_returns"])),
        **evaluation,
        **training_summary(episodes_csv, rollouts_csv),
        "conf": str(args.conf.resolve().relative_to(ROOT)) if args.conf.resolve().is_relative_to(ROOT) else str(args.conf),
        "hyperparameters": {key: str(value) for key, value in kwargs.items()},
        "n_envs": n_envs,
        "normalize": normalize,
        "env_kwargs": env_kwargs,
    }
    result_path.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps({key: value for key, value in result.items() if not isinstance(value, list)}, indent=2))


if __name__ == "__main__":
    main()
