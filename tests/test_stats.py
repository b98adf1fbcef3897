"""The benchmark's statistics on data built so that the answer is known.

Each expectation is derived apart from the code under test: by hand on asymmetric data (where
the mean, a 10% and a 25% trimmed mean all differ), by ``scipy.stats.bootstrap`` called
directly with the documented settings (percentile, 95%, 2,000 resamples) on the same
resamples, or by the coverage of a known population value over many simulated data sets.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.stats

from eval.episodes import ROW_KEYS
from eval.policies import PolicyGroup
from eval.summary import summarize
from train import stats

# pooled over two strata: sorted -50, 0, 1, 2, 3, 10, 20, 1000. The 25%-trimmed mean drops two
# values at each end and averages 1, 2, 3, 10 -> 4. The mean is 986 / 8 = 123.25; a 10% trim of
# 8 values drops none (int(0.8) = 0), so it is the mean too.
STRATUM_A = [3.0, 0.0, 1000.0, 2.0]
STRATUM_B = [10.0, -50.0, 1.0, 20.0]
POOLED_IQM = 4.0
POOLED_MEAN = 123.25


def _hand_iqm(x: list[float]) -> float:
    """The mean of the middle half, for a length that is a multiple of 4 (by hand)."""
    s = sorted(x)
    q = len(s) // 4
    middle = s[q : len(s) - q]
    return sum(middle) / len(middle)


def test_pooled_iqm_on_asymmetric_data_is_the_middle_half() -> None:
    assert _hand_iqm(STRATUM_A + STRATUM_B) == POOLED_IQM
    assert np.mean(STRATUM_A + STRATUM_B) == POOLED_MEAN  # the data tell the estimators apart
    assert stats.iqm(STRATUM_A + STRATUM_B) == POOLED_IQM
    point, _ = stats.iqm_ci([STRATUM_A, STRATUM_B], seed=0)
    assert point == POOLED_IQM
    # 12 values: the middle half of 0..9 plus 100, 100 (100s trimmed) is 3, 4, 5, 6, 7, 8
    skewed = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 100, 100]
    assert stats.iqm(skewed) == pytest.approx(_hand_iqm(skewed)) == pytest.approx(5.5)


def _reference_interval(strata: list[np.ndarray], seed: int, method: str) -> tuple[float, float]:
    """scipy's own stratified bootstrap with the documented settings, on the same generator."""

    def pooled_trimmed_mean(*xs: np.ndarray, axis: int = -1) -> np.ndarray:
        return scipy.stats.trim_mean(np.concatenate(xs, axis=axis), 0.25, axis=axis)

    res = scipy.stats.bootstrap(
        tuple(strata),
        pooled_trimmed_mean,
        n_resamples=2000,
        confidence_level=0.95,
        method=method,
        vectorized=True,
        paired=False,
        rng=np.random.default_rng(seed),
    )
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def test_iqm_interval_is_scipys_95_percent_percentile_bootstrap_with_2000_resamples() -> None:
    rng = np.random.default_rng(7)
    strata = [rng.lognormal(0.0, 1.0, 16), 5.0 + rng.exponential(3.0, 12)]  # right-skewed
    _, (lo, hi) = stats.iqm_ci(strata, seed=11)
    ref_lo, ref_hi = _reference_interval(strata, 11, "percentile")
    assert (lo, hi) == pytest.approx((ref_lo, ref_hi), rel=1e-12)
    # the data are skewed enough that "basic" would be another interval, and so would 50%
    basic = _reference_interval(strata, 11, "basic")
    assert abs(basic[0] - ref_lo) > 0.05 * (ref_hi - ref_lo)
    # the width of a 95% interval, not a 50% one (about 2.9 times narrower for a normal)
    assert hi - lo == pytest.approx(ref_hi - ref_lo, rel=1e-12)


