"""
The paper's figures from the committed raw results (no training), written to benchmarks/results/figures/:

- ``figure1_four_rooms.png``: steps to goal per training episode on Four-Rooms, before and after the goal moves
  (suite options: original, flexible and a fixed cost, at two termination learning rates);
- ``figure3_discrete.png``: training return per episode, CartPole-v1 and LunarLander-v3 (suite table1);
- ``figure4_mujoco.png``: training return against timesteps, HalfCheetah-v5 and Ant-v5 at 1M steps, the shipped
  entries and their baselines (suite mujoco);
- ``figure5_switches.png``: option changes per training episode, LunarLander-v3 and HalfCheetah-v5;
- ``sensitivity.png``: score and mean option duration against the deliberation cost (suite sensitivity);
- ``figure2_four_rooms.png``: where the options end on Four-Rooms, every seed of the entry's variants (suite options);
- ``figure2_interest.png``: where the options are interested on Four-Rooms, every seed of the interest variants;
- ``specialisation.png``: every Four-Rooms variant against the criteria of options that specialise (suite options);
- ``steps_budget.png``: training return against timesteps at the fixed step budget, the shipped entries and their
  baselines (suite steps);
- ``held_out.png``: training return against timesteps on the environments without an entry, OptionCritic through the
  fallback entry against PPO's zoo entry (suite own_env).
- ``fallback_tuning.png``: the same on the paper's environments with PPO's entries, where the fallback's settings are
  chosen (suite fallback_tuning).

Curves: mean over seeds with a 95% bootstrap band of the mean (none with one seed). Only finished runs (their JSON
exists) are drawn.

    python benchmarks/figures.py        # also run by python benchmarks/report.py
"""

import collections
import csv
import json
import sys
import textwrap
from collections.abc import Collection
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from aggregate import SENSITIVITY_ORDER, binned, bootstrap_ci, curve_band, iqm, sensitivity_score  # noqa: E402
from report import shown_runs  # noqa: E402
from zoo_suite import SENSITIVITY_ENVS, several_options, suite_results  # noqa: E402

RESULTS = Path(__file__).parent / "results"
COLORS = {
    "fixed_0.02": "tab:gray",
    "original": "tab:red",
    "flexible": "tab:blue",
    "fallback": "tab:blue",
    "ppo": "tab:green",
    "a2c": "tab:olive",
    "one_option": "tab:purple",
    "ppo_entry": "tab:cyan",
    "flexible_intra_policies": "tab:orange",
    "flexible_intra": "tab:brown",
    "flexible_normalized": "tab:pink",
    "flexible_intra_normalized": "black",
    "flexible_intra_normalized_own": "darkgoldenrod",
}


def save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def finished_runs(folder: Path, shown: bool = False) -> dict[str, list[list[dict]]]:
    """
    Variant -> list over seeds of the training episodes of each finished run in ``folder``.

    :param shown: Only the runs of the shipped entries, their baselines and the claims (``report.shown_runs``): the
        candidates are in RESULTS.md's "What was tried", not in the figures
    """
    runs: dict[str, list[list[dict]]] = {}
    kept = shown_runs()
    for result in sorted(folder.glob("*.json")):
        row = json.loads(result.read_text())
        variant = row["variant"]
        if shown and (row["suite"], row["env"], variant) not in kept:
            continue
        with result.with_name(result.stem + "_episodes.csv").open() as file:
            runs.setdefault(variant, []).append(list(csv.DictReader(file)))
    return runs


def band(ax, x: np.ndarray, curves: list[np.ndarray], label: str, color: str) -> None:
    mean, low, high = curve_band(curves)
    x = x[: len(mean)]
    ax.plot(x, mean, color=color, label=f"{label} (n={len(curves)} seeds)" if len(curves) > 1 else f"{label} (1 seed)")
    if len(curves) > 1:
        ax.fill_between(x, low, high, color=color, alpha=0.2)


