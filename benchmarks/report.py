"""
Regenerate the benchmark tables from the committed raw results (no training):

    python benchmarks/report.py            # writes benchmarks/RESULTS.md and prints it
"""

import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import four_rooms  # noqa: E402

RESULTS = Path(__file__).parent / "results"
OUT = Path(__file__).parent / "RESULTS.md"


def _load(folder: Path) -> list[dict]:
    return [json.loads(path.read_text()) for path in sorted(folder.glob("*.json"))]


def cartpole_table() -> list[str]:
    rows = _load(RESULTS / "cartpole_flexible")
    if not rows:
        return []
    lines = [
        "## CartPole-v1, flexible deliberation cost, default hyperparameters",
        "",
        "`python benchmarks/cartpole_flexible.py --seeds 0 1 2` (deterministic evaluation, 20 episodes a seed)",
        "",
        "| seed | timesteps | eval mean | eval std | mean option duration (steps) | train time (s) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for row in rows:
        lines.append(
            f"| {row['seed']} | {row['timesteps']} | {row['eval_mean']:.1f} | {row['eval_std']:.1f} "
            f"| {row['mean_option_duration']:.1f} | {row['train_seconds']:.0f} |"
        )
    return [*lines, ""]


def defaults_tables() -> list[str]:
    lines: list[str] = []
    for folder in sorted(p for p in (RESULTS / "defaults").glob("*") if p.is_dir()):
        by_agent: dict[str, list[dict]] = defaultdict(list)
        for row in _load(folder):
            by_agent[row["agent"]].append(row)
        if not by_agent:
            continue
        sample = next(iter(by_agent.values()))[0]
        env_id, preset = sample["env"], sample.get("preset", "defaults")
        budget = max(row["timesteps"] for rows in by_agent.values() for row in rows)
        lines += [
            f"## {env_id} ({preset}), {budget} steps",
            "",
            f"`python benchmarks/defaults_check.py --env {env_id} --timesteps {budget}"
            + (f" --preset {preset}`" if preset != "defaults" else "`")
            + f" (deterministic evaluation, {sample['n_eval_episodes']} episodes a seed)",
            "",
            "| agent | seeds | mean of seed means | std over seeds | per seed |",
            "| --- | --- | --- | --- | --- |",
        ]
        for agent, rows in sorted(by_agent.items()):
            means = [row["eval_mean"] for row in sorted(rows, key=lambda r: r["seed"])]
            per_seed = ", ".join(f"{m:.0f}" for m in means)
            lines.append(f"| {agent} | {len(means)} | {np.mean(means):.1f} | {np.std(means):.1f} | {per_seed} |")
        lines.append("")
    return lines


def throughput_table() -> list[str]:
    path = RESULTS / "throughput.json"
    if not path.exists():
        return []
    data = json.loads(path.read_text())
    lines = [
        "## Throughput (env-steps per second, one torch thread, median of interleaved repeats)",
        "",
        "`python benchmarks/throughput.py` (configurations in the script's docstring)",
        "",
        "| env | baseline | n_envs | timesteps | OptionCritic | baseline | ratio |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in data["rows"]:
        lines.append(
            f"| {row['env']} | {row['baseline']} | {row['n_envs']} | {row['timesteps']} | {row['option_critic_fps']:.0f} "
            f"| {row['baseline_fps']:.0f} | {row['ratio']:.2f} |"
        )
    return [*lines, ""]


def four_rooms_table() -> list[str]:
    rows = _load(RESULTS / "four_rooms")
    if not rows:
        return []
    seeds = sorted({row["seed"] for row in rows})
    return [
        "## Four-Rooms: steps to goal and recovery after the goal change (paper Figure 1)",
        "",
        f"`python benchmarks/four_rooms.py --seeds {' '.join(map(str, seeds))}`: {rows[0]['episodes']} episodes, "
        f"goal moved to a random cell after episode {rows[0]['goal_change_after']}; recovery = episodes until the "
        "20-episode moving average is within 1.5x of its level over the 100 episodes before the change. Figure: "
        "`benchmarks/results/four_rooms/figure1_four_rooms.png`.",
        "",
        *four_rooms.summarise(rows),
        "",
    ]


def long_run_table() -> list[str]:
    rows = _load(RESULTS / "long_run")
    if not rows:
        return []
    lines = [
        "## Long runs: losses and parameters stay finite (1M steps, shipped zoo hyperparameters, flexible cost)",
        "",
        "`python benchmarks/long_run.py --env ENV --seed 0` (checked after every update; "
        "deterministic evaluation over 10 episodes)",
        "",
        "| env | seed | timesteps | updates checked | all finite | max abs loss | max abs parameter | eval mean | eval std |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in rows:
        lines.append(
            f"| {row['env']} | {row['seed']} | {row['timesteps']} | {row['updates_checked']} | {row['all_finite']} "
            f"| {row['max_abs_loss']:.1f} | {row['max_abs_parameter']:.2f} | {row['eval_mean']:.1f} | {row['eval_std']:.1f} |"
        )
    return [*lines, ""]


def main() -> None:
    lines = ["# Benchmark results", "", "Generated by `python benchmarks/report.py` from `benchmarks/results/`.", ""]
    lines += cartpole_table() + defaults_tables() + four_rooms_table() + long_run_table() + throughput_table()
    OUT.write_text("\n".join(lines))
    print(OUT.read_text())


if __name__ == "__main__":
    main()
