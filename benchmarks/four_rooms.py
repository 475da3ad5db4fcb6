"""
Four-Rooms, the paper's Figure 1: steps to goal per episode, the goal moved to a random cell after episode 1000,
original option-critic against the flexible deliberation cost and a fixed cost, two termination learning rates,
several runs each. Tabular option-critic: one-hot states, linear heads (no hidden layer), the PPO-style update with
Adam (the zoo's FourRooms-v0 entry); the termination learning rate is set through its own parameter group
(``policy_kwargs=dict(termination_lr_scale=...)``).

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
#: The tabular configuration (also the zoo's FourRooms-v0 entry)
TABULAR = dict(
    learning_rate=3e-3,
    n_steps=128,
    batch_size=32,
    n_epochs=4,
    gae_lambda=0.95,
    gamma=0.99,
    ent_coef=0.01,
    num_options=4,
    epsilon=0.05,
)
POLICY_KWARGS = dict(net_arch=[], ortho_init=False)
#: Termination learning rates, relative to the learning rate of the other heads
TERMINATION_LR_SCALES = (1.0, 0.25)


def run(variant: str, termination_lr_scale: float, seed: int, episodes: int, change_after: int) -> dict:
    env = make_vec_env("FourRooms-v0", n_envs=1, seed=seed, env_kwargs=dict(goal_change_episodes=change_after))
    four_rooms = env.envs[0].unwrapped
    first_goal = four_rooms.goal
    model = OptionCritic(
        "MlpPolicy",
        env,
        seed=seed,
        deliberation_cost=FIXED_COST if variant == "fixed" else 0.0,
        policy_kwargs=dict(**POLICY_KWARGS, termination_lr_scale=termination_lr_scale),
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
        "termination_lr_scale": termination_lr_scale,
        "termination_lr": termination_lr_scale * TABULAR["learning_rate"],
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
        "| variant | termination lr | runs | steps to goal, last 100 before change | optimal (expected) "
        "| option switches per episode, same episodes | episodes to recover (mean, std) | not recovered |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    groups: dict[tuple[str, float], list[dict]] = {}
    for row in rows:
        groups.setdefault((row["variant"], row["termination_lr_scale"]), []).append(row)
    for (variant, scale), group in sorted(groups.items()):
        change = group[0]["goal_change_after"]
        before = [np.mean(row["lengths"][change - 100 : change]) for row in group]
        optimal = [row["optimal_expected_steps"][0] for row in group]
        switches = [np.mean(row["switches"][change - 100 : change]) for row in group]
        recoveries = [recovery_episodes(np.asarray(row["lengths"], dtype=float), change) for row in group]
        done = [r for r in recoveries if r is not None]
        recovery = f"{np.mean(done):.0f}, {np.std(done):.0f}" if done else "-"
        lr = scale * TABULAR["learning_rate"]
        lines.append(
            f"| {variant} | {lr:g} | {len(group)} | {np.mean(before):.1f} +/- {np.std(before):.1f} "
            f"| {np.mean(optimal):.1f} | {np.mean(switches):.2f} | {recovery} | {len(recoveries) - len(done)} |"
        )
    return lines


def plot(rows: list[dict], path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    coefs = sorted({row["termination_lr_scale"] for row in rows}, reverse=True)
    fig = Figure(figsize=(6 * len(coefs), 4))
    FigureCanvasAgg(fig)
    for panel, coef in enumerate(coefs):
        ax = fig.add_subplot(1, len(coefs), panel + 1)
        for variant in VARIANTS:
            group = [row for row in rows if row["variant"] == variant and row["termination_lr_scale"] == coef]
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
            ax.fill_between(x, np.maximum(mean - half, 1.0), mean + half, alpha=0.25)  # log axis: keep the band >= 1
        change = rows[0]["goal_change_after"]
        ax.axvline(change, color="gray", linestyle="--", linewidth=1)
        ax.set_yscale("log")
        ax.set_xlabel("episode")
        ax.set_ylabel("steps to goal (20-episode moving average, 95% CI)")
        ax.set_title(f"Four-Rooms, termination learning rate {coef * TABULAR['learning_rate']:g}")
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=list(range(10)))
    parser.add_argument("--variants", nargs="+", choices=VARIANTS, default=list(VARIANTS))
    parser.add_argument("--termination-lr-scales", type=float, nargs="+", default=list(TERMINATION_LR_SCALES))
    parser.add_argument("--episodes", type=int, default=2000)
    parser.add_argument("--change-after", type=int, default=1000)
    parser.add_argument("--plot", action="store_true", help="only redraw the figure and table from the result files")
    args = parser.parse_args()
    th.set_num_threads(1)  # one core per run: two runs share this 2-core machine
    RESULTS.mkdir(parents=True, exist_ok=True)
    if not args.plot:
        for seed in args.seeds:
            for scale in args.termination_lr_scales:
                for variant in args.variants:
                    path = RESULTS / f"{variant}_tls{scale:g}_seed{seed}.json"
                    if not path.exists():
                        path.write_text(json.dumps(run(variant, scale, seed, args.episodes, args.change_after)) + "\n")
                        print(f"done {path.name}", flush=True)
    rows = [json.loads(path.read_text()) for path in sorted(RESULTS.glob("*.json"))]
    if rows:
        plot(rows, RESULTS / "figure1_four_rooms.png")
        table = "\n".join(summarise(rows))
        (RESULTS / "summary.md").write_text(table + "\n")
        print(table)


if __name__ == "__main__":
    main()