def per_episode_panel(ax, runs: dict[str, list[list[dict]]], key: str, width: int) -> bool:
    drawn = False
    for variant, seeds in sorted(runs.items()):
        values = [row[key] for row in seeds[0]]
        if key == "switches" and values and values[0] == "":
            continue  # no options
        curves = [binned([float(row[key]) for row in episodes], width) for episodes in seeds]
        if min(len(curve) for curve in curves) == 0:
            continue
        band(ax, (np.arange(min(len(c) for c in curves)) + 1) * width, curves, variant, COLORS.get(variant, "gray"))
        drawn = True
    return drawn


def per_timestep_panel(ax, runs: dict[str, list[list[dict]]], key: str, step: int, total: int) -> bool:
    """Mean of ``key`` over the episodes ending in each bin of ``step`` timesteps."""
    edges = np.arange(0, total + step, step)
    drawn = False
    for variant, seeds in sorted(runs.items()):
        if key == "switches" and seeds[0] and seeds[0][0][key] == "":
            continue
        curves = []
        for episodes in seeds:
            t = np.array([int(row["timestep"]) for row in episodes])
            v = np.array([float(row[key]) for row in episodes])
            idx = np.digitize(t, edges[1:-1])
            curve = np.array([v[idx == b].mean() if np.any(idx == b) else np.nan for b in range(len(edges) - 1)])
            curves.append(curve)
        band(ax, edges[1:], curves, variant, COLORS.get(variant, "gray"))
        drawn = True
    return drawn


def figure1(results: Path, out: Path) -> Path | None:
    """
    Four-Rooms (suite options): steps to goal per training episode for the original option-critic, the flexible
    cost and a fixed cost, one panel per termination learning rate (the first with the entry's one-option run too);
    the dashed line is the goal change.
    """
    from zoo_suite import FOUR_ROOMS_FIXED_COST, FOUR_ROOMS_SLOW_TERMINATIONS

    runs = finished_runs(results / "zoo" / "options" / "FourRooms-v0") if (results / "zoo" / "options").exists() else {}
    costs = ("original", "flexible", f"fixed_{FOUR_ROOMS_FIXED_COST:g}")
    # one option (no choice, no termination) on the first panel: the flat agent with the same updates
    panels = [("terminations at the entry's learning rate", {cost: cost for cost in (*costs, "one_option")})]
    slow = f"_tls{FOUR_ROOMS_SLOW_TERMINATIONS:g}"
    panels.append((f"terminations at {FOUR_ROOMS_SLOW_TERMINATIONS:g}x that rate", {cost + slow: cost for cost in costs}))
    panels = [(title, names) for title, names in panels if any(name in runs for name in names)]
    if not panels:
        return None
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 3.2 * len(panels)), squeeze=False)
    for ax, (title, names) in zip(axes[:, 0], panels, strict=True):
        # drawn under the cost's name, so the two panels share colours and labels
        per_episode_panel(ax, {cost: runs[name] for name, cost in names.items() if name in runs}, "length", 20)
        ax.axvline(1000, color="gray", linestyle="--", linewidth=1)
        ax.set(title=f"Four-Rooms, {title}", xlabel="episode", ylabel="steps to goal (20-episode bins)")
        ax.set_yscale("log")
        ax.legend(fontsize=8)
    return save(fig, out / "figure1_four_rooms.png")


def figure3(results: Path, out: Path) -> Path | None:
    envs = [("CartPole-v1", 20), ("LunarLander-v3", 20)]
    data = {
        env: finished_runs(results / "zoo" / "table1" / env) for env, _ in envs if (results / "zoo" / "table1" / env).exists()
    }
    if not data:
        return None
    fig, axes = plt.subplots(len(data), 1, figsize=(7, 3.2 * len(data)), squeeze=False)
    for ax, (env, width) in zip(axes[:, 0], [e for e in envs if e[0] in data], strict=True):
        per_episode_panel(ax, data[env], "return", width)
        ax.set(title=f"{env}: training return (mean of {width}-episode bins)", xlabel="episode", ylabel="return")
        ax.legend(fontsize=8)
    return save(fig, out / "figure3_discrete.png")


