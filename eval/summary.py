"""From ``episodes.jsonl`` rows to ``summary.json``: the benchmark's statistics.

:func:`summarize` computes, per policy and scenario and aggregated over scenarios: the success
rate with its Wilson interval (for a policy given as several training runs, a two-level
bootstrap over the runs and their episodes); the IQM of the final error (m and %) and of the
return with stratified-bootstrap intervals; the probability of improvement over the behavior
controller on paired episodes (return, final error), over ours (``behavior``) and over the
paper's as published (``behavior-paper``); the normalised score (random = 0, ``behavior`` =
1); failure counts and the paper's other metrics. :mod:`eval.report` writes them as tables.
"""

from __future__ import annotations

import math
import zlib
from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from train import stats

MEAN_METRICS = (
    "max_deviation_m", "time_s", "slack_time_s", "anchor_slip_m", "winch_energy_j",
    "peak_tension_ratio",
)  # fmt: skip
SUM_METRICS = ("tether_catches", "catches_freed")
IQM_METRICS = ("final_error_m", "final_error_pct", "return")


def bootstrap_seed(base: int, *parts: str) -> int:
    """A bootstrap seed that depends only on the run's seed and what is estimated."""
    return (base * 1_000_003 + zlib.crc32("|".join(parts).encode())) % 2**32


def _num(x: float) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None


def _interval(ci: tuple[float, float]) -> list[float | None]:
    return [_num(ci[0]), _num(ci[1])]


def _values(rows: Sequence[dict], key: str) -> np.ndarray:
    return np.array([np.nan if r[key] is None else r[key] for r in rows], np.float64)


def references(groups: Sequence[Any]) -> tuple[str | None, str | None]:
    """Labels of the normalisation references: (random, behavior), ``None`` where absent.

    The plain ``behavior`` spec is preferred over a behavior with options.
    """
    behaviors = [g.label for g in groups if g.kind == "behavior"]
    high = "behavior" if "behavior" in behaviors else (behaviors[0] if behaviors else None)
    randoms = [g.label for g in groups if g.kind == "random"]
    return (randoms[0] if randoms else None), high


def paper_reference(groups: Sequence[Any]) -> str | None:
    """Label of the paper's controller as published (``behavior-paper``), ``None`` if absent.

    The plain spec is preferred over one with options. It is a second reference for the
    probability of improvement only: normalised scores keep ``behavior`` = 1.
    """
    papers = [g.label for g in groups if g.kind == "behavior-paper"]
    return "behavior-paper" if "behavior-paper" in papers else (papers[0] if papers else None)


def summarize(
    rows: Sequence[dict],
    groups: Sequence[Any],
    scenarios: Sequence[str],
    seed: int = 0,
    distinct: Mapping[str, int] | None = None,
) -> dict[str, Any]:
    """Statistics of the benchmark (``summary.json``).

    Args:
        rows: the episodes (``episodes.jsonl`` rows).
        groups: the :class:`eval.policies.PolicyGroup` s, in report order.
        scenarios: the scenario labels, in report order.
        seed: the run's seed (bootstrap intervals are seeded from it).
        distinct: per scenario, how many distinct episodes its seeds give
            (:func:`eval.benchmark.distinct_episodes`). A scenario with fewer distinct episodes
            than seeds is *repeated*: no interval is computed over it (nor over an aggregate
            that holds it), since its repeats are not independent samples.
    """
    cells = _Cells(rows, groups, scenarios, seed, distinct)
    labels = [g.label for g in groups]
    per = {p: {s: cells.cell(p, [s], s) for s in scenarios} for p in labels}
    # One scenario: "All scenarios" is that scenario's cell (one computation, one interval).
    one = len(scenarios) == 1
    agg = {p: per[p][scenarios[0]] if one else cells.cell(p, scenarios, "all") for p in labels}
    return {
        "policies": labels,
        "members": {g.label: list(g.members) for g in groups},
        "scenarios": list(scenarios),
        "references": {
            "random": cells.low_ref,
            "behavior": cells.high_ref,
            "behavior-paper": cells.paper_ref,
        },
        "normalization": {
            s: {"random": _num(lo), "behavior": _num(hi)} for s, (lo, hi) in cells.refs.items()
        },
        "aggregate": agg,
        "per_scenario": per,
    }


