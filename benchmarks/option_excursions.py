"""
Where the non-dominant options run, for how long, and what the return does with and without them.

On HalfCheetah-v5 the flexible entry's options collapse onto one (one option takes about 95% of the training steps and
all of the evaluation's), yet the 4-option entry trains well above one option. This looks at a finished run's final
policy (from the zoo's runs folder that ``zoo_suite.py`` trained it in) acting as it did at the end of training:
actions sampled, options epsilon-greedy at the final epsilon, terminations drawn. The dominant option is the one with
the most steps over those episodes; an excursion is a maximal run of steps in any other option. For each excursion:
its length, whether it began because another option was the greedy choice there (a state where the dominant option's
value is not the highest) or because of the epsilon draw, and the reward per step during it against the dominant
option's steps. The same episodes (same env and torch seeds) are then rerun with the option pinned to the dominant one,
so that the return with and without excursions compare pair for pair. From the run's training episodes: the share of
the steps outside the training's dominant option in each tenth of the training.

    python benchmarks/option_excursions.py --suite mujoco --env HalfCheetah-v5 --variants flexible --seeds 0 1 2

Writes ``excursions/{variant}_seed{seed}.json`` beside the run's result file (benchmarks/results/zoo/{suite}/{env}/);
``python benchmarks/report.py`` tabulates them. Runs whose final model is no longer in ``--runs`` are skipped (say so).
"""

import argparse
import json
import warnings
from pathlib import Path

import numpy as np
from aggregate import bootstrap_ci
from zoo_suite import RESULTS, RUNS, Run, load, result_name

TRAINING_PARTS = 10  # the training's episodes in tenths, by timestep
EXCURSIONS = "excursions"  # a folder beside the result files, whose globs do not reach into it


def behaviour_episodes(model, env, n_episodes: int, seed: int, pinned: int | None = None) -> list[dict]:
    """
    Episodes of the final policy as it acted at the end of training (actions sampled, options epsilon-greedy at the
    policy's epsilon, terminations drawn), or with the option pinned to ``pinned`` throughout.

    :return: Per episode, per step: the option, the option values ``Q_Omega(s, .)`` and the reward
    """
    import torch as th

    policy = model.policy
    policy.set_training_mode(False)
    epsilon = float(policy.epsilon)
    np.random.seed(seed)
    th.manual_seed(seed)
    env.seed(seed)
    obs = env.reset()
    episodes, steps = [], []
    previous, start = np.zeros(1, dtype=np.int64), np.ones(1, dtype=bool)
    while len(episodes) < n_episodes:
        with th.no_grad():
            obs_tensor = policy.obs_to_tensor(obs)[0]
            if pinned is None:
                step = policy._act(obs_tensor, previous, start, epsilon, deterministic=False)
                options, values, actions = step.options, step.heads.option_values[0].cpu().numpy(), step.actions
            else:
                heads = policy.forward_heads(obs_tensor)
                options = np.full(1, pinned, dtype=np.int64)
                actions = policy.action_distribution(heads, th.as_tensor(options)).sample()
                values = heads.option_values[0].cpu().numpy()
        actions = actions.cpu().numpy().reshape((-1, *model.action_space.shape))
        actions = np.clip(actions, model.action_space.low, model.action_space.high)
        obs, rewards, dones, _ = env.step(actions)
        option = int(options[0])
        steps.append(dict(option=option, values=values, reward=float(rewards[0])))
        previous, start = options, dones
        if dones[0]:
            episodes.append(steps)
            steps = []
    return episodes


def excursions(episodes: list[list[dict]], dominant: int) -> list[dict]:
    """:return: each maximal run of steps outside ``dominant``: its length, how it began and its reward per step"""
    found = []
    for steps in episodes:
        t = 0
        while t < len(steps):
            if steps[t]["option"] == dominant:
                t += 1
                continue
            end = t
            while end < len(steps) and steps[end]["option"] != dominant:
                end += 1
            rewards = [s["reward"] for s in steps[t:end]]
            greedy = steps[t]["option"] == int(np.argmax(steps[t]["values"]))
            found.append(dict(start=t, length=end - t, greedy_start=greedy, mean_reward=float(np.mean(rewards))))
            t = end
    return found


