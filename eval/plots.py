"""The benchmark's figures (matplotlib, Agg backend), written as PNG files.

* :func:`trajectories`: each policy's path over the cliff for a few seeds per scenario, the
  planned path solid (the paper's Fig. 12 style), rocks, slope changes and anchors drawn.
* :func:`tensions`: both tethers' tension over time against ``F_max`` (Fig. 4 style).
* :func:`intervals`: point estimates and 95% intervals of the aggregate scores (rliable style).
* :func:`profiles`: performance profiles (fraction of episodes past each threshold) with bands.
* :func:`strips`: every episode's final error per scenario and policy, IQM marked.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from train import stats  # noqa: E402

DPI = 110
FAIL_MARK = {"success": "o", "timeout": "s"}  # anything else (a failure): "X"


DASHES = ((0, (5, 2)), (0, (1, 1.5)), (0, (6, 2, 1, 2)), (0, (3, 1, 1, 1, 1, 1)), "-")


def colors(policies: Sequence[str]) -> dict[str, Any]:
    """A fixed colour per policy, in report order."""
    cmap = plt.get_cmap("tab10")
    return {p: cmap(i % 10) for i, p in enumerate(policies)}


def line_style(policies: Sequence[str], background: Sequence[str] = ()) -> dict[str, dict]:
    """Colour, dash pattern, width and transparency per policy; ``background`` ones faint."""
    col = colors(policies)
    out = {}
    for i, p in enumerate(policies):
        faint = p in background
        out[p] = {
            "color": col[p],
            "ls": "-" if faint else DASHES[i % len(DASHES)],
            "lw": 0.8 if faint else 1.5,
            "alpha": 0.5 if faint else 0.95,
            "zorder": 3 if faint else 4 + (len(policies) - i) * 0.01,
        }
    return out


def _short(label: str, width: int = 28) -> str:
    return label if len(label) <= width else "…" + label[-(width - 1) :]


def scenario_name(label: str) -> str:
    """A scenario's label for a figure: a YAML file's stem (``heldout_mars_ledge``), else as is."""
    return Path(label).stem if label.endswith((".yaml", ".yml")) else label


def _save(fig: Any, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return path


def _end_marker(track: dict[str, Any]) -> str:
    if track["success"]:
        return "o"
    return FAIL_MARK.get(track["failure_reason"] or "timeout", "X")


def _cliff(ax: Any, g: dict[str, Any]) -> None:
    """The cliff of one episode in the (y across, x down) plane, edge at the top."""
    w, length = g["width"], g["length"]
    ax.axhspan(min(g["anchor_x"], 0.0) - 0.3, 0.0, color="#e9e4d8", zorder=0)  # the plateau
    ax.axhline(0.0, color="#8a7f66", lw=1.2, zorder=1)
    for i, (x0, deg) in enumerate(g["slope"]):
        if i:
            ax.axhline(x0, color="#8a7f66", lw=0.8, ls=(0, (4, 3)), zorder=1)
        ax.annotate(
            f"{deg:.0f}°", (0.0, x0), xytext=(3, -3), textcoords="offset points",
            xycoords=("axes fraction", "data"), va="top", ha="left", fontsize=7, color="#6b614c",
        )  # fmt: skip
    for y in (0.0, w):  # the anchors' lines down the face
        ax.axvline(y, color="#b9b09a", lw=0.6, ls=":", zorder=1)
    for poly in g["rocks"]:
        xy = np.array(poly)
        ax.fill(xy[:, 1], xy[:, 0], color="#7d7468", zorder=2)
    for poly in g["unsafe"]:
        xy = np.array(poly)
        ax.fill(xy[:, 1], xy[:, 0], facecolor="none", edgecolor="#c0392b", hatch="///", zorder=2)
    ax.set_xlim(-0.08 * w, 1.08 * w)
    ax.set_ylim(min(length, g.get("_xmax", length)), min(g["anchor_x"], 0.0) - 0.3)


def trajectories(
    tracks: Sequence[dict[str, Any]],
    policies: Sequence[str],
    scenarios: Sequence[str],
    path: Path,
    seeds_per_scenario: int = 3,
    background: Sequence[str] = (),
) -> Path | None:
    """Paths of every policy on the first seeds of each scenario (one panel per cliff)."""
    if not tracks:
        return None
    sty = line_style(policies, background)
    grid: dict[str, dict[int, list[dict]]] = {}
    for t in tracks:
        grid.setdefault(t["scenario"], {}).setdefault(t["seed"], []).append(t)
    rows = [s for s in scenarios if s in grid]
    ncols = min(seeds_per_scenario, max(len(v) for v in grid.values()))
    fig, axes = plt.subplots(
        len(rows), ncols, figsize=(3.3 * ncols, 3.3 * len(rows)), squeeze=False
    )
    for i, s in enumerate(rows):
        seeds = sorted(grid[s])[:ncols]
        for j in range(ncols):
            ax = axes[i][j]
            if j >= len(seeds):
                ax.axis("off")
                continue
            episodes = sorted(grid[s][seeds[j]], key=lambda t: policies.index(t["policy"]))
            g = dict(episodes[0])
            xs = [x for t in episodes for x in t["x"]]
            g["_xmax"] = max(max(xs), max(p[0] for p in g["waypoints"])) * 1.1 + 0.1
            _cliff(ax, g)
            plan = np.array([g["start"], *g["waypoints"]])
            ax.plot(plan[:, 1], plan[:, 0], "-", color="k", lw=1.6, zorder=3, label="planned")
            ax.plot(plan[1:, 1], plan[1:, 0], "*", color="k", ms=8, zorder=6)
            ax.plot(plan[0, 1], plan[0, 0], "D", color="k", ms=4, zorder=6)
            for t in episodes:
                st = sty[t["policy"]]
                c = st["color"]
                ax.plot(t["y"], t["x"], label=_short(t["policy"]), **st)
                ax.plot(
                    t["y"][-1], t["x"][-1], _end_marker(t), color=c, ms=6, mfc="white", zorder=5
                )
                a0 = t["anchors"][0]
                ax.plot([a0[1], a0[3]], [a0[0], a0[2]], "^", color="#444", ms=6, zorder=5)
                a1 = t["anchors"][-1]
                if max(abs(a - b) for a, b in zip(a0, a1)) > 0.02:  # the anchors moved
                    ax.plot([a1[1], a1[3]], [a1[0], a1[2]], "^", color=c, ms=5, mfc="none")
            ax.set_aspect("equal", adjustable="box")
            ax.set_title(f"{_short(scenario_name(s), 32)}  seed {seeds[j]}", fontsize=8)
            ax.tick_params(labelsize=7)
            if j == 0:
                ax.set_ylabel("x down the slope (m)", fontsize=8)
            if i == len(rows) - 1:
                ax.set_xlabel("y across (m)", fontsize=8)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=min(5, len(labels)), fontsize=8,
               bbox_to_anchor=(0.5, 1.0), frameon=False)  # fmt: skip
    fig.suptitle(
        "Paths over the cliff (planned: solid; end: o success, □ time-out, X failure; ▲ anchors)",
        fontsize=9, y=1.02,
    )  # fmt: skip
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    return _save(fig, path)


def tensions(
    tracks: Sequence[dict[str, Any]],
    policies: Sequence[str],
    scenarios: Sequence[str],
    path: Path,
    background: Sequence[str] = (),
) -> Path | None:
    """Tether tensions over time on each scenario's first recorded seed (Fig. 4 style)."""
    if not tracks:
        return None
    sty = line_style(policies, background)
    first: dict[str, int] = {}
    for t in tracks:
        first[t["scenario"]] = min(first.get(t["scenario"], t["seed"]), t["seed"])
    rows = [s for s in scenarios if s in first]
    ncols = min(2, len(rows))
    nrows = math.ceil(len(rows) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(5.2 * ncols, 2.8 * nrows), squeeze=False)
    for k, s in enumerate(rows):
        ax = axes[k // ncols][k % ncols]
        episodes = [t for t in tracks if t["scenario"] == s and t["seed"] == first[s]]
        episodes.sort(key=lambda t: policies.index(t["policy"]))
        f_max = episodes[0]["f_max"]
        top = f_max
        for t in episodes:
            time = np.arange(len(t["t_l"])) * t["dt"]
            st = dict(sty[t["policy"]])
            st.pop("ls")
            ax.plot(time, t["t_l"], "-", label=_short(t["policy"]), **st)
            ax.plot(time, t["t_r"], ":", **st)
            top = max(top, max(t["t_l"]), max(t["t_r"]))
        ax.axhline(f_max, color="#c0392b", ls="--", lw=1.0)
        ax.text(0.0, f_max, " F_max", color="#c0392b", fontsize=7, va="bottom")
        ax.set_ylim(0, top * 1.08)
        ax.set_title(f"{_short(scenario_name(s), 40)}  seed {first[s]}", fontsize=8)
        ax.set_xlabel("time (s)", fontsize=8)
        ax.set_ylabel("tension (N)", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.25)
    for k in range(len(rows), nrows * ncols):
        axes[k // ncols][k % ncols].axis("off")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=min(5, len(labels)), fontsize=8,
               bbox_to_anchor=(0.5, 1.0), frameon=False)  # fmt: skip
    fig.suptitle("Tether tension (left: solid, right: dotted)", fontsize=9, y=1.03)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    return _save(fig, path)


MAX_LOG_TICKS = 4


def log_ticks(lo: float, hi: float) -> list[float]:
    """At most :data:`MAX_LOG_TICKS` ticks in ``[lo, hi]`` (``0 < lo <= hi``): 1-2-5 steps,
    else decades (every k-th if there are many); on a short range the ends (two digits) too."""
    decades = range(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1)
    inside: list[float] = []
    for subs in ((1.0, 2.0, 5.0), (1.0,)):
        inside = [m * 10.0**d for d in decades for m in subs if lo <= m * 10.0**d <= hi]
        if len(inside) <= MAX_LOG_TICKS:
            break
    if len(inside) > MAX_LOG_TICKS:
        inside = inside[:: math.ceil(len(inside) / MAX_LOG_TICKS)]
    if len(inside) < 2:  # a short range: its ends too, where they clear the tick inside
        span = math.log10(hi / lo) if hi > lo else 1.0
        for end in (float(f"{lo:.2g}"), float(f"{hi:.2g}")):
            if all(abs(math.log10(end / t)) > 0.2 * span for t in inside):
                inside.append(end)
    return sorted(set(inside))


def log_axis(ax: Any, values: Sequence[float]) -> None:
    """A log x-axis over ``values``, labelled with :func:`log_ticks` in plain numbers.

    Matplotlib's default labels minor ticks (``2x10^0``, ``3x10^0``, ...) on short ranges,
    where they collide; here there are no minor labels.
    """
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullFormatter

    ax.set_xscale("log")
    finite = [v for v in values if v > 0 and math.isfinite(v)]
    if not finite:
        return
    lo, hi = min(finite), max(finite)
    ticks = log_ticks(lo / 1.1, hi * 1.1)
    ax.set_xlim(min(lo, *ticks) / 1.15, max(hi, *ticks) * 1.15)
    ax.xaxis.set_major_locator(FixedLocator(ticks))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.xaxis.set_minor_formatter(NullFormatter())


def intervals(summary: dict[str, Any], path: Path) -> Path:
    """Aggregate scores with 95% intervals, one panel per score, one row per policy."""
    return _save(intervals_figure(summary), path)


def intervals_figure(summary: dict[str, Any]) -> Any:
    """The figure of :func:`intervals` (not saved)."""
    policies = summary["policies"]
    col = colors(policies)
    agg = summary["aggregate"]
    refs = summary["references"]
    panels = [("success rate", "success"), ("final error (% of path), IQM", "final_error_pct")]
    if refs["random"] and refs["behavior"]:
        panels.append(("normalised score, IQM", "normalized_score"))
    if refs["behavior"]:
        panels.append(("P(return > behavior)", "improvement"))

    def get(c: dict[str, Any], key: str) -> tuple[Any, Any]:
        if key == "success":
            return c["success_rate"], c["success_ci95"]
        if key == "improvement":
            poi = c["improvement_over_behavior"]
            return (poi["return"]["p"], poi["return"]["ci95"]) if poi else (None, None)
        return c[key]["iqm"], c[key]["ci95"]

    fig, axes = plt.subplots(
        1, len(panels), figsize=(3.0 * len(panels), 0.45 * len(policies) + 1.0), squeeze=False
    )
    for ax, (title, key) in zip(axes[0], panels):
        shown: list[float] = []
        for i, p in enumerate(policies):
            value, ci = get(agg[p], key)
            if value is None:
                continue
            shown += [value, *(c for c in ci if c is not None)]
            y = len(policies) - 1 - i
            if ci[0] is not None:
                ax.plot(
                    [ci[0], ci[1]], [y, y], color=col[p], lw=6, alpha=0.45, solid_capstyle="butt"
                )
            ax.plot([value], [y], "|", color=col[p], ms=14, mew=2.5)
        if "error" in title:
            log_axis(ax, shown)
        if "P(" in title:
            ax.axvline(0.5, color="#888", ls=":", lw=1)
        if "normalised" in title:
            for v in (0.0, 1.0):
                ax.axvline(v, color="#888", ls=":", lw=1)
        ax.set_title(title, fontsize=9)
        ax.set_yticks(range(len(policies)))
        ax.set_yticklabels(
            [_short(p) for p in reversed(policies)] if ax is axes[0][0] else [], fontsize=8
        )
        ax.set_ylim(-0.6, len(policies) - 0.4)
        ax.tick_params(axis="x", labelsize=7)
        ax.grid(axis="x", alpha=0.25)
    fig.suptitle(
        "All scenarios: point estimate and 95% interval (stratified bootstrap / Wilson)", fontsize=9
    )
    fig.tight_layout()
    return fig


def _profile_panel(
    ax: Any, curves: dict[str, tuple], taus: np.ndarray, col: dict, log: bool
) -> None:
    for p, (frac, lo, hi) in curves.items():
        ax.plot(taus, frac, color=col[p], lw=1.6, label=_short(p))
        if np.all(np.isfinite(lo)):
            ax.fill_between(taus, lo, hi, color=col[p], alpha=0.18, lw=0)
    if log:
        ax.set_xscale("log")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.25)
    ax.tick_params(labelsize=7)


