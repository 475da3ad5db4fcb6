"""
Regenerate the benchmark tables from the committed raw results (no training):

    python benchmarks/report.py            # writes benchmarks/RESULTS.md and prints it
"""

import json
import sys
from collections import defaultdict
from collections.abc import Collection
from pathlib import Path
from typing import NamedTuple

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from aggregate import SENSITIVITY_ORDER, bootstrap_ci, iqm, sensitivity_score  # noqa: E402
from zoo_suite import MUJOCO_STEPS, PAPER_EPISODES, SENSITIVITY_ENVS, STEP_BUDGETS, several_options, suite_results  # noqa: E402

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
        "before CPU time was recorded, whose ratio is the wall clock's). OptionCritic's optimizer runs torch's foreach "
        "kernels by default (the same numbers); `--optimizer-loop` gives it the per-tensor loop that A2C and PPO run "
        "on CPU.",
        "",
        "| env | baseline | n_envs | OptionCritic optimizer | chunks x steps | OptionCritic | baseline "
        "| ratio, CPU time (chunk range) | ratio, wall clock (chunk range) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]

    def spread(ratios: list[float]) -> str:
        return f"{min(ratios):.2f}-{max(ratios):.2f}"

    for optimizer, data in runs.items():
        for row in data["rows"]:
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
        "(`ppo_entry`: PPO on the same hyperparameters and network, the shared trunk as the first layers of both heads)",
    ),
    "candidates": (
        "Candidate entries (suite candidates: Ant-v5 at 1M steps, CartPole-v1 and LunarLander-v3 on Table 1's protocol)",
        "`python benchmarks/zoo_suite.py --suite candidates --env ENV --variants CANDIDATE --seeds SEED`: the "
        "entry of `benchmarks/tuning/CANDIDATE.yml` (the reason for each candidate is in its header) with the flexible "
        "cost, `CANDIDATE_original` without a cost",
    ),
}


def runs_table(suite: str) -> list[str]:
    """Suite mujoco or candidates: return and option structure of each variant, seed by seed."""
    rows = zoo_rows(suite)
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
        "absolute value ('-' where a result file predates the check). Rows written by `mujoco_1m.py` before it was "
        "removed say so in their `written_by` field (the suite trains the same runs). Mean +/- std over seeds (per seed).",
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


TUNED_VARIANTS = {  # table1_tuned's variants, and the rows taken from table1, in the order shown
    "flexible": "tuned entry, flexible cost (the entry when the run was made: CartPole before its three keys, "
    "LunarLander with n_epochs 4)",
    "flexible_constant_lr": "tuned entry, learning rate constant (the trial as selected)",
    "flexible_intra_normalized": "tuned entry + intra-option policies and values, normalised termination advantage "
    "(LunarLander's entry with n_epochs 4; CartPole's until batch_size 128, these rows with its batch_size 64)",
    "flexible_clip_lin": "CartPole's batch-64 entry, clip range decaying linearly (lin_0.1)",
    "flexible_gamma_0.98_gae_0.8": "CartPole's batch-64 entry with PPO zoo's gamma 0.98 and gae_lambda 0.8",
    "flexible_batch_256": "CartPole's batch-64 entry with batch_size 256 (a quarter of the gradient steps)",
    "flexible_batch_128": "CartPole's batch-64 entry with batch_size 128 (half the gradient steps): its shipped entry "
    "since the fresh seeds 10-19",
    "one_option_batch_128": "CartPole's shipped entry (batch_size 128), num_options=1",
    "ppo_entry_batch_128": "PPO, CartPole's shipped entry's hyperparameters (batch_size 128)",
    "original_batch_128": "CartPole's shipped entry (batch_size 128), no deliberation cost",
    "original": "tuned entry, no deliberation cost",
    "one_option": "tuned entry, num_options=1",
    "ppo_entry": "PPO, the tuned entry's hyperparameters",
    "one_option_n_epochs5": "tuned entry with n_epochs 5 (LunarLander's shipped value), num_options=1",
    "ppo_entry_n_epochs5": "PPO, the tuned entry's hyperparameters with n_epochs 5",
    "flexible_n_epochs10": "tuned entry with n_epochs 10 (LunarLander's entry from trial 9 of the study "
    "oc-lunarlander-v3-long until termination_init 0.1)",
    "one_option_n_epochs10": "tuned entry with n_epochs 10, num_options=1",
    "ppo_entry_n_epochs10": "PPO, the tuned entry's hyperparameters with n_epochs 10",
    "original_n_epochs10": "tuned entry with n_epochs 10, no deliberation cost",
    "flexible_lr_lin_850k": "LunarLander's n_epochs-10 entry, learning rate decaying linearly (lin_7e-4) over 850k steps",
    "one_option_lr_lin_850k": "the same, num_options=1",
    "ppo_entry_lr_lin_850k": "PPO, the same hyperparameters (lin_7e-4 over 850k steps)",
    "flexible_n_epochs10_termination_init_0.1": "LunarLander's n_epochs-10 entry, terminations starting at 0.1 (its "
    "shipped entry)",
    "original_n_epochs10_termination_init_0.1": "the same, no deliberation cost",
    "ppo": "PPO (zoo entry)",
    "a2c": "A2C (zoo entry)",
}


