"""From ``episodes.jsonl`` rows to ``summary.json`` and the tables of ``report.md``.

:func:`summarize` computes, per policy and scenario and aggregated over scenarios: the success
rate with its Wilson interval (for a policy given as several training runs, a two-level
bootstrap over the runs and their episodes); the IQM of the final error (m and %) and of the
return with stratified-bootstrap intervals; the probability of improvement over the behavior
controller on paired episodes (return, final error), over ours (``behavior``) and over the
paper's as published (``behavior-paper``); the normalised score (random = 0, ``behavior`` =
1); failure counts and the paper's other metrics. :func:`markdown` writes the report around
the tables.
"""

from __future__ import annotations

import math
import zlib
from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from baselines.params import DEPARTURES
from train import stats

MEAN_METRICS = (
    "max_deviation_m", "time_s", "slack_time_s", "anchor_slip_m", "winch_energy_j",
    "peak_tension_ratio",
)  # fmt: skip
SUM_METRICS = ("tether_catches", "catches_freed")


def _seed(base: int, *parts: str) -> int:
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
    member_of = {m: g.label for g in groups for m in g.members}
    by: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        by.setdefault((member_of[r["policy"]], r["scenario"]), []).append(r)
    low_ref, high_ref = references(groups)
    n_seeds = {s: len({r["seed"] for r in rows if r["scenario"] == s}) for s in scenarios}
    repeated = {s for s in scenarios if distinct is not None and distinct[s] < n_seeds[s]}

    def solved(label: str, s: str) -> set[int]:
        """Seeds that more than half of the policy's runs solve."""
        wins: dict[int, list[bool]] = {}
        for r in by.get((label, s), []):
            wins.setdefault(r["seed"], []).append(bool(r["success"]))
        return {k for k, v in wins.items() if sum(v) > len(v) / 2}

    paper_ref = paper_reference(groups)

    # normalisation references: IQM of the reference policies' returns, per scenario
    refs: dict[str, tuple[float, float]] = {}
    if low_ref and high_ref:
        for s in scenarios:
            lo = stats.iqm(_values(by.get((low_ref, s), []), "return"))
            hi = stats.iqm(_values(by.get((high_ref, s), []), "return"))
            refs[s] = (lo, hi)

    def normalized(label: str, s: str) -> np.ndarray:
        if s not in refs:
            return np.array([])
        return stats.normalize(_values(by.get((label, s), []), "return"), *refs[s])

    def pairs(label: str, s: str, key: str, higher: bool, against: str) -> np.ndarray:
        if label == against:
            return np.array([])
        ref = {r["seed"]: r[key] for r in by.get((against, s), [])}
        mine = [(r[key], ref[r["seed"]]) for r in by.get((label, s), []) if r["seed"] in ref]
        mine = [(a, b) for a, b in mine if a is not None and b is not None]
        if not mine:
            return np.array([])
        a, b = zip(*mine)
        return stats.improvement(a, b, higher_is_better=higher)

    def improvement(
        label: str, scen: Sequence[str], where: str, against: str | None, tag: tuple[str, ...]
    ) -> dict[str, Any] | None:
        """Probability that ``label`` beats ``against`` (paired and unpaired), or ``None``."""
        if against is None or label == against:
            return None
        poi = {}
        for key, higher in (("return", True), ("final_error_m", False)):
            strata = [pairs(label, s, key, higher, against) for s in scen]
            point, ci = stats.probability_of_improvement(
                strata, _seed(seed, label, where, key, *tag)
            )
            samples = [
                (_values(by.get((label, s), []), key), _values(by.get((against, s), []), key))
                for s in scen
            ]
            u_point, u_ci = stats.probability_of_improvement_unpaired(
                samples, _seed(seed, label, where, key, "unpaired", *tag), higher
            )
            poi[key] = {
                "p": _num(point),
                "ci95": _interval(ci),
                "unpaired_p": _num(u_point),
                "unpaired_ci95": _interval(u_ci),
            }
        return poi

    def success_ci(label: str, cell_rows: list[dict], where: str) -> Any:
        """Wilson for one policy; for a group of training runs the two-level bootstrap (runs,
        then each run's episodes), which spans the spread between the runs."""
        members = next(g.members for g in groups if g.label == label)
        wins = sum(bool(r["success"]) for r in cell_rows)
        if len(members) < 2:
            return stats.wilson_interval(wins, len(cell_rows))
        per_run = [[float(r["success"]) for r in cell_rows if r["policy"] == m] for m in members]
        return stats.seed_bootstrap_rate(per_run, _seed(seed, label, where, "success"))

    def cell(label: str, scen: Sequence[str], where: str) -> dict[str, Any]:
        cell_rows = [r for s in scen for r in by.get((label, s), [])]
        n = len(cell_rows)
        wins = sum(bool(r["success"]) for r in cell_rows)
        out: dict[str, Any] = {
            "episodes": n,
            "runs": next(len(g.members) for g in groups if g.label == label),
            "successes": wins,
            "success_rate": wins / n if n else None,
            "success_ci95": _interval(success_ci(label, cell_rows, where)),
        }
        for key in ("final_error_m", "final_error_pct", "return"):
            strata = [_values(by.get((label, s), []), key) for s in scen]
            point, ci = stats.iqm_ci(strata, _seed(seed, label, where, key))
            flat = np.concatenate(strata) if strata else np.array([])
            flat = flat[np.isfinite(flat)]
            out[key] = {
                "iqm": _num(point),
                "ci95": _interval(ci),
                "mean": _num(float(flat.mean())) if flat.size else None,
                "median": _num(float(np.median(flat))) if flat.size else None,
            }
        if refs:
            strata = [normalized(label, s) for s in scen]
            point, ci = stats.iqm_ci(strata, _seed(seed, label, where, "normalized"))
            out["normalized_score"] = {"iqm": _num(point), "ci95": _interval(ci)}
        else:
            out["normalized_score"] = None
        out["improvement_over_behavior"] = improvement(label, scen, where, high_ref, ())
        out["improvement_over_behavior_paper"] = improvement(
            label, scen, where, paper_ref, ("behavior-paper",)
        )
        out["failures"] = dict(
            sorted(Counter(r["failure_reason"] or "none" for r in cell_rows).items())
        )
        out["means"] = {
            k: _num(float(np.nanmean(_values(cell_rows, k)))) if n else None for k in MEAN_METRICS
        }
        out["peak_tension_ratio_max"] = (
            _num(float(np.nanmax(_values(cell_rows, "peak_tension_ratio")))) if n else None
        )
        out["totals"] = {k: int(sum(r[k] for r in cell_rows)) for k in SUM_METRICS}
        out["seeds"] = sum(n_seeds[s] for s in scen)
        out["distinct_episodes"] = sum(distinct[s] for s in scen) if distinct is not None else None
        out["repeated"] = any(s in repeated for s in scen)
        if out["repeated"]:
            _drop_intervals(out)
        out["vs_behavior"] = None
        if high_ref is not None and label != high_ref:
            mine = {(s, k) for s in scen for k in solved(label, s)}
            ref = {(s, k) for s in scen for k in solved(high_ref, s)}
            only, ref_only = mine - ref, ref - mine
            one = where != "all"  # the seeds per scenario; their counts in the aggregate
            out["vs_behavior"] = {
                "only_this": sorted(k for _, k in only) if one else len(only),
                "only_behavior": sorted(k for _, k in ref_only) if one else len(ref_only),
            }
        return out

    labels = [g.label for g in groups]
    per = {p: {s: cell(p, [s], s) for s in scenarios} for p in labels}
    # One scenario: "All scenarios" is that scenario's cell (one computation, one interval).
    one = len(scenarios) == 1
    agg = {p: per[p][scenarios[0]] if one else cell(p, scenarios, "all") for p in labels}
    return {
        "policies": labels,
        "members": {g.label: list(g.members) for g in groups},
        "scenarios": list(scenarios),
        "references": {"random": low_ref, "behavior": high_ref, "behavior-paper": paper_ref},
        "normalization": {
            s: {"random": _num(lo), "behavior": _num(hi)} for s, (lo, hi) in refs.items()
        },
        "aggregate": agg,
        "per_scenario": per,
    }