def test_probability_of_improvement_interval_is_the_same_bootstrap() -> None:
    pairs = [np.array([1.0, 1.0, 0.0, 0.5, 1.0, 0.0, 1.0, 1.0]), np.array([0.0, 1.0, 1.0, 0.0])]

    def mean_of_means(*xs: np.ndarray, axis: int = -1) -> np.ndarray:
        return (np.mean(xs[0], axis=axis) + np.mean(xs[1], axis=axis)) / 2

    p, (lo, hi) = stats.probability_of_improvement(pairs, seed=5)
    assert p == pytest.approx((5.5 / 8 + 2 / 4) / 2)
    res = scipy.stats.bootstrap(
        tuple(pairs), mean_of_means, n_resamples=2000, confidence_level=0.95,
        method="percentile", vectorized=True, paired=False, rng=np.random.default_rng(5),
    )  # fmt: skip
    assert (lo, hi) == pytest.approx(
        (res.confidence_interval.low, res.confidence_interval.high), rel=1e-12
    )


@pytest.mark.slow
def test_iqm_interval_covers_the_known_centre_about_95_percent_of_the_time() -> None:
    """For a normal population the IQM and the mean coincide: the centre is known (here 2)."""
    rng = np.random.default_rng(2024)
    n_sets, covered, widths = 200, 0, []
    for k in range(n_sets):
        strata = [rng.normal(2.0, 1.0, 20), rng.normal(2.0, 1.0, 20)]
        _, (lo, hi) = stats.iqm_ci(strata, seed=k)
        covered += lo <= 2.0 <= hi
        widths.append(hi - lo)
    # binomial(200, 0.95) lies in [181, 197] with probability > 0.998; a 50% interval covers
    # about half, an interval from the mean with the wrong spread misses more often
    assert 181 <= covered <= 197, covered
    # the IQM of 40 normal values has a standard error of about 1.1 / sqrt(40) = 0.17 (the
    # 25%-trimmed mean's efficiency is 0.84): a 95% interval is about 2 x 1.96 x 0.17 wide
    assert np.median(widths) == pytest.approx(2 * 1.96 * 1.1 / np.sqrt(40), rel=0.2)


# ----------------------------------------------------------------------------- the report
def _row(policy: str, scenario: str, seed: int, ret: float, err: float) -> dict:
    r = dict.fromkeys(ROW_KEYS, 0.0)
    r.update(policy=policy, scenario=scenario, seed=seed, success=True, failure_reason=None)
    r.update({"return": ret, "final_error_m": err, "final_error_pct": 10 * err})
    r.update(tether_catches=0, catches_freed=0)
    return r


GROUPS = [PolicyGroup(p, p, (p,)) for p in ("behavior", "random", "mine")]


def test_report_return_iqm_is_the_pooled_25_percent_trimmed_mean() -> None:
    rows = []
    for scen, values in (("a", STRATUM_A), ("b", STRATUM_B)):
        for seed, v in enumerate(values):
            rows += [_row("mine", scen, seed, v, 0.1), _row("behavior", scen, seed, 1.0, 0.1)]
            rows.append(_row("random", scen, seed, 0.0, 1.0))
    summary = summarize(rows, GROUPS, ["a", "b"], seed=0)
    agg = summary["aggregate"]["mine"]["return"]
    assert agg["iqm"] == POOLED_IQM
    assert agg["mean"] == POOLED_MEAN
    # per scenario: a = 0, 2, 3, 1000 -> mean of 2, 3; b = -50, 1, 10, 20 -> mean of 1, 10
    assert summary["per_scenario"]["mine"]["a"]["return"]["iqm"] == 2.5
    assert summary["per_scenario"]["mine"]["b"]["return"]["iqm"] == 5.5