def curves_on_budget(
    results: Path, out: Path, suite: str, budgets: dict[str, int], name: str, columns: int = 1
) -> Path | None:
    """A step-budget suite: the training return of every variant against timesteps, one panel per env."""
    envs = [env for env in budgets if list((results / "zoo" / suite / env).glob("*.json"))]
    if not envs:
        return None
    rows = -(-len(envs) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(7 * columns, 3.4 * rows), squeeze=False)
    for ax, env in zip(axes.flat, envs, strict=False):  # a last row with an empty panel
        runs = finished_runs(results / "zoo" / suite / env, shown=True)
        # a bin at least as long as the longest episode, so that an episode ends in every bin of every seed
        longest = max((int(row["length"]) for seeds in runs.values() for episodes in seeds for row in episodes), default=0)
        step = max(budgets[env] // 30, longest)
        per_timestep_panel(ax, runs, "return", step, budgets[env])
        ax.set(title=f"{env}: training return, episodes by {step}-step bin", xlabel="timesteps", ylabel="return")
        ax.legend(fontsize=7)
    for ax in axes.flat[len(envs) :]:
        ax.set_visible(False)
    return save(fig, out / name)


def steps_budget(results: Path, out: Path) -> Path | None:
    """Suite steps (CartPole-v1, LunarLander-v3 at a fixed step budget)."""
    from zoo_suite import STEP_BUDGETS

    return curves_on_budget(results, out, "steps", STEP_BUDGETS, "steps_budget.png")


def figure4(results: Path, out: Path) -> Path | None:
    """The paper's Figure 4 from suite mujoco (HalfCheetah-v5, Ant-v5 at 1M steps), the shipped entries' rows."""
    from zoo_suite import MUJOCO_STEPS

    return curves_on_budget(results, out, "mujoco", MUJOCO_STEPS, "figure4_mujoco.png")


def fallback_curves(results: Path, out: Path, suite: str, envs: Collection[str], name: str) -> Path | None:
    """A suite of the fallback entry against PPO's zoo entry, on each env's budget (the timesteps its runs record)."""
    budgets = {}
    for env in envs:
        runs = suite_results(results / "zoo", suite, env)
        if runs:
            budgets[env] = max(int(row["timesteps"]) for row in runs)
    return curves_on_budget(results, out, suite, budgets, name, columns=2)


def held_out(results: Path, out: Path) -> Path | None:
    """Suite own_env: the fallback entry against PPO's zoo entry where nothing was tuned."""
    from zoo_suite import OWN_ENVS

    return fallback_curves(results, out, "own_env", OWN_ENVS, "held_out.png")


def fallback_tuning(results: Path, out: Path) -> Path | None:
    """Suite fallback_tuning: the fallback entry against PPO's zoo entry where its settings are chosen."""
    from zoo_suite import FALLBACK_TUNING_ENVS

    return fallback_curves(results, out, "fallback_tuning", FALLBACK_TUNING_ENVS, "fallback_tuning.png")


def figure5(results: Path, out: Path) -> Path | None:
    panels = []
    lunar = results / "zoo" / "table1" / "LunarLander-v3"
    if list(lunar.glob("*.json")):
        panels.append(("LunarLander-v3", finished_runs(lunar), "episode"))
    cheetah = results / "zoo" / "mujoco" / "HalfCheetah-v5"
    if list(cheetah.glob("*.json")):
        panels.append(("HalfCheetah-v5", finished_runs(cheetah, shown=True), "timestep"))
    if not panels:
        return None
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 3.2 * len(panels)), squeeze=False)
    for ax, (env, runs, axis) in zip(axes[:, 0], panels, strict=True):
        if axis == "episode":
            per_episode_panel(ax, runs, "switches", 20)
            ax.set(xlabel="episode")
        else:
            per_timestep_panel(ax, runs, "switches", 25_000, 1_000_000)
            ax.set(xlabel="timesteps")
        ax.set(title=f"{env}: option changes per training episode", ylabel="switches / episode")
        ax.set_yscale("symlog", linthresh=1.0)
        ax.legend(fontsize=8)
    return save(fig, out / "figure5_switches.png")


