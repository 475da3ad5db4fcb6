"""
Four-Rooms, the paper's Figure 1: steps to goal per episode, the goal moved to a random cell after episode 1000,
original option-critic against the flexible deliberation cost and a fixed cost, two termination learning rates,
several runs each. Tabular option-critic: one-hot states, linear heads, plain SGD (so that ``termination_coef`` is
exactly the ratio of the termination learning rate to the others), one update every ``n_steps`` steps.

One JSON file per (variant, termination learning rate, seed) in benchmarks/results/four_rooms/; finished runs are
skipped, so an interrupted sweep continues where it stopped. ``--plot`` only redraws the figure from the files.

    python benchmarks/four_rooms.py --seeds 0 1 2 3 4 5 6 7 8 9
    python benchmarks/four_rooms.py --plot
"""

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import StopTrainingOnMaxEpisodes
from stable_baselines3.common.env_util import make_vec_env

from sb3_options import DeliberationCostCallback, OptionCritic, OptionEpisodeRecorder

RESULTS = Path(__file__).parent / "results" / "four_rooms"
VARIANTS = ("original", "flexible", "fixed")
FIXED_COST = 0.02
#: The tabular configuration (also the zoo's FourRooms-v0 entry, with the learning rate per sample)
TABULAR = dict(
    n_steps=16,
    batch_size=None,
    n_epochs=1,
    gae_lambda=0.95,
    gamma=0.99,
    learning_rate=8.0,  # SGD on the batch mean: 0.5 per sample, as the critic rate of Bacon et al.
    normalize_advantage=False,
    max_grad_norm=1e9,
    vf_coef=0.5,
    ent_coef=0.0,
    num_options=4,
    epsilon=0.05,
    policy_kwargs=dict(net_arch=[], ortho_init=False, optimizer_class=th.optim.SGD, optimizer_kwargs={}),
)
TERMINATION_COEFS = (0.5, 0.1)


def run(variant: str, termination_coef: float, seed: int, episodes: int, change_after: int) -> dict:
    env = make_vec_env("FourRooms-v0", n_envs=1, seed=seed, env_kwargs=dict(goal_change_episodes=change_after))
    four_rooms = env.envs[0].unwrapped
    first_goal = four_rooms.goal
    model = OptionCritic(
        "MlpPolicy",
        env,
        seed=seed,
        termination_coef=termination_coef,
        deliberation_cost=FIXED_COST if variant == "fixed" else 0.0,
        **TABULAR,
    )
    recorder = OptionEpisodeRecorder()
    callbacks = [StopTrainingOnMaxEpisodes(episodes), recorder]
    if variant == "flexible":
        callbacks.append(DeliberationCostCallback())
    start = time.time()
    model.learn(10**8, callback=callbacks)
    second_goal = four_rooms.goal
    return {
        "variant": variant,
        "termination_coef": termination_coef,
        "termination_lr_per_sample": termination_coef * TABULAR["learning_rate"] / TABULAR["n_steps"],
        "seed": seed,
        "episodes": episodes,
        "goal_change_after": change_after,
        "goals": [list(first_goal), list(second_goal)],
        "optimal_expected_steps": [
            four_rooms.optimal_expected_steps(goal=first_goal),
            four_rooms.optimal_expected_steps(goal=second_goal),
        ],
        "lengths": [row["length"] for row in recorder.episodes],
        "switches": [row["switches"] for row in recorder.episodes],
        "timesteps": model.num_timesteps,
        "seconds": time.time() - start,
    }


def recovery_episodes(lengths: np.ndarray, change_after: int, window: int = 20, factor: float = 1.5) -> int | None:
    """Episodes after the change until the moving average of ``window`` episodes is within ``factor`` of its level before."""
    before = lengths[change_after - 100 : change_after].mean()
    after = lengths[change_after:]
    for end in range(window, len(after) + 1):
        if after[end - window : end].mean() <= factor * before:
            return end
    return None