def test_normalisation_references_are_the_iqm_not_the_mean() -> None:
    # random's returns: middle half of (-100, 0, 0, 0, 0, 0, 0, 4) is 0 (mean -12)
    # behavior's: middle half of (10, 10, 10, 10, 10, 10, 10, 90) is 10 (mean 20)
    low = [-100.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 4.0]
    high = [10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 90.0]
    rows = []
    for seed in range(8):
        rows.append(_row("random", "a", seed, low[seed], 1.0))
        rows.append(_row("behavior", "a", seed, high[seed], 0.1))
        rows.append(_row("mine", "a", seed, 6.0, 0.2))
    summary = summarize(rows, GROUPS, ["a"], seed=0)
    assert summary["normalization"]["a"] == {"random": 0.0, "behavior": 10.0}
    # (6 - 0) / (10 - 0) = 0.6 (from the means it would be (6 + 12) / (20 + 12) = 0.5625)
    assert summary["aggregate"]["mine"]["normalized_score"]["iqm"] == pytest.approx(0.6)


def test_probability_of_improvement_pairs_episodes_by_seed() -> None:
    """``mine`` beats the reference by 0.1 on every seed, but the seeds differ by much more.

    Paired by seed it wins every pair (P = 1 for the return, lower error on every pair too);
    paired any other way, or unpaired, it wins about half.
    """
    rows = []
    for scen, scale in (("a", 1.0), ("b", 3.0)):
        for seed in range(10):
            base = scale * seed  # 0, 1, ..., 9 (a) and 0, 3, ..., 27 (b)
            rows.append(_row("behavior", scen, seed, base, 1.0 + base))
            rows.append(_row("mine", scen, seed, base + 0.1, 0.9 + base))
            rows.append(_row("random", scen, seed, base - 5.0, 5.0 + base))
    # rows in an order unrelated to the seed: the report must pair by the seed, not by position
    rows = [rows[i] for i in np.random.default_rng(0).permutation(len(rows))]
    summary = summarize(rows, GROUPS, ["a", "b"], seed=0)
    poi = summary["aggregate"]["mine"]["improvement_over_behavior"]
    assert poi["return"]["p"] == 1.0
    assert poi["final_error_m"]["p"] == 1.0
    # unpaired, reported beside it: base + 0.1 beats base' in the 55 of 100 cross pairs with
    # seed >= seed', in both scenarios (and the same for the error)
    assert poi["return"]["unpaired_p"] == pytest.approx(0.55)
    assert poi["final_error_m"]["unpaired_p"] == pytest.approx(0.55)
    assert poi["return"]["unpaired_ci95"][0] < 0.55 < poi["return"]["unpaired_ci95"][1]
    # random trails by 5: it wins no pair
    assert summary["aggregate"]["random"]["improvement_over_behavior"]["return"]["p"] == 0.0


# ----------------------------------------------------------------------------- unpaired
def test_paired_and_unpaired_probability_of_improvement_differ_as_documented() -> None:
    x, y = [1.0, 2.0, 3.0, 4.0], [2.0, 3.0, 4.0, 5.0]
    # paired: x loses every pair
    assert stats.improvement(x, y).tolist() == [0.0, 0.0, 0.0, 0.0]
    # unpaired (Mann-Whitney): of the 16 cross pairs x wins 3 (3 > 2, 4 > 2, 4 > 3) and ties 3
    p, _ = stats.probability_of_improvement_unpaired([(x, y)])
    assert p == pytest.approx((3 + 0.5 * 3) / 16) == pytest.approx(0.28125)
    # scipy's Mann-Whitney U of x over y counts the same: U / (n m)
    u = scipy.stats.mannwhitneyu(x, y).statistic
    assert p == pytest.approx(u / 16)


def test_unpaired_improvement_averages_over_strata_and_has_an_interval() -> None:
    rng = np.random.default_rng(3)
    strata = [(rng.normal(0, 1, 12), rng.normal(0.5, 1, 15)), (rng.normal(1, 2, 9), [0.0] * 9)]
    expected = np.mean(
        [scipy.stats.mannwhitneyu(a, b).statistic / (len(a) * len(b)) for a, b in strata]
    )
    p, (lo, hi) = stats.probability_of_improvement_unpaired(strata, seed=1)
    assert p == pytest.approx(expected)
    assert 0.0 <= lo < p < hi <= 1.0
    # lower is better: the same as swapping the samples
    q, _ = stats.probability_of_improvement_unpaired(strata, higher_is_better=False)
    assert q == pytest.approx(1.0 - expected)
    assert stats.probability_of_improvement_unpaired(strata, seed=1) == (p, (lo, hi))