def _drop_intervals(cell: dict[str, Any]) -> None:
    """Blank every interval of a cell (repeated episodes are not independent samples)."""
    none = [None, None]
    cell["success_ci95"] = none
    for key in ("final_error_m", "final_error_pct", "return"):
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


# ----------------------------------------------------------------------------- markdown
def _f(x: float | None, digits: int = 3) -> str:
    if x is None or not math.isfinite(x):
        return "–"
    if abs(x) < 1e-9:  # rounding noise of an exact 0 (e.g. a reference's own score)
        return "0"
    return f"{x:.{digits}g}" if abs(x) < 10**digits else f"{x:.0f}"


def _ci(value: float | None, ci: Sequence[float | None], digits: int = 3) -> str:
    if value is None:
        return "–"
    if ci[0] is None:
        return _f(value, digits)
    return f"{_f(value, digits)} [{_f(ci[0], digits)}, {_f(ci[1], digits)}]"


def _pct(value: float | None, ci: Sequence[float | None]) -> str:
    if value is None:
        return "–"
    lo, hi = ci
    if lo is None:
        return f"{100 * value:.0f}%"
    return f"{100 * value:.0f}% [{100 * lo:.0f}, {100 * hi:.0f}]"


def _stat_row(c: dict[str, Any]) -> list[str]:
    norm = c["normalized_score"]
    poi = c["improvement_over_behavior"]
    paper = c.get("improvement_over_behavior_paper")
    return [
        str(c["episodes"]) + (f" ({c['runs']} runs)" if c["runs"] > 1 else ""),
        _pct(c["success_rate"], c["success_ci95"]),
        _ci(c["final_error_m"]["iqm"], c["final_error_m"]["ci95"]),
        _f(c["final_error_pct"]["iqm"]),
        _ci(c["return"]["iqm"], c["return"]["ci95"]),
        _ci(norm["iqm"], norm["ci95"], 2) if norm else "–",
        _ci(poi["return"]["p"], poi["return"]["ci95"], 2) if poi else "–",
        _ci(poi["final_error_m"]["p"], poi["final_error_m"]["ci95"], 2) if poi else "–",
        _f(poi["return"]["unpaired_p"], 2) if poi else "–",
        _ci(paper["return"]["p"], paper["return"]["ci95"], 2) if paper else "–",
        _ci(paper["final_error_m"]["p"], paper["final_error_m"]["ci95"], 2) if paper else "–",
    ]


