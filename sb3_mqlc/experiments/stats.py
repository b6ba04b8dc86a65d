"""Statistics of a comparison over training seeds, as the field reports them.

- :func:`mean_ci`: mean and 95 % Student-t half-width over the per-seed scores (the quantile from
  ``scipy.stats.t``, not a table);
- :func:`iqm`: the interquartile mean (``scipy.stats.trim_mean`` cutting 25 % at each end), the
  aggregate Agarwal et al. (2021, "Deep RL at the edge of the statistical precipice") recommend;
- :func:`stratified_bootstrap_ci`: percentile bootstrap CI of any statistic, resampling the runs
  of every stratum (an algorithm, or an algorithm on one scenario) independently, as rliable's
  ``StratifiedBootstrap`` does; :func:`iqm_ci`, :func:`probability_of_improvement_ci` use it;
- :func:`probability_of_improvement`: P(X > Y) + P(X = Y) / 2 for a random run of X against a
  random run of Y, the Mann-Whitney U statistic over ``m * n``, averaged over scenarios.

rliable itself installs next to torch 2.13.0+cpu but does not import with pandas 3 (its
dependency ``arch < 8`` calls a pandas decorator that pandas 3 changed), so the same estimators are
computed here with scipy (``scipy.stats.bootstrap`` with ``paired=False`` resamples every
sample independently: exactly the stratified bootstrap) and checked against hand-computed cases
in ``tests/experiments/test_stats.py``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from scipy import stats

Scores = Sequence[float] | np.ndarray
"""The scores of runs: one per training run."""

ScoresByScenario = Sequence[float] | Sequence[Sequence[float]] | np.ndarray
"""Run scores, or one sequence of run scores per scenario."""

N_RESAMPLES = 2000
"""Bootstrap resamples (rliable's default is 2000 as well)."""

CONFIDENCE = 0.95


def _as_array(values: Any, name: str = "values") -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64).ravel()
    if arr.size == 0:
        raise ValueError(f"{name} is empty: at least one score is needed")
    return arr


def mean_ci(values: Scores, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """(mean, half-width of the Student-t interval); the half-width is nan for a single value.

    :param values: one score per training seed
    :param confidence: coverage of the interval, in (0, 1)
    """
    arr = _as_array(values)
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must lie in (0, 1), got {confidence!r}")
    if arr.size < 2:
        return float(arr.mean()), float("nan")
    quantile = float(stats.t.ppf(0.5 + confidence / 2, df=arr.size - 1))
    return float(arr.mean()), quantile * float(arr.std(ddof=1)) / math.sqrt(arr.size)


def iqm(values: Scores) -> float:
    """Interquartile mean: the mean of the middle 50 % of the scores (25 % trimmed at each end)."""
    return float(stats.trim_mean(_as_array(values), 0.25))


def probability_of_improvement(x: ScoresByScenario, y: ScoresByScenario) -> float:
    """P(X > Y) + P(X = Y) / 2 for random runs of X and Y, averaged over scenarios.

    :param x: scores of X's runs, or one sequence of run scores per scenario
    :param y: the same for Y (the same scenarios in the same order)
    """
    xs, ys = _strata(x), _strata(y)
    if len(xs) != len(ys):
        raise ValueError(f"x has {len(xs)} scenarios and y {len(ys)}; they must match")
    return float(np.mean([_poi_one(a, b) for a, b in zip(xs, ys)]))


def _poi_one(x: np.ndarray, y: np.ndarray, axis: int = -1) -> np.ndarray:
    """U / (m n) along ``axis`` (batched for the bootstrap); only the statistic is used, not the p-value."""
    u = stats.mannwhitneyu(x, y, axis=axis, method="asymptotic").statistic
    return np.asarray(u) / (x.shape[axis] * y.shape[axis])


def _strata(values: ScoresByScenario) -> list[np.ndarray]:
    """One array per scenario: a flat sequence is one scenario."""
    if len(values) and np.ndim(values[0]) > 0:
        return [_as_array(v, "scores of a scenario") for v in values]
    return [_as_array(values)]


def stratified_bootstrap_ci(
    statistic: Callable[..., Any],
    strata: Sequence[Scores],
    n_resamples: int = N_RESAMPLES,
    confidence: float = CONFIDENCE,
    seed: int = 0,
) -> tuple[float, float]:
    """Percentile bootstrap CI of ``statistic(*strata)``, each stratum's runs resampled on their own.

    :param statistic: a function of one array per stratum and ``axis`` (vectorized: the bootstrap
        passes arrays with the resamples on the leading axes and the runs on ``axis``)
    :param strata: the run scores of every stratum (an algorithm, or an algorithm on a scenario)
    :param n_resamples: bootstrap resamples
    :param confidence: coverage of the interval
    :param seed: seed of the resampling (the same seed gives the same interval)
    :return: (low, high); (nan, nan) when some stratum has a single run (nothing to resample)
    """
    arrays = [_as_array(s, "stratum") for s in strata]
    if min(a.size for a in arrays) < 2:
        return float("nan"), float("nan")
    if all(np.ptp(a) == 0 for a in arrays):  # constant data: every resample is the data itself
        value = float(statistic(*arrays))
        return value, value
    result = stats.bootstrap(
        arrays,
        statistic,
        n_resamples=n_resamples,
        vectorized=True,
        paired=False,
        confidence_level=confidence,
        method="percentile",
        rng=np.random.default_rng(seed),
    )
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def iqm_ci(strata: ScoresByScenario, seed: int = 0, n_resamples: int = N_RESAMPLES) -> tuple[float, float, float]:
    """(IQM, low, high): the IQM over every run of every scenario, with its stratified bootstrap CI.

    :param strata: run scores, or one sequence of run scores per scenario
    """
    arrays = _strata(strata)

    def statistic(*samples: np.ndarray, axis: int = -1) -> np.ndarray:
        return stats.trim_mean(np.concatenate(samples, axis=axis), 0.25, axis=axis)

    value = float(statistic(*arrays))
    return (value, *stratified_bootstrap_ci(statistic, arrays, n_resamples=n_resamples, seed=seed))


def probability_of_improvement_ci(
    x: ScoresByScenario,
    y: ScoresByScenario,
    seed: int = 0,
    n_resamples: int = N_RESAMPLES,
) -> tuple[float, float, float]:
    """(P(X > Y), low, high) with the runs of X and of Y resampled independently per scenario."""
    xs, ys = _strata(x), _strata(y)
    k = len(xs)
    if len(ys) != k:
        raise ValueError(f"x has {k} scenarios and y {len(ys)}; they must match")

    def statistic(*samples: np.ndarray, axis: int = -1) -> np.ndarray:
        return np.mean([_poi_one(samples[i], samples[k + i], axis) for i in range(k)], axis=0)

    value = float(statistic(*xs, *ys))
    return (value, *stratified_bootstrap_ci(statistic, [*xs, *ys], n_resamples=n_resamples, seed=seed))


def format_ci(values: Scores) -> str:
    """``"mean ± half-width"`` (t-interval), or ``"mean"`` for a single value."""
    mean, half = mean_ci(values)
    return f"{mean:.2f}" if math.isnan(half) else f"{mean:.2f} ± {half:.2f}"


def format_interval(value: float, low: float, high: float) -> str:
    """``"value [low, high]"``, or ``"value"`` when the interval is undefined."""
    return f"{value:.2f}" if math.isnan(low) else f"{value:.2f} [{low:.2f}, {high:.2f}]"