def sensitivity(results: Path, out: Path) -> Path | None:
    by_env = {env: rows for env in SENSITIVITY_ENVS if (rows := suite_results(results / "zoo", "sensitivity", env))}
    if not by_env:
        return None
    fig, axes = plt.subplots(2, len(by_env), figsize=(4.6 * len(by_env), 6.4), squeeze=False)
    for col, (env, rows) in enumerate(by_env.items()):
        variants = [v for v in SENSITIVITY_ORDER if any(r["variant"] == v for r in rows)]
        for row_idx, (getter, label) in enumerate(
            [
                (sensitivity_score, "steps to goal (lower is better)" if env == "FourRooms-v0" else "average training return"),
                (lambda r: float(r["train_mean_option_duration"]), "mean option duration (steps)"),
            ]
        ):
            ax = axes[row_idx, col]
            for x, variant in enumerate(variants):
                scores = [getter(r) for r in rows if r["variant"] == variant]
                low, high = bootstrap_ci(scores)
                center = iqm(scores)
                color = "tab:blue" if variant.startswith("flexible") else "tab:gray"
                ax.errorbar([x], [center], yerr=[[center - low], [high - center]], fmt="o", color=color, capsize=3)
                ax.scatter([x] * len(scores), scores, s=8, color=color, alpha=0.4)
            ax.set_xticks(range(len(variants)), [v.replace("flexible_", "flex. ").replace("fixed_", "c=") for v in variants])
            ax.tick_params(axis="x", rotation=45)
            ax.set(ylabel=label)
            if row_idx == 1:
                ax.set_yscale("log")
            else:
                ax.set_title(f"{env}: IQM, 95% bootstrap CI, runs")
                if env == "FourRooms-v0":  # exact optimum for the first goal, by policy iteration
                    from sb3_options.envs.four_rooms import FourRoomsEnv

                    ax.axhline(FourRoomsEnv().optimal_expected_steps(), color="black", linestyle=":", label="optimal policy")
                    ax.legend(fontsize=8)
    return save(fig, out / "sensitivity.png")


def _grid(maps: list) -> np.ndarray:
    """A result file's per-option maps (None on walls) as an array (num_options, H, W), NaN on walls."""
    return np.array([[[np.nan if p is None else p for p in line] for line in m] for m in maps])


def _four_rooms_panels(rows: list[dict], variants: list[str], seeds: list[int], width: float, draw, label=str):
    """
    One Four-Rooms panel per (variant, seed), as Figure 2 and its interest maps draw them: ``draw(ax, row, live,
    colors)`` paints the cells and returns (what it drew, the title's end), then the greedy trajectory in the colour of
    its option and the goal go on top.

    :param width: Extra figure width (inches) beside the panels
    :param label: The row label of a variant
    :return: The figure, its axes, and what the last ``draw`` drew
    """
    from sb3_options.common.statistics import live_options

    fig, axes = plt.subplots(
        len(variants), len(seeds), figsize=(1.6 * len(seeds) + width, 1.8 * len(variants) + 0.6), squeeze=False,
        layout="constrained",
    )  # fmt: skip
    drawn = None
    option_colors = plt.get_cmap("tab10")
    for i, variant in enumerate(variants):
        by_seed = {row["seed"]: row for row in rows if row["variant"] == variant}
        for j, seed in enumerate(seeds):
            ax = axes[i, j]
            ax.set_xticks([])
            ax.set_yticks([])
            row = by_seed.get(seed)
            if row is None:
                ax.set_visible(False)
                continue
            shares = np.array(row["eval_option_shares"])
            live = live_options(shares) or [int(shares.argmax())]
            drawn, title = draw(ax, row, live, option_colors)
            path = np.array(row["greedy_trajectory"])
            for (r0, c0, k), (r1, c1, _) in zip(path[:-1], path[1:], strict=True):
                ax.plot([c0, c1], [r0, r1], color=option_colors(k % 10), linewidth=1.5)
            ax.scatter([row["eval_goal"][1]], [row["eval_goal"][0]], marker="*", color="red", s=40, zorder=3)
            ax.set_title(f"seed {seed}: {len(live)} live, {title}", fontsize=7)
            if j == 0:
                ax.set_ylabel(label(variant), fontsize=7)
    return fig, axes, drawn


