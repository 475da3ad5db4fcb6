"""
Regenerate the benchmark tables from the committed raw results (no training):

    python benchmarks/report.py            # writes benchmarks/RESULTS.md and prints it
"""

import functools
import json
import sys
from collections import defaultdict
from collections.abc import Collection
from pathlib import Path
from typing import NamedTuple

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from aggregate import SENSITIVITY_ORDER, bootstrap_ci, iqm, sensitivity_score  # noqa: E402
from zoo_suite import (  # noqa: E402
    FALLBACK_TUNING_ENVS,
    FIXED_RECOVERY_LEVEL,
    MUJOCO_STEPS,
    OWN_ENVS,
    PAPER_EPISODES,
    SENSITIVITY_ENVS,
    STEP_BUDGETS,
    recovery_to_fixed_level,
    several_options,
    suite_results,
)

RESULTS = Path(__file__).parent / "results"
OUT = Path(__file__).parent / "RESULTS.md"


def defaults_suite_table() -> list[str]:
    """Suite defaults: OptionCritic (flexible cost) and PPO with their constructor defaults, and a random policy."""
    rows = zoo_rows("defaults")
    if not rows:
        return []
    lines = [
        "## Do the defaults learn? (suite defaults)",
        "",
        "`python benchmarks/zoo_suite.py --suite defaults --env ENV --seeds 0 1 2`: `benchmarks/defaults.yml` names "
        "only the policy and the budget, so the zoo builds each algorithm with its constructor defaults (Pendulum-v1: "
        "the zoo's PPO hyperparameters for both, without gSDE); `random`: uniform actions. Deterministic evaluation of "
        "the final policy (episodes a seed in the table).",
        "",
        "| env | steps | variant | eval episodes | eval return, mean +/- std over seeds | per seed | mean option duration |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for (env_id, variant), group in _by(rows, "env", "variant").items():
        steps = max(row["timesteps"] for row in rows if row["env"] == env_id)
        options = "train_mean_option_duration" in group[0]
        duration = _mean_std([r["train_mean_option_duration"] for r in group]) if options else "-"
        per_seed = ", ".join(f"{row['eval_mean']:.0f}" for row in group)
        mean = _mean_std([r["eval_mean"] for r in group])
        episodes = "/".join(sorted({str(len(r["eval_returns"])) for r in group}))
        lines.append(f"| {env_id} | {steps} | {variant} | {episodes} | {mean} | {per_seed} | {duration} |")
    return [*lines, ""]


def throughput_table() -> list[str]:
    # OptionCritic's optimizer; the reruns measure rows of the first file again on code with the same rollout and update
    files = {
        "throughput.json": "foreach",
        "throughput_rerun.json": "foreach, rerun",
        "throughput_rerun_48.json": "foreach, rerun, 48 pairs",
        "throughput_rerun_48_repeat.json": "foreach, rerun, 48 pairs, repeated",
        "throughput_optimizer_loop.json": "loop",
        "throughput_own_env.json": "the zoo's settings (--zoo)",
        "throughput_own_env_repeat.json": "the zoo's settings (--zoo), repeated",
        "throughput_own_env_fused_baseline.json": "the zoo's settings, PPO's optimizer fused too (--baseline-fused)",
    }
    runs = {
        optimizer: json.loads((RESULTS / name).read_text()) for name, optimizer in files.items() if (RESULTS / name).exists()
    }
    if not runs:
        return []
    lines = [
        "## Throughput (env-steps per second, one torch thread, alternating chunks)",
        "",
        "`python benchmarks/throughput.py` (configurations in the script's docstring): OptionCritic and the baseline "
        "train in alternating chunks; steps per second over all of a model's chunks by the wall clock; ratios the "
        "median of the chunk pairs' ratios (their range in brackets), in the process's CPU time (what the code costs, "
        "without the time the process waited for its core on a shared host) and by the wall clock ('-': a file from "
        "before CPU time was recorded, whose ratio is the wall clock's). OptionCritic's optimizer: the implementation "
        "its default gave when the file was measured (foreach, the per-tensor loop's numbers; fused, the default "
        "since, the same update rounded differently), as the file records it; `--optimizer-loop` gives it the "
        "per-tensor loop that A2C and PPO run on CPU.",
        "",
        "| env | baseline | n_envs | OptionCritic optimizer | chunks x steps | OptionCritic | baseline "
        "| ratio, CPU time (chunk range) | ratio, wall clock (chunk range) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]

    def spread(ratios: list[float]) -> str:
        return f"{min(ratios):.2f}-{max(ratios):.2f}"

    for label, data in runs.items():
        for row in data["rows"]:
            recorded = row.get("optimizers", {}).get("option_critic")
            optimizer = label if recorded is None else f"{recorded}, {label}"
            if row.get("clock") == "cpu":
                cpu = f"{row['ratio']:.2f} ({spread(row['chunk_ratios'])})"
                wall = f"{row['wall_ratio']:.2f} ({spread(row['wall_chunk_ratios'])})"
            else:
                cpu, wall = "-", f"{row['ratio']:.2f} ({spread(row['chunk_ratios'])})"
            lines.append(
                f"| {row['env']} | {row['baseline']} | {row['n_envs']} | {optimizer} "
                f"| {row['chunks']} x {row['chunk_steps']} "
                f"| {row['option_critic_fps']:.0f} | {row['baseline_fps']:.0f} | {cpu} | {wall} |"
            )
    return [*lines, ""]


def throughput_breakdown_table() -> list[str]:
    path = RESULTS / "throughput_breakdown.json"
    if not path.exists():
        return []
    lines = [
        "### Where the time goes (`python benchmarks/throughput.py --breakdown`)",
        "",
        "CPU microseconds per rollout (with its update) of each phase, OptionCritic / baseline, and the torch operations "
        "a rollout and an update run (counted by torch's profiler: exact, whatever the host's speed). The policy step "
        "is OptionCritic's `_act` (all option heads, the termination draws and the option choice, the action) against "
        "`ActorCriticPolicy.forward`; the values at the rollout's end are OptionCritic's continuation values "
        "(the whole network: the terminations need the policy's latent) against the critic alone.",
        "",
    ]
    rows = json.loads(path.read_text())["rows"]
    phases = list(rows[0]["option_critic"]["us_per_rollout"])
    lines += [
        "| env | baseline | " + " | ".join(phases) + " | torch ops / rollout | torch ops / update |",
        "| --- | --- | " + " | ".join("---" for _ in phases) + " | --- | --- |",
    ]
    for row in rows:
        oc, base = row["option_critic"], row["baseline"]
        cells = [f"{oc['us_per_rollout'][p]:.0f} / {base['us_per_rollout'][p]:.0f}" for p in phases]
        ops = [f"{oc['torch_ops'][part]:.0f} / {base['torch_ops'][part]:.0f}" for part in ("rollout", "update")]
        lines.append(f"| {row['env']} | {row['form']} | " + " | ".join(cells + ops) + " |")
    return [*lines, ""]


# Table 1 of the paper: average training reward, original option-critic and flexible deliberation cost.
PAPER_TABLE1 = {
    "CartPole-v1": (328.586, 415.418),
    "LunarLander-v3": (191.286, 225.70),
    "Ant-v5": (680.717, 1287.45),
    "HalfCheetah-v5": (1738.108, 2001.45),
}
PAPER_BUDGET = {"CartPole-v1": "1700 episodes", "LunarLander-v3": "2000 episodes", "Ant-v5": "4000 episodes",
                "HalfCheetah-v5": "1000 episodes"}  # fmt: skip


def _mean_std(values: list[float], digits: int = 1) -> str:
    if not values:
        return "-"
    return f"{np.mean(values):.{digits}f} +/- {np.std(values):.{digits}f} ({len(values)})"


def _by(rows: list[dict], *keys: str) -> dict[tuple, list[dict]]:
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for row in rows:
        groups[tuple(row[key] for key in keys)].append(row)
    return {key: sorted(value, key=lambda r: r["seed"]) for key, value in sorted(groups.items())}


def _shown(rows: list[dict]) -> list[dict]:
    """The rows of the shipped entries, their baselines and the claims (``shown_runs``)."""
    shown = shown_runs()
    return [row for row in rows if (row["suite"], row["env"], row["variant"]) in shown]


def zoo_rows(suite: str) -> list[dict]:
    envs = SENSITIVITY_ENVS if suite == "sensitivity" else sorted(p.name for p in (RESULTS / "zoo" / suite).glob("*"))
    return [row for env_id in envs for row in suite_results(RESULTS / "zoo", suite, env_id)]


def _per_seed(rows: list[dict], key: str, digits: int = 0) -> str:
    return _mean_std([row[key] for row in rows], digits) + "; " + ", ".join(f"{row[key]:.{digits}f}" for row in rows)


def _counts_per_seed(rows: list[dict], key: str) -> str:
    """Integer counts (live options): the mean to one digit, then each seed's."""
    return _mean_std([row[key] for row in rows]) + "; " + ", ".join(str(row[key]) for row in rows)


def _finite_weights(rows: list[dict]) -> str:
    if any("parameters_finite" not in row for row in rows):
        return "-"  # results written before the check
    return f"{all(row['parameters_finite'] for row in rows)} ({max(row['max_abs_parameter'] for row in rows):.1f})"


RUN_TABLES = {  # suite -> heading and what its runs train (one row per env and variant)
    "mujoco": (
        "MuJoCo at 1M steps (suite mujoco)",
        "`python benchmarks/zoo_suite.py --suite mujoco --env ENV --variants VARIANT --seeds SEED`: the shipped entry "
        "(`ppo_entry`: PPO on the same hyperparameters and network, the shared trunk as the first layers of both heads; "
        "on Ant-v5 `flexible_intra_normalized_own` is the shipped entry, `flexible` and `original` the entry without its "
        "intra-option keys)",
    ),
}


def runs_table(suite: str) -> list[str]:
    """Suite mujoco or candidates: return and option structure of each variant, seed by seed."""
    rows = _shown(zoo_rows(suite))
    if not rows:
        return []
    heading, trains = RUN_TABLES[suite]
    lines = [
        f"## {heading}",
        "",
        f"{trains}; on VecNormalize entries the statistics are resumed with each checkpoint; deterministic evaluation over "
        "10 episodes of "
        "the final policy with the statistics frozen. Live options: at least 10% of the steps (training: all steps; "
        "evaluation: the 10 episodes). Weights: whether every weight of the final model is finite, and the largest in "
        "absolute value ('-' where a result file does not record them). A result file's `written_by` field names the "
        "script that trained it where that was not the suite (the suite trains the same runs). Mean +/- std over seeds "
        "(per seed).",
        "",
        "| env | variant | seeds | eval return (per seed) | train average return | live options train (per seed) "
        "| live options eval (per seed) | option shares eval, seed by seed | mean option duration | weights finite (max abs) "
        "| wall time (min) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for (env_id, variant), group in _by(rows, "env", "variant").items():
        options = "train_live_options" in group[0]
        cells = [
            env_id,
            variant,
            ", ".join(str(r["seed"]) for r in group),
            _per_seed(group, "eval_mean"),
            _mean_std([r["train_average_return"] for r in group]),
            _counts_per_seed(group, "train_live_options") if options else "-",
            _counts_per_seed(group, "eval_live_options") if options else "-",
            "; ".join("/".join(f"{share:.2f}" for share in r["eval_option_shares"]) for r in group) if options else "-",
            _mean_std([r["train_mean_option_duration"] for r in group]) if options else "-",
            _finite_weights(group),
            f"{np.mean([r['train_wall_seconds'] for r in group]) / 60:.0f}",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    if suite == "mujoco":
        # the price of options: one option against PPO on the same entry, and the entries' options against one
        by_seed = _returns_by_seed(rows)
        pairs = [("ppo_entry", "one_option"), ("one_option", "flexible"), ("one_option", "flexible_intra_normalized_own")]
        pairs += [("ppo_entry", "flexible_intra_normalized_own")]
        # what of the 4-option update pays on HalfCheetah: terminations that do not learn, and learnt terminations whose
        # gradient stops at their head, against one option and against the entry
        pairs += [("one_option", "termination_fixed_0.01"), ("one_option", "flexible_detached_terminations")]
        pairs += [("flexible_detached_terminations", "flexible")]
        # the keys that keep the options alive: are they above one option and PPO on the same entry?
        pairs += [("one_option", "flexible_intra_normalized"), ("ppo_entry", "flexible_intra_normalized")]
        paired = [line for env_id in MUJOCO_STEPS for base, other in pairs if (line := _paired(env_id, by_seed, base, other))]
        if paired:
            lines += ["", "Paired on common seeds, average training return (mean difference, 95% bootstrap interval):", ""]
            lines += paired
        by_seed = _returns_by_seed(rows, "eval_mean")
        variants_vs_ppo = ("flexible_intra_normalized", "flexible_intra_normalized_own", "flexible", "one_option")
        eval_pairs = [("ppo_entry", variant) for variant in variants_vs_ppo]
        paired = [
            line for env_id in MUJOCO_STEPS for base, other in eval_pairs if (line := _paired(env_id, by_seed, base, other))
        ]
        if paired:
            lines += ["", "Paired on common seeds, deterministic evaluation return:", ""]
            lines += paired
    return [*lines, ""]


def _returns_by_seed(rows: list[dict], key: str = "train_average_return") -> dict[tuple, dict]:
    """(env, variant) -> {seed: the row's ``key``, the average training return by default}; one result file per seed."""
    by_seed: dict[tuple, dict] = {}
    for row in rows:
        by_seed.setdefault((row["env"], row["variant"]), {})[row["seed"]] = row[key]
    return by_seed


def table1() -> list[str]:
    mujoco = [{**row, "variant": "ppo"} if row["variant"] == "ppo_entry" else row for row in zoo_rows("mujoco")]
    by_seed = _returns_by_seed(zoo_rows("table1") + mujoco)
    if not any(variant in ("original", "flexible") for _, variant in by_seed):
        return []
    lines = [
        "## Table 1 of the paper side by side: average training return",
        "",
        "Average return of all training episodes of a run; cells: mean +/- std over seeds (number of seeds). "
        "CartPole and LunarLander: `python benchmarks/zoo_suite.py --suite table1 --env ENV` (the paper's episode "
        "budget and learning rate through `rl_zoo3.train`); Ant and HalfCheetah: suite mujoco's 1M-step runs above "
        "(the paper's HalfCheetah budget, 1000 episodes of 1000 steps; Ant: 1M steps instead of the paper's 4000 episodes). "
        "PPO and A2C: the zoo's own hyperparameters for CartPole and LunarLander; for MuJoCo, PPO with the "
        "option-critic entry's shared keys.",
        "",
        "| environment | paper budget | our budget | paper original | paper flexible | ours original | ours flexible "
        "| ours PPO | ours A2C |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for env_id, (paper_original, paper_flexible) in PAPER_TABLE1.items():
        ours = f"{PAPER_EPISODES[env_id]} episodes" if env_id in PAPER_EPISODES else "1M steps"  # MuJoCo: suite mujoco
        cells = [
            _mean_std(list(by_seed.get((env_id, variant), {}).values())) for variant in ("original", "flexible", "ppo", "a2c")
        ]
        lines.append(
            f"| {env_id} | {PAPER_BUDGET[env_id]} | {ours} | {paper_original} | {paper_flexible} | " + " | ".join(cells) + " |"
        )
    # the seeds may differ between the two variants while runs are pending: compare them on the seeds both have
    lines += [
        "",
        "Paired, on the seeds both option-critic variants have (difference: flexible minus original, mean over seeds "
        "with a 95% percentile-bootstrap interval over seeds):",
        "",
    ]
    for env_id in PAPER_TABLE1:
        line = _paired(env_id, by_seed, "original", "flexible")
        lines += [line] if line else []
    return [*lines, ""]


#: Table 1's rows on each environment's shipped entry (suite table1_tuned, the entry's value of the key it has changed
#: since pinned, so that the rows stay the shipped entry's): original (no deliberation cost), flexible (the entry as
#: shipped), one option, PPO on the same hyperparameters
SHIPPED_ROWS = {
    "CartPole-v1": ("original_batch_128", "flexible_batch_128", "one_option_batch_128", "ppo_entry_batch_128"),
    # one option reads no termination start: its row is the same run with and without termination_init
    "LunarLander-v3": (
        "original_n_epochs10_termination_init_0.1",
        "flexible_n_epochs10_termination_init_0.1",
        "one_option_n_epochs10",
        "ppo_entry_n_epochs10",
    ),
}


def table1_shipped() -> list[str]:
    """Table 1's protocol on the shipped CartPole-v1 and LunarLander-v3 entries, in the shape of the paper's table."""
    rows = zoo_rows("table1_tuned") + [row for row in zoo_rows("table1") if row["variant"] in ("ppo", "a2c")]
    by_seed = _returns_by_seed(rows)
    evaluations = _returns_by_seed(rows, key="eval_mean")
    if not any((env_id, names[0]) in by_seed for env_id, names in SHIPPED_ROWS.items()):
        return []
    lines = [
        "## Table 1 on the shipped entries: average training return",
        "",
        "The paper's protocol (its episode budgets) with the default `option_critic.yml` as shipped (`python "
        "benchmarks/zoo_suite.py --suite table1_tuned --env ENV --variants ...`, the variants named in "
        "`benchmarks/report.py`'s `SHIPPED_ROWS`): the original option-critic (the entry without its "
        "`DeliberationCostCallback`), the flexible cost (the entry as shipped), the entry with `num_options=1`, PPO on "
        "the entry's hyperparameters, and PPO's and A2C's zoo entries (the runs of the block above). Cells: mean +/- std "
        "over the original row's seeds (their number), a row that lacks some of them over its own seeds (named); the "
        "final evaluation: the deterministic evaluation of the final policies, 10 episodes a seed, mean over seeds.",
        "",
        "| environment | seeds | paper original / flexible | original | flexible | flexible - original [95% CI] "
        "| num_options=1 | PPO, same hyperparameters | PPO zoo | A2C zoo | final evaluation original / flexible |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for env_id, (original, flexible, one_option, ppo_entry) in SHIPPED_ROWS.items():
        seeds = sorted(by_seed.get((env_id, original), {}))
        if not seeds:
            continue

        def cell(variant: str, values: dict = by_seed, env_id: str = env_id, seeds: list = seeds) -> str:
            runs = values.get((env_id, variant), {})
            if not runs:
                return "-"
            if all(seed in runs for seed in seeds):
                return _mean_std([runs[seed] for seed in seeds])
            own = list(runs.values())
            return f"{np.mean(own):.1f} +/- {np.std(own):.1f}; seeds {_seed_span(sorted(runs))}"

        paired = _paired_difference(by_seed[(env_id, original)], by_seed.get((env_id, flexible), {}))
        difference = "-" if paired is None else f"{paired[0]:+.1f} [{paired[1]:+.1f}, {paired[2]:+.1f}] ({paired[3]})"
        paper_original, paper_flexible = PAPER_TABLE1[env_id]
        cells = [cell(original), cell(flexible), difference, cell(one_option), cell(ppo_entry), cell("ppo"), cell("a2c")]
        lines.append(
            f"| {env_id} | {_seed_span(seeds)} | {paper_original:.1f} / {paper_flexible:.1f} | "
            + " | ".join(cells)
            + f" | {cell(original, evaluations)} / {cell(flexible, evaluations)} |"
        )
    lines += ["", "Paired on the original row's seeds (mean difference, 95% percentile-bootstrap interval over seeds):", ""]
    for env_id, (original, flexible, one_option, _) in SHIPPED_ROWS.items():
        seeds = set(by_seed.get((env_id, original), {}))
        for base, other in ((original, flexible), ("ppo", flexible), ("ppo", original), (one_option, flexible)):
            line = _paired(env_id, by_seed, base, other, only=seeds) if seeds else None
            lines += [line] if line else []
    return [*lines, ""]


def _paired(env_id: str, by_seed: dict, base: str, other: str, only: Collection[int] | None = None) -> str | None:
    """
    ``other`` against ``base`` on the seeds both have: their means, how often ``other`` is higher, and the mean
    difference (other minus base) with a 95% percentile-bootstrap interval over seeds; None without common seeds.

    :param only: The seeds to compare on, of those both have (None: all of them)
    """
    first, second = by_seed.get((env_id, base), {}), by_seed.get((env_id, other), {})
    paired = _paired_difference(first, second, only)
    if paired is None:
        return None
    mean, low, high, _ = paired
    seeds = sorted(seed for seed in set(first) & set(second) if only is None or seed in only)
    wins = sum(second[seed] > first[seed] for seed in seeds)
    return (
        f"- {env_id}: {base} {np.mean([first[s] for s in seeds]):.1f}, {other} "
        f"{np.mean([second[s] for s in seeds]):.1f} over {len(seeds)} seeds; {other} higher on {wins}; "
        f"difference {mean:+.1f} [{low:+.1f}, {high:+.1f}]"
    )


def _paired_difference(
    first: dict, second: dict, only: Collection[int] | None = None
) -> tuple[float, float, float, int] | None:
    """
    :param first: Seed -> value of the base row
    :param second: Seed -> value of the other row
    :param only: The seeds to compare on, of those both have (None: all of them)
    :return: The mean difference (second minus first) on the common seeds, its 95% percentile-bootstrap interval and
        the number of seeds; None without common seeds
    """
    seeds = sorted(seed for seed in set(first) & set(second) if only is None or seed in only)
    if not seeds:
        return None
    differences = [second[seed] - first[seed] for seed in seeds]
    low, high = bootstrap_ci(differences, statistic=np.mean)
    return float(np.mean(differences)), low, high, len(seeds)


STEPS_VARIANTS = {  # suite steps: column label of each variant, in the order shown
    "flexible": "option_critic (the entry when the run was made, flexible cost)",
    "flexible_intra_policies": "option_critic, intra_option_policies=True",
    "flexible_intra": "option_critic, intra_option_policies and intra_option_values",
    "flexible_normalized": "option_critic, normalize_termination_advantage",
    "flexible_intra_normalized": "option_critic, intra policies, intra values, normalize_termination_advantage "
    "(CartPole: batch_size 64)",
    "flexible_intra_normalized_own": "option_critic, the same with intra_option_clip='own'",
    "flexible_batch_128": "option_critic, CartPole's shipped entry (batch_size 128)",
    "one_option": "option_critic, num_options=1",
    "ppo_entry": "PPO, option_critic's hyperparameters",
    "ppo": "PPO (zoo entry)",
    "flexible_n_epochs5": "option_critic, n_epochs 5 (LunarLander's entry until n_epochs 10)",
    "one_option_n_epochs5": "option_critic, n_epochs 5, num_options=1",
    "ppo_entry_n_epochs5": "PPO, option_critic's hyperparameters with n_epochs 5",
    "flexible_n_epochs10": "option_critic, n_epochs 10 (LunarLander's entry until termination_init 0.1)",
    "one_option_n_epochs10": "option_critic, n_epochs 10, num_options=1",
    "ppo_entry_n_epochs10": "PPO, option_critic's hyperparameters with n_epochs 10",
    "flexible_n_epochs10_detached": "option_critic, n_epochs 10, detach_terminations=True",
    "flexible_n_epochs10_epsilon_lin": "option_critic, n_epochs 10, epsilon lin_0.05",
    "flexible_n_epochs10_own": "option_critic, n_epochs 10, intra_option_clip='own'",
    "flexible_n_epochs10_termination_init_0.1": "option_critic, n_epochs 10, termination_init=0.1 (LunarLander's "
    "shipped entry)",
    "flexible_n_epochs10_termination_init_0.1_epsilon_lin": "option_critic, n_epochs 10, termination_init=0.1, epsilon "
    "lin_0.05",
}


def steps_table() -> list[str]:
    """The shipped entry, its one-option version and PPO (on the same hyperparameters and on its zoo entry) at a fixed
    step budget, seed for seed."""
    rows = _shown(zoo_rows("steps"))
    if not rows:
        return []
    lines = [
        "## The shipped entry against PPO at a fixed step budget",
        "",
        "`python benchmarks/zoo_suite.py --suite steps --env ENV` (CartPole-v1 150k steps, LunarLander-v3 300k): "
        "the shipped option_critic entry (flexible cost), the same entry with `num_options=1` (the price of options), "
        "PPO with that entry's hyperparameters (`ppo_entry`: the option keys and the callback dropped) and the zoo's own "
        "PPO entry, same seeds. Average training return / deterministic evaluation of the final policy (10 episodes) per "
        "seed, then the mean over the seeds that have every column; live options (at least 10% of the steps) in training.",
        "",
    ]
    by = {(row["env"], row["variant"], row["seed"]): row for row in rows}
    by_seed = _returns_by_seed(rows)
    for env_id in STEP_BUDGETS:
        shown = [v for v in STEPS_VARIANTS if any(key[:2] == (env_id, v) for key in by)]
        if not shown:
            continue
        lines += [
            f"### {env_id}, {STEP_BUDGETS[env_id]} steps",
            "",
            "| seed | " + " | ".join(STEPS_VARIANTS[v] for v in shown) + " |",
            "| --- |" + " --- |" * len(shown),
        ]
        seeds = sorted({seed for (env, _, seed) in by if env == env_id})
        for seed in seeds:
            cells = []
            for variant in shown:
                row = by.get((env_id, variant, seed))
                live = f" ({row['train_live_options']} live)" if row and "train_live_options" in row else ""
                cells.append(f"{row['train_average_return']:.1f} / {row['eval_mean']:.1f}{live}" if row else "-")
            lines.append(f"| {seed} | " + " | ".join(cells) + " |")
        common = [seed for seed in seeds if all((env_id, v, seed) in by for v in shown)]
        if common:
            means = [
                f"{np.mean([by[(env_id, v, s)]['train_average_return'] for s in common]):.1f} / "
                f"{np.mean([by[(env_id, v, s)]['eval_mean'] for s in common]):.1f}"
                for v in shown
            ]
            lines.append(f"| mean ({len(common)} seeds) | " + " | ".join(means) + " |")
        lines += ["", "Paired on common seeds, average training return (mean difference, 95% bootstrap interval):", ""]
        pairs = [("ppo", "flexible"), ("ppo_entry", "one_option"), ("one_option", "flexible")]
        pairs += [("flexible", "flexible_intra_policies"), ("one_option", "flexible_intra_policies")]
        pairs += [("flexible_intra_policies", "flexible_intra"), ("one_option", "flexible_intra")]
        pairs += [("flexible", "flexible_normalized"), ("flexible_intra", "flexible_intra_normalized")]
        pairs += [("one_option", "flexible_intra_normalized"), ("ppo", "flexible_intra_normalized")]
        pairs += [("flexible_intra_normalized", "flexible_intra_normalized_own")]
        pairs += [("one_option_n_epochs5", "flexible_n_epochs5"), ("ppo_entry_n_epochs5", "one_option_n_epochs5")]
        pairs += [("ppo_entry_n_epochs5", "flexible_n_epochs5"), ("ppo", "flexible_n_epochs5")]
        pairs += [("one_option_n_epochs10", "flexible_n_epochs10"), ("ppo_entry_n_epochs10", "one_option_n_epochs10")]
        pairs += [("ppo_entry_n_epochs10", "flexible_n_epochs10"), ("ppo", "flexible_n_epochs10")]
        pairs += [("flexible_n_epochs5", "flexible_n_epochs10")]
        for candidate in ("detached", "epsilon_lin", "own", "termination_init_0.1"):
            pairs += [(base, f"flexible_n_epochs10_{candidate}") for base in ("flexible_n_epochs10", "one_option_n_epochs10")]
        both = "flexible_n_epochs10_termination_init_0.1_epsilon_lin"
        pairs += [(base, both) for base in ("flexible_n_epochs10_termination_init_0.1", "one_option_n_epochs10")]
        pairs += [("flexible_intra_normalized", "flexible_batch_128"), ("ppo", "flexible_batch_128")]
        for base, other in pairs:
            line = _paired(env_id, by_seed, base, other)
            lines += [line] if line else []
        lines.append("")
    return lines


def sensitivity_tables() -> list[str]:
    rows = zoo_rows("sensitivity")
    if not rows:
        return []
    lines = [
        "## Sensitivity to the deliberation cost: fixed costs against the flexible cost and its counting rules",
        "",
        "`python benchmarks/zoo_suite.py --suite sensitivity --env ENV` (shipped zoo entry, `deliberation_cost` or "
        "the `DeliberationCostCallback` rule changed with `-params`). Score per run: CartPole-v1 and LunarLander-v3 "
        "the average training return (the final policies of CartPole all evaluate at 500, so the evaluation cannot tell the "
        "costs apart; the eval column keeps it); Four-Rooms the mean steps to the goal of the last 100 training "
        "episodes before the goal moves (lower is better; the evaluation env keeps the first goal, so it is not used). "
        "IQM and 95% percentile-bootstrap interval over seeds; option statistics averaged over all training episodes.",
        "",
    ]
    for env_id, env_rows in _by(rows, "env").items():
        four_rooms_env = env_id[0] == "FourRooms-v0"
        lines += [
            f"### {env_id[0]}",
            "",
            f"| variant | seeds | {'steps to goal' if four_rooms_env else 'average training return'} IQM [95% CI] "
            f"| per seed | {'train average return' if four_rooms_env else 'eval return'} | switches / episode "
            "| mean option duration |",
            "| --- | --- | --- | --- | --- | --- | --- |",
        ]
        groups = _by(env_rows, "variant")
        for variant in sorted(groups, key=lambda v: SENSITIVITY_ORDER.index(v[0])):
            group = groups[variant]
            scores = [sensitivity_score(row) for row in group]
            low, high = bootstrap_ci(scores)
            lines.append(
                f"| {variant[0]} | {len(group)} | {iqm(scores):.1f} [{low:.1f}, {high:.1f}] | "
                + ", ".join(f"{score:.1f}" for score in scores)
                + f" | {_mean_std([r['train_average_return' if four_rooms_env else 'eval_mean'] for r in group], 2)} "
                f"| {_mean_std([r['train_switches_per_episode'] for r in group], 2)} "
                f"| {_mean_std([r['train_mean_option_duration'] for r in group])} |"
            )
        lines.append("")
    return lines


def _fmt(value: float | None, digits: int = 1) -> str:
    return "never" if value is None else f"{value:.{digits}f}"


def options_table() -> list[str]:
    """Suite options: how the options are used, per env and variant over seeds, next to the return."""
    rows = _shown(zoo_rows("options"))
    if not rows:
        return []
    lines = [
        "## Option structure (suite options)",
        "",
        "`python benchmarks/zoo_suite.py --suite options --env FourRooms-v0 --seeds 0 ... 9` (default entry, 2000 "
        "episodes, the goal moves after 1000). Live options: options with at least 10% of the steps (training over all "
        "episodes; evaluation: 10 greedy episodes on the goal training ended with). Doorway ratio: mean termination "
        "probability of the evaluation's live options at the doorways over their mean in the other cells (the goal "
        "left out). Recovery: episodes after the goal moved until the 50-episode mean steps to goal, relative to the "
        "optimum, is within 1.25x of its level before the change. Mean +/- std over seeds (seeds).",
        "",
        "| env | variant | steps to goal before the change | recovery episodes (per seed) | switches per episode train "
        "| live options train | live options eval | options per greedy episode | doorway ratio | option entropy train "
        "| eval return |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for (env_id, variant), group in _by(rows, "env", "variant").items():
        recovery = [row.get("train_recovery_episodes") for row in group]
        finite = [r for r in recovery if r is not None]
        ratios = [row["doorway_termination_ratio"] for row in group if several_options(row)]
        ratios = [ratio for ratio in ratios if np.isfinite(ratio)]
        lines.append(
            f"| {env_id} | {variant} | {_mean_std([row['train_steps_before_change'] for row in group])} "
            f"| {_mean_std(finite, 0) if finite else 'none'}, median {_fmt(np.median(finite) if finite else None, 0)}; "
            + ", ".join(_fmt(r, 0) for r in recovery)
            + f" | {_mean_std([row['train_switches_per_episode'] for row in group], 2)} "
            f"| {_mean_std([row['train_live_options'] for row in group])} "
            f"| {_mean_std([row['eval_live_options'] for row in group])} "
            f"| {_mean_std([row['eval_options_per_episode'] for row in group], 2)} "
            f"| {_mean_std(ratios, 2) + f', median {np.median(ratios):.2f}' if ratios else 'n/a'} "
            f"| {_mean_std([row['train_option_entropy'] for row in group], 2)} "
            f"| {_mean_std([row['eval_mean'] for row in group], 2)} |"
        )
    return lines + [""]


#: The Four-Rooms criteria of options that specialise, each (result key, what it is, the bar, higher is better)
SPECIALISATION_CRITERIA = (
    ("eval_live_options", "live options in evaluation", 3.0, True),
    ("eval_room_purity", "room purity", 0.7, True),
    ("doorway_termination_ratio", "doorway ratio (median)", 2.0, True),
    ("train_steps_before_change", "steps to the goal before it moves", 20.0, False),
    ("train_recovery_episodes", "recovery episodes (median)", 111.0, False),
)


def specialisation_table() -> list[str]:
    """Four-Rooms runs with the room purity: the option-structure numbers against the criteria of options that specialise."""
    runs = _rows("options", "FourRooms-v0")
    variants = [variant for variant, by_seed in runs.items() if any("eval_room_purity" in row for row in by_seed.values())]
    if not variants:
        return []
    header = " | ".join(
        f"{label} (criterion {'>=' if higher else '<='} {bar:g})" for _, label, bar, higher in SPECIALISATION_CRITERIA
    )
    lines = [
        "## Options that specialise (Four-Rooms)",
        "",
        "The Four-Rooms variants whose result files have the room purity (for each live option, the share of its "
        "non-doorway greedy steps in its most visited room, over 20 greedy episodes; mean over the live options) "
        "against the criteria of options that divide the work by room. Mean over seeds, medians where named; the "
        "interest maps are drawn in `figures/figure2_interest.png`, and every variant run on at least 10 seeds against "
        "the criteria in `figures/specialisation.png`. The recovery criterion measures each run against its own level "
        "before the goal moved (within 1.25 times it), a stricter bar the better a run learnt; the last column holds "
        f"every run to one bar, the mean steps within {FIXED_RECOVERY_LEVEL:g} times the optimum for the new goal "
        "(median over the runs that get there; none that never do is counted).",
        "",
        f"| variant | seeds | {header} | recovery to {FIXED_RECOVERY_LEVEL:g}x the optimum (median) |",
        "| --- | --- |" + " --- |" * (len(SPECIALISATION_CRITERIA) + 1),
    ]
    folder = RESULTS / "zoo" / "options" / "FourRooms-v0"
    for variant in sorted(variants):
        group = sorted(runs[variant].values(), key=lambda row: row["seed"])
        cells = [f"`{variant}`", _seed_span([row["seed"] for row in group])]
        for key, label, _, _ in SPECIALISATION_CRITERIA:
            values = [row.get(key) for row in group]
            values = [v for v in values if v is not None and np.isfinite(v)]
            if not values:
                cells.append("never" if key == "train_recovery_episodes" else "-")
            elif "median" in label:
                cells.append(f"{np.median(values):.2f}" if key != "train_recovery_episodes" else f"{np.median(values):.0f}")
            else:
                cells.append(_mean_std(values, 2))
        fixed = [recovery_to_fixed_level(row, folder) for row in group if row.get("goal_change_episode") is not None]
        reached = [episodes for episodes in fixed if episodes is not None]
        never = f", {len(fixed) - len(reached)} never" if len(reached) < len(fixed) else ""
        cells.append(f"{np.median(reached):.0f}{never}" if reached else "never")
        lines.append("| " + " | ".join(cells) + " |")
    return lines + [""]


def termination_rules_table() -> list[str]:
    """Every option-critic result evaluated under each ``deterministic_terminations`` rule: return and live options."""
    rows = [
        row
        for suite in sorted(p.name for p in (RESULTS / "zoo").glob("*"))
        for row in zoo_rows(suite)
        if "eval_termination_rules" in row
    ]
    rows = _shown(rows)
    if not rows:
        return []
    rules = list(rows[0]["eval_termination_rules"])
    lines = [
        "## Deterministic evaluation under each termination rule",
        "",
        "The final policy of each run evaluated (10 episodes, the same evaluation env) with greedy options and the mode "
        "of the action, its options ended by each rule of the policy keyword `deterministic_terminations`: "
        "`threshold` (the default, and the other tables' evaluation) where beta > 0.5, `median` at the median of the "
        "option's termination time, `sample` drawn as in training. `zoo_suite.py` evaluates every new run so; "
        "`--termination-rules` adds it to finished runs whose final model is still in their runs folder. Cells: "
        "evaluation return, live options (at least 10% of the steps) and options per episode, mean over seeds "
        "(per seed).",
        "",
        "| suite | env | variant | seeds | " + " | ".join(f"{rule}: return / live / per episode" for rule in rules) + " |",
        "| --- | --- | --- | --- | " + " | ".join("---" for _ in rules) + " |",
    ]
    for (suite, env_id, variant), group in _by(rows, "suite", "env", "variant").items():
        cells = [suite, env_id, variant, ", ".join(str(r["seed"]) for r in group)]
        for rule in rules:
            evaluations = [r["eval_termination_rules"][rule] for r in group]
            cells.append(
                f"{_per_seed(evaluations, 'eval_mean')} / {_counts_per_seed(evaluations, 'eval_live_options')} "
                f"/ {_mean_std([e['eval_options_per_episode'] for e in evaluations], 2)}"
            )
        lines.append("| " + " | ".join(cells) + " |")
    return [*lines, ""]


def _csv_rows(path: Path) -> list[dict]:
    import csv

    with path.open() as file:
        return list(csv.DictReader(file))


def lunarlander_step_blocks_table(block: int = 50_000, variants: Collection[str] | None = None) -> list[str]:
    """LunarLander's 300k-step runs (suite steps) in blocks of training steps: where the 4 options fall behind one."""
    budget = STEP_BUDGETS["LunarLander-v3"]
    if variants is None:  # the n_epochs-10 entry and its candidates
        variants = [v for v in STEPS_VARIANTS if v.endswith("n_epochs10") or v.startswith("flexible_n_epochs10_")]
    lines = [
        f"## LunarLander-v3 at {budget} steps in blocks of {block} steps",
        "",
        f"Suite `steps`, from each run's `*_episodes.csv`: the mean return and length of the training episodes ending in "
        f"each block of {block} steps (the last block takes the episodes past the budget's last rollout), mean over "
        "seeds; the average training return over the same seeds.",
        "",
        "| variant | seeds | return by block | length by block | average training return |",
        "| --- | --- | --- | --- | --- |",
    ]
    last = budget // block - 1
    for variant in variants:
        returns, lengths, averages, seeds = [], [], [], []
        for result in sorted((RESULTS / "zoo" / "steps" / "LunarLander-v3").glob(f"{variant}_seed*.json")):
            episodes = _csv_rows(result.with_name(result.stem + "_episodes.csv"))
            blocks = np.minimum(np.array([int(e["timestep"]) for e in episodes]) // block, last)
            episode_returns = np.array([float(e["return"]) for e in episodes])
            episode_lengths = np.array([float(e["length"]) for e in episodes])
            returns.append([episode_returns[blocks == k].mean() for k in range(last + 1)])
            lengths.append([episode_lengths[blocks == k].mean() for k in range(last + 1)])
            averages.append(float(episode_returns.mean()))
            seeds.append(int(result.stem.split("_seed")[1]))
        if not returns:
            continue
        lines.append(
            f"| {variant} | {_seed_span(sorted(seeds))} | " + " / ".join(f"{value:.1f}" for value in np.mean(returns, axis=0))
            + " | " + " / ".join(f"{value:.0f}" for value in np.mean(lengths, axis=0)) + f" | {np.mean(averages):.1f} |"
        )  # fmt: skip
    return [*lines, ""]


def _seed_span(seeds: list[int]) -> str:
    """``0-9 (10)`` for consecutive seeds, else the list: which seeds a row holds, and how many."""
    if seeds == list(range(seeds[0], seeds[-1] + 1)) and len(seeds) > 1:
        return f"{seeds[0]}-{seeds[-1]} ({len(seeds)})"
    return f"{', '.join(map(str, seeds))} ({len(seeds)})"


def reruns_table() -> list[str]:
    """Runs trained again from the same seeds (``benchmarks/results/reruns/``) against the result files they repeat."""
    paths = sorted((RESULTS / "reruns").glob("*/*/*.json"))
    if not paths:
        return []
    lines = [
        "## Reruns of committed results (same seeds, same suite)",
        "",
        "`python benchmarks/zoo_suite.py --suite S --env E --variants V --seeds K --results R --runs D` with `--results` "
        "elsewhere, the result file copied to `benchmarks/results/reruns/{suite}/{env}/{variant}_seed{K}_rerun{n}.json`. "
        "Identical: every field both files have, but the wall time and the code version, equal.",
        "",
        "| suite | env | variant | seed | rerun | code (committed / rerun) | train average return (committed / rerun) "
        "| eval return (committed / rerun) | live options eval | identical |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for path in paths:
        rerun = json.loads(path.read_text())
        name = path.stem.rsplit("_rerun", 1)[0]
        committed = json.loads((RESULTS / "zoo" / rerun["suite"] / rerun["env"] / f"{name}.json").read_text())
        ignored = {"train_wall_seconds", "code"}
        identical = all(committed[key] == rerun[key] for key in (set(committed) & set(rerun)) - ignored)
        codes = " / ".join(str((row.get("code") or {}).get("commit", "-"))[:7] for row in (committed, rerun))
        lines.append(
            f"| {rerun['suite']} | {rerun['env']} | {rerun['variant']} | {rerun['seed']} | {path.stem.rsplit('_rerun', 1)[1]} "
            f"| {codes} | {committed['train_average_return']:.1f} / {rerun['train_average_return']:.1f} "
            f"| {committed['eval_mean']:.1f} / {rerun['eval_mean']:.1f} "
            f"| {committed.get('eval_live_options', '-')} / {rerun.get('eval_live_options', '-')} "
            f"| {'yes' if identical else 'no'} |"
        )
    return [*lines, ""]


# -- The results table of README.md and the algorithm page (also RESULTS.md's first table) -----------------------------

ROOT = Path(__file__).parents[1]
#: The pages that carry the results table between the markers; report.py rewrites the block, a test checks it
BLOCK_PAGES = [ROOT / "README.md", ROOT / "docs" / "modules" / "option_critic.md"]
BLOCK_START, BLOCK_END = "<!-- results-table:start -->", "<!-- results-table:end -->"
PAIRED_PAGE = BLOCK_PAGES[1].relative_to(ROOT).as_posix()  # where README.md links for the paired differences


class Headline(NamedTuple):
    """One environment of the results table: where its shipped entry's runs are, and the rows beside it."""

    suite: str
    budget: str
    shipped: str
    reference: str  # the variant whose seeds every cell is taken on (where the other row has them)
    original: str | None  # the shipped entry without its DeliberationCostCallback; None: not run on this entry
    one_option: str
    ppo_entry: str  # PPO on the entry's hyperparameters
    ppo_zoo: str | None  # PPO's zoo entry, suite table1 (the same protocol); None: the zoo has no entry for the env
    digits: int


HEADLINE = {
    "CartPole-v1": Headline("table1_tuned", "1700 episodes", SHIPPED_ROWS["CartPole-v1"][1], SHIPPED_ROWS["CartPole-v1"][0],
                            SHIPPED_ROWS["CartPole-v1"][0], SHIPPED_ROWS["CartPole-v1"][2], SHIPPED_ROWS["CartPole-v1"][3],
                            "ppo", 1),
    "LunarLander-v3": Headline("table1_tuned", "2000 episodes", SHIPPED_ROWS["LunarLander-v3"][1],
                               SHIPPED_ROWS["LunarLander-v3"][0], SHIPPED_ROWS["LunarLander-v3"][0],
                               SHIPPED_ROWS["LunarLander-v3"][2], SHIPPED_ROWS["LunarLander-v3"][3], "ppo", 1),
    # the zoo's PPO entries are for the -v4 MuJoCo envs only; PPO on the same hyperparameters is the comparison there
    "HalfCheetah-v5": Headline("mujoco", "1M steps", "flexible", "flexible", "original", "one_option", "ppo_entry", None, 0),
    # the original option-critic ran on Ant's entry before its intra-option keys, not on the shipped one
    "Ant-v5": Headline("mujoco", "1M steps", "flexible_intra_normalized_own", "flexible_intra_normalized_own", None,
                       "one_option", "ppo_entry", None, 0),
}  # fmt: skip
FOUR_ROOMS = ("options", "FourRooms-v0", "flexible", "original", "one_option")  # suite, env, shipped, original, one option
#: Held-out environments ("your own environment"): OptionCritic through the fallback built from PPO's zoo entry,
#: against PPO's zoo entry; a row appears once result files exist
OWN_ENV_SUITE = "own_env"
FALLBACK_TUNING_SUITE = "fallback_tuning"  # the fallback on the paper's envs, where its settings are chosen
METRICS = (("train_average_return", "average training return"), ("eval_mean", "final evaluation"))


def _spread(values: list[float], digits: int) -> str:
    """One cell: mean +/- std over seeds (their number)."""
    return f"{np.mean(values):.{digits}f} ± {np.std(values):.{digits}f} ({len(values)})"


def _budget(rows: list[dict]) -> str:
    steps = max(row["timesteps"] for row in rows)
    return f"{steps / 1e6:.2g}M steps" if steps >= 1e6 else f"{steps / 1e3:.3g}k steps"


def _seed_values(rows: list[dict], variant: str | None, key: str, seeds: Collection[int]) -> list[float]:
    """``variant``'s ``key`` on the reference ``seeds`` it has (all its seeds where it has none of them)."""
    own = {row["seed"]: row[key] for row in rows if row["variant"] == variant}
    common = [own[seed] for seed in sorted(own) if seed in seeds]
    return common or [own[seed] for seed in sorted(own)]


def _cell(rows: list[dict], variant: str | None, key: str, seeds: Collection[int], digits: int, missing: str) -> str:
    values = _seed_values(rows, variant, key, seeds) if variant else []
    return _spread(values, digits) if values else missing


def _paired_cell(base: dict, other: dict, digits: int) -> str:
    """``other`` minus ``base`` on their common seeds: mean difference [95% bootstrap interval], higher on k of n."""
    paired = _paired_difference(base, other)
    if paired is None:
        return "-"
    mean, low, high, count = paired
    wins = sum(other[seed] > base[seed] for seed in set(base) & set(other))
    return f"{mean:+.{digits}f} [{low:+.{digits}f}, {high:+.{digits}f}] (higher on {wins} of {count})"


def results_table(paired: bool = True) -> list[str]:
    """
    The shipped entries on the paper's environments beside their baselines, then the held-out environments.

    :param paired: With the per-env differences paired on common seeds (the algorithm page); without them a line
        that says where they are (README.md, kept short)
    """
    lines = [
        "| environment | budget | metric | OptionCritic, shipped entry | original option-critic, same entry "
        "| num_options=1 | PPO, same hyperparameters | PPO, zoo entry | paper (flexible cost) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    summary = []
    for env_id, entry in HEADLINE.items():
        rows = suite_results(RESULTS / "zoo", entry.suite, env_id)
        zoo = [row for row in suite_results(RESULTS / "zoo", "table1", env_id) if row["variant"] == entry.ppo_zoo]
        seeds = {row["seed"] for row in rows if row["variant"] == entry.reference}
        if not seeds:
            continue
        for key, metric in METRICS:
            first = key == METRICS[0][0]
            paper = f"{PAPER_TABLE1[env_id][1]:.1f}" if first else "not reported"
            cells = [env_id if first else "", entry.budget if first else "", metric]
            for variant, missing in ((entry.shipped, "-"), (entry.original, "not run on this entry")):
                cells.append(_cell(rows, variant, key, seeds, entry.digits, missing))
            for variant in (entry.one_option, entry.ppo_entry):
                cells.append(_cell(rows, variant, key, seeds, entry.digits, "not run"))
            cells += [_cell(zoo, entry.ppo_zoo, key, seeds, entry.digits, "no zoo entry"), paper]
            lines.append("| " + " | ".join(cells) + " |")
        train = _returns_by_seed(rows + zoo)
        shipped = {seed: value for seed, value in train[(env_id, entry.shipped)].items() if seed in seeds}
        same = _paired_cell(train.get((env_id, entry.ppo_entry), {}), shipped, entry.digits)
        versus = [f"against PPO on the same hyperparameters {same}"]
        if entry.ppo_zoo:
            versus.append(
                f"against PPO's zoo entry {_paired_cell(train.get((env_id, entry.ppo_zoo), {}), shipped, entry.digits)}"
            )
        summary.append(f"- {env_id}: " + "; ".join(versus))
    cartpole = HEADLINE["CartPole-v1"]
    fresh = sorted({row["seed"] for row in suite_results(RESULTS / "zoo", cartpole.suite, "CartPole-v1")
                    if row["variant"] == cartpole.reference})  # fmt: skip
    # CartPole's rows are on other seeds than those its entry's last change was chosen on: say which
    reference_seeds = f" (CartPole-v1: seeds {_seed_span(fresh).split(' (')[0]})" if fresh else ""
    four_rooms = four_rooms_row()
    lines += four_rooms
    own = own_env_rows()
    lines += own["rows"]
    summary += own["summary"]
    notes = [
        "",
        "Cells: mean ± standard deviation over seeds (number of seeds), on the seeds of the shipped entry's row where a "
        f"row has them{reference_seeds}. Average training return: the mean return of all training episodes of a run, the "
        "paper's Table 1 quantity; final evaluation: the final policy, deterministic, 10 episodes a seed"
        + (f" ({own['episodes']} on the held-out environments)" if own["rows"] else "")
        + ". CartPole-v1 and LunarLander-v3 run the paper's episode budgets; the paper's column is its Table 1 "
        "(flexible cost, on the paper's budgets). PPO, same hyperparameters: SB3's PPO on the option-critic entry's "
        "hyperparameters and network.",
    ]
    if four_rooms:
        notes[-1] += (
            " FourRooms-v0: the paper's Figure 1 protocol (2000 episodes, the goal moved after 1000), mean steps to the "
            "goal over the last 100 episodes before it moves (fewer is better)."
        )
    if own["rows"]:
        notes[-1] += (
            " Held-out environments (no option_critic entry): OptionCritic through the fallback built from PPO's zoo "
            "entry, against PPO's zoo entry."
        )
    if not paired:
        return [*lines, *notes, "", f"The differences to PPO paired seed by seed: [the algorithm page]({PAIRED_PAGE})."]
    notes += [
        "",
        "Shipped entry minus PPO, average training return, paired on common seeds (mean difference [95% bootstrap "
        "interval], seeds where the shipped entry is higher):",
        "",
        *summary,
    ]
    return lines + notes


def four_rooms_row() -> list[str]:
    suite, env_id, shipped, original, one_option = FOUR_ROOMS
    rows = suite_results(RESULTS / "zoo", suite, env_id)
    values = {
        variant: [
            row["train_steps_before_change"] for row in sorted(rows, key=lambda r: r["seed"]) if row["variant"] == variant
        ]
        for variant in (shipped, original, one_option)
    }
    if not values[shipped]:
        return []
    cells = [
        env_id,
        "2000 episodes",
        "steps to the goal",
        *(_spread(values[v], 1) if values[v] else "not run" for v in values),
    ]
    cells += ["PPO not run", "no zoo entry", "figure only"]
    return ["| " + " | ".join(cells) + " |"]


#: The files of OptionCritic's speed against PPO's at the zoo's settings (``throughput.py --zoo``), first to last
SPEED_FILES = ("throughput_own_env.json", "throughput_own_env_repeat.json")


def own_env_rows() -> dict:
    """The held-out environments' rows and paired lines (nothing for an env without result files)."""
    rows, summary = [], []
    # every side-by-side measurement of an env at the zoo's settings, in the order they were made
    speeds: dict[str, list[tuple[float, str]]] = defaultdict(list)
    for name in SPEED_FILES:
        if (RESULTS / name).exists():
            for row in json.loads((RESULTS / name).read_text())["rows"]:
                speeds[row["env"]].append((row["ratio"], name))
    for env_id in OWN_ENVS:
        runs = suite_results(RESULTS / "zoo", OWN_ENV_SUITE, env_id)
        if not runs:
            continue
        # on the seeds both have, where they have some in common (a run of more seeds may be under way)
        by_variant = {v: {row["seed"] for row in runs if row["variant"] == v} for v in ("fallback", "ppo")}
        common = by_variant["fallback"] & by_variant["ppo"]
        for key, metric in METRICS:
            cells = [f"{env_id} (held out)" if key == METRICS[0][0] else "", _budget(runs) if key == METRICS[0][0] else ""]
            cells.append(metric)
            for variant in ("fallback", "ppo"):
                cells.append(_cell(runs, variant, key, common, 1, "not run"))
            cells[4:4] = ["no entry", "no entry", "no entry"]
            cells.append("not in the paper")
            rows.append("| " + " | ".join(cells) + " |")
        train, final = _returns_by_seed(runs), _returns_by_seed(runs, "eval_mean")
        line = _paired_cell(train.get((env_id, "ppo"), {}), train.get((env_id, "fallback"), {}), 1)
        evaluated = _paired_cell(final.get((env_id, "ppo"), {}), final.get((env_id, "fallback"), {}), 1)
        shown = common or by_variant["fallback"]
        ours = sorted(
            (row for row in runs if row["variant"] == "fallback" and row["seed"] in shown), key=lambda row: row["seed"]
        )
        details = ""
        if ours:
            live = [row["train_live_options"] for row in ours]
            stochastic = _spread([row["eval_stochastic_mean"] for row in ours], 1)
            details = f"; stochastic evaluation {stochastic}; live options in training {min(live)}-{max(live)}"
            if env_id in speeds:
                ratios = ", ".join(f"{ratio:.2f}" for ratio, _ in speeds[env_id])
                files = ", ".join(dict.fromkeys(name for _, name in speeds[env_id]))
                details += f"; env steps per second {ratios} of PPO's ({files})"
        summary.append(f"- {env_id} (held out): against PPO's zoo entry {line}, final evaluation {evaluated}" + details)
    episodes = "/".join(sorted({str(len(row["eval_returns"])) for env_id in OWN_ENVS
                                for row in suite_results(RESULTS / "zoo", OWN_ENV_SUITE, env_id)}))  # fmt: skip
    return {"rows": rows, "summary": summary, "episodes": episodes}


def episode_options(path: Path, tail: float = 0.1) -> tuple[float, int] | None:
    """
    How a run's options divide its last training episodes (a run's ``*_episodes.csv``): the mean share of an episode's
    steps that its most used option took, and how many options are the most used of at least 10% of those episodes.
    None for a run without option columns (PPO).

    :param path: The run's episodes file
    :param tail: The share of the training episodes, the last ones, that are read
    """
    rows = [row for row in _csv_rows(path) if row.get("option_0")]
    if not rows:
        return None
    last = rows[-max(1, int(len(rows) * tail)) :]
    columns = [key for key in rows[0] if key.startswith("option_")]
    steps = np.array([[float(row[key]) for key in columns] for row in last])
    share = float(np.mean(steps.max(axis=1) / np.maximum(steps.sum(axis=1), 1.0)))
    leads = np.bincount(steps.argmax(axis=1), minlength=len(columns))
    return share, int(np.sum(leads >= 0.1 * len(last)))


def fallback_suite_table(suite: str, envs: Collection[str], intro: list[str]) -> list[str]:
    """Every variant of a suite of the fallback against PPO's zoo entry, env by env (nothing without result files)."""
    lines = []
    for env_id in envs:
        runs = suite_results(RESULTS / "zoo", suite, env_id)
        if not runs:
            continue
        if not lines:
            lines = [
                *intro,
                "",
                "| env | variant | seeds | average training return | final evaluation | stochastic evaluation "
                "| live options, training / evaluation | episodes: main option's share / options leading |",
                "| --- | --- | --- | --- | --- | --- | --- | --- |",
            ]
        for variant in dict.fromkeys(row["variant"] for row in sorted(runs, key=lambda r: r["variant"])):
            mine = sorted((row for row in runs if row["variant"] == variant), key=lambda row: row["seed"])
            live = "-"
            if mine[0].get("train_live_options") is not None:
                live = " / ".join(
                    _fmt(float(np.mean([row[f"{where}_live_options"] for row in mine]))) for where in ("train", "eval")
                )
            cells = [env_id, variant, _seed_span([row["seed"] for row in mine])]
            cells += [_spread([row[key] for row in mine], 1) for key in ("train_average_return", "eval_mean")]
            cells += [_spread([row["eval_stochastic_mean"] for row in mine], 1), live]
            folder = RESULTS / "zoo" / suite / env_id
            split = [episode_options(folder / f"{variant}_seed{row['seed']}_episodes.csv") for row in mine]
            known = [pair for pair in split if pair is not None]
            cells.append(
                f"{np.mean([share for share, _ in known]):.2f} / {np.mean([leading for _, leading in known]):.1f}"
                if known
                else "-"
            )
            lines.append("| " + " | ".join(cells) + " |")
    return lines


def own_env_table() -> list[str]:
    """Every variant of the held-out suite, and the ways the fallback's final models act (benchmarks/eval_modes.py)."""
    intro = [
        "## Held-out environments",
        "",
        "`python benchmarks/zoo_suite.py --suite own_env --env ENV` (variants in `benchmarks/suites/own_env.yml`): "
        "environments without an option_critic entry, on PPO's zoo budget; `fallback` is OptionCritic through the "
        "zoo plugin's fallback entry, `ppo` PPO's zoo entry as the zoo runs it. Final evaluations over 20 episodes "
        "a seed, deterministic and stochastic; live options: at least 10% of the steps; episodes: over the last tenth "
        "of the training episodes, the mean share of an episode's steps taken by its most used option, and how many "
        "options are the most used of at least 10% of those episodes. Then the fallback's final "
        "models in each way `predict` can act (`python benchmarks/eval_modes.py --env ENV`).",
    ]
    lines = fallback_suite_table(OWN_ENV_SUITE, OWN_ENVS, intro)
    modes = sorted((RESULTS / "eval_modes" / OWN_ENV_SUITE).glob("*/*.json"))
    if modes:
        rows = [json.loads(path.read_text()) for path in modes]
        names = list(rows[0]["modes"])
        lines += ["", "| env | variant | seeds | " + " | ".join(names) + " |", "|" + " --- |" * (3 + len(names))]
        for env_id in OWN_ENVS:
            for variant in sorted({row["variant"] for row in rows if row["env"] == env_id}):
                mine = sorted((r for r in rows if r["env"] == env_id and r["variant"] == variant), key=lambda r: r["seed"])
                cells = [env_id, variant, _seed_span([row["seed"] for row in mine])]
                cells += [_spread([row["modes"][name]["mean"] for row in mine], 1) for name in names]
                lines.append("| " + " | ".join(cells) + " |")
    return [*lines, ""] if lines else []


def fallback_tuning_table() -> list[str]:
    """The fallback entry on the paper's environments, where a change to its option settings is chosen."""
    intro = [
        "## Where the fallback's settings are chosen",
        "",
        "`python benchmarks/zoo_suite.py --suite fallback_tuning --env ENV` (variants in "
        "`benchmarks/suites/fallback_tuning.yml`): the fallback entry (PPO's zoo entry with the option defaults, as an "
        "environment without an option_critic entry gets it) on the paper's CartPole-v1, LunarLander-v3 and HalfCheetah-v5 "
        "(PPO's HalfCheetah-v4 entry), against "
        "PPO's zoo entry, on PPO's budget. A change to the fallback's option settings is chosen on these runs, not on "
        "the held-out ones, so that the held-out environments measure what a user gets. Columns as above.",
    ]
    lines = fallback_suite_table(FALLBACK_TUNING_SUITE, FALLBACK_TUNING_ENVS, intro)
    return [*lines, ""] if lines else []


def option_agreement_table() -> list[str]:
    """How much the fallback's options learn from each other's steps, per env (benchmarks/option_agreement.py)."""
    folder = RESULTS / "option_agreement"
    rows = [json.loads(path.read_text()) for path in sorted(folder.glob("*/*/*.json"))]
    if not rows:
        return []
    lines = [
        "## How much the options learn from each other's steps",
        "",
        "`python benchmarks/option_agreement.py --suite SUITE --env ENV`: each finished run's final model acts as training "
        "does for 2000 steps of its evaluation env; agreement is the mean weight `min(1, pi_w(a | s) / pi_w_t(a | s))` "
        "with which the options not in force learn from those steps under `intra_option_policies` and "
        "`intra_option_values` (1: they act alike and share every step; near 0: each option learns from its own steps "
        "only). Discrete actions first, then Gaussian.",
        "",
        "| env | suite | variant | seeds | agreement | lowest seed |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    discrete = ("CartPole-v1", "LunarLander-v3", "Acrobot-v1")
    envs = [
        (suite, env_id)
        for suite, ids in ((FALLBACK_TUNING_SUITE, FALLBACK_TUNING_ENVS), (OWN_ENV_SUITE, OWN_ENVS))
        for env_id in ids
    ]
    for suite, env_id in sorted(envs, key=lambda pair: pair[1] not in discrete):  # stable: the suites' order within each
        for variant in sorted({row["variant"] for row in rows if row["suite"] == suite and row["env"] == env_id}):
            mine = sorted(
                (r for r in rows if r["suite"] == suite and r["env"] == env_id and r["variant"] == variant),
                key=lambda r: r["seed"],
            )
            values = [row["agreement"] for row in mine]
            lowest = mine[int(np.argmin(values))]
            cells = [env_id, suite, variant, _seed_span([row["seed"] for row in mine]), _spread(values, 2)]
            cells.append(f"{lowest['agreement']:.2f} (seed {lowest['seed']})")
            lines.append("| " + " | ".join(cells) + " |")
    return [*lines, ""]


def clip_share_table() -> list[str]:
    """What the gradient clipping leaves the policy of each update, by form (benchmarks/clip_share.py)."""
    rows = [row for path in sorted((RESULTS / "clip_share").glob("*.json")) for row in json.loads(path.read_text())["rows"]]
    if not rows:
        return []
    lines = [
        "## What the gradient clipping leaves the policy",
        "",
        "`python benchmarks/clip_share.py --env ENV`: a zoo run of each form, with every update's gradient norm on the "
        "value and the policy parameters before clipping (means over the updates) and the clipping's coefficient "
        "`min(1, max_grad_norm / total norm)`, which scales the step of every parameter (its mean over the updates, "
        'then over each third of the run). `mean_option_values`: the candidate `intra_option_values="mean"`, '
        "measured at commit ae290de.",
        "",
        "| env | form | seed | updates | value norm | policy norm | coefficient | coefficient by third | clipped |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in rows:
        thirds = ", ".join(f"{value:.3f}" for value in row["coefficient_by_third"])
        cells = [row["env"], row["form"], str(row["seed"]), str(row["updates"]), f"{row['mean_value_norm']:.1f}"]
        cells += [f"{row['mean_policy_norm']:.2f}", f"{row['mean_coefficient']:.3f}", thirds, f"{row['clipped_share']:.0%}"]
        lines.append("| " + " | ".join(cells) + " |")
    return [*lines, ""]


def results_block(page: Path = BLOCK_PAGES[1]) -> str:
    """What ``page`` (README.md or the algorithm page) holds between the markers."""
    header = "Generated by `python benchmarks/report.py` from the committed results (`benchmarks/results/`)."
    return "\n".join([BLOCK_START, header, "", *results_table(paired=page != BLOCK_PAGES[0]), BLOCK_END])


def block_of(text: str) -> str | None:
    """The results block of a page's text (markers included), None without markers."""
    start, end = text.find(BLOCK_START), text.find(BLOCK_END)
    return None if start < 0 or end < 0 else text[start : end + len(BLOCK_END)]


def write_block(path: Path, block: str) -> None:
    text = path.read_text()
    old = block_of(text)
    if old is None:
        raise ValueError(f"{path} has no {BLOCK_START} ... {BLOCK_END} markers")
    if old != block:
        path.write_text(text.replace(old, block))


# -- The paper's claims, and what was tried ------------------------------------------------------------------------


@functools.cache
def _read(results: Path, suite: str, env_id: str) -> tuple[dict, ...]:
    """The result files of one suite and env under ``results``, read once: the claims and the tried table share them."""
    return tuple(suite_results(results / "zoo", suite, env_id))


def _rows(suite: str, env_id: str) -> dict[str, dict[int, dict]]:
    """variant -> seed -> result of one suite and env."""
    by: dict[str, dict[int, dict]] = defaultdict(dict)
    for row in _read(RESULTS, suite, env_id):
        by[row["variant"]][row["seed"]] = row
    return by


def _difference(base: dict[int, dict], other: dict[int, dict], key: str, digits: int, only=None) -> str | None:
    """``other`` minus ``base`` in ``key`` on the seeds both have: ``+x [low, high] (seeds)``; None without any."""
    first = {seed: row[key] for seed, row in base.items() if row.get(key) is not None}
    second = {seed: row[key] for seed, row in other.items() if row.get(key) is not None}
    paired = _paired_difference(first, second, only)
    if paired is None:
        return None
    mean, low, high, count = paired
    return f"{mean:+.{digits}f} [{low:+.{digits}f}, {high:+.{digits}f}] ({count})"


def _median_recovery(runs: dict[int, dict], seeds: Collection[int] | None = None) -> str:
    """Median episodes to recover after the goal moved, over the runs that recovered (and the number of runs)."""
    chosen = [row for seed, row in runs.items() if seeds is None or seed in seeds]
    finite = [row["train_recovery_episodes"] for row in chosen if row.get("train_recovery_episodes") is not None]
    return f"{np.median(finite):g} ({len(chosen)})" if finite else f"never ({len(chosen)})"


def _mean_of(runs: dict[int, dict], key: str, digits: int = 1, seeds: Collection[int] | None = None) -> str:
    # NaN where a run has nothing to score (a room purity with no live option in a room): left out, as in the tables
    values = [row[key] for seed, row in runs.items() if (seeds is None or seed in seeds) and row.get(key) is not None]
    values = [value for value in values if not (isinstance(value, float) and np.isnan(value))]
    return f"{np.mean(values):.{digits}f}" if values else "-"


def _claim_table1() -> list[tuple[str, str]]:
    """Flexible minus original, average training return: the paper's protocol and entries, and the shipped entries."""
    paper, shipped = [], []
    for env_id in PAPER_EPISODES:
        runs = _rows("table1", env_id)
        if (line := _difference(runs["original"], runs["flexible"], "train_average_return", 1)) is not None:
            paper.append(f"{env_id} {line}")
        original, flexible = SHIPPED_ROWS[env_id][:2]
        tuned = _rows("table1_tuned", env_id)
        if (line := _difference(tuned[original], tuned[flexible], "train_average_return", 1)) is not None:
            shipped.append(f"{env_id} {line}")
    for env_id in MUJOCO_STEPS:  # the entry the original ran on (Ant's before its intra-option keys)
        runs = _rows("mujoco", env_id)
        if (line := _difference(runs["original"], runs["flexible"], "train_average_return", 0)) is not None:
            paper.append(f"{env_id} {line}")
    return [("; ".join(paper), "; ".join(shipped))]


def _claim_sensitivity() -> str:
    cells = []
    for env_id, env_rows in _by(zoo_rows("sensitivity"), "env").items():
        scores = {
            variant[0]: iqm([sensitivity_score(row) for row in group]) for variant, group in _by(env_rows, "variant").items()
        }
        fixed = [score for variant, score in scores.items() if variant.startswith("fixed_")]
        if "flexible_duration" in scores and fixed:
            what = "steps to goal" if env_id[0] == "FourRooms-v0" else "training return"
            cells.append(
                f"{env_id[0]} ({what}, IQM): flexible {scores['flexible_duration']:.1f}, fixed costs "
                f"{min(fixed):.1f} to {max(fixed):.1f}"
            )
    return "; ".join(cells)


def _claim_recovery() -> str:
    runs = _rows("options", "FourRooms-v0")
    cells = []
    for label, flexible, original in (
        ("entry", "flexible", "original"),
        ("terminations at 0.25x the rate", "flexible_tls0.25", "original_tls0.25"),
        ("learning rate 1e-2", "flexible_lr_0.01", "original_lr_0.01"),
    ):
        if runs[flexible] and runs[original]:
            cells.append(f"{label}: {_median_recovery(runs[flexible])} against {_median_recovery(runs[original])}")
    return "median episodes to recover, flexible against original (runs): " + "; ".join(cells)


def _claim_doorways() -> str:
    runs = _rows("options", "FourRooms-v0")
    cells = []
    for variant in ("flexible", "original"):
        ratios = [row["doorway_termination_ratio"] for row in runs[variant].values() if several_options(row)]
        ratios = [ratio for ratio in ratios if np.isfinite(ratio)]
        if ratios:
            cells.append(
                f"{variant}: doorway ratio median {np.median(ratios):.2f} ({len(ratios)} runs), "
                f"{_mean_of(runs[variant], 'eval_live_options')} live options and "
                f"{_mean_of(runs[variant], 'eval_options_per_episode', 2)} per greedy episode"
            )
    return "; ".join(cells)


def _claim_durations() -> str:
    cells = []
    for suite, env_id in (("table1", "LunarLander-v3"), ("mujoco", "HalfCheetah-v5"), ("options", "FourRooms-v0")):
        runs = _rows(suite, env_id)
        if runs["flexible"] and runs["original"]:
            cells.append(
                f"{env_id} {_mean_of(runs['flexible'], 'train_mean_option_duration')} against "
                f"{_mean_of(runs['original'], 'train_mean_option_duration')}"
            )
    return "mean option duration in training, flexible against original (steps): " + "; ".join(cells)


def _claim_one_option() -> str:
    cells = []
    for env_id, entry in HEADLINE.items():
        runs = _rows(entry.suite, env_id)
        seeds = set(runs[entry.reference])
        line = _difference(runs[entry.one_option], runs[entry.shipped], "train_average_return", entry.digits, seeds)
        if line is not None:
            cells.append(f"{env_id} {line}")
    return "shipped entry minus num_options=1, average training return: " + "; ".join(cells)


def _claim_specialisation(variants: tuple[str, ...]) -> str:
    runs = _rows("options", "FourRooms-v0")
    cells = []
    for variant in variants:
        if not runs[variant]:
            continue
        ratios = [row["doorway_termination_ratio"] for row in runs[variant].values() if several_options(row)]
        ratios = [ratio for ratio in ratios if np.isfinite(ratio)]
        doorways = f"{np.median(ratios):.2f}" if ratios else "-"
        cells.append(
            f"`{variant}` ({len(runs[variant])}): live {_mean_of(runs[variant], 'eval_live_options')}, purity "
            f"{_mean_of(runs[variant], 'eval_room_purity', 2)}, doorway {doorways}, steps "
            f"{_mean_of(runs[variant], 'train_steps_before_change')}, "
            f"recovery {_median_recovery(runs[variant]).split(' (')[0]}"
        )
    return "; ".join(cells)


def _claim_mujoco_live(variants: tuple[tuple[str, str, str], ...]) -> str:
    """Per (env, variant, label) of suite mujoco: the mean evaluation return and each seed's live options in evaluation."""
    by_env: dict[str, list[str]] = defaultdict(list)
    for env_id, variant, label in variants:
        runs = _rows("mujoco", env_id)[variant]
        if runs:
            live = ", ".join(str(runs[seed]["eval_live_options"]) for seed in sorted(runs))
            by_env[env_id].append(f"{label} {_mean_of(runs, 'eval_mean', 0)} ({live})")
    return "; ".join(f"{env_id}: " + ", ".join(cells) for env_id, cells in by_env.items())


def claims_table() -> list[str]:
    """The paper's claims one by one: the claim, what the committed runs give, and whether that supports it."""
    (paper, shipped) = _claim_table1()[0]
    rows = [
        ("Table 1: the flexible cost trains above the original option-critic (the paper's protocol and entries)",
         f"flexible minus original, average training return [95% CI] (seeds): {paper}",
         "Supported on HalfCheetah-v5 and Ant-v5; not on CartPole-v1 (level) or LunarLander-v3 (behind on the mean, "
         "the interval includes zero)"),
        ("Table 1 on the shipped entries", f"flexible minus original: {shipped}",
         "Not supported: level on CartPole-v1, behind on the mean on LunarLander-v3 with an interval that includes zero"),
        ("The flexible cost removes a sensitive hyperparameter, the fixed cost", _claim_sensitivity(),
         "Partly: on Four-Rooms the flexible cost lands among the best fixed costs without tuning; on CartPole-v1 "
         "and LunarLander-v3 the fixed costs' intervals overlap, so there is no sensitivity to remove"),
        ("Figure 1: after the goal moves, the flexible cost adapts faster than the original", _claim_recovery(),
         "Not supported with the entry or with the slower terminations of the paper's runs (slower on the median); at "
         "learning rate 1e-2 faster on the median, inside the seeds' spread"),
        ("Figure 2: the options terminate at the bottlenecks (the doorways)", _claim_doorways(),
         "Not supported: no doorway structure, and with the flexible cost one option runs each greedy episode"),
        ("Figure 5: the flexible cost keeps options from degenerating into one-step actions", _claim_durations(),
         "Supported where the original's options degenerate (HalfCheetah-v5, Four-Rooms: under two steps); on "
         "LunarLander-v3 they do not, and the two are close"),
        ("(Khetarpal et al. 2020) interest functions make options local: on Four-Rooms, options that divide the rooms",
         "(live options, room purity, doorway ratio median, steps to goal, recovery median) "
         + _claim_specialisation(("flexible_interest_boltzmann_0.05", "flexible_interest_boltzmann_0.05_seeded")),
         "Not supported: from a uniform start one option's interest rises everywhere; seeded by room, the options keep "
         "more of their rooms, but one option still runs each greedy episode, with no hand-over at the doorways"),
        ("(ours) under interest functions, a cost that lets options end (0.02 of the flexible cost) gives hand-overs "
         "at the doorways",
         "(the same numbers) "
         + _claim_specialisation(("flexible_interest_boltzmann_0.05_scale_0.02",
                                  "flexible_interest_boltzmann_0.05_seeded_scale_0.02")),
         "Not supported: more than one option runs in a greedy episode, but they hand over away from the doorways "
         "(ratio below 1) and mix the rooms (purity below the scale-1 runs')"),
        ("(ours) the learned interest is what mixes the rooms: held at its seeded start, options keep to their rooms",
         "(the same numbers) "
         + _claim_specialisation(("flexible_interest_boltzmann_0.05_seeded_frozen_scale_0.02",
                                  "flexible_interest_boltzmann_0.05_seeded_scale_0.02")),
         "Supported: held, the interest keeps each option to its room and more options live, with fewer steps to the "
         "goal; the terminations still do not fall at the doorways, and recovery is no faster"),
        ("(Klissarov & Precup 2021) the option-weighted multi-update: options that all learn, and specialise",
         "(live options, room purity, doorway ratio median, steps to goal, recovery median) "
         + _claim_specialisation(("flexible_option_weighted_0.5", "flexible_option_weighted_0.9")),
         "Not supported on Four-Rooms: one option each greedy episode at either mixing, as with the entry; at 0.9 the "
         "median recovery of 20 seeds is faster than the entry's but slower on seeds 10-19 alone, and the steps to the "
         "goal are more on the mean"),
        ("(ours) on MuJoCo, the multi-update (mixing 0.9) with a cost that lets options end keeps options live "
         "without the return falling",
         "(evaluation return, live options in evaluation per seed) "
         + _claim_mujoco_live((
             ("HalfCheetah-v5", "flexible", "entry"),
             ("HalfCheetah-v5", "flexible_option_weighted_0.9_scale_0.02", "cost at 0.02"),
             ("HalfCheetah-v5", "flexible_option_weighted_0.9_scale_0.05", "at 0.05"),
             ("HalfCheetah-v5", "flexible_option_weighted_0.9_scale_0.1", "at 0.1"),
             ("HalfCheetah-v5", "flexible_option_weighted_0.9_scale_0.15", "at 0.15"),
             ("HalfCheetah-v5", "flexible_option_weighted_0.9_scale_0.2", "at 0.2"),
             ("Ant-v5", "flexible_intra_normalized_own", "entry"),
             ("Ant-v5", "flexible_option_weighted_0.9_scale_0.02_in_place_of_keys", "for the keys, at 0.02"),
         )),
         "Not supported: on HalfCheetah-v5 the options stay live up to 0.15 of the cost's scale with the return below "
         "PPO's on the same hyperparameters, and at 0.2 the return holds with one live option; on Ant-v5, in place of "
         "the intra-option keys, one option is live"),
        ("(ours) the shipped entries' options cost nothing against one option", _claim_one_option(),
         "Supported: level with or above their one-option version on every environment (on HalfCheetah-v5 with its "
         "options collapsed onto one in evaluation)"),
    ]  # fmt: skip
    lines = [
        "| claim | our result | supported? |",
        "| --- | --- | --- |",
    ]
    lines += [f"| {claim} | {result} | {verdict} |" for claim, result, verdict in rows if result]
    return lines


class Tried(NamedTuple):
    """A candidate measured against the configuration it changes, on the seeds both have."""

    suite: str
    env: str
    variant: str
    base: str
    changes: str
    commit: str
    base_suite: str | None = None  # where the base's runs are, when not in the candidate's suite
    seeds: Collection[int] | None = None  # the seeds to compare on (None: all common seeds)


#: Every candidate tried, against what it was tried on; the commit is the one that committed its first result.
#: A dagger marks a keyword whose only results are these negative ones (not documented on the algorithm page).
TRIED = [
    # CartPole-v1, the paper's 1700 episodes
    Tried("table1_tuned", "CartPole-v1", "flexible_constant_lr", "flexible",
          "the Optuna trial's constant learning rate instead of its linear decay", "61876d5"),
    Tried("table1_tuned", "CartPole-v1", "flexible_intra_normalized", "flexible",
          "`intra_option_policies`, `intra_option_values`, `normalize_termination_advantage`", "1c40fd9"),
    Tried("table1_tuned", "CartPole-v1", "flexible_clip_lin", "flexible_intra_normalized",
          "clip range decaying linearly (`lin_0.1`)", "3f26a03"),
    Tried("table1_tuned", "CartPole-v1", "flexible_gamma_0.98_gae_0.8", "flexible_intra_normalized",
          "PPO zoo's `gamma` 0.98 and `gae_lambda` 0.8", "ff01ade"),
    Tried("table1_tuned", "CartPole-v1", "flexible_batch_256", "flexible_intra_normalized", "`batch_size` 256", "526b9a3"),
    Tried("table1_tuned", "CartPole-v1", "flexible_batch_128", "flexible_intra_normalized",
          "`batch_size` 128 (shipped; compared on the seeds 10-19 it was not chosen on)", "0e93e6d", seeds=range(10, 20)),
    Tried("steps", "CartPole-v1", "flexible_intra_normalized", "flexible", "the three intra-option keys, 150k steps",
          "66b0b08"),
    # LunarLander-v3, 300k steps
    Tried("steps", "LunarLander-v3", "flexible_intra_policies", "flexible", "`intra_option_policies`", "10f39ae"),
    Tried("steps", "LunarLander-v3", "flexible_intra", "flexible", "`intra_option_policies` and `intra_option_values`",
          "24b53bd"),
    Tried("steps", "LunarLander-v3", "flexible_normalized", "flexible", "`normalize_termination_advantage`", "7634e13"),
    Tried("steps", "LunarLander-v3", "flexible_intra_normalized", "flexible", "the three intra-option keys", "7634e13"),
    Tried("steps", "LunarLander-v3", "flexible_intra_normalized_own", "flexible_intra_normalized",
          "`intra_option_clip='own'`", "12df885"),
    Tried("steps", "LunarLander-v3", "flexible_n_epochs5", "flexible_intra_normalized", "`n_epochs` 5", "2ed1a1a"),
    Tried("steps", "LunarLander-v3", "flexible_n_epochs10", "flexible_n_epochs5", "`n_epochs` 10", "b92965a"),
    Tried("steps", "LunarLander-v3", "flexible_n_epochs10_detached", "flexible_n_epochs10",
          "`detach_terminations=True`", "d06fcf6"),
    Tried("steps", "LunarLander-v3", "flexible_n_epochs10_epsilon_lin", "flexible_n_epochs10", "`epsilon` `lin_0.05`",
          "014d293"),
    Tried("steps", "LunarLander-v3", "flexible_n_epochs10_own", "flexible_n_epochs10", "`intra_option_clip='own'`",
          "014d293"),
    Tried("steps", "LunarLander-v3", "flexible_n_epochs10_termination_init_0.1", "flexible_n_epochs10",
          "`termination_init=0.1` (shipped)", "014d293"),
    Tried("steps", "LunarLander-v3", "flexible_n_epochs10_termination_init_0.1_epsilon_lin",
          "flexible_n_epochs10_termination_init_0.1", "`epsilon` `lin_0.05` on top", "5996b3a"),
    # LunarLander-v3, the paper's 2000 episodes
    Tried("candidates", "LunarLander-v3", "oc-lunarlander-v3-base", "flexible",
          "the selected trial of the Optuna study `oc-lunarlander-v3-base`", "f7bee55", base_suite="table1_tuned"),
    Tried("candidates", "LunarLander-v3", "oc-lunarlander-v3-train-return", "flexible",
          "the selected trial of the study `oc-lunarlander-v3-train-return`", "1702085", base_suite="table1_tuned"),
    Tried("candidates", "LunarLander-v3", "oc-lunarlander-v3-keys", "flexible",
          "the selected trial of the study `oc-lunarlander-v3-keys` (`n_epochs` 5)", "f6f835c", base_suite="table1_tuned"),
    Tried("table1_tuned", "LunarLander-v3", "flexible_n_epochs10", "oc-lunarlander-v3-keys",
          "`n_epochs` 10 (trial 9 of the study `oc-lunarlander-v3-long`)", "c6bd3d2", base_suite="candidates"),
    Tried("table1_tuned", "LunarLander-v3", "flexible_lr_lin_850k", "flexible_n_epochs10",
          "learning rate decaying linearly (`lin_7e-4` over 850k steps)", "69ed34f"),
    Tried("table1_tuned", "LunarLander-v3", "flexible_n_epochs10_termination_init_0.1", "flexible_n_epochs10",
          "`termination_init=0.1` (shipped)", "2656cb0"),
    # HalfCheetah-v5 and Ant-v5, 1M steps
    Tried("mujoco", "HalfCheetah-v5", "flexible_intra_normalized", "flexible", "the three intra-option keys", "fa19d80"),
    Tried("mujoco", "HalfCheetah-v5", "flexible_intra_normalized_own", "flexible",
          "the three keys and `intra_option_clip='own'`", "a2a0d8b"),
    Tried("mujoco", "HalfCheetah-v5", "flexible_intra_normalized_termination_init_0.1", "flexible_intra_normalized",
          "`termination_init=0.1` on the keys", "d307077"),
    Tried("mujoco", "HalfCheetah-v5", "flexible_detached_terminations", "flexible", "`detach_terminations=True`",
          "31df766"),
    Tried("mujoco", "HalfCheetah-v5", "termination_fixed_0.01", "flexible",
          "terminations that do not learn (`termination_coef` 0, `termination_init=0.01`)", "f2e6a25"),
    Tried("mujoco", "HalfCheetah-v5", "flexible_option_weighted_0.9_scale_0.02", "flexible",
          "the option-weighted multi-update at mixing 0.9 with the flexible cost at 0.02 of its scale", "1dcfcd1"),
    Tried("mujoco", "HalfCheetah-v5", "flexible_scale_0.02", "flexible", "the flexible cost at 0.02 of its scale", "f37c9a2"),
    Tried("mujoco", "HalfCheetah-v5", "flexible_option_weighted_0.9_scale_0.02", "flexible_scale_0.02",
          "the multi-update at mixing 0.9 under the flexible cost at 0.02 of its scale", "1dcfcd1"),
    Tried("mujoco", "HalfCheetah-v5", "flexible_option_weighted_0.9_scale_0.05", "flexible_option_weighted_0.9_scale_0.02",
          "the cost at 0.05 of its scale instead of 0.02", "9cf7c28"),
    Tried("mujoco", "HalfCheetah-v5", "flexible_option_weighted_0.9_scale_0.1", "flexible_option_weighted_0.9_scale_0.05",
          "the cost at 0.1 of its scale instead of 0.05", "61bfb31"),
    Tried("mujoco", "HalfCheetah-v5", "flexible_option_weighted_0.9_scale_0.15", "flexible_option_weighted_0.9_scale_0.1",
          "the cost at 0.15 of its scale instead of 0.1", "e1a8d94"),
    Tried("mujoco", "HalfCheetah-v5", "flexible_option_weighted_0.9_scale_0.2", "flexible_option_weighted_0.9_scale_0.15",
          "the cost at 0.2 of its scale instead of 0.15", "04ba68e"),
    Tried("candidates", "Ant-v5", "ant_v5_parallel_lowstd", "ant_v5_parallel",
          "8 envs, linear learning-rate decay, 64x64 networks, `log_std_init` -1 (against unit std)", "bd780e8"),
    Tried("candidates", "Ant-v5", "ant_v5_parallel_lowstd_256", "ant_v5_parallel_lowstd", "256x256 networks", "bd780e8"),
    Tried("candidates", "Ant-v5", "ant_v5_constant_lr", "ant_v5_parallel_lowstd", "a constant learning rate", "bd780e8"),
    Tried("candidates", "Ant-v5", "ant_v5_no_contact_obs", "ant_v5_parallel_lowstd",
          "no contact forces in the observation", "bd780e8"),
    Tried("candidates", "Ant-v5", "ant_v5_shared_trunk", "ant_v5_no_contact_obs",
          "one 64x64 trunk under every head (`shared_net_arch`)", "bd780e8"),
    Tried("mujoco", "Ant-v5", "flexible_intra_normalized", "flexible", "the three intra-option keys", "b214d09"),
    Tried("mujoco", "Ant-v5", "flexible_intra_normalized_own", "flexible",
          "the three keys and `intra_option_clip='own'` (shipped)", "b214d09"),
    Tried("mujoco", "Ant-v5", "flexible_option_weighted_0.9_scale_0.02_in_place_of_keys", "flexible_intra_normalized_own",
          "the multi-update at mixing 0.9 in place of the intra-option keys, with the cost at 0.02 of its scale", "4e94132"),
    Tried("mujoco", "Ant-v5", "one_option_separate_networks", "one_option",
          "one option on separate value and policy networks", "08d3ff6"),
    # Four-Rooms, the Figure 1 protocol
    Tried("options", "FourRooms-v0", "flexible_intra_values", "flexible", "`intra_option_values`", "05153c2"),
    Tried("options", "FourRooms-v0", "flexible_intra_normalized", "flexible", "the three intra-option keys", "7a3af61"),
    Tried("options", "FourRooms-v0", "flexible_intra_normalized_ent_0", "flexible_intra_normalized",
          "no entropy bonus", "4feadf1"),
    Tried("options", "FourRooms-v0", "flexible_intra_normalized_lr_0.01", "flexible_intra_normalized",
          "learning rate 1e-2", "f699e54"),
    Tried("options", "FourRooms-v0", "flexible_intra_normalized_ent_0_lr_0.01", "flexible_intra_normalized_lr_0.01",
          "no entropy bonus, at 1e-2", "56a8ef2"),
    Tried("options", "FourRooms-v0", "flexible_intra_normalized_termination_init_0.1", "flexible_intra_normalized",
          "`termination_init=0.1` on the keys", "58963c7"),
    Tried("options", "FourRooms-v0", "flexible_intra_normalized_hidden_16", "flexible_intra_normalized",
          "a hidden layer of 16 units", "d307077"),
    Tried("options", "FourRooms-v0", "flexible_epsilon_0.2", "flexible", "`epsilon` 0.2", "a2f04ce"),
    Tried("options", "FourRooms-v0", "flexible_termination_init_0.1", "flexible", "`termination_init=0.1`", "07b2e50"),
    Tried("options", "FourRooms-v0", "flexible_termination_init_0.05", "flexible", "`termination_init=0.05`", "cd01ef8"),
    Tried("options", "FourRooms-v0", "flexible_termination_init_0.1_tls4", "flexible_termination_init_0.1",
          "`termination_lr_scale` 4 on top", "8f40c40"),
    Tried("options", "FourRooms-v0", "flexible_tls0.25", "flexible", "`termination_lr_scale` 0.25", "66b0b08"),
    Tried("options", "FourRooms-v0", "original_tls0.25", "original",
          "`termination_lr_scale` 0.25, original option-critic", "66b0b08"),
    Tried("options", "FourRooms-v0", "fixed_0.02", "flexible", "a fixed cost of 0.02 instead of the flexible cost",
          "adee8be"),
    Tried("options", "FourRooms-v0", "fixed_0.02_tls0.25", "fixed_0.02", "`termination_lr_scale` 0.25, fixed cost",
          "66b0b08"),
    Tried("options", "FourRooms-v0", "flexible_lr_0.01", "flexible", "learning rate 1e-2", "f2e6a25"),
    Tried("options", "FourRooms-v0", "original_lr_0.01", "original", "learning rate 1e-2, original option-critic",
          "f2e6a25"),
    Tried("options", "FourRooms-v0", "one_option_lr_0.01", "one_option", "learning rate 1e-2, one option", "56a8ef2"),
    Tried("options", "FourRooms-v0", "flexible_lr_0.01_termination_init_0.1", "flexible_lr_0.01",
          "`termination_init=0.1` at 1e-2", "f920355"),
    Tried("options", "FourRooms-v0", "flexible_hidden_16", "flexible", "a hidden layer of 16 units", "d307077"),
    Tried("options", "FourRooms-v0", "original_hidden_16", "original", "a hidden layer of 16 units, original",
          "d307077"),
    Tried("options", "FourRooms-v0", "one_option_hidden_16", "one_option", "a hidden layer of 16 units, one option",
          "d307077"),
    Tried("options", "FourRooms-v0", "flexible_scale_0.1", "flexible", "`DeliberationCostCallback(scale=0.1)`", "9d7d9c3"),
    Tried("options", "FourRooms-v0", "flexible_scale_0.02", "flexible", "`DeliberationCostCallback(scale=0.02)`",
          "9d7d9c3"),
    Tried("options", "FourRooms-v0", "flexible_option_gap", "flexible",
          "the cost in units of the option-value gap (`DeliberationCostCallback(relative_to='option_gap')` †)", "b20f751"),
    Tried("options", "FourRooms-v0", "flexible_boltzmann_0.05", "flexible",
          "a Boltzmann policy over options (`option_temperature=0.05` †)", "07b2e50"),
    Tried("options", "FourRooms-v0", "flexible_diversity_0.05", "flexible",
          "an option-diversity bonus (`option_diversity_coef=0.05` †)", "07b2e50"),
    Tried("options", "FourRooms-v0", "flexible_optimistic_1", "flexible", "optimistic option values (`option_value_init=1` †)",
          "42ebbd5"),
    Tried("options", "FourRooms-v0", "flexible_optimistic_per_cell_1", "flexible",
          "optimistic option values per input (`option_value_init_per_input=True` †)", "a2d2fc3"),
    Tried("options", "FourRooms-v0", "flexible_constant_actions", "flexible",
          "options that repeat one action (`constant_actions=True` †)", "78d5d9e"),
    Tried("options", "FourRooms-v0", "original_constant_actions", "original",
          "options that repeat one action, original option-critic (`constant_actions=True` †)", "78d5d9e"),
    Tried("options", "FourRooms-v0", "flexible_interest_boltzmann_0.05", "flexible_boltzmann_0.05",
          "interest functions (`interest_functions=True`) on the Boltzmann choice", "60b75d9"),
    Tried("options", "FourRooms-v0", "flexible_interest_boltzmann_0.05_seeded", "flexible_interest_boltzmann_0.05",
          "the interest seeded by room (0.9 in the option's room, 0.1 elsewhere) instead of 0.5 everywhere", "5af8b1c"),
    Tried("options", "FourRooms-v0", "flexible_option_weighted_0.5", "flexible",
          "the option-weighted multi-update (`option_weighted_updates=0.5`)", "21a65b5"),
    Tried("options", "FourRooms-v0", "flexible_option_weighted_0.9", "flexible",
          "the option-weighted multi-update at mixing 0.9 (`option_weighted_updates=0.9`)", "e4936c0"),
    Tried("options", "FourRooms-v0", "flexible_option_weighted_0.9_scale_0.02", "flexible_option_weighted_0.9",
          "the flexible cost at 0.02 of its scale under the multi-update at mixing 0.9", "df1d0d4"),
    Tried("options", "FourRooms-v0", "flexible_option_weighted_0.9_scale_0.02", "flexible_scale_0.02",
          "the multi-update at mixing 0.9 under the flexible cost at 0.02 of its scale", "df1d0d4"),
    Tried("options", "FourRooms-v0", "flexible_option_weighted_1.0_scale_0.02", "flexible_option_weighted_0.9_scale_0.02",
          "mixing 1 instead of 0.9 (the option-weighted update on every transition)", "e353e84"),
    Tried("options", "FourRooms-v0", "flexible_option_weighted_0.9_scale_0.02_hidden_16",
          "flexible_option_weighted_0.9_scale_0.02", "a hidden layer of 16 under the tabular heads", "28a31fc"),
    Tried("options", "FourRooms-v0", "flexible_option_weighted_0.9_scale_0.02_lr_0.01",
          "flexible_option_weighted_0.9_scale_0.02", "the learning rate at 1e-2 instead of 3e-3", "28a31fc"),
    Tried("options", "FourRooms-v0", "flexible_option_weighted_0.9_scale_0.02_hidden_16_lr_0.01",
          "flexible_option_weighted_0.9_scale_0.02_hidden_16", "the learning rate at 1e-2 as well", "2de51ad"),
    Tried("options", "FourRooms-v0", "flexible_option_weighted_0.9_scale_0.02_options_8",
          "flexible_option_weighted_0.9_scale_0.02", "8 options instead of 4", "594d4b9"),
    Tried("options", "FourRooms-v0", "flexible_option_weighted_0.9_scale_0.02_options_8_hidden_16",
          "flexible_option_weighted_0.9_scale_0.02_options_8", "a hidden layer of 16 under the tabular heads",
          "c6255bb"),
    Tried("options", "FourRooms-v0", "flexible_option_weighted_0.9_scale_0.02_interest_boltzmann_0.05",
          "flexible_option_weighted_0.9_scale_0.02", "the interest functions (uniform start, Boltzmann choice) as well",
          "47e770a"),
    Tried("options", "FourRooms-v0", "flexible_interest_boltzmann_0.05_scale_0.02", "flexible_interest_boltzmann_0.05",
          "the flexible cost at 0.02 of its scale under the interest functions", "7ce8db9"),
    Tried("options", "FourRooms-v0", "flexible_interest_boltzmann_0.05_scale_0.02_slow_interest_0.25",
          "flexible_interest_boltzmann_0.05_scale_0.02", "the interest learning at a quarter of the other heads' pace",
          "16547a5"),
    Tried("options", "FourRooms-v0", "flexible_interest_boltzmann_0.05_seeded_scale_0.02",
          "flexible_interest_boltzmann_0.05_seeded", "the flexible cost at 0.02 of its scale under the seeded interest",
          "7ce8db9"),
    Tried("options", "FourRooms-v0", "flexible_interest_boltzmann_0.05_seeded_frozen_scale_0.02",
          "flexible_interest_boltzmann_0.05_seeded_scale_0.02", "the seeded interest held at its start (not learned)",
          "e2d190e"),
    Tried("options", "FourRooms-v0", "flexible_interest_boltzmann_0.05_seeded_frozen_scale_0.2",
          "flexible_interest_boltzmann_0.05_seeded_frozen_scale_0.02", "the cost at 0.2 of its scale instead of 0.02",
          "b38f464"),
    # Held-out environments: a candidate for the fallback's option settings, measured on each of them (none is adopted
    # from these envs: a change to the fallback is chosen on suite fallback_tuning)
    Tried("own_env", "Pendulum-v1", "fallback_detached_terminations", "fallback",
          "`detach_terminations=True`: the termination head reads the policy latent detached", "2f95ac6"),
    Tried("own_env", "LunarLanderContinuous-v3", "fallback_detached_terminations", "fallback",
          "`detach_terminations=True`", "67e6422"),
    Tried("own_env", "Swimmer-v5", "fallback_detached_terminations", "fallback", "`detach_terminations=True`", "3056448"),
    Tried("own_env", "Hopper-v5", "fallback_detached_terminations", "fallback", "`detach_terminations=True`", "6d828b3"),
    Tried("own_env", "Acrobot-v1", "fallback_detached_terminations", "fallback", "`detach_terminations=True`", "c44359f"),
    Tried("own_env", "MountainCarContinuous-v0", "fallback_detached_terminations", "fallback", "`detach_terminations=True`",
          "818c573"),
    # The fallback on the paper's environments (suite fallback_tuning), where a change to its option settings is chosen
    Tried("fallback_tuning", "CartPole-v1", "fallback_detached_terminations", "fallback", "`detach_terminations=True`",
          "6d828b3"),
    Tried("fallback_tuning", "CartPole-v1", "fallback_two_options", "fallback", "2 options instead of 4", "6d828b3"),
    Tried("fallback_tuning", "CartPole-v1", "fallback_slow_terminations", "fallback",
          "the terminations at a quarter of the learning rate (`termination_lr_scale=0.25`)", "6d828b3"),
    Tried("fallback_tuning", "CartPole-v1", "fallback_without_cost", "fallback",
          "no deliberation cost (the original option-critic)", "6d828b3"),
    Tried("fallback_tuning", "CartPole-v1", "fallback_greedy_choice", "fallback", "the greedy choice over options (epsilon 0)",
          "6d828b3"),
    Tried("fallback_tuning", "CartPole-v1", "fallback_termination_init_0.1", "fallback",
          "the terminations starting at 0.1 instead of 0.5 (`termination_init=0.1`)", "13ffdba"),
    Tried("fallback_tuning", "HalfCheetah-v5", "fallback_detached_terminations", "fallback", "`detach_terminations=True`",
          "8b567b5"),
    Tried("fallback_tuning", "HalfCheetah-v5", "fallback_greedy_choice", "fallback",
          "the greedy choice over options (epsilon 0)", "d1273c0"),
    Tried("fallback_tuning", "HalfCheetah-v5", "fallback_two_options", "fallback", "2 options instead of 4", "812c750"),
    Tried("fallback_tuning", "LunarLander-v3", "fallback_termination_init_0.1", "fallback",
          "the terminations starting at 0.1 instead of 0.5 (`termination_init=0.1`)", "1a6e621"),
    Tried("fallback_tuning", "HalfCheetah-v5", "fallback_termination_init_0.1", "fallback",
          "the terminations starting at 0.1 instead of 0.5 (`termination_init=0.1`)", "79b56df"),
    Tried("fallback_tuning", "CartPole-v1", "fallback_state_value_baseline", "fallback",
          "the intra-option policies' advantages from one state value (`state_value_baseline=True` †)", "c3acf3a"),
    Tried("fallback_tuning", "LunarLander-v3", "fallback_state_value_baseline", "fallback",
          "the intra-option policies' advantages from one state value (`state_value_baseline=True` †)", "0fe8c2d"),
    Tried("fallback_tuning", "HalfCheetah-v5", "fallback_state_value_baseline", "fallback",
          "the intra-option policies' advantages from one state value (`state_value_baseline=True` †)", "7277bef"),
    Tried("fallback_tuning", "LunarLander-v3", "fallback_mean_option_values", "fallback",
          "the value loss as each transition's weighted mean over the options (`intra_option_values=\"mean\"` †)",
          "bd07e06"),
]  # fmt: skip


def tried_table() -> list[str]:
    """One row per candidate: what it changes, where, and its effect on the score and on the live options."""
    lines = [
        "| candidate | against | what it changes | env, seeds | effect on the score [95% CI] (seeds) "
        "| live options in evaluation | commit |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for tried in TRIED:
        runs = _rows(tried.suite, tried.env)
        base = _rows(tried.base_suite or tried.suite, tried.env)[tried.base]
        candidate = runs.get(tried.variant, {})
        if not candidate or not base:
            continue
        seeds = sorted(set(candidate) & set(base) & (set(tried.seeds) if tried.seeds is not None else set(candidate)))
        if not seeds:
            continue
        if tried.suite == "options":
            steps = _difference(base, candidate, "train_steps_before_change", 1, seeds)
            effect = (
                f"steps to goal {steps}; recovery median {_median_recovery(base, seeds).split(' (')[0]} "
                f"→ {_median_recovery(candidate, seeds).split(' (')[0]}"
            )
        else:
            digits = 0 if tried.env in MUJOCO_STEPS else 1
            effect = f"training return {_difference(base, candidate, 'train_average_return', digits, seeds)}"
        live = f"{_mean_of(base, 'eval_live_options', 1, seeds)} → {_mean_of(candidate, 'eval_live_options', 1, seeds)}"
        lines.append(
            f"| `{tried.variant}` | `{tried.base}` | {tried.changes} | {tried.env}, {_seed_span(seeds)} | {effect} | {live} "
            f"| {tried.commit} |"
        )
    return lines


#: The runs the detailed tables show: the shipped entries and their baselines, and the rows the paper's claims read;
#: the candidates are in "What was tried" (their result files stay under benchmarks/results/)
def shown_runs() -> set[tuple[str, str, str]]:
    runs = {
        (entry.suite, env_id, variant)
        for env_id, entry in HEADLINE.items()
        for variant in (entry.shipped, entry.original, entry.one_option, entry.ppo_entry)
        if variant
    }
    runs |= {("mujoco", env_id, variant) for env_id in MUJOCO_STEPS for variant in ("flexible", "original")}
    four_rooms = ("flexible", "original", "one_option", "fixed_0.02")
    four_rooms += ("flexible_tls0.25", "original_tls0.25", "fixed_0.02_tls0.25", "flexible_lr_0.01", "original_lr_0.01")
    runs |= {("options", "FourRooms-v0", variant) for variant in four_rooms}
    runs |= {("steps", "CartPole-v1", variant) for variant in ("flexible_batch_128", "ppo")}
    steps = ("flexible_n_epochs10_termination_init_0.1", "one_option_n_epochs10", "ppo_entry_n_epochs10", "ppo")
    runs |= {("steps", "LunarLander-v3", variant) for variant in steps}
    runs |= {(FALLBACK_TUNING_SUITE, env_id, variant) for env_id in FALLBACK_TUNING_ENVS for variant in ("fallback", "ppo")}
    return runs | {(OWN_ENV_SUITE, env_id, variant) for env_id in OWN_ENVS for variant in ("fallback", "ppo")}


CLAIMS_INTRO = (
    "Each claim of the paper, what the committed runs give (the rows of the tables below, or of the suites they name), "
    "and whether that supports it. Differences are paired on the seeds both rows have: mean [95% percentile-bootstrap "
    "interval] (number of seeds)."
)
TRIED_INTRO = (
    "Every candidate measured against the variant it changes (`against`; `flexible` is the env's entry as the suite "
    "ran it, which each result file records, `python benchmarks/zoo_suite.py --list` describes the others), on the "
    "seeds both have. The score: the average "
    "training return (higher is better), on Four-Rooms the steps to the goal before it moves (fewer is better) and the "
    "median episodes to recover after it moves; live options in evaluation: the base's mean, then the candidate's. "
    "Commit: the one that committed the candidate's first result (`git show COMMIT`). † marks a keyword whose only "
    "results are the negative ones here: removed from the API in 0.2.0 (`option_temperature` stays, undocumented)."
)


def main(argv: list[str] | None = None) -> None:
    import argparse

    parser = argparse.ArgumentParser(description="Regenerate benchmarks/RESULTS.md (and the figures) from the results")
    parser.add_argument("--no-figures", action="store_true", help="tables only")
    args = parser.parse_args(argv)
    lines = ["# Benchmark results", "", "Generated by `python benchmarks/report.py` from `benchmarks/results/`.", ""]
    lines += ["## The shipped entries against PPO", "", *results_table(), ""]
    lines += ["## The paper's claims", "", CLAIMS_INTRO, "", *claims_table(), ""]
    lines += ["## What was tried", "", TRIED_INTRO, "", *tried_table(), ""]
    shown = [variant for suite, env_id, variant in sorted(shown_runs()) if (suite, env_id) == ("steps", "LunarLander-v3")]
    lines += table1() + table1_shipped() + steps_table() + lunarlander_step_blocks_table(variants=shown) + options_table()
    lines += specialisation_table()
    lines += runs_table("mujoco") + termination_rules_table() + sensitivity_tables() + defaults_suite_table()
    lines += own_env_table() + fallback_tuning_table() + option_agreement_table() + clip_share_table()
    lines += throughput_table() + throughput_breakdown_table() + reruns_table()
    OUT.write_text("\n".join(lines))
    for page in BLOCK_PAGES:
        write_block(page, results_block(page))
    print(OUT.read_text())
    if not args.no_figures:
        import figures

        for path in figures.make_all(RESULTS):
            print(f"wrote {path}")


if __name__ == "__main__":
    main()