def profiles(rows: Sequence[dict], summary: dict[str, Any], path: Path, seed: int = 0) -> Path:
    """Performance profiles over all episodes: final error, and the normalised score."""
    policies = summary["policies"]
    col = colors(policies)
    member_of = {m: p for p, ms in summary["members"].items() for m in ms}
    by: dict[str, dict[str, list[dict]]] = {}
    for r in rows:
        by.setdefault(member_of[r["policy"]], {}).setdefault(r["scenario"], []).append(r)
    scen = summary["scenarios"]
    errs = [r["final_error_pct"] for r in rows if r["final_error_pct"] is not None]
    lo_e = max(min([e for e in errs if e > 0], default=0.1), 1e-2)
    taus_e = np.geomspace(lo_e, max(max(errs, default=100.0), lo_e * 10), 120)
    norm = summary["normalization"]
    panels = 2 if norm else 1
    fig, axes = plt.subplots(1, panels, figsize=(4.6 * panels, 3.4), squeeze=False)
    curves = {}
    for p in policies:
        strata = [[r["final_error_pct"] for r in by.get(p, {}).get(s, [])] for s in scen]
        strata = [np.array([np.nan if v is None else v for v in st], float) for st in strata if st]
        curves[p] = stats.performance_profile(strata, taus_e, seed, below=True)
    _profile_panel(axes[0][0], curves, taus_e, col, log=True)
    axes[0][0].set_xlabel("final error τ (% of the planned path)", fontsize=8)
    axes[0][0].set_ylabel("fraction of episodes with error ≤ τ", fontsize=8)
    if norm:
        curves = {}
        all_scores = []
        for p in policies:
            strata = []
            for s in scen:
                if s not in norm:
                    continue
                ret = np.array([r["return"] for r in by.get(p, {}).get(s, [])], float)
                strata.append(
                    stats.normalize(ret, norm[s]["random"] or 0.0, norm[s]["behavior"] or 0.0)
                )
            curves[p] = strata
            all_scores += [v for st in strata for v in st if math.isfinite(v)]
        lo = max(min(min(all_scores, default=-0.5), -0.25), -2.0)  # past -2 all look alike
        hi = min(max(max(all_scores, default=1.5), 1.25), 3.0)
        taus_n = np.linspace(lo, hi, 120)
        curves = {p: stats.performance_profile(st, taus_n, seed) for p, st in curves.items()}
        _profile_panel(axes[0][1], curves, taus_n, col, log=False)
        for v in (0.0, 1.0):
            axes[0][1].axvline(v, color="#888", ls=":", lw=1)
        axes[0][1].set_xlabel("normalised score τ (random 0, behavior 1)", fontsize=8)
        axes[0][1].set_ylabel("fraction of episodes with score > τ", fontsize=8)
    axes[0][0].legend(fontsize=7, loc="best")
    fig.suptitle(
        "Performance profiles, all scenarios (bands: 95% stratified bootstrap)", fontsize=9
    )
    fig.tight_layout()
    return _save(fig, path)