@pytest.mark.slow
def test_seed_bootstrap_rate_spans_the_spread_between_training_runs() -> None:
    """Ten runs, five that always fail and five that always succeed: every resample's mean is
    Binomial(10, 1/2) / 10, so the 95% interval is its 2.5% and 97.5% quantiles (scipy)."""
    from scipy.stats import binom

    from train.stats import seed_bootstrap_rate

    runs = [[0.0] * 50] * 5 + [[1.0] * 50] * 5
    expected = binom.ppf([0.025, 0.975], 10, 0.5) / 10
    np.testing.assert_allclose(seed_bootstrap_rate(runs, n_resamples=20000), expected)


@pytest.mark.slow
def test_seed_bootstrap_rate_of_identical_runs_is_the_binomial_interval() -> None:
    """Five identical runs of 50 episodes at 50%: only episode luck is left, so the interval is
    the normal approximation of a rate over 250 episodes, 0.5 +- 1.96 sqrt(0.25 / 250)."""
    from train.stats import seed_bootstrap_rate

    low, high = seed_bootstrap_rate([[0.0] * 25 + [1.0] * 25] * 5, n_resamples=20000)
    half = 1.96 * math.sqrt(0.25 / 250)
    assert abs(low - (0.5 - half)) < 0.015 and abs(high - (0.5 + half)) < 0.015


def test_paired_runs_share_their_episodes_luck() -> None:
    """Five identical runs on the same 50 episodes at 50% have seen 50 episodes: the interval
    is the normal approximation of a rate over 50, 0.5 +- 1.96 sqrt(0.25 / 50) (unpaired, the
    test above: over 250)."""
    from train.stats import seed_bootstrap_rate

    low, high = seed_bootstrap_rate([[0.0] * 25 + [1.0] * 25] * 5, n_resamples=20000, paired=True)
    half = 1.96 * math.sqrt(0.25 / 50)
    assert abs(low - (0.5 - half)) < 0.02 and abs(high - (0.5 + half)) < 0.02


def test_paired_bootstrap_of_constant_runs_is_the_spread_between_them() -> None:
    """Runs that always fail or always succeed: drawing episodes changes nothing, so paired or
    not the interval is that of Binomial(10, 1/2) / 10 (scipy)."""
    from scipy.stats import binom

    from train.stats import seed_bootstrap_rate

    runs = [[0.0] * 30] * 5 + [[1.0] * 30] * 5
    expected = binom.ppf([0.025, 0.975], 10, 0.5) / 10
    got = seed_bootstrap_rate(runs, n_resamples=20000, paired=True)
    np.testing.assert_allclose(got, expected)


@pytest.mark.slow
def test_paired_and_unpaired_draws_differ_as_enumerated() -> None:
    """Runs [1, 0] and [1, 1]. A mean below 1/2 needs the first run drawn twice (P 1/4).
    Paired, the two episodes drawn for both: a mean of 0 is both the second, P = 1/4 * 1/4 =
    6.25% > 2.5%, so the low end is 0. Unpaired, each copy draws its own two: 0 is four zeros,
    P = 1/4 * 1/16 = 1.6%; 1/4 is one 1 of four draws, P = 1/4 * 4/16; so P(mean <= 1/4) =
    7.8% and the low end is 1/4."""
    from train.stats import seed_bootstrap_rate

    runs = [[1.0, 0.0], [1.0, 1.0]]
    assert seed_bootstrap_rate(runs, n_resamples=40000, paired=True) == (0.0, 1.0)
    assert seed_bootstrap_rate(runs, n_resamples=40000)[0] == 0.25
    with pytest.raises(ValueError, match="same episodes"):
        seed_bootstrap_rate([[1.0, 0.0], [1.0]], paired=True)