def figure2(results: Path, out: Path) -> Path | None:
    """
    One panel per (variant, seed): the mean termination probability of the options live in evaluation, cell by cell,
    with the greedy trajectory drawn in the colour of its option, the goal, and the run's doorway ratio. Options are
    numbered arbitrarily in each run, so the live options are pooled rather than matched across seeds.
    """
    from matplotlib.colors import ListedColormap

    from sb3_options.envs.four_rooms import FourRoomsEnv

    rows = suite_results(results / "zoo", "options", "FourRooms-v0")
    kept = shown_runs()
    rows = [row for row in rows if "termination_maps" in row and several_options(row)]
    rows = [row for row in rows if (row["suite"], row["env"], row["variant"]) in kept]
    if not rows:
        return None
    # the variants run on the suite's usual seed count (the most common one): a probe on one or two seeds is in
    # RESULTS.md's tables, not a row of panels here; a variant run on more seeds is drawn on the seeds all share
    seed_counts = collections.Counter(row["variant"] for row in rows)
    full = collections.Counter(seed_counts.values()).most_common(1)[0][0]
    variants = sorted((v for v, count in seed_counts.items() if count >= full), key=lambda v: (v != "original", v))
    seeds = sorted(set.intersection(*({row["seed"] for row in rows if row["variant"] == v} for v in variants)))
    wall_mask = FourRoomsEnv().wall_mask

    def terminations(ax, row: dict, live: list[int], _colors) -> tuple:
        image = ax.imshow(_grid(row["termination_maps"])[live].mean(axis=0), cmap="Blues", vmin=0.0, vmax=1.0,
                          interpolation="nearest")  # fmt: skip
        ax.imshow(np.ma.masked_where(~wall_mask, wall_mask), cmap=ListedColormap(["gold"]), interpolation="nearest")
        return image, f"x{row['doorway_termination_ratio']:.1f}"

    fig, axes, image = _four_rooms_panels(rows, variants, seeds, 1.5, terminations)
    title = "Four-Rooms: mean termination probability of the live options (x: doorway ratio), greedy path by option"
    fig.suptitle(title, fontsize=9)
    if image is not None:
        fig.colorbar(image, ax=axes, shrink=0.6, label="termination probability")
    fig.savefig(out / "figure2_four_rooms.png", dpi=110)
    plt.close(fig)
    return out / "figure2_four_rooms.png"