def summarise(rows: list[dict]) -> list[str]:
    lines = [
        "| variant | termination coef | runs | steps to goal, last 100 before change | optimal (expected) "
        "| episodes to recover (mean, std) | not recovered |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    groups: dict[tuple[str, float], list[dict]] = {}
    for row in rows:
        groups.setdefault((row["variant"], row["termination_coef"]), []).append(row)
    for (variant, coef), group in sorted(groups.items()):
        change = group[0]["goal_change_after"]
        before = [np.mean(row["lengths"][change - 100 : change]) for row in group]
        optimal = [row["optimal_expected_steps"][0] for row in group]
        recoveries = [recovery_episodes(np.asarray(row["lengths"], dtype=float), change) for row in group]
        done = [r for r in recoveries if r is not None]
        recovery = f"{np.mean(done):.0f}, {np.std(done):.0f}" if done else "-"
        lines.append(
            f"| {variant} | {coef} | {len(group)} | {np.mean(before):.1f} +/- {np.std(before):.1f} | {np.mean(optimal):.1f} "
            f"| {recovery} | {len(recoveries) - len(done)} |"
        )
    return lines


def plot(rows: list[dict], path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    coefs = sorted({row["termination_coef"] for row in rows}, reverse=True)
    fig = Figure(figsize=(6 * len(coefs), 4))
    FigureCanvasAgg(fig)
    for panel, coef in enumerate(coefs):
        ax = fig.add_subplot(1, len(coefs), panel + 1)
        for variant in VARIANTS:
            group = [row for row in rows if row["variant"] == variant and row["termination_coef"] == coef]
            if not group:
                continue
            n = min(len(row["lengths"]) for row in group)
            lengths = np.array([row["lengths"][:n] for row in group], dtype=float)
            # 20-episode moving average per run, then mean and 95% confidence band over runs
            kernel = np.ones(20) / 20
            smooth = np.array([np.convolve(run, kernel, mode="valid") for run in lengths])
            mean = smooth.mean(axis=0)
            half = 1.96 * smooth.std(axis=0, ddof=1) / np.sqrt(len(smooth)) if len(smooth) > 1 else 0 * mean
            x = np.arange(len(mean)) + 20
            ax.plot(x, mean, label=f"{variant} ({len(group)} runs)")
            ax.fill_between(x, mean - half, mean + half, alpha=0.25)
        change = rows[0]["goal_change_after"]
        ax.axvline(change, color="gray", linestyle="--", linewidth=1)
        ax.set_yscale("log")
        ax.set_xlabel("episode")
        ax.set_ylabel("steps to goal (20-episode moving average)")
        ax.set_title(f"Four-Rooms, termination coef {coef} (lr per sample {coef * 0.5:g})")
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=list(range(10)))
    parser.add_argument("--variants", nargs="+", choices=VARIANTS, default=list(VARIANTS))
    parser.add_argument("--termination-coefs", type=float, nargs="+", default=list(TERMINATION_COEFS))
    parser.add_argument("--episodes", type=int, default=2000)
    parser.add_argument("--change-after", type=int, default=1000)
    parser.add_argument("--plot", action="store_true", help="only redraw the figure and table from the result files")
    args = parser.parse_args()
    th.set_num_threads(1)  # one core per run: two runs share this 2-core machine
    RESULTS.mkdir(parents=True, exist_ok=True)
    if not args.plot:
        for seed in args.seeds:
            for coef in args.termination_coefs:
                for variant in args.variants:
                    path = RESULTS / f"{variant}_tc{coef:g}_seed{seed}.json"
                    if not path.exists():
                        path.write_text(json.dumps(run(variant, coef, seed, args.episodes, args.change_after)) + "\n")
                        print(f"done {path.name}", flush=True)
    rows = [json.loads(path.read_text()) for path in sorted(RESULTS.glob("*.json"))]
    if rows:
        plot(rows, RESULTS / "figure1_four_rooms.png")
        table = "\n".join(summarise(rows))
        (RESULTS / "summary.md").write_text(table + "\n")
        print(table)


if __name__ == "__main__":
    main()