STAT_HEAD = [
    "episodes", "success [95% CI]", "final error m, IQM [95% CI]", "final error %, IQM",
    "return, IQM [95% CI]", "normalised score, IQM [95% CI]", "P(return > behavior)",
    "P(error < behavior)", "P(return > behavior), unpaired", "P(return > behavior-paper)",
    "P(error < behavior-paper)",
]  # fmt: skip


def table(head: Sequence[str], body: Sequence[Sequence[str]]) -> str:
    """A GitHub markdown table."""
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in body]
    return "\n".join(lines)


def aggregate_table(summary: dict[str, Any]) -> str:
    """Per policy, over all scenarios (the README's table)."""
    body = [[f"`{p}`", *_stat_row(summary["aggregate"][p])] for p in summary["policies"]]
    return table(["policy", *STAT_HEAD], body)


def scenario_table(summary: dict[str, Any]) -> str:
    """Per scenario and policy."""
    body = []
    for s in summary["scenarios"]:
        for p in summary["policies"]:
            body.append([f"`{s}`", f"`{p}`", *_stat_row(summary["per_scenario"][p][s])])
    return table(["scenario", "policy", *STAT_HEAD], body)


def metrics_table(summary: dict[str, Any]) -> str:
    """The paper's other metrics per scenario and policy (means unless said)."""
    head = [
        "scenario", "policy", "max deviation m", "peak tension / F_max (max)", "slack s",
        "anchor slip m", "catches / freed (total)", "winch energy J", "time s", "failures",
    ]  # fmt: skip
    body = []
    for s in summary["scenarios"]:
        for p in summary["policies"]:
            c = summary["per_scenario"][p][s]
            m, t = c["means"], c["totals"]
            fails = ", ".join(f"{k} {v}" for k, v in c["failures"].items() if k != "none") or "–"
            body.append([
                f"`{s}`", f"`{p}`", _f(m["max_deviation_m"]),
                f"{_f(m['peak_tension_ratio'])} ({_f(c['peak_tension_ratio_max'])})",
                _f(m["slack_time_s"]), _f(m["anchor_slip_m"]),
                f"{t['tether_catches']} / {t['catches_freed']}", _f(m["winch_energy_j"]),
                _f(m["time_s"]), fails,
            ])  # fmt: skip
    return table(head, body)


def _seed_list(seeds: Sequence[int], base: int) -> str:
    return ", ".join(f"+{k - base}" for k in seeds) if seeds else "–"