class _Cells:
    """The episodes grouped by (policy group, scenario), and the statistics of a cell: one
    policy over some scenarios (one scenario, or all of them as ``where="all"``)."""

    def __init__(
        self,
        rows: Sequence[dict],
        groups: Sequence[Any],
        scenarios: Sequence[str],
        seed: int,
        distinct: Mapping[str, int] | None,
    ) -> None:
        member_of = {m: g.label for g in groups for m in g.members}
        self.by: dict[tuple[str, str], list[dict]] = {}
        for r in rows:
            self.by.setdefault((member_of[r["policy"]], r["scenario"]), []).append(r)
        self.members = {g.label: list(g.members) for g in groups}
        self.seed, self.distinct = seed, distinct
        self.low_ref, self.high_ref = references(groups)
        self.paper_ref = paper_reference(groups)
        self.n_seeds = {s: len({r["seed"] for r in rows if r["scenario"] == s}) for s in scenarios}
        self.repeated = {
            s for s in scenarios if distinct is not None and distinct[s] < self.n_seeds[s]
        }
        # normalisation references: IQM of the reference policies' returns, per scenario
        self.refs: dict[str, tuple[float, float]] = {}
        if self.low_ref and self.high_ref:
            for s in scenarios:
                lo = stats.iqm(self.values(self.low_ref, s, "return"))
                hi = stats.iqm(self.values(self.high_ref, s, "return"))
                self.refs[s] = (lo, hi)

    def values(self, label: str, s: str, key: str) -> np.ndarray:
        return _values(self.by.get((label, s), []), key)

    def solved(self, label: str, s: str) -> set[int]:
        """Seeds that more than half of the policy's runs solve."""
        wins: dict[int, list[bool]] = {}
        for r in self.by.get((label, s), []):
            wins.setdefault(r["seed"], []).append(bool(r["success"]))
        return {k for k, v in wins.items() if sum(v) > len(v) / 2}

    def normalized(self, label: str, s: str) -> np.ndarray:
        if s not in self.refs:
            return np.array([])
        return stats.normalize(self.values(label, s, "return"), *self.refs[s])

    def pairs(self, label: str, s: str, key: str, higher: bool, against: str) -> np.ndarray:
        """Paired improvements of ``label`` over ``against`` on the seeds both ran."""
        if label == against:
            return np.array([])
        ref = {r["seed"]: r[key] for r in self.by.get((against, s), [])}
        mine = [(r[key], ref[r["seed"]]) for r in self.by.get((label, s), []) if r["seed"] in ref]
        mine = [(a, b) for a, b in mine if a is not None and b is not None]
        if not mine:
            return np.array([])
        a, b = zip(*mine)
        return stats.improvement(a, b, higher_is_better=higher)

    def improvement(
        self,
        label: str,
        scen: Sequence[str],
        where: str,
        against: str | None,
        tag: tuple[str, ...],
    ) -> dict[str, Any] | None:
        """Probability that ``label`` beats ``against`` (paired and unpaired), or ``None``."""
        if against is None or label == against:
            return None
        poi = {}
        for key, higher in (("return", True), ("final_error_m", False)):
            strata = [self.pairs(label, s, key, higher, against) for s in scen]
            point, ci = stats.probability_of_improvement(
                strata, bootstrap_seed(self.seed, label, where, key, *tag)
            )
            samples = [(self.values(label, s, key), self.values(against, s, key)) for s in scen]
            u_point, u_ci = stats.probability_of_improvement_unpaired(
                samples, bootstrap_seed(self.seed, label, where, key, "unpaired", *tag), higher
            )
            poi[key] = {
                "p": _num(point),
                "ci95": _interval(ci),
                "unpaired_p": _num(u_point),
                "unpaired_ci95": _interval(u_ci),
            }
        return poi

    def success_ci(self, label: str, cell_rows: list[dict], where: str) -> Any:
        """Wilson for one policy; for a group of training runs the two-level bootstrap (runs,
        then the episodes they share: :func:`train.stats.runs_rate_interval`), which spans the
        spread between the runs and counts each episode's luck once."""
        members = self.members[label]
        wins = sum(bool(r["success"]) for r in cell_rows)
        if len(members) < 2:
            return stats.wilson_interval(wins, len(cell_rows))
        per_run = [
            {(r["scenario"], r["seed"]): float(r["success"]) for r in cell_rows if r["policy"] == m}
            for m in members
        ]
        return stats.runs_rate_interval(per_run, bootstrap_seed(self.seed, label, where, "success"))

    def cell(self, label: str, scen: Sequence[str], where: str) -> dict[str, Any]:
        """Every statistic of ``label`` over the scenarios ``scen``."""
        cell_rows = [r for s in scen for r in self.by.get((label, s), [])]
        n = len(cell_rows)
        wins = sum(bool(r["success"]) for r in cell_rows)
        out: dict[str, Any] = {
            "episodes": n,
            "runs": len(self.members[label]),
            "successes": wins,
            "success_rate": wins / n if n else None,
            "success_ci95": _interval(self.success_ci(label, cell_rows, where)),
        }
        for key in IQM_METRICS:
            strata = [self.values(label, s, key) for s in scen]
            point, ci = stats.iqm_ci(strata, bootstrap_seed(self.seed, label, where, key))
            flat = np.concatenate(strata) if strata else np.array([])
            flat = flat[np.isfinite(flat)]
            out[key] = {
                "iqm": _num(point),
                "ci95": _interval(ci),
                "mean": _num(float(flat.mean())) if flat.size else None,
                "median": _num(float(np.median(flat))) if flat.size else None,
            }
        out["normalized_score"] = None
        if self.refs:
            strata = [self.normalized(label, s) for s in scen]
            point, ci = stats.iqm_ci(strata, bootstrap_seed(self.seed, label, where, "normalized"))
            out["normalized_score"] = {"iqm": _num(point), "ci95": _interval(ci)}
        out["improvement_over_behavior"] = self.improvement(label, scen, where, self.high_ref, ())
        out["improvement_over_behavior_paper"] = self.improvement(
            label, scen, where, self.paper_ref, ("behavior-paper",)
        )
        out.update(_metrics(cell_rows))
        out["seeds"] = sum(self.n_seeds[s] for s in scen)
        d = self.distinct
        out["distinct_episodes"] = sum(d[s] for s in scen) if d is not None else None
        out["repeated"] = any(s in self.repeated for s in scen)
        if out["repeated"]:
            _drop_intervals(out)
        out["vs_behavior"] = self.vs_behavior(label, scen, where)
        return out

    def vs_behavior(self, label: str, scen: Sequence[str], where: str) -> dict[str, Any] | None:
        """The seeds only ``label`` solves and those only the controller solves (per scenario
        the seeds, in the aggregate their counts); ``None`` for the controller itself."""
        if self.high_ref is None or label == self.high_ref:
            return None
        mine = {(s, k) for s in scen for k in self.solved(label, s)}
        ref = {(s, k) for s in scen for k in self.solved(self.high_ref, s)}
        only, ref_only = mine - ref, ref - mine
        if where == "all":
            return {"only_this": len(only), "only_behavior": len(ref_only)}
        return {
            "only_this": sorted(k for _, k in only),
            "only_behavior": sorted(k for _, k in ref_only),
        }


