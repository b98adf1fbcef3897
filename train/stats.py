"""Statistics of evaluation episodes, from maintained libraries (scipy), on plain arrays.

The one statistics module: training's learning curve (:mod:`train.evaluate`) and the
benchmark (:mod:`eval.report`, :mod:`eval.plots`) both use it. It lives in ``train`` because
the dependency rule lets ``eval`` import ``train`` and not the other way round; it needs
scipy and numpy only (no torch).

* Success rates: the Wilson score interval, in closed form (Newcombe 1998, the formula of
  ``scipy.stats.binomtest(...).proportion_ci(method="wilson")``; tests/test_stats.py holds the
  two equal). Every training run computes it at each evaluation, and importing
  ``scipy.stats`` costs about 1.5 s of each run's start; so the module imports it only where
  a function below needs it (:func:`_scipy_stats`).
* Interquartile mean (IQM): ``scipy.stats.trim_mean(x, 0.25)``, the mean of the middle 50%.
* Intervals: the stratified bootstrap of rliable (Agarwal et al., "Deep RL at the edge of the
  statistical precipice", NeurIPS 2021): each stratum (a scenario) is resampled on its own,
  with replacement, and the statistic is computed on the pooled resample. ``scipy.stats.bootstrap``
  does exactly that when it is given one sample per stratum (``paired=False``); percentile
  intervals, as rliable's default.
* Probability of improvement on paired episodes (:func:`probability_of_improvement`): per pair,
  1 if the policy did better than the reference on the same episode (same seed), 1/2 on a tie,
  0 otherwise; averaged within each scenario, then over scenarios. This is *not* rliable's
  ``probability_of_improvement``, which is the unpaired Mann-Whitney estimate
  :func:`probability_of_improvement_unpaired`: the chance that a random episode of the policy
  beats a random, independent episode of the reference, over all cross pairs. On X = [1, 2, 3,
  4] against Y = [2, 3, 4, 5] the paired form gives 0 (Y is better on every episode) and the
  unpaired one (3 + 3/2) / 16 = 0.28. With paired seeds the paired form compares the policies on
  the same cliff, start and noise, so differences between episodes cancel; the unpaired one
  answers the question for episodes that are not shared. Both average over scenarios the same way.
* Normalised scores: ``(x - low) / (high - low)`` per scenario (random = 0, behavior = 1).
* Performance profiles: the fraction of episodes whose score exceeds each threshold.

Bootstraps take a seed: the same data give the same intervals.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable, Hashable, Mapping, Sequence
from types import ModuleType

import numpy as np

CONFIDENCE = 0.95
N_RESAMPLES = 2000

Interval = tuple[float, float]
NAN_INTERVAL: Interval = (math.nan, math.nan)


def wilson_interval(successes: int, n: int, confidence: float = CONFIDENCE) -> Interval:
    """The Wilson score interval of a success rate ``successes / n`` (``(nan, nan)`` for n = 0).

    >>> [round(v, 4) for v in wilson_interval(7, 10)]
    [0.3968, 0.8922]
    """
    if n <= 0:
        return NAN_INTERVAL
    k, n = int(successes), int(n)
    z = statistics.NormalDist().inv_cdf(0.5 + 0.5 * confidence)
    p = k / n
    denom = 2 * (n + z * z)
    center = (2 * n * p + z * z) / denom
    delta = z / denom * math.sqrt(4 * n * p * (1 - p) + z * z)
    return (0.0 if k == 0 else center - delta, 1.0 if k == n else center + delta)


def _scipy_stats() -> ModuleType:
    """``scipy.stats``, imported on first use (see the module docstring)."""
    import scipy.stats

    return scipy.stats


def seed_bootstrap_rate(
    per_seed: Sequence[Sequence[float] | np.ndarray],
    seed: int = 0,
    confidence: float = CONFIDENCE,
    n_resamples: int = N_RESAMPLES,
    paired: bool = False,
) -> Interval:
    """Percentile interval of a rate pooled over training seeds, by a two-level bootstrap.

    Each resample draws the training seeds (runs) with replacement, then episodes with
    replacement, and takes the mean over all drawn episodes. The interval so spans the spread
    between training runs as well as episode luck; a Wilson interval over the pooled episodes
    would treat five runs of 50 episodes as 250 independent tries of one policy.

    ``paired``: episode ``j`` of every run is the same episode (the benchmark's paired seeds).
    The episodes are then drawn once a resample for all the drawn runs (a crossed bootstrap),
    since the runs share their episodes' luck: five runs on the same 50 cliffs have seen 50
    cliffs, not 250. Without it each drawn run's episodes are drawn on their own (runs that
    met different episodes). With fewer than two runs it falls back to the one level of
    episodes.

    >>> seed_bootstrap_rate([[0.0] * 50, [1.0] * 50, [0.0] * 50, [1.0] * 50])
    (0.0, 1.0)
    """
    runs = [np.asarray(r, np.float64) for r in per_seed if len(r)]
    if not runs:
        return NAN_INTERVAL
    rng = np.random.default_rng(seed)
    k = len(runs)
    picks = rng.integers(0, k, (n_resamples, k)) if k > 1 else np.zeros((n_resamples, 1), int)
    if paired:
        means = _crossed_means(runs, picks, rng)
    else:
        totals = np.zeros(n_resamples)
        counts = np.zeros(n_resamples)
        for i, run in enumerate(runs):
            drawn = (picks == i).sum(axis=1)  # how often run i is drawn in each resample
            for b in np.flatnonzero(drawn):
                totals[b] += run[rng.integers(0, run.size, (drawn[b], run.size))].sum()
                counts[b] += drawn[b] * run.size
        means = totals / counts
    alpha = (1.0 - confidence) / 2.0
    low, high = np.quantile(means, [alpha, 1.0 - alpha])
    return (float(low), float(high))


def runs_rate_interval(
    per_run: Sequence[Mapping[Hashable, float]], seed: int = 0, n_resamples: int = N_RESAMPLES
) -> Interval:
    """:func:`seed_bootstrap_rate` of runs given as ``{episode: outcome}``: paired when every
    run holds the same episodes (keys: the episode's seed, or its scenario and seed), which
    are then lined up; otherwise each run's episodes are drawn on their own.

    Where every outcome is the same (all successes, or none) a percentile bootstrap has
    nothing to draw from and collapses to a point; the interval is then Wilson's over the
    distinct episodes, as for one policy on them (a team that solved all 30 cliffs has seen
    30 cliffs, however many runs solved them).
    """
    keys = [set(r) for r in per_run if r]
    paired = bool(keys) and all(k == keys[0] for k in keys)
    order = sorted(keys[0], key=repr) if paired else []
    runs = [[r[k] for k in order] if paired else list(r.values()) for r in per_run if r]
    outcomes = {float(x) for run in runs for x in run}
    if outcomes <= {0.0} or outcomes <= {1.0}:
        n = len(order) if paired else sum(len(r) for r in runs)
        return wilson_interval(n if outcomes == {1.0} else 0, n)
    return seed_bootstrap_rate(runs, seed, n_resamples=n_resamples, paired=paired)


def _crossed_means(
    runs: list[np.ndarray], picks: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """Per resample, the mean of the drawn runs (rows of ``picks``) over one draw of the
    episodes shared by all of them."""
    if len({r.size for r in runs}) != 1:
        raise ValueError("paired runs must have the same episodes (equal counts)")
    m = np.stack(runs)  # runs x episodes
    b, n = len(picks), m.shape[1]
    run_counts = np.zeros((b, len(runs)))
    np.add.at(run_counts, (np.arange(b)[:, None], picks), 1.0)
    episode_counts = np.zeros((b, n))
    np.add.at(episode_counts, (np.arange(b)[:, None], rng.integers(0, n, (b, n))), 1.0)
    return ((run_counts @ m) * episode_counts).sum(axis=1) / (picks.shape[1] * n)


def iqm(x: Sequence[float] | np.ndarray) -> float:
    """Interquartile mean: ``scipy.stats.trim_mean(x, 0.25)`` (``nan`` for no data).

    >>> iqm([1, 2, 3, 4, 5, 6, 7, 8])
    4.5
    """
    a = np.asarray(x, np.float64)
    return float(_scipy_stats().trim_mean(a, 0.25)) if a.size else math.nan


def _clean(strata: Sequence[Sequence[float] | np.ndarray]) -> list[np.ndarray]:
    out = []
    for s in strata:
        a = np.asarray(s, np.float64)
        a = a[np.isfinite(a)]
        if a.size:
            out.append(a)
    return out


def stratified_bootstrap(
    strata: Sequence[Sequence[float] | np.ndarray],
    statistic: Callable[..., np.ndarray],
    seed: int = 0,
    confidence: float = CONFIDENCE,
    n_resamples: int = N_RESAMPLES,
) -> tuple[np.ndarray, np.ndarray]:
    """Percentile interval of ``statistic(*strata, axis=-1)``, resampling each stratum alone.

    ``statistic`` must be vectorised (take an ``axis``), as ``scipy.stats.bootstrap`` wants. A
    stratum with fewer than two values has no spread to resample: with any such stratum the
    interval is ``nan``. Returns ``(low, high)`` (arrays for a vector-valued statistic).
    """
    data = [np.asarray(s, np.float64) for s in strata]
    probe = np.asarray(statistic(*data, axis=-1), np.float64)
    if not data or any(d.size < 2 for d in data):
        return np.full(probe.shape, np.nan), np.full(probe.shape, np.nan)
    res = _scipy_stats().bootstrap(
        tuple(data),
        statistic,
        n_resamples=n_resamples,
        confidence_level=confidence,
        method="percentile",
        vectorized=True,
        paired=False,
        rng=np.random.default_rng(seed),
    )
    return np.asarray(res.confidence_interval.low), np.asarray(res.confidence_interval.high)


def _pooled_iqm(*xs: np.ndarray, axis: int = -1) -> np.ndarray:
    return _scipy_stats().trim_mean(np.concatenate(xs, axis=axis), 0.25, axis=axis)


def _estimate(
    strata: Sequence[Sequence[float] | np.ndarray], statistic: Callable[..., float], seed: int
) -> tuple[float, Interval]:
    """``statistic`` of the cleaned strata and its stratified-bootstrap interval (``nan``
    and no interval without data)."""
    data = _clean(strata)
    if not data:
        return math.nan, NAN_INTERVAL
    point = float(statistic(*data))
    lo, hi = stratified_bootstrap(data, statistic, seed)
    return point, (float(lo), float(hi))


def iqm_ci(strata: Sequence[Sequence[float] | np.ndarray], seed: int = 0) -> tuple[float, Interval]:
    """The IQM of the pooled strata and its stratified-bootstrap 95% interval.

    Non-finite values are dropped; no data gives ``nan``.
    """
    return _estimate(strata, _pooled_iqm, seed)


def improvement(
    x: Sequence[float], y: Sequence[float], higher_is_better: bool = True
) -> np.ndarray:
    """Per paired episode: 1 where ``x`` beats ``y``, 0.5 on a tie, 0 where it loses.

    >>> improvement([2, 3, 4], [1, 3, 5]).tolist()
    [1.0, 0.5, 0.0]
    """
    a, b = np.asarray(x, np.float64), np.asarray(y, np.float64)
    if a.shape != b.shape:
        raise ValueError(f"paired samples differ in length: {a.shape} vs {b.shape}")
    if not higher_is_better:
        a, b = -a, -b
    return (a > b).astype(np.float64) + 0.5 * (a == b)


def _mean_of_means(*xs: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean([np.mean(x, axis=axis) for x in xs], axis=0)


def probability_of_improvement(
    pairs: Sequence[Sequence[float] | np.ndarray], seed: int = 0
) -> tuple[float, Interval]:
    """Mean over strata of the mean of :func:`improvement` values, with its 95% interval.

    ``pairs`` holds one array of per-pair values (0, 0.5, 1) per stratum (scenario).

    >>> probability_of_improvement([[1.0, 0.5, 0.0], [1.0, 1.0]])[0]
    0.75
    """
    return _estimate(pairs, _mean_of_means, seed)


def _mann_whitney(*xs: np.ndarray, axis: int = -1) -> np.ndarray:
    """Mean over strata of P(x > y) + P(x = y) / 2 over all cross pairs; ``xs`` = x1, y1, x2, ..."""
    out = []
    for x, y in zip(xs[0::2], xs[1::2]):
        a = np.moveaxis(x, axis, -1)[..., :, None]
        b = np.moveaxis(y, axis, -1)[..., None, :]
        out.append((a > b).mean(axis=(-2, -1)) + 0.5 * (a == b).mean(axis=(-2, -1)))
    return np.mean(out, axis=0)


def probability_of_improvement_unpaired(
    samples: Sequence[tuple[Sequence[float] | np.ndarray, Sequence[float] | np.ndarray]],
    seed: int = 0,
    higher_is_better: bool = True,
) -> tuple[float, Interval]:
    """rliable's probability of improvement: the Mann-Whitney estimate, averaged over strata.

    ``samples`` holds one ``(x, y)`` per stratum (scenario): the policy's values and the
    reference's, not paired. Per stratum, the fraction of the ``len(x) * len(y)`` cross pairs in
    which ``x`` does better (a tie counts 1/2), i.e. ``U / (n m)`` with ``U`` the Mann-Whitney
    statistic of ``x`` over ``y``; the interval resamples every ``x`` and ``y`` on its own.

    >>> probability_of_improvement_unpaired([([1, 2, 3, 4], [2, 3, 4, 5])])[0]
    0.28125
    """
    data: list[np.ndarray] = []
    for x, y in samples:
        a, b = (np.asarray(v, np.float64) for v in (x, y))
        a, b = a[np.isfinite(a)], b[np.isfinite(b)]
        if not (a.size and b.size):
            continue
        data += [a, b] if higher_is_better else [-a, -b]
    if not data:
        return math.nan, NAN_INTERVAL
    point = float(_mann_whitney(*data))
    lo, hi = stratified_bootstrap(data, _mann_whitney, seed)
    return point, (float(lo), float(hi))


def normalize(x: Sequence[float] | np.ndarray, low: float, high: float) -> np.ndarray:
    """``(x - low) / (high - low)``; all ``nan`` when the references coincide (no scale).

    >>> normalize([0.0, 5.0, 10.0], 0.0, 10.0).tolist()
    [0.0, 0.5, 1.0]
    """
    a = np.asarray(x, np.float64)
    span = high - low
    if not (math.isfinite(span) and abs(span) > 1e-9):
        return np.full(a.shape, np.nan)
    return (a - low) / span


def performance_profile(
    strata: Sequence[Sequence[float] | np.ndarray],
    thresholds: np.ndarray,
    seed: int = 0,
    below: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fraction of pooled values above each threshold (``below``: at or under it), with bands.

    Returns ``(fraction, low, high)``, one value per threshold; the bands are stratified
    bootstrap 95% intervals.
    """
    data = _clean(strata)
    taus = np.asarray(thresholds, np.float64)
    if not data:
        nan = np.full(taus.shape, np.nan)
        return nan, nan, nan

    def fraction(*xs: np.ndarray, axis: int = -1) -> np.ndarray:
        pooled = np.concatenate(xs, axis=axis)[..., None]
        hit = pooled <= taus if below else pooled > taus
        return np.moveaxis(hit.mean(axis=-2 if axis == -1 else axis), -1, 0)

    point = fraction(*data)
    lo, hi = stratified_bootstrap(data, fraction, seed)
    return point, lo, hi