def figure2_interest(results: Path, out: Path) -> Path | None:
    """
    The interest functions' maps on Four-Rooms, beside Figure 2's terminations: one panel per (variant, seed) of the
    options suite's interest variants, each cell coloured by the live option most interested in it (its shade the
    interest), with the greedy trajectory in the colour of its option and the run's room purity.
    """
    from matplotlib.colors import to_rgb

    from sb3_options.envs.four_rooms import FourRoomsEnv

    rows = [row for row in suite_results(results / "zoo", "options", "FourRooms-v0") if "interest_maps" in row]
    if not rows:
        return None
    wall_mask = FourRoomsEnv().wall_mask

    def interests(ax, row: dict, live: list[int], option_colors) -> tuple:
        interest = _grid(row["interest_maps"])
        best = np.array(live)[np.nan_to_num(interest[live], nan=-1.0).argmax(axis=0)]
        image = np.ones((*wall_mask.shape, 3))
        for (r, c), k in np.ndenumerate(best):
            if not wall_mask[r, c]:
                level = float(interest[k, r, c])
                image[r, c] = 1.0 - level * (1.0 - np.array(to_rgb(option_colors(k % 10))))
        image[wall_mask] = to_rgb("gold")
        return ax.imshow(image, interpolation="nearest"), f"purity {row.get('eval_room_purity', float('nan')):.2f}"

    variants = sorted({row["variant"] for row in rows})
    # the seeds every variant has, so that the grid has no empty panels where one variant ran more seeds
    seeds = sorted(set.intersection(*({row["seed"] for row in rows if row["variant"] == v} for v in variants)))
    fig, _, _ = _four_rooms_panels(
        rows, variants, seeds, 1.0, interests, label=lambda v: textwrap.fill(v.replace("_", " "), 24)
    )
    fig.suptitle("Four-Rooms: the live option most interested in each cell (shade: its interest), greedy path", fontsize=9)
    fig.savefig(out / "figure2_interest.png", dpi=110)
    plt.close(fig)
    return out / "figure2_interest.png"


def _family(variant: str) -> tuple[str, str]:
    """:return: The colour and legend label of a Four-Rooms variant's family (which mechanism it varies)"""
    if variant in ("flexible", "original", "one_option"):
        labels = {"flexible": "the entry", "original": "original option-critic", "one_option": "one option"}
        return COLORS[variant], labels[variant]
    if "interest" in variant:
        return "tab:orange", "interest functions"
    if "option_weighted" in variant:
        return "tab:green", "option-weighted multi-update"
    return "tab:gray", "other one-change candidates"


def _short(variant: str) -> str:
    """A Four-Rooms variant's name in a crowded panel: ``interest`` for ``flexible_interest_boltzmann_0.05``, without the
    ``flexible_`` that every variant but the original's shares"""
    return variant.replace("flexible_interest_boltzmann_0.05", "interest").removeprefix("flexible_")


