"""The benchmark suite's own machinery: aggregate statistics, resuming a zoo run from its checkpoint, figures."""

import csv
import importlib.util
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).parents[1]
BENCHMARKS = ROOT / "benchmarks"


def _module(name: str):
    sys.path.insert(0, str(BENCHMARKS))
    try:
        spec = importlib.util.spec_from_file_location(f"benchmark_{name}", BENCHMARKS / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module
    finally:
        sys.path.remove(str(BENCHMARKS))


def _episodes(path: Path) -> list[dict]:
    with path.open() as file:
        return list(csv.DictReader(file))


def test_iqm_and_bootstrap():
    aggregate = _module("aggregate")
    # 8 runs: the middle 50% are 3, 4, 5, 6, whatever the outliers
    assert aggregate.iqm([1, 2, 3, 4, 5, 6, 7, 1000]) == pytest.approx(4.5)
    assert aggregate.iqm([2.0, 4.0]) == pytest.approx(3.0)
    scores = [10.0, 12.0, 11.0, 30.0, 9.0]
    low, high = aggregate.bootstrap_ci(scores)
    assert low <= aggregate.iqm(scores) <= high
    assert (low, high) == aggregate.bootstrap_ci(scores)  # seeded
    assert aggregate.bootstrap_ci([5.0, 5.0, 5.0]) == (5.0, 5.0)
    with pytest.raises(ValueError, match="finite"):
        aggregate.iqm([1.0, float("nan")])
    np.testing.assert_allclose(aggregate.binned([1, 3, 5, 7, 9], 2), [2.0, 6.0])
    mean, lower, upper = aggregate.curve_band([np.array([0.0, 1.0, 2.0]), np.array([2.0, 3.0])])
    np.testing.assert_allclose(mean, [1.0, 2.0])
    assert np.all(lower <= mean) and np.all(mean <= upper)


def _suite(tmp_path: Path, *args: str, suite: str = "table1", env: str = "CartPole-v1") -> subprocess.CompletedProcess:
    command = [sys.executable, str(BENCHMARKS / "zoo_suite.py"), "--results", str(tmp_path / "results")]
    command += ["--runs", str(tmp_path / "runs"), "--suite", suite, "--env", env, "--seeds", "0", *args]
    return subprocess.run(command, capture_output=True, text=True, timeout=300, check=True)


def test_zoo_suite_resumes_from_the_zoo_checkpoint(tmp_path):
    _suite(tmp_path, "--variants", "flexible", "--episodes", "20", "--save-freq", "128")
    run_dir = tmp_path / "runs" / "table1" / "CartPole-v1" / "flexible_seed0"
    result_path = tmp_path / "results" / "table1" / "CartPole-v1" / "flexible_seed0.json"
    first = json.loads(result_path.read_text())
    assert first["train_episodes"] == 20 and first["attempts"] == 1 and first["kappa_rule"] == "duration"
    assert len(first["eval_returns"]) == 10 and first["train_mean_option_duration"] >= 1.0
    # the evaluation under each deterministic_terminations rule; the policy's own is the evaluation above
    rules = first["eval_termination_rules"]
    assert first["deterministic_terminations"] == "threshold" and list(rules) == ["threshold", "median", "sample"]
    assert rules["threshold"]["eval_returns"] == first["eval_returns"]
    assert rules["threshold"]["eval_option_shares"] == first["eval_option_shares"]
    assert all(len(rule["eval_returns"]) == 10 and 1.0 <= rule["eval_options_per_episode"] <= 4 for rule in rules.values())
    # --termination-rules adds them, from the final model, to a result that lacks them, and leaves the rest alone
    added_keys = ("eval_termination_rules", "deterministic_terminations")
    without = {key: value for key, value in first.items() if key not in added_keys}
    result_path.write_text(json.dumps(without))
    _suite(tmp_path, "--variants", "flexible", "--episodes", "20", "--termination-rules")
    added = json.loads(result_path.read_text())
    assert added.pop("eval_termination_rules_code")["commit"] and added == first
    # Cut the run off after its 256-step checkpoint: as if the process had died there, then ask for more episodes.
    folder = run_dir / "attempt_0" / "option_critic" / "CartPole-v1_1"
    for path in [folder / "CartPole-v1.zip", run_dir / "attempt_0" / "steps.txt", result_path, *folder.glob("rl_model_*")]:
        if path.name != "rl_model_256_steps.zip":
            path.unlink()
    fields = ("timestep", "return", "length", "switches", *(f"option_{k}" for k in range(4)))  # the recorder's, kept
    kept = [
        {k: row[k] for k in fields} for row in _episodes(run_dir / "attempt_0" / "episodes.csv") if int(row["timestep"]) <= 256
    ]
    _suite(tmp_path, "--variants", "flexible", "--episodes", "25", "--save-freq", "128")
    second = json.loads(result_path.read_text())
    assert second["attempts"] == 2 and second["train_episodes"] == 25
    rows = _episodes(result_path.with_name("flexible_seed0_episodes.csv"))
    assert rows[: len(kept)] == kept  # the episodes before the checkpoint, as they were
    timesteps = [int(row["timestep"]) for row in rows]
    assert timesteps == sorted(timesteps) and timesteps[len(kept)] > 256
    assert second["timesteps"] == 256 + int((run_dir / "attempt_1" / "steps.txt").read_text())
    # Ctrl-C: the zoo still saves a final model, but the attempt never got its marker; it counts as a checkpoint
    (run_dir / "attempt_1" / "steps.txt").unlink()
    result_path.unlink()
    _suite(tmp_path, "--variants", "flexible", "--episodes", "30", "--save-freq", "128")
    third = json.loads(result_path.read_text())
    assert third["attempts"] == 3 and third["train_episodes"] == 30 and third["timesteps"] > second["timesteps"]
    assert third["train_wall_seconds"] > second["train_wall_seconds"] > first["train_wall_seconds"] > 0
    # a finished run is skipped
    assert "flexible seed 0" not in _suite(tmp_path, "--variants", "flexible", "--episodes", "30").stdout


def test_zoo_suite_resumes_vecnormalize_statistics(tmp_path):
    import pickle

    def suite(steps: int) -> dict:
        args = ("--variants", "flexible", "--steps", str(steps), "--save-freq", "2048", "--eval-episodes", "1")
        _suite(tmp_path, *args, suite="mujoco", env="Ant-v5")
        return json.loads((tmp_path / "results" / "mujoco" / "Ant-v5" / "flexible_seed0.json").read_text())

    def count(path: Path) -> float:  # observations the VecNormalize statistics have seen
        with path.open("rb") as file:
            return pickle.load(file).obs_rms.count

    first = suite(4096)
    assert first["normalize"] and first["timesteps"] == 4096
    assert first["parameters_finite"] is True and 0 < first["max_abs_parameter"] < 100
    run_dir = tmp_path / "runs" / "mujoco" / "Ant-v5" / "flexible_seed0"
    checkpoints = run_dir / "attempt_0" / "checkpoints"
    # the zoo's own checkpoints are off: SB3's CheckpointCallback keeps the statistics with each model
    assert sorted(path.name for path in checkpoints.iterdir()) == [
        "rl_model_2048_steps.zip", "rl_model_4096_steps.zip",
        "rl_model_vecnormalize_2048_steps.pkl", "rl_model_vecnormalize_4096_steps.pkl",
    ]  # fmt: skip
    # cut off after the 2048-step checkpoint; a checkpoint whose statistics were not written yet is not resumed from
    final = run_dir / "attempt_0" / "option_critic" / "Ant-v5_1"
    cut = [final / "Ant-v5.zip", run_dir / "attempt_0" / "steps.txt", checkpoints / "rl_model_vecnormalize_4096_steps.pkl"]
    for path in cut:
        path.unlink()
    (tmp_path / "results" / "mujoco" / "Ant-v5" / "flexible_seed0.json").unlink()
    at_cut = count(checkpoints / "rl_model_vecnormalize_2048_steps.pkl")
    second = suite(6144)
    assert second["attempts"] == 2 and second["timesteps"] == 6144
    resumed = run_dir / "attempt_1" / "resume"
    assert count(resumed / "Ant-v5" / "vecnormalize.pkl") == at_cut  # what the zoo loaded with -i
    # the statistics continue from the cut: 4096 more steps and the 8 envs' first reset
    assert count(run_dir / "attempt_1" / "option_critic" / "Ant-v5_1" / "Ant-v5" / "vecnormalize.pkl") == at_cut + 4096 + 8
    # the training episodes keep each option's steps, and the final policy's excursions are measured from the run
    rows = _episodes(tmp_path / "results" / "mujoco" / "Ant-v5" / "flexible_seed0_episodes.csv")
    assert all(sum(int(row[f"option_{k}"]) for k in range(4)) == int(row["length"]) for row in rows)
    folders = ["--results", str(tmp_path / "results"), "--runs", str(tmp_path / "runs")]
    command = [sys.executable, str(BENCHMARKS / "option_excursions.py"), "--env", "Ant-v5", "--seeds", "0", "--episodes", "1"]
    subprocess.run([*command, *folders], check=True, timeout=300)
    found = json.loads((tmp_path / "results" / "mujoco" / "Ant-v5" / "excursions" / "flexible_seed0.json").read_text())
    assert found["timesteps"] == 6144 and sum(found["option_shares"]) == pytest.approx(1.0, abs=1e-3)
    assert len(found["returns"]) == len(found["pinned_returns"]) == 1 and 0.0 <= found["excursion_share"] <= 0.75
    assert len(found["training_excursion_share_by_tenth"]) == 10 and len(found["return_difference_ci"]) == 2
    # the paper's Figure 4 is drawn from this layout
    shutil.copytree(tmp_path / "results", tmp_path / "layout" / "zoo")  # the suite's --results is the zoo folder
    written = _module("figures").make_all(tmp_path / "layout")
    assert [path.name for path in written] == ["figure4_mujoco.png"] and written[0].stat().st_size > 0


def test_zoo_suite_random_policy_floor(tmp_path):
    zoo_suite = _module("zoo_suite")
    job = dict(suite="defaults", env_id="CartPole-v1", variant="random", seed=3)
    path = Path(zoo_suite.run_job(job, 1000, tmp_path / "results", tmp_path / "runs", 4, {}))
    result = json.loads(path.read_text())
    assert result["timesteps"] == 0 and len(result["eval_returns"]) == 4
    assert 8 <= result["eval_mean"] <= 60  # uniform actions on CartPole: a couple of dozen steps
    assert not (tmp_path / "runs").exists()  # nothing trained
    assert zoo_suite.run_job(job, 1000, tmp_path / "results", tmp_path / "runs", 4, {}) == str(path)
    assert json.loads(path.read_text()) == result  # a finished job is not redone


def test_zoo_suite_rejects_unknown_variants(tmp_path):
    with pytest.raises(subprocess.CalledProcessError) as error:
        _suite(tmp_path, "--variants", "flexibel")
    assert "--variants: unknown ['flexibel']" in error.value.stderr


def test_table1_ppo_gets_the_option_critic_rollout_on_lunarlander(tmp_path):
    zoo_suite = _module("zoo_suite")
    ppo = zoo_suite.Run("table1", "LunarLander-v3", "ppo", 0, 1000, tmp_path, tmp_path)
    assert ppo.spec["params"] == {"n_envs": 8, "n_steps": 256}  # option_critic_paper.yml, not the zoo's 16 x 1024
    assert zoo_suite.zoo_n_envs("ppo", "LunarLander-v3", None, ppo.spec["params"]) == 8
    assert zoo_suite.zoo_n_envs("ppo", "LunarLander-v3", None, {}) == 16
    for env_id, variant in [("CartPole-v1", "ppo"), ("LunarLander-v3", "a2c"), ("LunarLander-v3", "flexible")]:
        assert zoo_suite.Run("table1", env_id, variant, 0, 1000, tmp_path, tmp_path).spec["params"] == {}


def test_tuned_suites_use_the_entry_as_shipped(tmp_path):
    import yaml

    zoo_suite = _module("zoo_suite")
    entry = yaml.safe_load((ROOT / "hyperparams" / "option_critic.yml").read_text())["CartPole-v1"]
    shipped = entry["callback"][0]["sb3_options.DeliberationCostCallback"]
    flexible = zoo_suite.Run("table1_tuned", "CartPole-v1", "flexible", 0, 1000, tmp_path, tmp_path)
    assert flexible.spec["params"] == {} and flexible.deliberation_kwargs == shipped
    assert flexible.callbacks(tmp_path / "e.csv", 1700)[0] == {"sb3_options.DeliberationCostCallback": shipped}
    assert (flexible.steps, flexible.episodes) == (1700 * 500, 1700)  # the paper's protocol
    one = zoo_suite.Run("table1_tuned", "CartPole-v1", "one_option", 0, 1000, tmp_path, tmp_path)
    assert one.spec["params"] == {"num_options": 1} and one.deliberation_kwargs == shipped
    original = zoo_suite.Run("table1_tuned", "CartPole-v1", "original", 0, 1000, tmp_path, tmp_path)
    assert original.deliberation_kwargs is None
    assert not any("DeliberationCostCallback" in str(c) for c in original.callbacks(tmp_path / "e.csv", 10))
    constant = zoo_suite.Run("table1_tuned", "CartPole-v1", "flexible_constant_lr", 0, 1000, tmp_path, tmp_path)
    initial = float(str(entry["learning_rate"]).removeprefix("lin_"))
    assert constant.spec["params"] == {"learning_rate": initial}
    steps = zoo_suite.Run("steps", "CartPole-v1", "ppo", 0, 1000, tmp_path, tmp_path)
    assert (steps.steps, steps.episodes) == (150_000, None) and steps.spec["algo"] == "ppo"
    # The paper-protocol and sensitivity runs keep the paper file's entries, whatever the default file says
    assert (
        zoo_suite.Run("sensitivity", "CartPole-v1", "fixed_1", 0, 1, tmp_path, tmp_path).spec["conf"]
        == "option_critic_paper.yml"
    )
    assert zoo_suite.entry_deliberation_kwargs("LunarLander-v3", "option_critic_paper.yml") == dict(
        kappa_rule="duration", schedule="inverse", scale=1.0, smoothing=0.0
    )


def test_table1_shipped_rows_are_the_shipped_entries(tmp_path):
    import yaml

    zoo_suite, report = _module("zoo_suite"), _module("report")
    entries = yaml.safe_load((ROOT / "hyperparams" / "option_critic.yml").read_text())
    for env_id, names in report.SHIPPED_ROWS.items():
        original, flexible, one_option, ppo_entry = names
        runs = {name: zoo_suite.Run("table1_tuned", env_id, name, 0, 1000, tmp_path, tmp_path) for name in names}
        # the pinned key is the entry's value: a changed entry makes these rows stale, and this test says so
        pinned = runs[flexible].spec["params"]
        assert pinned and all(entries[env_id][key] == value for key, value in pinned.items())
        assert runs[original].spec["params"] == pinned and runs[original].deliberation_kwargs is None
        assert runs[flexible].deliberation_kwargs is not None  # the entry's own callback arguments ({} for none)
        # neither one option nor PPO reads a termination start (one option: see
        # test_termination_init_changes_nothing_but_its_own_bias_with_one_option): their rows need not pin it
        # (the entry's other option keywords, at the policy's defaults, are not pinned either)
        unread = dict(pinned)
        if "policy_kwargs" in unread:
            # (and the optimizer the entry names: the one-option rows read it from the entry, PPO keeps SB3's)
            at_defaults = {"termination_init", "termination_lr_scale", "deterministic_terminations", "optimizer_kwargs"}
            kept = zoo_suite.edit_policy_kwargs(unread.pop("policy_kwargs"), drop=at_defaults)
            unread.update({} if kept == "dict()" else {"policy_kwargs": kept})
        assert runs[one_option].spec["params"] == {**unread, "num_options": 1}
        assert runs[one_option].deliberation_kwargs == runs[flexible].deliberation_kwargs
        assert runs[ppo_entry].spec["algo"] == "ppo" and runs[ppo_entry].spec["params"] == unread


def test_table1_shipped_pairs_flexible_with_original_on_the_original_seeds(tmp_path):
    report = _module("report")
    folder = tmp_path / "zoo" / "table1_tuned" / "CartPole-v1"
    folder.mkdir(parents=True)
    returns = {"original_batch_128": {10: 400.0, 11: 410.0}, "flexible_batch_128": {0: 100.0, 10: 450.0, 11: 450.0}}
    for variant, by_seed in returns.items():
        for seed, value in by_seed.items():
            row = dict(suite="table1_tuned", env="CartPole-v1", variant=variant, seed=seed, algo="option_critic",
                       train_average_return=value, eval_mean=500.0, eval_returns=[500.0])  # fmt: skip
            (folder / f"{variant}_seed{seed}.json").write_text(json.dumps(row))
    report.RESULTS = tmp_path
    lines = report.table1_shipped()
    row = next(line for line in lines if line.startswith("| CartPole-v1"))
    cells = row.split(" | ")
    assert cells[1] == "10-11 (2)" and cells[3].startswith("405.0 +/- 5.0 (2)")
    assert cells[4].startswith("450.0 +/- 0.0 (2)") and row.endswith(
        "| 500.0 +/- 0.0 (2) / 500.0 +/- 0.0 (2) |"
    )  # seed 0 of the flexible row is not on the original's seeds
    assert cells[5].startswith("+45.0 [+40.0, +50.0] (2)")
    assert any("flexible_batch_128 higher on 2; difference +45.0" in line for line in lines)


def test_lunarlander_step_blocks_put_each_episode_in_the_block_where_it_ended(tmp_path):
    report = _module("report")
    folder = tmp_path / "zoo" / "steps" / "LunarLander-v3"
    folder.mkdir(parents=True)
    # (timestep at the episode's end, return, length): one episode ending in each block of 50k steps; seed 0 has one more
    # past the 300k budget (the last rollout overshoots it), which goes to the last block
    episodes = {
        0: [(10_000 + 50_000 * k, 10.0 * k, 100) for k in range(6)] + [(301_000, 110.0, 300)],
        1: [(10_000 + 50_000 * k, 20.0 * k, 300) for k in range(6)],
    }
    for seed, rows in episodes.items():
        result = folder / f"flexible_n_epochs10_seed{seed}.json"
        result.write_text(json.dumps(dict(variant="flexible_n_epochs10", seed=seed)))
        lines = ["timestep,return,length"] + [f"{t},{r},{n}" for t, r, n in rows]
        (folder / f"flexible_n_epochs10_seed{seed}_episodes.csv").write_text("\n".join(lines) + "\n")
    report.RESULTS = tmp_path
    row = next(line for line in report.lunarlander_step_blocks_table() if line.startswith("| flexible_n_epochs10 |"))
    _, seeds, returns, lengths, average = row.strip("| ").split(" | ")
    assert seeds == "0-1 (2)"
    assert returns == "0.0 / 15.0 / 30.0 / 45.0 / 60.0 / 90.0"  # the last block: seed 0 (50 + 110) / 2, seed 1 100
    assert lengths == "200 / 200 / 200 / 200 / 200 / 250"
    assert average == "43.6"  # seed 0: 260 / 7, seed 1: 300 / 6


def test_candidates_suite_runs_each_candidate_file_on_its_env(tmp_path):
    import yaml

    zoo_suite = _module("zoo_suite")
    files = sorted((BENCHMARKS / "tuning").glob("*.yml"))
    # each file with and without its cost, then the hand-made variants of the files (their own step caps)
    assert files and list(zoo_suite.variants("candidates")) == [
        name for path in files for name in (path.stem, f"{path.stem}_original")
    ] + ["oc-lunarlander-v3-long-trial1_700k"]
    ant = [path for path in files if "Ant-v5" in yaml.safe_load(path.read_text())]
    assert ant and list(zoo_suite.variants("candidates", "Ant-v5")) == [
        name for path in ant for name in (path.stem, f"{path.stem}_original")
    ]
    for path in ant:
        flexible = zoo_suite.Run("candidates", "Ant-v5", path.stem, 0, 1000, tmp_path, tmp_path)
        original = zoo_suite.Run("candidates", "Ant-v5", f"{path.stem}_original", 0, 1000, tmp_path, tmp_path)
        assert flexible.entry == original.entry == yaml.safe_load(path.read_text())["Ant-v5"]
        assert flexible.deliberation_kwargs == {} and original.deliberation_kwargs is None  # the file's bare callback
        assert (flexible.steps, flexible.episodes) == (1_000_000, None)
    # a file for a discrete env of the paper runs on Table 1's protocol (its episode budget)
    (tmp_path / "tuning").mkdir()
    entry = yaml.safe_load((ROOT / "hyperparams" / "option_critic.yml").read_text())["LunarLander-v3"]
    (tmp_path / "tuning" / "lunar_candidate.yml").write_text(yaml.safe_dump({"LunarLander-v3": entry}))
    zoo_suite.TUNING = tmp_path / "tuning"
    assert list(zoo_suite.variants("candidates", "LunarLander-v3")) == ["lunar_candidate", "lunar_candidate_original"]
    assert zoo_suite.variants("candidates", "Ant-v5") == {}
    run = zoo_suite.Run("candidates", "LunarLander-v3", "lunar_candidate", 0, 1000, tmp_path, tmp_path)
    assert (run.steps, run.episodes) == (2000 * 1000, 2000) and run.entry == entry


def test_variant_step_cap(tmp_path):
    # a variant's own step cap is the zoo's -n (what lin_ schedules decay over); the episode budget stays
    zoo_suite = _module("zoo_suite")
    capped = zoo_suite.Run("candidates", "LunarLander-v3", "oc-lunarlander-v3-long-trial1_700k", 0, 1000, tmp_path, tmp_path)
    uncapped = zoo_suite.Run("candidates", "LunarLander-v3", "oc-lunarlander-v3-long-trial1", 0, 1000, tmp_path, tmp_path)
    assert (capped.steps, capped.episodes) == (700_000, 2000) and (uncapped.steps, uncapped.episodes) == (2_000_000, 2000)
    assert capped.entry == uncapped.entry and capped.deliberation_kwargs == uncapped.deliberation_kwargs


def test_sensitivity_reads_its_table1_twins(tmp_path):
    import yaml

    zoo_suite = _module("zoo_suite")
    paper = yaml.safe_load((ROOT / "hyperparams" / zoo_suite.PAPER_CONF).read_text())
    for (env_id, variant), twin in zoo_suite.TABLE1_TWINS.items():
        # the same run: the same entry (the paper file's), budget, algorithm, cost and kappa rule
        runs = [zoo_suite.Run(suite, env_id, name, 0, 1, tmp_path, tmp_path) for suite, name in
                [("sensitivity", variant), ("table1", twin)]]  # fmt: skip
        assert [run.spec["conf"] for run in runs] == [zoo_suite.PAPER_CONF] * 2
        assert zoo_suite.budget("sensitivity", env_id) == zoo_suite.budget("table1", env_id)
        study, table1 = zoo_suite.variants("sensitivity")[variant], zoo_suite.variants("table1")[twin]
        assert (study["algo"], study["flexible"]) == (table1["algo"], table1["flexible"])
        assert study["params"].get("deliberation_cost", 0.0) == paper[env_id]["deliberation_cost"] == 0.0
        assert zoo_suite.trained_as("sensitivity", env_id, variant) == ("table1", twin)
    assert zoo_suite.trained_as("sensitivity", "LunarLander-v3", "fixed_0") == ("sensitivity", "fixed_0")
    assert zoo_suite.trained_as("table1", "CartPole-v1", "original") == ("table1", "original")
    for suite, variant, seed in [("table1", "original", 0), ("table1", "original", 5), ("table1", "ppo", 0),
                                 ("sensitivity", "fixed_1", 0)]:  # fmt: skip
        folder = tmp_path / suite / "CartPole-v1"
        folder.mkdir(parents=True, exist_ok=True)
        row = {"suite": suite, "env": "CartPole-v1", "variant": variant, "seed": seed}
        (folder / f"{variant}_seed{seed}.json").write_text(json.dumps(row))
    rows = zoo_suite.suite_results(tmp_path, "sensitivity", "CartPole-v1")
    # named as in the study, only the seeds the study ran
    assert sorted((row["variant"], row["seed"]) for row in rows) == [("fixed_0", 0), ("fixed_1", 0)]
    assert {row["suite"] for row in rows} == {"sensitivity"}
    assert len(zoo_suite.suite_results(tmp_path, "table1", "CartPole-v1")) == 3
    assert zoo_suite.suite_results(tmp_path, "sensitivity", "LunarLander-v3") == []


def test_options_suite_measures_the_option_structure(tmp_path):
    command = [sys.executable, str(BENCHMARKS / "zoo_suite.py"), "--results", str(tmp_path / "results")]
    command += ["--runs", str(tmp_path / "runs"), "--suite", "options", "--env", "FourRooms-v0", "--seeds", "0"]
    subprocess.run([*command, "--variants", "flexible", "--episodes", "20", "--eval-episodes", "2"], check=True, timeout=300)
    result = json.loads((tmp_path / "results" / "options" / "FourRooms-v0" / "flexible_seed0.json").read_text())
    assert result["eval_goal"] == [7, 9]  # no change within 20 episodes: evaluated on the goal it trained for
    maps = np.array(result["termination_maps"], dtype=float)
    assert maps.shape == (4, 13, 13) and np.isnan(maps[:, 0, 0]).all() and np.nanmax(maps) <= 1.0
    assert result["doorway_termination_ratio"] > 0 and 1.0 <= result["eval_options_per_episode"] <= 4.0
    assert result["greedy_trajectory"][0][2] in range(4) and "train_recovery_episodes" not in result
    with pytest.raises(subprocess.CalledProcessError):
        subprocess.run([*command[:-4], "--env", "CartPole-v1", "--suite", "options"], check=True, capture_output=True)


def test_four_rooms_recovery_counts_episodes_back_to_the_level_before_the_change():
    from sb3_options import OptionCritic
    from sb3_options.envs.four_rooms import FourRoomsEnv

    zoo_suite = _module("zoo_suite")
    env = FourRoomsEnv()
    model = OptionCritic("MlpPolicy", "FourRooms-v0", n_steps=16, batch_size=16, seed=0)
    old, new = (7, 9), (1, 1)
    ratio = env.optimal_expected_steps(goal=new) / env.optimal_expected_steps(goal=old)
    before = [{"goal": old, "length": 20} for _ in range(100)]
    # after the change: 30 episodes at 5x the old efficiency, then back to exactly the old efficiency
    after = [{"goal": new, "length": 100 * ratio} for _ in range(30)] + [
        {"goal": new, "length": 20 * ratio} for _ in range(60)
    ]
    structure = zoo_suite.Run.four_rooms_structure(model, env, before + after, np.array([10, 0, 0, 0]))
    assert structure["goal_change_episode"] == 100
    # the first 50-episode window within 1.25x: at most 1.25 * 20 * 50 - 20 * 50 = 250 steps of 100-step episodes left
    slow, fast = 100 * ratio, 20 * ratio
    expected = next(e for e in range(31) if ((30 - e) * slow + (20 + e) * fast) / 50 <= 1.25 * fast)
    assert structure["train_recovery_episodes"] == expected
    assert (
        zoo_suite.Run.four_rooms_structure(model, env, before + after[:40], np.array([10, 0, 0, 0]))["train_recovery_episodes"]
        is None
    )


def test_zoo_suite_runs_its_job_list_on_local_workers(tmp_path):
    pytest.importorskip("submitit")
    zoo_suite = _module("zoo_suite")
    command = [sys.executable, str(BENCHMARKS / "zoo_suite.py"), "--results", str(tmp_path / "results")]
    command += ["--runs", str(tmp_path / "runs"), "--suite", "options", "--env", "FourRooms-v0", "--seeds", "0", "1"]
    command += ["--variants", "original", "--episodes", "5", "--eval-episodes", "1", "--executor", "local", "--workers", "2"]
    first = subprocess.run(command, check=True, capture_output=True, text=True, timeout=300)
    assert "2 jobs, 0 finished, 2 to run (local)" in first.stdout
    # a line as each job starts and ends, the end with the result's numbers
    for seed in (0, 1):
        assert f"started options FourRooms-v0 original seed {seed}" in first.stdout
        done = re.search(rf"done    options FourRooms-v0 original seed {seed} in [0-9.]+ min \([12]/2\): (.*)", first.stdout)
        assert done is not None, first.stdout
        result = json.loads((tmp_path / "results" / "options" / "FourRooms-v0" / f"original_seed{seed}.json").read_text())
        assert f"evaluation {result['eval_mean']:.1f}" in done.group(1) and "live options" in done.group(1)
    results = sorted(p.name for p in (tmp_path / "results" / "options" / "FourRooms-v0").glob("*.json"))
    assert results == ["original_seed0.json", "original_seed1.json"]
    logs = list((tmp_path / "runs" / "submitit").glob("*_log.out"))
    assert len(logs) == 2  # one submitit job per run
    result_dir = tmp_path / "results" / "options" / "FourRooms-v0"
    assert json.loads((result_dir / "original_seed0.json").read_text())["code"] == zoo_suite.code_version()
    # a result measured at another commit is kept, and named as such
    older = json.loads((result_dir / "original_seed1.json").read_text())
    (result_dir / "original_seed1.json").write_text(json.dumps({**older, "code": {"commit": "0" * 40, "modified": False}}))
    again = subprocess.run(command, check=True, capture_output=True, text=True, timeout=300)
    assert "2 jobs, 2 finished, 0 to run (local)" in again.stdout
    if zoo_suite.code_version()["commit"] is not None and not zoo_suite.code_version()["modified"]:
        assert "1 finished result(s) measured with other code" in again.stdout
        assert "options/FourRooms-v0/original_seed1.json" in again.stdout


def test_the_suite_files_hold_each_suites_variants(tmp_path):
    import yaml

    zoo_suite = _module("zoo_suite")
    assert sorted(path.stem for path in zoo_suite.SUITE_FILES.glob("*.yml")) == sorted(zoo_suite.SUITES)
    for suite in zoo_suite.SUITES:
        data = yaml.safe_load((zoo_suite.SUITE_FILES / f"{suite}.yml").read_text())
        assert set(data) <= {"variants", "pins", "each_tuning_file"} and data["variants"], suite
        for name, spec in data["variants"].items():
            assert spec["algo"] in ("option_critic", "ppo", "a2c", "random"), (suite, name)
            assert set(spec) <= {"algo", *zoo_suite.VARIANT_KEYS}, (suite, name)
            assert spec.get("flexible") in (None, zoo_suite.ENTRY, "duration", "reselect", "literal"), (suite, name)
            assert set(spec.get("envs", [])) <= set(zoo_suite.SUITE_ENVS[suite]), (suite, name)
        for pin in data.get("pins", []):
            assert pin["env"] in zoo_suite.SUITE_ENVS[suite] and set(pin) <= {"env", "variants", "params", "policy_kwargs"}
        for env_id in zoo_suite.SUITE_ENVS[suite]:
            table = zoo_suite.variants(suite, env_id)  # every pin names a variant of its env
            assert table or suite == "candidates", (suite, env_id)  # candidates: the files of benchmarks/tuning/ for it
            for spec in table.values():
                spec["params"]["edited"] = True  # Run edits its spec: each call gives fresh dicts
            assert all("edited" not in spec["params"] for spec in zoo_suite.variants(suite, env_id).values())

    # what known variants run, as the code that defined them wrote them
    entry = dict(algo="option_critic", flexible=zoo_suite.ENTRY)
    keys = {"intra_option_policies": True, "intra_option_values": True, "normalize_termination_advantage": True}
    assert zoo_suite.variants("table1", "CartPole-v1")["flexible"] == dict(
        algo="option_critic", flexible="duration", params={}, conf=zoo_suite.PAPER_CONF
    )
    assert zoo_suite.variants("sensitivity", "LunarLander-v3")["fixed_0"] == dict(
        algo="option_critic", flexible=None, params={"deliberation_cost": 0.0}
    )
    assert repr(zoo_suite.variants("sensitivity")["fixed_1"]["params"]) == "{'deliberation_cost': 1.0}"  # a float
    # pins go under the variant's own settings, on their env only
    tuned = zoo_suite.variants("table1_tuned", "CartPole-v1")["flexible_intra_normalized"]
    assert list(tuned["params"].items()) == [("batch_size", 64), *keys.items()]
    assert zoo_suite.variants("table1_tuned")["flexible_intra_normalized"] == {**entry, "params": keys}
    assert zoo_suite.variants("table1_tuned", "LunarLander-v3")["flexible_lr_lin_850k"] == {
        **entry, "params": {"n_epochs": 10, "learning_rate": "lin_7e-4"}, "steps": 850_000,
        "policy_kwargs": {"termination_init": None},
    }  # fmt: skip
    assert "flexible_clip_lin" not in zoo_suite.variants("table1_tuned", "LunarLander-v3")
    assert zoo_suite.variants("steps", "LunarLander-v3")["flexible_n_epochs10_termination_init_0.1_epsilon_lin"] == {
        **entry, "params": {"n_epochs": 10, "epsilon": "lin_0.05"}, "policy_kwargs": {"termination_init": 0.1},
    }  # fmt: skip
    assert zoo_suite.variants("mujoco", "Ant-v5")["one_option_separate_networks"] == {
        **entry, "params": {"num_options": 1}, "separate_networks": True,
    }  # fmt: skip
    assert zoo_suite.variants("defaults", "Pendulum-v1")["random"] == dict(
        algo="random", flexible=None, params={}, conf=zoo_suite.DEFAULTS_CONF
    )
    own_env = zoo_suite.variants("own_env", "Hopper-v5")
    assert {name: own_env[name] for name in ("fallback", "ppo")} == {
        "fallback": {**entry, "params": {}},
        "ppo": dict(algo="ppo", flexible=None, params={}, conf=zoo_suite.PPO_ZOO),
    }
    tuning = zoo_suite.variants("fallback_tuning", "LunarLander-v3")
    assert tuning["fallback"] == {**entry, "params": {}, "conf": zoo_suite.FALLBACK}
    # the fallback entry, not option_critic.yml's own LunarLander-v3 entry: PPO's rollout and budget, the option defaults
    fallback = zoo_suite.entry_of("LunarLander-v3", zoo_suite.FALLBACK)
    ppo_source, ppo = zoo_suite.ppo_zoo_entry("LunarLander-v3")
    assert ppo_source == "LunarLander-v3" and fallback != zoo_suite.entry_of("LunarLander-v3", None)
    assert {key: fallback[key] for key in ("n_envs", "n_steps", "batch_size")} == {
        key: ppo[key] for key in ("n_envs", "n_steps", "batch_size")
    }
    assert fallback["num_options"] == zoo_suite.entry_of("Acrobot-v1", None)["num_options"]
    assert zoo_suite.budget("fallback_tuning", "LunarLander-v3") == (int(float(ppo["n_timesteps"])), None)
    assert zoo_suite.variants("candidates", "LunarLander-v3")["oc-lunarlander-v3-long-trial1_700k"] == {
        **entry, "params": {}, "conf": str(zoo_suite.TUNING / "oc-lunarlander-v3-long-trial1.yml"), "steps": 700_000,
    }  # fmt: skip
    options = zoo_suite.variants("options", "FourRooms-v0")
    assert options["flexible_boltzmann_0.05"] == {
        **entry,
        "params": {"epsilon": 0.0},
        "policy_kwargs": {"option_temperature": 0.05},
    }
    assert options["flexible_scale_0.02"] == {**entry, "params": {}, "cost": {"scale": 0.02}}
    # the Figure 1 variants that benchmarks/figures.py draws by name
    fixed, slow = f"fixed_{zoo_suite.FOUR_ROOMS_FIXED_COST:g}", f"_tls{zoo_suite.FOUR_ROOMS_SLOW_TERMINATIONS:g}"
    assert options[fixed]["params"] == {"deliberation_cost": zoo_suite.FOUR_ROOMS_FIXED_COST}
    for name in ("original", "flexible", fixed):
        assert options[name + slow]["policy_kwargs"] == {"termination_lr_scale": zoo_suite.FOUR_ROOMS_SLOW_TERMINATIONS}
    # the keywords removed from the package left the suites with them
    assert {"flexible_option_gap", "flexible_diversity_0.05", "flexible_optimistic_1", "flexible_constant_actions"}.isdisjoint(
        options
    )

    # a file that sets what no variant takes, or pins a variant it lacks, fails naming it
    zoo_suite.SUITE_FILES = tmp_path
    (tmp_path / "options.yml").write_text("variants:\n  odd: {algo: option_critic, param: {n_epochs: 1}}\n")
    with pytest.raises(ValueError, match="variant 'odd' needs an algo and may set"):
        zoo_suite.variants("options", "FourRooms-v0")
    text = "pins:\n  - {env: FourRooms-v0, params: {n_epochs: 1}, variants: [gone]}\nvariants:\n  one: {algo: ppo}\n"
    (tmp_path / "options.yml").write_text(text)
    assert zoo_suite.variants("options") == {"one": dict(algo="ppo", flexible=None, params={})}
    with pytest.raises(ValueError, match="the pin on FourRooms-v0 names 'gone'"):
        zoo_suite.variants("options", "FourRooms-v0")


def test_variants_built_on_the_entry(tmp_path):
    import yaml

    zoo_suite = _module("zoo_suite")
    # PPO on the option_critic entry: what only OptionCritic and its policy take is dropped, the rest is the entry's
    ppo = zoo_suite.ppo_entry("CartPole-v1")
    entries = yaml.safe_load((ROOT / "hyperparams" / "option_critic.yml").read_text())
    entry = entries["CartPole-v1"]
    assert {"num_options", "epsilon", "termination_coef", "deliberation_cost", "callback"} & set(ppo) == set()
    assert all(ppo[key] == entry[key] for key in ("n_envs", "n_steps", "batch_size", "learning_rate", "gae_lambda"))
    assert ppo["policy_kwargs"] == "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.ReLU)"
    # PPO's heads share nothing: the option-critic trunk becomes the first layers of both (the same network shape)
    ant = zoo_suite.ppo_entry("Ant-v5")
    assert ant["policy_kwargs"] == "dict(log_std_init=-1, net_arch={'pi': [64, 64], 'vf': [64, 64]})"
    assert ant["normalize"] is True and ant["env_kwargs"] == {"include_cfrc_ext_in_observation": False}
    run = zoo_suite.Run("steps", "LunarLander-v3", "ppo_entry", 0, 1000, tmp_path, tmp_path)
    assert run.spec["algo"] == "ppo" and run.spec["conf"] == str(
        tmp_path / "steps/LunarLander-v3/ppo_entry_seed0/ppo_entry.yml"
    )
    assert zoo_suite.zoo_n_envs("ppo", "LunarLander-v3", run.spec["conf"], {}) == 8  # the entry's, not the zoo's 16
    # LunarLander's entry starts its terminations at 0.1: PPO gets none of it, and the 4-option rows run before keep
    # the old start (one option reads none), so that they rerun to their committed numbers
    assert "policy_kwargs" not in zoo_suite.ppo_entry("LunarLander-v3")
    assert entries["LunarLander-v3"]["policy_kwargs"].startswith("dict(termination_init=0.1,")
    pinned = {
        suite: pin["variants"]
        for suite in ("table1_tuned", "steps")
        for pin in yaml.safe_load((zoo_suite.SUITE_FILES / f"{suite}.yml").read_text())["pins"]
        if pin["env"] == "LunarLander-v3"
    }
    assert pinned["steps"] and pinned["table1_tuned"]
    for suite, names in pinned.items():
        for name in names:
            before = zoo_suite.Run(suite, "LunarLander-v3", name, 0, 1000, tmp_path, tmp_path).spec["params"]
            assert "termination_init=None" in before["policy_kwargs"], (suite, name)
    shipped = zoo_suite.Run(
        "table1_tuned", "LunarLander-v3", "flexible_n_epochs10_termination_init_0.1", 0, 1, tmp_path, tmp_path
    )
    assert shipped.spec["params"]["policy_kwargs"] == entries["LunarLander-v3"]["policy_kwargs"]
    cartpole = zoo_suite.Run("steps", "CartPole-v1", "flexible_n_epochs10", 0, 1000, tmp_path, tmp_path)
    assert "policy_kwargs" not in cartpole.spec["params"]
    # a variant's policy keys go on top of the entry's own
    init = zoo_suite.Run("options", "FourRooms-v0", "flexible_termination_init_0.1", 0, 1000, tmp_path, tmp_path)
    # (the entry writes the policy's option keywords in full: net_arch=[], ortho_init=False, then those, and its
    # optimizer)
    rooms = (
        "net_arch=[], ortho_init=False, termination_init={}, termination_lr_scale={}, deterministic_terminations='threshold'"
        ", optimizer_kwargs=dict(eps=1e-05, foreach=True)"
    )
    assert init.spec["params"] == {"policy_kwargs": f"dict({rooms.format(0.1, 1.0)})"}
    boltzmann = zoo_suite.Run("options", "FourRooms-v0", "flexible_boltzmann_0.05", 0, 1000, tmp_path, tmp_path)
    assert boltzmann.spec["params"] == {
        "epsilon": 0.0,
        "policy_kwargs": f"dict({rooms.format(None, 1.0)}, option_temperature=0.05)",
    }
    both = zoo_suite.Run("options", "FourRooms-v0", "flexible_intra_normalized_termination_init_0.1", 0, 1, tmp_path, tmp_path)
    assert both.spec["params"] == {
        "intra_option_policies": True,
        "intra_option_values": True,
        "normalize_termination_advantage": True,
        "policy_kwargs": f"dict({rooms.format(0.1, 1.0)})",
    }
    # Figure 1's fixed cost and slow terminations (the paper's Figure 1 protocol), on the same entry
    slow_fixed = zoo_suite.Run("options", "FourRooms-v0", "fixed_0.02_tls0.25", 0, 1000, tmp_path, tmp_path)
    assert slow_fixed.deliberation_kwargs is None and slow_fixed.spec["params"] == {
        "deliberation_cost": 0.02,
        "policy_kwargs": f"dict({rooms.format(None, 0.25)})",
    }
    written = dict(kappa_rule="duration", schedule="inverse", scale=1.0, smoothing=0.0)  # the entry's cost arguments
    assert (
        zoo_suite.Run("options", "FourRooms-v0", "flexible_tls0.25", 0, 1, tmp_path, tmp_path).deliberation_kwargs == written
    )
    # suite defaults: both algorithms from one file of bare entries, so each gets its constructor defaults
    defaults = zoo_suite.Run("defaults", "HalfCheetah-v5", "ppo", 0, 1000, tmp_path, tmp_path)
    assert (defaults.steps, defaults.episodes, defaults.normalize) == (200704, None, False)
    assert zoo_suite.conf_name(defaults.spec["conf"]) == "benchmarks/defaults.yml"
    assert zoo_suite.zoo_n_envs("option_critic", "Pendulum-v1", zoo_suite.DEFAULTS_CONF, {}) == 4
    with pytest.raises(ValueError, match="policy_kwargs must be written dict"):
        zoo_suite.edit_policy_kwargs("{'net_arch': []}", termination_init=0.1)


def test_throughput_trains_both_models_in_alternating_chunks_with_matched_configs():
    throughput = _module("throughput")
    config = throughput.configs()["a2c"]
    oc_kwargs, a2c_kwargs = config["option_critic"][1], config["baseline"][1]
    assert oc_kwargs["normalize_advantage"] is a2c_kwargs["normalize_advantage"] is False  # A2C's default, on both
    assert oc_kwargs["policy_kwargs"]["net_arch"] == a2c_kwargs["policy_kwargs"]["net_arch"]
    loop = throughput.configs(optimizer_loop=True)
    assert loop["a2c"]["option_critic"][1]["policy_kwargs"]["optimizer_kwargs"]["foreach"] is False
    assert loop["ppo"]["option_critic"][1]["policy_kwargs"]["optimizer_kwargs"] == dict(eps=1e-5, foreach=False)
    assert "foreach" not in loop["a2c"]["baseline"][1]["policy_kwargs"]["optimizer_kwargs"]  # A2C keeps torch's default

    seconds, optimizers = throughput.alternating_chunks(config, "CartPole-v1", chunk_steps=80, chunks=2)
    assert set(seconds) == {"option_critic", "baseline"}
    assert optimizers == {"option_critic": "foreach", "baseline": "loop"}  # RMSprop has no fused kernel; A2C: torch's
    for clocks in seconds.values():
        assert set(clocks) == {"wall", "cpu"}
        assert all(len(chunks) == 2 and min(chunks) > 0 for chunks in clocks.values())
    # the baseline's seconds over OptionCritic's, pair by pair, on the clock asked for
    timed = {"option_critic": {"cpu": [2.0, 4.0], "wall": [8.0, 8.0]}, "baseline": {"cpu": [1.0, 3.0], "wall": [4.0, 2.0]}}
    assert throughput.chunk_ratios(timed, "cpu") == [0.5, 0.75]
    assert throughput.chunk_ratios(timed, "wall") == [0.5, 0.25]


def test_option_excursions_are_the_runs_outside_the_dominant_option():
    excursions = _module("option_excursions")
    q = {0: [1.0, 0.0], 1: [0.0, 1.0]}  # the greedy option is the key

    def episode(options: list[int], greedy: list[int]) -> list[dict]:
        return [dict(option=o, values=q[g], reward=float(o)) for o, g in zip(options, greedy, strict=True)]

    # option 1 runs twice in the first episode (once where it is the greedy choice, once by epsilon), and starts the second
    episodes = [episode([0, 1, 1, 0, 0, 1], [0, 1, 0, 0, 0, 0]), episode([1, 1, 1, 0], [1, 1, 1, 0])]
    found = excursions.excursions(episodes, dominant=0)
    assert [(e["start"], e["length"], e["greedy_start"]) for e in found] == [(1, 2, True), (5, 1, False), (0, 3, True)]
    assert all(e["mean_reward"] == 1.0 for e in found)
    # episodes ending at steps 5, 10, 15, 20 of 20 fall in the tenths 2, 4, 7 and 9; the others hold no episode
    shares = excursions.training_shares([[4, 1], [4, 1], [5, 0], [5, 0]], [5, 10, 15, 20], 20)
    assert shares[2] == shares[4] == 0.2 and shares[7] == shares[9] == 0.0
    assert np.isnan([shares[k] for k in (0, 1, 3, 5, 6, 8)]).all()


def test_reruns_table_tells_identical_reruns_from_different_ones(tmp_path):
    report = _module("report")
    committed = dict(suite="options", env="FourRooms-v0", variant="flexible", seed=0, train_average_return=0.9,
                     eval_mean=1.0, eval_live_options=2, train_wall_seconds=100.0, code={"commit": "a" * 40})  # fmt: skip
    (tmp_path / "zoo" / "options" / "FourRooms-v0").mkdir(parents=True)
    (tmp_path / "zoo" / "options" / "FourRooms-v0" / "flexible_seed0.json").write_text(json.dumps(committed))
    reruns = tmp_path / "reruns" / "options" / "FourRooms-v0"
    reruns.mkdir(parents=True)
    same = {**committed, "train_wall_seconds": 90.0, "code": {"commit": "b" * 40}}
    (reruns / "flexible_seed0_rerun1.json").write_text(json.dumps(same))
    (reruns / "flexible_seed0_rerun2.json").write_text(json.dumps({**same, "eval_mean": 0.5}))
    report.RESULTS = tmp_path
    rows = [line for line in report.reruns_table() if line.startswith("| options")]
    assert [row.split(" | ")[4] for row in rows] == ["1", "2"]
    assert rows[0].endswith("| yes |") and rows[1].endswith("| no |") and "aaaaaaa / bbbbbbb" in rows[0]


def test_throughput_breakdown_times_every_phase_and_counts_torch_ops():
    throughput = _module("throughput")
    phases = throughput.phase_breakdown(throughput.configs()["a2c"], "CartPole-v1", rollouts=3, rounds=2)
    assert set(phases) == {"option_critic", "baseline"}
    for model in phases.values():
        assert set(model["us_per_rollout"]) == {
            "policy step", "env step", "values at rollout end", "buffer add", "update", "rest of rollout"
        }  # fmt: skip
        assert all(value > 0 for key, value in model["us_per_rollout"].items() if key != "rest of rollout")
        assert model["torch_ops"]["rollout"] > 0 and model["torch_ops"]["update"] > 0
    # the termination loss is torch operations A2C's update does not run (on CartPole, OptionCritic's rollout runs
    # fewer than A2C's: its categorical sampling is a few tensor operations, torch's Categorical many more)
    assert phases["option_critic"]["torch_ops"]["update"] > phases["baseline"]["torch_ops"]["update"]


def test_throughput_groups_probe_times_both_optimizer_layouts():
    throughput = _module("throughput")
    row = throughput.groups_probe("CartPole-v1", pairs=2, updates=2)
    assert row["param_groups"] == {"one group": 1, "two groups": 2}
    assert all(len(times) == 2 and min(times) > 0 for times in row["us_per_update"].values())
    assert row["median_us_saved_per_update"] == pytest.approx(
        np.median(np.subtract(row["us_per_update"]["two groups"], row["us_per_update"]["one group"])), abs=0.1
    )


def test_specialisation_table_scores_the_runs_with_a_room_purity(tmp_path):
    report = _module("report")
    folder = tmp_path / "zoo" / "options" / "FourRooms-v0"
    folder.mkdir(parents=True)
    base = dict(suite="options", env="FourRooms-v0", algo="option_critic", eval_mean=1.0, eval_returns=[1.0])
    for seed, (live, purity, ratio, recovery) in enumerate([(1, 0.3, 0.8, 150), (3, 0.9, 2.5, None), (2, 0.6, 1.5, 90)]):
        row = dict(base, variant="flexible_interest", seed=seed, eval_live_options=live, eval_room_purity=purity,
                   doorway_termination_ratio=ratio, train_steps_before_change=20.0 + seed,
                   train_recovery_episodes=recovery)  # fmt: skip
        (folder / f"flexible_interest_seed{seed}.json").write_text(json.dumps(row))
    (folder / "flexible_seed0.json").write_text(json.dumps(dict(base, variant="flexible", seed=0, eval_live_options=1)))
    report.RESULTS = tmp_path
    rows = [line for line in report.specialisation_table() if line.startswith("| `")]
    assert len(rows) == 1  # the run without a purity is not a row
    cells = rows[0].strip("| ").split(" | ")
    assert cells[:2] == ["`flexible_interest`", "0-2 (3)"]
    assert cells[2].startswith("2.00") and cells[3].startswith("0.60") and cells[4] == "1.50"
    assert cells[5].startswith("21.00") and cells[6] == "120"  # the median of the runs that recovered


def _four_rooms_interest_model():
    import gymnasium as gym

    from sb3_options import OptionCritic

    env = gym.make("FourRooms-v0", observation_type="onehot")
    policy_kwargs = dict(net_arch=[], interest_functions=True, option_temperature=0.05)
    return OptionCritic("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=2, policy_kwargs=policy_kwargs, seed=0)


def test_seeded_room_interest_starts_by_room_and_frozen_holds_it():
    import torch as th

    seeded_interest = _module("seeded_interest")
    model = _four_rooms_interest_model()
    callback = seeded_interest.SeededRoomInterest(high=0.9, low=0.1, frozen=True)
    model.learn(64, callback=callback)
    start = model.policy.interest_net.weight.detach().clone()
    # 0.9 for the option of a cell's room, 0.1 for the others, 0.5 for all at the doorways
    assert th.sigmoid(start).round(decimals=4).unique().tolist() == pytest.approx([0.1, 0.5, 0.9])
    model.learn(256, callback=callback, reset_num_timesteps=False)
    assert th.equal(model.policy.interest_net.weight, start)
    learned = _four_rooms_interest_model()
    learned.learn(320, callback=seeded_interest.SeededRoomInterest(high=0.9, low=0.1))
    assert not th.equal(learned.policy.interest_net.weight, start)
    with pytest.raises(ValueError, match="high and low"):
        seeded_interest.SeededRoomInterest(high=1.0)


def test_slow_interest_moves_the_logits_less_and_folds_its_factor_into_the_saved_head(tmp_path):
    import torch as th

    from sb3_options import OptionCritic

    interest_rate = _module("interest_rate")
    slow, plain = _four_rooms_interest_model(), _four_rooms_interest_model()
    slow.learn(640, callback=interest_rate.SlowInterest(scale=0.1))
    plain.learn(640)
    assert not slow.policy.interest_net._forward_hooks  # the factor is in the weights, not in a hook
    cells = th.eye(slow.policy.interest_net.in_features)
    with th.no_grad():
        moved_slow = slow.policy.interest_net(cells).abs().max()
        moved_plain = plain.policy.interest_net(cells).abs().max()
    assert 0 < moved_slow < 0.3 * moved_plain
    slow.save(tmp_path / "slow")
    loaded = OptionCritic.load(tmp_path / "slow", device="cpu")
    with th.no_grad():
        assert th.equal(loaded.policy.interest_net(cells), slow.policy.interest_net(cells))
    with pytest.raises(ValueError, match="scale"):
        interest_rate.SlowInterest(scale=0.0)


def test_specialisation_figure_draws_the_variants_run_on_enough_seeds(tmp_path):
    figures = _module("figures")
    folder = tmp_path / "zoo" / "options" / "FourRooms-v0"
    folder.mkdir(parents=True)

    def write(variant: str, seeds: int) -> None:
        for seed in range(seeds):
            row = dict(
                suite="options", env="FourRooms-v0", variant=variant, seed=seed, train_option_shares=[0.5, 0.5],
                train_steps_before_change=25.0 + seed, train_recovery_episodes=None if seed == 0 else 150 + seed,
                eval_live_options=2, eval_room_purity=0.6, doorway_termination_ratio=1.2,
            )  # fmt: skip
            (folder / f"{variant}_seed{seed}.json").write_text(json.dumps(row))

    write("flexible", 3)
    assert figures.specialisation(tmp_path, tmp_path) is None  # a probe on a few seeds is a table row, not a point
    write("original", 10)
    path = figures.specialisation(tmp_path, tmp_path)
    assert path == tmp_path / "specialisation.png" and path.stat().st_size > 0


def test_recovery_to_one_bar_for_every_run(tmp_path):
    zoo_suite = _module("zoo_suite")
    # 100 episodes at the goal, then the goal moves: 40 episodes of 60 steps, then 20 steps a episode
    lengths = np.array([20.0] * 100 + [60.0] * 40 + [20.0] * 200)
    window = zoo_suite.RECOVERY_WINDOW
    # the window from episode e holds k = max(0, 140 - e) long episodes, its mean 20 + 0.8 k: at most 30 (twice 15) from
    # k = 12, e = 128
    assert zoo_suite.episodes_to_level(lengths, 100, 15.0, 2.0) == 28
    assert zoo_suite.episodes_to_level(lengths, 100, 15.0, 20.0 / 15.0) == 40  # no long episode left in the window
    assert zoo_suite.episodes_to_level(lengths, 100, 15.0, 1.0) is None  # never within the optimum
    assert zoo_suite.episodes_to_level(lengths[: 100 + window - 1], 100, 15.0, 10.0) is None  # no whole window after
    # from a result file's episodes, against the optimum for the goal training ended with
    from sb3_options.envs.four_rooms import FourRoomsEnv

    goal = (3, 3)
    optimum = FourRoomsEnv().optimal_expected_steps(goal=goal)
    with (tmp_path / "flexible_seed4_episodes.csv").open("w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(["timestep", "return", "length", "switches"])
        writer.writerows([0, 1.0, length, 0] for length in [optimum] * 10 + [3 * optimum] * 30 + [optimum] * 60)
    row = dict(variant="flexible", seed=4, goal_change_episode=10, eval_goal=list(goal))
    # the window's mean is within twice the optimum once at most half of it is long episodes: 25 of them, 5 episodes on
    assert zoo_suite.recovery_to_fixed_level(row, tmp_path) == 5


def test_runs_trained_with_other_code_are_named_before_they_are_continued_or_scored(tmp_path):
    zoo_suite = _module("zoo_suite")
    run = zoo_suite.Run("options", "FourRooms-v0", "flexible", 0, 1000, tmp_path / "results", tmp_path / "runs")
    assert run.attempts_code() == [] and zoo_suite.runs_on_other_code([run]) == []
    current = zoo_suite.code_version()
    attempt = run.run_dir / "attempt_0"
    attempt.mkdir(parents=True)
    (attempt / zoo_suite.CODE).write_text(json.dumps({**current, "modified": False}))
    assert run.attempts_code() == [{**current, "modified": False}]
    if current["commit"] is not None:  # a git checkout: the clean commit is this code
        assert zoo_suite.runs_on_other_code([run]) == []
        (run.run_dir / "attempt_1").mkdir()  # an attempt from before attempts recorded their code
        assert run.attempts_code()[1] is None and zoo_suite.runs_on_other_code([run]) == [run]


def test_option_agreement_measures_a_finished_runs_final_model(tmp_path):
    _suite(tmp_path, "--variants", "flexible", "--episodes", "20")
    command = [sys.executable, str(BENCHMARKS / "option_agreement.py"), "--suite", "table1", "--env", "CartPole-v1"]
    command += ["--variant", "flexible", "--seeds", "0", "--steps", "50", "--runs", str(tmp_path / "runs")]
    command += ["--output", str(tmp_path / "agreement")]
    first = subprocess.run(command, capture_output=True, text=True, timeout=300, check=True)
    assert "CartPole-v1 flexible seed 0: agreement" in first.stdout
    result = json.loads((tmp_path / "agreement" / "table1" / "CartPole-v1" / "flexible_seed0.json").read_text())
    assert 0.0 <= result["agreement"] <= 1.0 and result["steps"] == 50
    assert len(result["option_shares"]) == 4 and sum(result["option_shares"]) == pytest.approx(1.0, abs=1e-3)
    # a measured seed is skipped
    assert "agreement" not in subprocess.run(command, capture_output=True, text=True, timeout=300, check=True).stdout


def test_clip_share_records_each_parts_norm_and_the_clipping_coefficient():
    clip_share = _module("clip_share")
    import torch as th

    policy = th.nn.ModuleDict({"value_net": th.nn.Linear(1, 1, bias=False), "action_net": th.nn.Linear(1, 1, bias=False)})
    policy["value_net"].weight.grad = th.tensor([[3.0]])
    policy["action_net"].weight.grad = th.tensor([[4.0]])
    recorder = clip_share.ClipRecorder()
    recorder.watch(policy)
    total = recorder.wrap(th.nn.utils.clip_grad_norm_)(policy.parameters(), 0.5)
    assert float(total) == pytest.approx(5.0)
    (update,) = recorder.updates
    assert update["value"] == pytest.approx(3.0) and update["policy"] == pytest.approx(4.0)
    assert update["coefficient"] == pytest.approx(0.1, rel=1e-4)
    # the clipping ran: both gradients scaled by the recorded coefficient
    assert float(policy["action_net"].weight.grad) == pytest.approx(0.4, rel=1e-4)
    assert [clip_share.part(name) for name in ("option_value_net.weight", "termination_net.bias", "log_std")] == [
        "value",
        "termination",
        "policy",
    ]