def tenths(timesteps: list[int], total_steps: int) -> np.ndarray:
    """:return: the tenth of the training (0-9) that each timestep (an episode's or rollout's last step) falls in"""
    return np.minimum((np.asarray(timesteps) - 1) * TRAINING_PARTS // max(total_steps, 1), TRAINING_PARTS - 1)


def training_shares(option_steps: list[list[int]], timesteps: list[int], total_steps: int) -> list[float]:
    """:return: the share of the steps outside the training's dominant option, per tenth of the training"""
    counts = np.asarray(option_steps, dtype=np.int64)
    dominant = int(counts.sum(axis=0).argmax())
    part = tenths(timesteps, total_steps)
    shares = []
    for k in range(TRAINING_PARTS):
        in_part = counts[part == k]
        total = in_part.sum()
        shares.append(round(float(1.0 - in_part[:, dominant].sum() / total), 4) if total else float("nan"))
    return shares


def analyse(run: Run, n_episodes: int) -> dict | None:
    """:return: the excursion statistics of ``run``'s final policy, or ``None`` when its final model is gone"""
    episodes, steps, checkpoint, complete = run.history()
    if checkpoint is None or not complete:
        return None
    model = load(run.spec["algo"], checkpoint)
    seed = 20_000 + run.seed  # not the evaluation's seed: these episodes are another sample
    behaviour = behaviour_episodes(model, run.eval_env(checkpoint, episodes), n_episodes, seed)
    all_steps = [s for episode in behaviour for s in episode]
    counts = np.bincount([s["option"] for s in all_steps], minlength=model.num_options)
    dominant = int(counts.argmax())
    values = np.array([s["values"] for s in all_steps])
    pinned = behaviour_episodes(model, run.eval_env(checkpoint, episodes), n_episodes, seed, pinned=dominant)
    found = excursions(behaviour, dominant)
    lengths = np.array([e["length"] for e in found], dtype=float)
    in_dominant = [s["reward"] for s in all_steps if s["option"] == dominant]
    outside = [s["reward"] for s in all_steps if s["option"] != dominant]
    returns = [sum(s["reward"] for s in episode) for episode in behaviour]
    pinned_returns = [sum(s["reward"] for s in episode) for episode in pinned]
    differences = np.subtract(returns, pinned_returns)
    option_steps = [row["option_steps"] for row in episodes]
    return {
        "suite": run.suite,
        "env": run.env_id,
        "variant": run.variant,
        "seed": run.seed,
        "timesteps": steps,
        "episodes": n_episodes,
        "epsilon": float(model.policy.epsilon),
        "dominant_option": dominant,
        "option_shares": [round(float(c / counts.sum()), 4) for c in counts],
        "excursion_share": round(float(1.0 - counts[dominant] / counts.sum()), 4),
        "excursions_per_episode": len(found) / n_episodes,
        "excursion_mean_length": float(lengths.mean()) if len(found) else None,
        "excursion_median_length": float(np.median(lengths)) if len(found) else None,
        "excursion_max_length": int(lengths.max()) if len(found) else None,
        # begun where another option was the greedy choice (the dominant one's value is not the highest there)
        "excursion_greedy_start_share": float(np.mean([e["greedy_start"] for e in found])) if found else None,
        # states where the dominant option is not the greedy choice, over every step
        "dominant_not_greedy_share": round(float(np.mean(values.argmax(axis=1) != dominant)), 4),
        # Q_Omega(s, dominant) - the best other option's, over every step: how far the others are from being chosen
        "value_gap_median": float(np.median(values[:, dominant] - np.delete(values, dominant, axis=1).max(axis=1))),
        "reward_per_step_excursions": float(np.mean(outside)) if outside else None,
        "reward_per_step_dominant": float(np.mean(in_dominant)),
        "return_mean": float(np.mean(returns)),
        "pinned_return_mean": float(np.mean(pinned_returns)),
        # episode for episode (the same seeds: an episode without excursions is the same episode pinned)
        "return_difference_ci": [round(bound, 2) for bound in bootstrap_ci(differences, statistic=np.mean)],
        "episodes_without_excursions": int(np.sum(differences == 0.0)),
        "returns": [round(r, 2) for r in returns],
        "pinned_returns": [round(r, 2) for r in pinned_returns],
        "training_excursion_share_by_tenth": (
            training_shares(option_steps, [row["timestep"] for row in episodes], steps) if all(option_steps) else None
        ),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--suite", default="mujoco")
    parser.add_argument("--env", default="HalfCheetah-v5")
    parser.add_argument("--variants", nargs="+", default=["flexible"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--episodes", type=int, default=30, help="episodes per policy (with and without excursions)")
    parser.add_argument("--results", type=Path, default=RESULTS, help="folder of the result files")
    parser.add_argument("--runs", type=Path, default=RUNS, help="folder of the zoo's logs and checkpoints")
    args = parser.parse_args()
    if args.episodes < 1:
        parser.error(f"--episodes must be a positive integer, got {args.episodes}")
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    import torch as th

    th.set_num_threads(1)
    for variant in args.variants:
        for seed in args.seeds:
            run = Run(args.suite, args.env, variant, seed, 0, args.results.resolve(), args.runs.resolve())
            if run.spec["algo"] != "option_critic":
                parser.error(f"--variants: {variant} is not an option-critic variant")
            result = analyse(run, args.episodes)
            if result is None:
                print(f"{args.env} {variant} seed {seed}: no finished run under {args.runs}, skipped")
                continue
            path = run.out_dir / EXCURSIONS / result_name(dict(variant=variant, seed=seed))
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(result, indent=2) + "\n")
            print(json.dumps({k: v for k, v in result.items() if not isinstance(v, list)}), flush=True)


if __name__ == "__main__":
    main()