def _metrics(cell_rows: list[dict]) -> dict[str, Any]:
    """Failure counts and the paper's other metrics of a cell's episodes."""
    n = len(cell_rows)
    failures = Counter(r["failure_reason"] or "none" for r in cell_rows)
    return {
        "failures": dict(sorted(failures.items())),
        "means": {
            k: _num(float(np.nanmean(_values(cell_rows, k)))) if n else None for k in MEAN_METRICS
        },
        "peak_tension_ratio_max": (
            _num(float(np.nanmax(_values(cell_rows, "peak_tension_ratio")))) if n else None
        ),
        "totals": {k: int(sum(r[k] for r in cell_rows)) for k in SUM_METRICS},
    }


def _drop_intervals(cell: dict[str, Any]) -> None:
    """Blank every interval of a cell (repeated episodes are not independent samples)."""
    none = [None, None]
    cell["success_ci95"] = none
    for key in IQM_METRICS:
        cell[key]["ci95"] = none
    if cell["normalized_score"]:
        cell["normalized_score"]["ci95"] = none
    for value in (cell["improvement_over_behavior"] or {}).values():
        value["ci95"] = value["unpaired_ci95"] = none


def repeated_warnings(summary: dict[str, Any]) -> list[str]:
    """One line per scenario whose seeds repeat episodes (no interval is printed for it)."""
    first = summary["policies"][0]
    out = []
    for s in summary["scenarios"]:
        c = summary["per_scenario"][first][s]
        if c["repeated"]:
            d = c["distinct_episodes"]
            out.append(
                f"`{s}` gives {d} distinct episode{'' if d == 1 else 's'} over {c['seeds']} "
                "seeds: no interval is printed over its repeated episodes"
            )
    return out