def test_the_benchmark_pools_runs_on_their_shared_episodes() -> None:
    """The summary's interval for five identical runs on the same 50 episodes (episodes.jsonl
    rows, out of order) is the paired one: a rate over 50 episodes, 0.5 +- 0.139, not 250's
    +- 0.062. Runs that met different episodes keep the unpaired draw."""
    from types import SimpleNamespace

    from eval.summary import IQM_METRICS, MEAN_METRICS, SUM_METRICS, summarize

    members = [f"ppo:run{i}" for i in range(5)]
    group = SimpleNamespace(label="ppo:run*", members=members, kind="ppo")
    zeros = dict.fromkeys((*IQM_METRICS, *MEAN_METRICS, *SUM_METRICS), 0.0)
    rows = [
        {
            "policy": m,
            "scenario": "s",
            "seed": s,
            "success": s % 2 == 0,
            "failure_reason": None,
            **zeros,
        }  # fmt: skip
        for s in range(50)
        for m in members
    ][::-1]
    lo, hi = summarize(rows, [group], ["s"])["aggregate"]["ppo:run*"]["success_ci95"]
    half = 1.96 * math.sqrt(0.25 / 50)
    assert abs(lo - (0.5 - half)) < 0.03 and abs(hi - (0.5 + half)) < 0.03
    for r in rows:  # each run on its own seeds: 250 different episodes
        r["seed"] += 1000 * members.index(r["policy"])
    lo, hi = summarize(rows, [group], ["s"])["aggregate"]["ppo:run*"]["success_ci95"]
    assert hi - lo < 2 * 1.96 * math.sqrt(0.25 / 250) + 0.03


def test_runs_that_all_succeed_get_wilsons_interval_over_their_cliffs() -> None:
    """Five runs solving the same 30 cliffs: Wilson(30, 30) = [0.886, 1] (computed by hand:
    z^2 / (n + z^2) = 3.8415 / 33.8415 = 0.1135 below 1), not the bootstrap's point [1, 1];
    none solved: [0, 0.1135]."""
    from train.stats import runs_rate_interval

    low, high = runs_rate_interval([dict.fromkeys(range(30), 1.0)] * 5)
    assert high == 1.0 and abs(low - (1 - 3.8415 / 33.8415)) < 1e-3
    low, high = runs_rate_interval([dict.fromkeys(range(30), 0.0)] * 5)
    assert low == 0.0 and abs(high - 3.8415 / 33.8415) < 1e-3


@pytest.mark.parametrize("n", [1, 2, 3, 7, 20, 30, 100, 1001])
def test_wilson_interval_is_scipys(n: int) -> None:
    """The closed form equals ``scipy.stats.binomtest(...).proportion_ci(method="wilson")`` at
    every count (both ends and a few between for n = 1001), at 95% and at 80%."""
    for k in range(n + 1) if n <= 100 else (0, 1, 2, 333, 500, 999, 1000, 1001):
        for confidence in (0.95, 0.8):
            want = scipy.stats.binomtest(k, n).proportion_ci(confidence, method="wilson")
            lo, hi = stats.wilson_interval(k, n, confidence)
            assert lo == pytest.approx(want.low, rel=1e-12, abs=1e-15), (k, n, confidence)
            assert hi == pytest.approx(want.high, rel=1e-12, abs=1e-15), (k, n, confidence)


@pytest.mark.slow
def test_training_imports_no_scipy_stats() -> None:
    """A training run's evaluations (``train.evaluate``) need only the Wilson interval, so the
    run's start does not pay for ``scipy.stats`` (about 1.5 s)."""
    import subprocess
    import sys

    from conftest import REPO, subprocess_env

    code = "import sys, train.run, train.evaluate; print('scipy.stats' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=subprocess_env(),
                         capture_output=True, text=True, check=True)  # fmt: skip
    assert out.stdout.strip() == "False"