def specialisation(results: Path, out: Path, min_seeds: int = 10) -> Path | None:
    """
    Every Four-Rooms variant of suite options run on at least ``min_seeds`` seeds, one point each, against the criteria
    of options that specialise (report.SPECIALISATION_CRITERIA, the shaded corners): steps to the goal before it moves
    (mean) against the recovery episodes (median over the seeds that recover), as the criterion measures them (each
    run against its own level before the change) and to one bar for every run (zoo_suite.recovery_to_fixed_level);
    and, where the result files have the room purity, live options in evaluation against the room purity (means),
    the median doorway ratio written by each. The recovery panels name the entry, the original option-critic, one
    option, each family's point that recovers fastest and the points that learn within the criterion; names are
    shortened (:func:`_short`).
    """
    from report import SPECIALISATION_CRITERIA
    from zoo_suite import FIXED_RECOVERY_LEVEL, recovery_to_fixed_level

    bars = {key: bar for key, _, bar, _ in SPECIALISATION_CRITERIA}
    folder = results / "zoo" / "options" / "FourRooms-v0"
    by_variant: dict[str, list[dict]] = collections.defaultdict(list)
    for row in suite_results(results / "zoo", "options", "FourRooms-v0"):
        by_variant[row["variant"]].append(row)
    groups = {variant: rows for variant, rows in sorted(by_variant.items()) if len(rows) >= min_seeds}
    if not groups:
        return None

    def finite(values: list) -> list[float]:
        return [float(v) for v in values if v is not None and np.isfinite(v)]

    steps_bar, recovery_bar = bars["train_steps_before_change"], bars["train_recovery_episodes"]
    fig, (own, fixed, rooms) = plt.subplots(1, 3, figsize=(18, 5.6))
    for ax, recovery_of, ylabel in (
        (own, lambda row: row.get("train_recovery_episodes"),
         f"episodes to recover, each run to its own level (median; criterion <= {recovery_bar:g})"),
        (fixed, lambda row: recovery_to_fixed_level(row, folder),
         f"episodes to recover to {FIXED_RECOVERY_LEVEL:g}x the optimum, every run (median)"),
    ):  # fmt: skip
        points = {}  # variant -> (steps, recovery, family)
        for variant, rows in groups.items():
            recovery = finite([recovery_of(row) for row in rows if row.get("goal_change_episode") is not None])
            if recovery:
                steps = np.mean(finite([row.get("train_steps_before_change") for row in rows]))
                points[variant] = (steps, np.median(recovery), _family(variant))
        fastest: dict[str, str] = {}
        for variant, (_, recovery, (_, family)) in points.items():
            if family not in fastest or recovery < points[fastest[family]][1]:
                fastest[family] = variant
        named = {"flexible", "original", "one_option", *fastest.values()}
        named |= {variant for variant, (steps, _, _) in points.items() if steps <= steps_bar}
        families = {}
        for variant, (x, y, (color, family)) in points.items():
            families[family] = ax.scatter([x], [y], color=color, s=30, zorder=3)
            if variant in named:
                ax.annotate(_short(variant), (x, y), fontsize=6, xytext=(3, 2), textcoords="offset points")
        ax.set_xlabel(f"steps to the goal before it moves (mean; criterion <= {steps_bar:g}, optimal 15)")
        ax.set_ylabel(ylabel)
        ax.legend(families.values(), families.keys(), fontsize=7, loc="upper right")
    x0, y0 = own.get_xlim()[0], own.get_ylim()[0]
    own.add_patch(plt.Rectangle((x0, y0), steps_bar - x0, recovery_bar - y0, color="tab:green", alpha=0.15, zorder=1))
    own.set_title(f"Learning against recovery (the criterion's), variants with >= {min_seeds} seeds", fontsize=9)
    fixed.set_title("Learning against recovery to one bar for every run", fontsize=9)

    live_bar, purity_bar = bars["eval_live_options"], bars["eval_room_purity"]
    for variant, rows in groups.items():
        purity = finite([row.get("eval_room_purity") for row in rows])
        if purity:
            x, y = np.mean(finite([row.get("eval_live_options") for row in rows])), np.mean(purity)
            rooms.scatter([x], [y], color=_family(variant)[0], s=30, zorder=3)
            doorway = finite([row.get("doorway_termination_ratio") for row in rows if several_options(row)])
            ratio = f" (x{np.median(doorway):.2f})" if doorway else ""
            rooms.annotate(f"{_short(variant)}{ratio}", (x, y), fontsize=6, xytext=(3, 2), textcoords="offset points")
    rooms.set_xlim(0.8, 4.2)
    rooms.set_ylim(0.3, 1.0)
    rooms.add_patch(plt.Rectangle((live_bar, purity_bar), 4.2 - live_bar, 1.0 - purity_bar, color="tab:green", alpha=0.15))
    rooms.set_xlabel(f"live options in greedy evaluation (mean; criterion >= {live_bar:g})")
    rooms.set_ylabel(f"room purity of the live options (mean; criterion >= {purity_bar:g})")
    doorway_bar = bars["doorway_termination_ratio"]
    rooms.set_title(f"How the options divide the rooms (x: doorway ratio, criterion >= {doorway_bar:g})", fontsize=9)
    fig.suptitle(
        "Four-Rooms against the criteria of options that specialise (shaded: where every criterion of a panel holds; "
        "interest = flexible_interest_boltzmann_0.05)",
        fontsize=9,
    )
    return save(fig, out / "specialisation.png")


FIGURES = (figure1, figure2, figure2_interest, specialisation, figure3, figure4, figure5, sensitivity, steps_budget, held_out)
FIGURES += (fallback_tuning,)


def make_all(results: Path = RESULTS) -> list[Path]:
    """Write every figure whose results exist; return their paths."""
    out = results / "figures"
    out.mkdir(parents=True, exist_ok=True)
    return [path for make in FIGURES if (path := make(results, out)) is not None]


if __name__ == "__main__":
    for written in make_all():
        print(f"wrote {written}")