def family_table(summary: dict[str, Any], base_seed: int) -> str:
    """Per family (scenario) and policy: distinct episodes, success, final error, failures, and
    the seeds (as offsets from the run's seed) the policy solves and the controller does not,
    and the reverse."""
    head = [
        "family", "policy", "distinct episodes / seeds", "success [95% CI]",
        "final error m, IQM [95% CI]", "failures", "solved only by it", "solved only by behavior",
    ]  # fmt: skip
    body = []
    for s in summary["scenarios"]:
        for p in summary["policies"]:
            c = summary["per_scenario"][p][s]
            fails = ", ".join(f"{k} {v}" for k, v in c["failures"].items() if k != "none") or "–"
            vs = c["vs_behavior"]
            d = c["distinct_episodes"]
            body.append([
                f"`{s}`", f"`{p}`", f"{'?' if d is None else d} / {c['seeds']}",
                _pct(c["success_rate"], c["success_ci95"]),
                _ci(c["final_error_m"]["iqm"], c["final_error_m"]["ci95"]), fails,
                _seed_list(vs["only_this"], base_seed) if vs else "–",
                _seed_list(vs["only_behavior"], base_seed) if vs else "–",
            ])  # fmt: skip
    return table(head, body)


RETURN_NOTE = (
    "Success and final error lead; the return is secondary. The return adds shaped terms "
    "(progress, tension, slack, time, failure): a policy that fails early stops paying the "
    "per-step costs and can out-score one that works to the end of the budget and times out "
    "near the goal, so a higher return does not mean the task was done more often."
)


def controller_notes(summary: dict[str, Any]) -> list[str]:
    """What the report says about the two controllers: ``behavior``'s departures from
    ``behavior-paper`` and, when both ran, how they compare in this run.

    Args:
        summary: :func:`summarize`'s output.
    """
    agg = summary["aggregate"]
    ours, paper = summary["references"]["behavior"], summary["references"].get("behavior-paper")
    if ours is None:
        return []
    notes = [
        f"`{ours}` is our reconstruction of the paper's controller; it departs from the paper's "
        "as published (`behavior-paper`, `baselines.params.PAPER`) in: "
        + "; ".join(name for name, _ in DEPARTURES)
        + ". Each departure's own effect (turned off alone, same suite and seeds): "
        "`python scripts/ablation.py` (docs/ablation.md). Normalised scores keep "
        f"`{ours}` = 1."
    ]
    if paper is None:
        return notes
    a, b = agg[ours], agg[paper]
    poi = a["improvement_over_behavior_paper"]
    if a["success_rate"] is None or b["success_rate"] is None:
        return notes
    verdict = (
        "more" if a["success_rate"] > b["success_rate"]
        else "fewer" if a["success_rate"] < b["success_rate"] else "as many"
    )  # fmt: skip
    notes.append(
        f"In this run `{ours}` succeeded in {100 * a['success_rate']:.0f}% of its episodes "
        f"(final error IQM {_f(a['final_error_m']['iqm'])} m), `{paper}` in "
        f"{100 * b['success_rate']:.0f}% ({_f(b['final_error_m']['iqm'])} m): the departures "
        f"give {verdict} successes; on paired episodes `{ours}` has the lower final error with "
        f"probability {_f(poi['final_error_m']['p'], 2)}."
    )
    return notes


METHOD = """\
- **Paired episodes.** Episode *i* of a scenario resets with seed `{seed} + i` for every policy:
  the same cliff, start, waypoints and sensor noise. Rows: `episodes.jsonl`.
- **Success rate**: Wilson score 95% interval (`scipy.stats.binomtest(...).proportion_ci`); for a
  policy given as several training runs, a two-level bootstrap (runs, then each run's episodes).
- **IQM**: the interquartile mean, `scipy.stats.trim_mean(x, 0.25)`; its 95% interval is a
  stratified percentile bootstrap (`scipy.stats.bootstrap`, {resamples} resamples, each scenario
  resampled on its own: rliable's method). For a policy with several training runs, every run
  meets every episode and the bootstrap resamples the pooled (run, episode) pairs, so the
  interval spans training seeds too.
- **Probability of improvement** over `{high}`: on each paired episode 1 if the policy did
  better (higher return / lower final error), 1/2 on a tie, 0 otherwise; averaged per
  scenario, then over scenarios; stratified bootstrap interval. This paired estimate is not
  rliable's `probability_of_improvement`, which is the unpaired Mann-Whitney estimate (every
  episode of the policy against every episode of `{high}`); that one is reported beside it
  (`unpaired`; `summary.json` also holds its interval and the one for the final error). The
  paired one is the estimator for these data: both policies met the same seeds, so comparing
  them episode by episode cancels what makes one episode harder than another (the cliff, the
  start, the noise), which the unpaired one counts as a difference between the policies. They
  can differ much: on returns X = 1, 2, 3, 4 against Y = 2, 3, 4, 5 on the same four seeds,
  paired 0 (Y better on every episode), unpaired 0.28.
- **Normalised score**: `(return - R_random) / (R_behavior - R_random)`, with `R` the IQM
  return of `{low}` and `{high}` in the same scenario (so they score 0 and 1 there). The
  paper's controller as published (`behavior-paper`) is not a reference of this scale: it is
  scored on it like any other policy, and compared with by its own probability of improvement
  (`P(... behavior-paper)`).
- Final error is the distance from the rappeller to the last waypoint at the end, in m and in
  % of the planned path length (the paper's "% of distance travelled"). A time-out counts as a
  failure (`timeout`). Every metric is ground truth, never a sensor reading.
- `–`: not defined (the reference policy is not in the run, or fewer than two episodes).
"""


