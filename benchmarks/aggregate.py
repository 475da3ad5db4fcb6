"""
Aggregate statistics over seeds for the benchmark tables and figures: interquartile mean and percentile bootstrap
confidence intervals (the estimators rliable recommends, Agarwal et al. 2021, for one task at a time), and learning
curves binned by episode. Deterministic: the bootstrap uses a fixed seed.
"""

from collections.abc import Callable, Sequence

import numpy as np

BOOTSTRAP_REPS = 2000
# Variants of the sensitivity study (benchmarks/zoo_suite.py), in the order tables and figures show them
SENSITIVITY_ORDER = ("fixed_0", "fixed_0.001", "fixed_0.01", "fixed_0.1", "fixed_1", "flexible_duration",
                     "flexible_reselect", "flexible_literal")  # fmt: skip


def iqm(scores: Sequence[float]) -> float:
    """Interquartile mean: the mean of the middle 50% of the scores (rliable's definition, trimming 25% each side)."""
    values = np.sort(np.asarray(scores, dtype=float))
    n = len(values)
    if n == 0 or not np.all(np.isfinite(values)):
        raise ValueError(f"iqm needs at least one score, all finite; got {list(values)}")
    if n < 4:
        return float(values.mean())  # nothing to trim with fewer than 4 runs
    # scipy.stats.trim_mean(values, 0.25): drop int(0.25 n) scores at each end
    cut = int(0.25 * n)
    return float(values[cut : n - cut].mean())


def bootstrap_ci(
    scores: Sequence[float], statistic: Callable[[Sequence[float]], float] = iqm, confidence: float = 0.95, seed: int = 0
) -> tuple[float, float]:
    """
    Percentile bootstrap confidence interval of ``statistic`` over runs (resampling runs with replacement).

    :param scores: One score per run
    :param statistic: Aggregate of a sample of runs
    :param confidence: Coverage of the interval
    :param seed: Seed of the resampling
    :return: Lower and upper bounds
    """
    values = np.asarray(scores, dtype=float)
    if len(values) == 0 or not np.all(np.isfinite(values)):
        raise ValueError(f"bootstrap_ci needs at least one score, all finite; got {list(values)}")
    rng = np.random.default_rng(seed)
    samples = rng.choice(values, size=(BOOTSTRAP_REPS, len(values)), replace=True)
    stats = np.array([statistic(sample) for sample in samples])
    alpha = (1.0 - confidence) / 2.0
    return float(np.quantile(stats, alpha)), float(np.quantile(stats, 1.0 - alpha))


def binned(values: Sequence[float], width: int) -> np.ndarray:
    """Means over consecutive bins of ``width`` episodes (the last partial bin dropped)."""
    values = np.asarray(values, dtype=float)
    n = len(values) // width
    return values[: n * width].reshape(n, width).mean(axis=1)


def curve_band(curves: Sequence[np.ndarray], confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Mean curve over seeds with a bootstrap confidence band (of the mean), on the length of the shortest curve.

    :return: mean, lower, upper
    """
    length = min(len(curve) for curve in curves)
    stack = np.stack([curve[:length] for curve in curves])
    if len(curves) == 1:
        return stack[0], stack[0], stack[0]
    rng = np.random.default_rng(0)
    picks = rng.integers(0, len(curves), size=(BOOTSTRAP_REPS, len(curves)))
    means = stack[picks].mean(axis=1)
    alpha = (1.0 - confidence) / 2.0
    return stack.mean(axis=0), np.quantile(means, alpha, axis=0), np.quantile(means, 1.0 - alpha, axis=0)


def sensitivity_score(result: dict) -> float:
    """
    Score of one run of the sensitivity study: Four-Rooms the mean steps to goal of the 100 training episodes before
    the goal moves (lower is better; its evaluation env keeps the first goal); otherwise the average training return
    (Table 1's measure: how fast it learns, where the final policies of CartPole all reach 500 and cannot be told apart).
    """
    key = "train_steps_before_change" if result["env"] == "FourRooms-v0" else "train_average_return"
    return float(result[key])