WHERE = ("train", "eval")


def table1_tuned() -> list[str]:
    """Table 1's protocol with the tuned entries, beside the same PPO and A2C runs as the paper-protocol block."""
    rows = zoo_rows("table1_tuned") + [row for row in zoo_rows("table1") if row["variant"] in ("ppo", "a2c")]
    candidates = [row for row in zoo_rows("candidates") if row["env"] in PAPER_EPISODES]  # the same protocol
    labels = dict(TUNED_VARIANTS)
    labels.update({row["variant"]: f"candidate `benchmarks/tuning/{row['variant']}.yml`" for row in candidates})
    rows += candidates
    groups = _by(rows, "env", "variant")
    if not any(variant != "ppo" and variant != "a2c" for _, variant in groups):
        return []
    lines = [
        "## Table 1 with the tuned entries: average training return",
        "",
        "The paper's protocol (its episode budgets) with the default `option_critic.yml`, whose CartPole-v1 entry comes "
        "from the Optuna study in `benchmarks/tuning/studies/` (the entry's comment names the trial); its CartPole-v1 "
        "and LunarLander-v3 entries have the intra-option and normalisation keys measured in suite steps: "
        "`python benchmarks/zoo_suite.py --suite table1_tuned --env ENV`; candidate entries (a study's selected trial, "
        "`benchmarks/tune.py`): `--suite candidates`. PPO and A2C: the runs of the block above; "
        "`ppo_entry`: PPO on the option_critic entry's hyperparameters. "
        "Average training return and final deterministic evaluation (10 episodes a seed, pooled): mean +/- std over "
        "seeds (number of seeds). Options: live options (at least 10% of the steps) and the entropy of the options' "
        "shares (normalised: 1 uniform, 0 one option), in training and in the greedy evaluation, mean over seeds.",
        "",
        "| environment | variant | average training return | final evaluation | live options train / eval "
        "| option entropy train / eval |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for env_id in PAPER_EPISODES:
        paper_original, paper_flexible = PAPER_TABLE1[env_id]
        if not any((env_id, variant) in groups for variant in TUNED_VARIANTS if variant not in ("ppo", "a2c")):
            continue
        lines.append(f"| {env_id} | paper: original / flexible | {paper_original:.1f} / {paper_flexible:.1f} | | | |")
        for variant, label in labels.items():
            group = groups.get((env_id, variant))
            if not group:
                continue
            returns = [value for row in group for value in row["eval_returns"]]
            structure = ["-", "-"]
            if all("train_live_options" in row for row in group):
                structure = [
                    " / ".join(f"{np.mean([row[f'{where}_{key}'] for row in group]) + 0.0:.{digits}f}" for where in WHERE)
                    for key, digits in (("live_options", 1), ("option_entropy", 2))
                ]
            lines.append(
                f"| {env_id} | {label} | {_mean_std([row['train_average_return'] for row in group])} "
                f"| {np.mean(returns):.1f} (min {np.min(returns):.1f}) | " + " | ".join(structure) + " |"
            )
    by_seed = _returns_by_seed(rows)
    lines += ["", "Paired on common seeds (mean difference, 95% percentile-bootstrap interval over seeds):", ""]
    pairs = [("original", "flexible"), ("ppo", "flexible"), ("ppo_entry", "flexible"), ("flexible_constant_lr", "flexible")]
    pairs += [("ppo", "one_option"), ("ppo_entry", "one_option"), ("one_option", "flexible")]
    pairs += [("flexible", "flexible_intra_normalized"), ("ppo", "flexible_intra_normalized")]
    for variant in ("flexible_clip_lin", "flexible_gamma_0.98_gae_0.8", "flexible_batch_256", "flexible_batch_128"):
        pairs += [("flexible_intra_normalized", variant), ("ppo", variant)]
    pairs += [(base, row["variant"]) for row in candidates for base in ("flexible", "ppo", "ppo_entry")]
    pairs += [("ppo_entry_n_epochs5", "one_option_n_epochs5"), ("ppo", "one_option_n_epochs5")]
    pairs += [(base, row["variant"]) for row in candidates for base in ("one_option_n_epochs5", "ppo_entry_n_epochs5")]
    # LunarLander's shipped entry since n_epochs 10: against the n_epochs-5 entry (its candidate rows) and the baselines
    pairs += [(base, "flexible_n_epochs10") for base in ("oc-lunarlander-v3-keys", "ppo", "one_option_n_epochs10")]
    pairs += [(base, "flexible_n_epochs10") for base in ("ppo_entry_n_epochs10", "one_option_n_epochs5")]
    pairs += [("ppo_entry_n_epochs10", "one_option_n_epochs10")]
    pairs += [(base, "flexible_lr_lin_850k") for base in ("flexible_n_epochs10", "ppo", "ppo_entry_n_epochs10")]
    pairs += [(base, "flexible_lr_lin_850k") for base in ("one_option_lr_lin_850k", "ppo_entry_lr_lin_850k")]
    pairs += [(base, "flexible_n_epochs10_termination_init_0.1") for base in ("flexible_n_epochs10", "one_option_n_epochs10")]
    pairs += [("original_n_epochs10_termination_init_0.1", "flexible_n_epochs10_termination_init_0.1")]
    pairs += [("original_n_epochs10", "original_n_epochs10_termination_init_0.1")]
    pairs += [("ppo_entry_lr_lin_850k", "one_option_lr_lin_850k")]
    pairs += [(base, "flexible_batch_128") for base in ("one_option_batch_128", "ppo_entry_batch_128")]
    pairs += [(base, "one_option_batch_128") for base in ("ppo_entry_batch_128", "ppo")]
    pairs += [("original_batch_128", "flexible_batch_128"), ("original_n_epochs10", "flexible_n_epochs10")]
    pairs = list(dict.fromkeys(pairs))
    for env_id in PAPER_EPISODES:
        for base, other in pairs:
            line = _paired(env_id, by_seed, base, other)
            lines += [line] if line else []
    fresh = [
        line
        for base, other in CARTPOLE_FRESH_PAIRS
        if (line := _paired("CartPole-v1", by_seed, base, other, only=CARTPOLE_FRESH_SEEDS))
    ]
    if fresh:
        lines += [
            "",
            f"CartPole-v1 on fresh seeds ({CARTPOLE_FRESH_SEEDS.start}-{CARTPOLE_FRESH_SEEDS.stop - 1}): batch_size 128 was "
            f"chosen among the four one-key changes on seeds 0-9, so only seeds it was not chosen on compare it:",
            "",
            *fresh,
        ]
    return [*lines, ""]


#: Seeds that played no part in choosing among CartPole's one-key changes (seeds 0-9 did), and the pairs shown on them
CARTPOLE_FRESH_SEEDS = range(10, 20)
CARTPOLE_FRESH_PAIRS = [
    ("ppo", "flexible_intra_normalized"),
    ("ppo", "flexible_batch_128"),
    ("flexible_intra_normalized", "flexible_batch_128"),
]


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
    rows = zoo_rows("steps")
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


def zoo_style_table() -> list[str]:
    rows = zoo_rows("table1") + zoo_rows("mujoco")
    if not rows:
        return []
    lines = [
        "## Zoo-style table: deterministic evaluation of the final policies",
        "",
        "One line per (algo, env): mean and std pooled over all evaluation episodes of all seeds (10 episodes a seed), "
        "mean training timesteps, training episodes and wall time of a run (one core; '-' where the result file predates "
        "the wall-time field).",
        "",
        "| algo | env_id | mean_reward | std_reward | n_timesteps | train_episodes | eval_episodes | seeds | train minutes |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for (env_id, variant), group in _by(rows, "env", "variant").items():
        algo = (
            "option_critic" + ("" if variant == "flexible" else f" ({variant})")
            if variant in ("original", "flexible")
            else variant
        )
        returns = [value for row in group for value in row["eval_returns"]]
        steps = np.mean([row["timesteps"] for row in group])
        train_episodes = np.mean([row["train_episodes"] for row in group])
        seconds = [row.get("wall_seconds", row.get("train_wall_seconds")) for row in group]
        minutes = "-" if None in seconds else f"{np.mean(seconds) / 60:.0f}"
        cells = [algo, env_id, f"{np.mean(returns):.1f}", f"{np.std(returns):.1f}", f"{steps:.0f}", f"{train_episodes:.0f}"]
        cells += [len(returns), len(group), minutes]
        lines.append("| " + " | ".join(map(str, cells)) + " |")
    return [*lines, ""]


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
    rows = zoo_rows("options")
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


def termination_rules_table() -> list[str]:
    """Every option-critic result evaluated under each ``deterministic_terminations`` rule: return and live options."""
    rows = [
        row
        for suite in sorted(p.name for p in (RESULTS / "zoo").glob("*"))
        for row in zoo_rows(suite)
        if "eval_termination_rules" in row
    ]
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


def cartpole_phases_table(start: int = 300, window: int = 100, dip: float = 480.0) -> list[str]:
    """CartPole's paper-protocol runs split into the start and the rest, and the later windows that dip below 500."""
    budget = PAPER_EPISODES["CartPole-v1"]
    results = {"table1": ("ppo",), "table1_tuned": tuple(TUNED_VARIANTS)}
    lines = [
        f"## CartPole-v1 on the paper's protocol: the first {start} episodes, the rest, and the dips",
        "",
        f"From each run's `*_episodes.csv` (its first {budget} episodes): the mean training return over the first "
        f"{start} episodes and over the rest, mean over seeds, and the {window}-episode windows after the first {start} "
        f"whose mean return is below {dip:g}, over all seeds.",
        "",
        f"| suite | variant | seeds | first {start} | episodes {start + 1}-{budget} | windows below {dip:g} |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for suite, variants in results.items():
        # one row per variant and block of ten seeds (0-9, 10-19, ...): the fresh seeds apart from those that chose
        by_block: dict[tuple[str, int], dict[int, list[float]]] = defaultdict(dict)
        for result in sorted((RESULTS / "zoo" / suite / "CartPole-v1").glob("*.json")):
            run = json.loads(result.read_text())
            if run["variant"] in variants:
                episodes = _csv_rows(result.with_name(result.stem + "_episodes.csv"))[:budget]
                by_block[run["variant"], run["seed"] // 10][run["seed"]] = [float(e["return"]) for e in episodes]
        for variant, block in sorted(by_block, key=lambda key: (variants.index(key[0]), key[1])):
            seeds = sorted(by_block[variant, block])
            runs = [by_block[variant, block][seed] for seed in seeds]
            later = [[float(np.mean(r[k : k + window])) for k in range(start, budget, window)] for r in runs]
            dips = sum(value < dip for windows in later for value in windows)
            lines.append(
                f"| {suite} | {variant} | {_seed_span(seeds)} | {np.mean([np.mean(r[:start]) for r in runs]):.1f} "
                f"| {np.mean([np.mean(r[start:]) for r in runs]):.1f} | {dips} of {sum(map(len, later))} |"
            )
    return [*lines, ""]


def lunarlander_blocks_table(block: int = 250, target: float = 240.0) -> list[str]:
    """LunarLander's paper-protocol runs in blocks of episodes, and what the rest would need for the target average."""
    budget = PAPER_EPISODES["LunarLander-v3"]
    shown = {
        "table1_tuned": (
            "flexible_n_epochs10",
            "one_option_n_epochs10",
            "ppo_entry_n_epochs10",
            "flexible_lr_lin_850k",
            "one_option_lr_lin_850k",
            "ppo_entry_lr_lin_850k",
            "flexible_n_epochs10_termination_init_0.1",
        ),
        "candidates": ("oc-lunarlander-v3-keys",),
    }
    lines = [
        f"## LunarLander-v3 on the paper's protocol in blocks of {block} episodes",
        "",
        f"From each run's `*_episodes.csv` (its first {budget} episodes): the mean training return of each block of "
        f"{block} episodes, mean over seeds; the best block of any seed; and, per seed, the average the episodes after "
        f"the first block would need for an average of {target:g} over all {budget} (min-max over seeds); the mean "
        f"episode length of each block (longer: more hovering or slower landings), and the training steps the first "
        f"{budget // 2} episodes took (mean over seeds), which sets how many episodes a fixed step budget holds, and "
        f"all {budget} (min-max over seeds).",
        "",
        "| suite | variant | seeds | return by block | best block | needed after the first | length by block "
        f"| steps to episode {budget // 2} | steps to episode {budget} |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]  # fmt: skip
    for suite, variants in shown.items():
        for variant in variants:
            runs, lengths, half_steps, all_steps = [], [], [], []
            for result in sorted((RESULTS / "zoo" / suite / "LunarLander-v3").glob(f"{variant}_seed*.json")):
                episodes = _csv_rows(result.with_name(result.stem + "_episodes.csv"))[:budget]
                returns = [float(e["return"]) for e in episodes]
                runs.append([float(np.mean(returns[k : k + block])) for k in range(0, budget, block)])
                episode_lengths = [float(e["length"]) for e in episodes]
                lengths.append([float(np.mean(episode_lengths[k : k + block])) for k in range(0, budget, block)])
                half_steps.append(float(episodes[budget // 2 - 1]["timestep"]))
                all_steps.append(float(episodes[-1]["timestep"]))
            if not runs:
                continue
            blocks = np.array(runs)
            needed = (target * budget - blocks[:, 0] * block) / (budget - block)
            lines.append(
                f"| {suite} | {variant} | {len(runs)} | " + " / ".join(f"{value:.1f}" for value in blocks.mean(axis=0))
                + f" | {blocks.max():.1f} | {needed.min():.1f}-{needed.max():.1f} | "
                + " / ".join(f"{value:.0f}" for value in np.mean(lengths, axis=0)) + f" | {np.mean(half_steps):.0f} "
                + f"| {min(all_steps):.0f}-{max(all_steps):.0f} |"
            )  # fmt: skip
    return [*lines, ""]


def lunarlander_step_blocks_table(block: int = 50_000) -> list[str]:
    """LunarLander's 300k-step runs (suite steps) in blocks of training steps: where the 4 options fall behind one."""
    budget = STEP_BUDGETS["LunarLander-v3"]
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


def training_by_tenth_table() -> list[str]:
    """MuJoCo runs over the tenths of their training: the episodes' return and the steps outside the dominant option."""
    from option_excursions import tenths, training_shares

    shown = (0, 1, 2, 4, 9)
    lines = [
        "## MuJoCo training by tenths",
        "",
        "Suite `mujoco`, from each run's `*_episodes.csv`: the mean return of the training episodes ending in the 1st, "
        "2nd, 3rd, 5th and 10th tenth of the 1M steps, and the share of the steps in those tenths outside the option "
        "with the most steps over the run (from the episodes' option columns, or the `*_rollouts.csv` of the runs that "
        "have one; '-' where neither exists). Mean over seeds.",
        "",
        "| env | variant | seeds | return by tenth: " + " / ".join(str(k + 1) for k in shown)
        + " | share outside the dominant option: " + " / ".join(str(k + 1) for k in shown) + " |",
        "| --- | --- | --- | --- | --- |",
    ]  # fmt: skip
    for env_dir in sorted((RESULTS / "zoo" / "mujoco").glob("*")):
        by_variant: dict[str, list[tuple[list[float], list[float] | None]]] = defaultdict(list)
        for result in sorted(env_dir.glob("*.json")):
            row = json.loads(result.read_text())
            episodes = _csv_rows(result.with_name(result.stem + "_episodes.csv"))
            total = row["timesteps"]
            part = tenths([int(e["timestep"]) for e in episodes], total)
            returns = np.array([float(e["return"]) for e in episodes])
            by_tenth = [float(returns[part == k].mean()) if np.any(part == k) else float("nan") for k in range(10)]
            shares = None
            option_columns = sorted(key for key in episodes[0] if key.startswith("option_")) if episodes else []
            rollouts = result.with_name(result.stem + "_rollouts.csv")
            if row["algo"] == "option_critic" and option_columns:
                steps = [[int(e[key]) for key in option_columns] for e in episodes]
                shares = training_shares(steps, [int(e["timestep"]) for e in episodes], total)
            elif row["algo"] == "option_critic" and rollouts.exists():
                rollout_rows = _csv_rows(rollouts)
                columns = sorted(key for key in rollout_rows[0] if key.startswith("steps_option_"))
                steps = [[int(r[key]) for key in columns] for r in rollout_rows]
                shares = training_shares(steps, [int(r["timestep"]) for r in rollout_rows], total)
            by_variant[row["variant"]].append((by_tenth, shares))
        for variant, runs in by_variant.items():
            returns = np.nanmean([r for r, _ in runs], axis=0)
            known = [s for _, s in runs if s is not None]
            share_cells = (
                " / ".join(f"{np.mean([s[k] for s in known]):.2f}" for k in shown) + f" ({len(known)} seeds)" if known else "-"
            )
            lines.append(
                f"| {env_dir.name} | {variant} | {len(runs)} | " + " / ".join(f"{returns[k]:.0f}" for k in shown)
                + f" | {share_cells} |"
            )  # fmt: skip
    return [*lines, ""]


def excursions_table() -> list[str]:
    """The final policies' excursions out of their dominant option (``option_excursions.py``), one row per run."""
    paths = sorted((RESULTS / "zoo").glob("*/*/excursions/*.json"))
    if not paths:
        return []
    lines = [
        "## Excursions out of the dominant option",
        "",
        "`python benchmarks/option_excursions.py --suite S --env E --variants V --seeds ...`: the final policy acting as "
        "at the end of training (actions sampled, options epsilon-greedy, terminations drawn), episodes of the "
        "evaluation env. Excursion: a run of steps outside the option with the most steps. Greedy start: the share of "
        "excursions begun where another option had the highest value (the rest began by the epsilon draw). Value gap: "
        "median over steps of Q(dominant) minus the best other option's. Pinned: the same episodes (seeds) with the "
        "dominant option throughout, the difference episode for episode with its 95% bootstrap interval. Training: the "
        "share of steps outside the training's dominant option in the first, "
        "fifth and last tenth of the training.",
        "",
        "| suite | env | variant | seed | episodes | excursion share | per episode | length mean / median / max "
        "| greedy start | dominant not greedy | value gap | reward per step: excursions / dominant "
        "| return / pinned (difference) | training share: 1st / 5th / 10th tenth |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for path in paths:
        row = json.loads(path.read_text())
        tenths = row.get("training_excursion_share_by_tenth") or [None] * 10
        low, high = row["return_difference_ci"]
        lengths = " / ".join(_fmt(row[key], digits) for key, digits in (
            ("excursion_mean_length", 1), ("excursion_median_length", 0), ("excursion_max_length", 0)))  # fmt: skip
        lines.append(
            f"| {row['suite']} | {row['env']} | {row['variant']} | {row['seed']} | {row['episodes']} "
            f"| {row['excursion_share']:.3f} | {row['excursions_per_episode']:.1f} | {lengths} "
            f"| {_fmt(row['excursion_greedy_start_share'], 2)} | {row['dominant_not_greedy_share']:.3f} "
            f"| {row['value_gap_median']:.3f} "
            f"| {_fmt(row['reward_per_step_excursions'], 3)} / {row['reward_per_step_dominant']:.3f} "
            f"| {row['return_mean']:.0f} / {row['pinned_return_mean']:.0f} "
            f"({row['return_mean'] - row['pinned_return_mean']:+.0f} [{low:+.0f}, {high:+.0f}]) "
            f"| {' / '.join(_fmt(tenths[k], 3) for k in (0, 4, 9))} |"
        )
    return [*lines, ""]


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
OWN_ENV_SUITE, OWN_ENVS = "own_env", ("Acrobot-v1", "Pendulum-v1", "Hopper-v5")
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


def results_table() -> list[str]:
    """The shipped entries on the paper's environments beside their baselines, then the held-out environments."""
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
    four_rooms = four_rooms_row()
    lines += four_rooms
    own = own_env_rows()
    lines += own["rows"]
    summary += own["summary"]
    notes = [
        "",
        "Cells: mean ± standard deviation over seeds (number of seeds), on the seeds of the shipped entry's row where a "
        "row has them. Average training return: the mean return of all training episodes of a run, the paper's Table 1 "
        "quantity; final evaluation: the final policy, deterministic, 10 episodes a seed"
        + (" (20 on the held-out environments)" if own["rows"] else "")
        + ". CartPole-v1 and LunarLander-v3 run the paper's episode budgets; the paper's column is its Table 1 "
        "(flexible cost). PPO, same hyperparameters: SB3's PPO on the option-critic entry's hyperparameters and network.",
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


def own_env_rows() -> dict[str, list[str]]:
    """The held-out environments' rows and paired lines (nothing for an env without result files)."""
    rows, summary = [], []
    for env_id in OWN_ENVS:
        runs = suite_results(RESULTS / "zoo", OWN_ENV_SUITE, env_id)
        if not runs:
            continue
        for key, metric in METRICS:
            cells = [f"{env_id} (held out)" if key == METRICS[0][0] else "", _budget(runs) if key == METRICS[0][0] else ""]
            cells.append(metric)
            for variant in ("fallback", "ppo"):
                values = [row[key] for row in sorted(runs, key=lambda r: r["seed"]) if row["variant"] == variant]
                cells.append(_spread(values, 1) if values else "not run")
            cells[4:4] = ["no entry", "no entry", "no entry"]
            cells.append("not in the paper")
            rows.append("| " + " | ".join(cells) + " |")
        train = _returns_by_seed(runs)
        line = _paired_cell(train.get((env_id, "ppo"), {}), train.get((env_id, "fallback"), {}), 1)
        summary.append(f"- {env_id} (held out, through the fallback): against PPO's zoo entry {line}")
    return {"rows": rows, "summary": summary}


def results_block() -> str:
    """What README.md and the algorithm page hold between the markers."""
    header = "Generated by `python benchmarks/report.py` from the committed results (`benchmarks/results/`)."
    return "\n".join([BLOCK_START, header, "", *results_table(), BLOCK_END])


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


def main(argv: list[str] | None = None) -> None:
    import argparse

    parser = argparse.ArgumentParser(description="Regenerate benchmarks/RESULTS.md (and the figures) from the results")
    parser.add_argument("--no-figures", action="store_true", help="tables only")
    args = parser.parse_args(argv)
    lines = ["# Benchmark results", "", "Generated by `python benchmarks/report.py` from `benchmarks/results/`.", ""]
    lines += ["## The shipped entries against PPO", "", *results_table(), ""]
    lines += table1() + table1_shipped() + table1_tuned() + cartpole_phases_table() + lunarlander_blocks_table()
    lines += steps_table() + lunarlander_step_blocks_table() + options_table()
    lines += runs_table("mujoco") + termination_rules_table() + training_by_tenth_table() + excursions_table()
    lines += runs_table("candidates") + zoo_style_table()
    lines += sensitivity_tables()
    lines += defaults_suite_table()
    lines += throughput_table() + throughput_breakdown_table()
    lines += reruns_table()
    OUT.write_text("\n".join(lines))
    block = results_block()
    for page in BLOCK_PAGES:
        write_block(page, block)
    print(OUT.read_text())
    if not args.no_figures:
        import figures

        for path in figures.make_all(RESULTS):
            print(f"wrote {path}")


if __name__ == "__main__":
    main()