def strips(rows: Sequence[dict], summary: dict[str, Any], path: Path) -> Path:
    """Every episode's final error, per scenario (panel) and policy (column); IQM as a bar."""
    policies = summary["policies"]
    col = colors(policies)
    member_of = {m: p for p, ms in summary["members"].items() for m in ms}
    scen = summary["scenarios"]
    ncols = min(3, len(scen))
    nrows = math.ceil(len(scen) / ncols)
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(max(3.2, 0.75 * len(policies) + 1.2) * ncols, 3.2 * nrows),
        squeeze=False,
    )
    rng = np.random.default_rng(0)  # jitter only; fixed for identical figures
    for k, s in enumerate(scen):
        ax = axes[k // ncols][k % ncols]
        for i, p in enumerate(policies):
            cell = [r for r in rows if r["scenario"] == s and member_of[r["policy"]] == p]
            err = np.array(
                [
                    np.nan if r["final_error_m"] is None else max(r["final_error_m"], 1e-3)
                    for r in cell
                ]
            )
            ok = np.array([bool(r["success"]) for r in cell], bool)
            x = i + rng.uniform(-0.28, 0.28, len(cell))
            ax.scatter(x[ok], err[ok], s=12, color=col[p], alpha=0.75, lw=0)
            ax.scatter(
                x[~ok], err[~ok], s=14, facecolors="none", edgecolors=col[p], alpha=0.75, lw=0.9
            )
            value = summary["per_scenario"][p][s]["final_error_m"]["iqm"]
            if value is not None:
                ax.plot([i - 0.38, i + 0.38], [max(value, 1e-3)] * 2, color="k", lw=1.6)
        ax.set_yscale("log")
        ax.set_xticks(range(len(policies)))
        ax.set_xticklabels([_short(p, 16) for p in policies], rotation=30, ha="right", fontsize=7)
        ax.set_title(_short(scenario_name(s), 40), fontsize=8)
        ax.set_ylabel("final error (m)", fontsize=8)
        ax.tick_params(axis="y", labelsize=7)
        ax.grid(axis="y", alpha=0.25, which="both")
    for k in range(len(scen), nrows * ncols):
        axes[k // ncols][k % ncols].axis("off")
    fig.suptitle(
        "Final error of every episode (filled: success, hollow: not; bar: IQM)", fontsize=9
    )
    fig.tight_layout()
    return _save(fig, path)
