"""The tables of ``report.md`` from ``summary.json`` (:func:`eval.summary.summarize`), and
:func:`markdown`, the report around them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from baselines.params import DEPARTURES
from eval.summary import repeated_warnings
from train import stats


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
        summary: :func:`eval.summary.summarize`'s output.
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
        summary: :func:`eval.summary.summarize`'s output.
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