def markdown(
    summary: dict[str, Any],
    meta: dict[str, Any],
    plots: Sequence[tuple[str, str]],
    videos: Sequence[tuple[str, str, int, str]],
    sections: Sequence[tuple[str, str]] = (),
) -> str:
    """The whole ``report.md``.

    Args:
        summary: :func:`summarize`'s output.
        meta: ``command``, ``seed``, ``episodes``, timing (``wall_s``, ``run_episodes``,
            ``episodes_per_s``, ``steps_per_s``, ``workers``, ``resumed``), ``notes``.
        plots: ``(title, relative png path)``.
        videos: ``(policy, scenario, seed, relative path)``.
        sections: ``(title, markdown)`` placed after *All scenarios* (the radio's tables).
    """
    low, high = summary["references"]["random"], summary["references"]["behavior"]
    t = meta["timing"]
    n_total = sum(summary["aggregate"][p]["episodes"] for p in summary["policies"])
    run = (
        f"{n_total} episodes ({len(summary['policies'])} policies x "
        f"{len(summary['scenarios'])} scenarios x {meta['episodes']} seeds"
        + (
            ", several training runs pooled"
            if any(len(m) > 1 for m in summary["members"].values())
            else ""
        )
        + ")."
    )
    if t.get("run_episodes"):
        speed = (
            f" This invocation ran {t['run_episodes']} of them in {t['wall_s']:.1f} s on "
            f"{t['workers']} worker{'s' if t['workers'] != 1 else ''}: "
            f"**{t['episodes_per_s']:.2f} episodes/s** ({t['steps_per_s']:.0f} env steps/s)"
        )
        speed += (
            f"; {t['resumed']} came from an earlier, interrupted run." if t.get("resumed") else "."
        )
    else:
        speed = " All episodes were already on disk; only the report was rebuilt."
    out = [
        "# cliffbot benchmark",
        "",
        f"`{meta['command']}`",
        "",
        run + speed + f" Total time {t['total_s']:.1f} s (episodes, statistics, plots, videos).",
        "",
        "## All scenarios",
        "",
        aggregate_table(summary),
        "",
        *[line for title, body in sections for line in (f"## {title}", "", body, "")],
        "## Per scenario",
        "",
        scenario_table(summary),
        "",
        RETURN_NOTE,
        "",
        "## Per family: failures and the seeds each policy alone solves",
        "",
        f"Seeds as offsets from {meta['seed']}. A seed counts as solved by a policy with "
        "several training runs when more than half of them solve it.",
        "",
        family_table(summary, meta["seed"]),
        "",
        "## The paper's metrics",
        "",
        metrics_table(summary),
        "",
    ]
    warnings = repeated_warnings(summary)
    if warnings:
        out[6:6] = [f"**Warning:** {w}." for w in warnings] + [""]
    notes = [*meta.get("notes", []), *controller_notes(summary)]
    if notes:
        out += ["Notes:", ""] + [f"- {n}" for n in notes] + [""]
    if plots:
        out += ["## Plots", ""]
        for title, path in plots:
            out += [f"### {title}", "", f"![{title}]({path})", ""]
    if videos:
        out += ["## Videos", ""]
        for policy, scenario, seed, path in videos:
            out.append(f"- `{policy}` on `{scenario}`, seed {seed}: [{path}]({path})")
        out.append("")
    out += [
        "## Method",
        "",
        METHOD.format(
            seed=meta["seed"],
            resamples=stats.N_RESAMPLES,
            low=low or "random",
            high=high or "behavior",
        ),
    ]
    return "\n".join(out)
