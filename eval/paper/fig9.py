"""Fig. 9: workspace sensitivity for zero-degree headings (section 6).

Paper: "Sensitivity is lowest in the bottom middle of the workspace and highest when the
rappeller is below an anchor (y_min and y_max). [...] near the top of the workspace near the
anchors [it] becomes undefined. These areas are not shown [...]. The center of the workspace
has a sensitivity ~ 1 and increases to a maximum of 1.2 near the workspace edge."

Neither definition of :mod:`eval.paper.sensitivity` gives exactly that (DESIGN.md section 8);
we compute each, with each choice of erring tether, and report how close it comes: its value
at the centre ``(15 m, 2.5 m)``, its largest value within 0.25 m of the anchors' lines, and
whether its pattern matches: lowest in the middle third across the slope (where along ``x`` is
reported: the paper says the bottom), highest within 0.25 m of the anchors' lines. Statistics use
``x >= 5 m`` (one workspace width below the anchors, where the paper's map starts to be
readable); the maps show ``x >= 1 m``.
"""

from __future__ import annotations

import math

import numpy as np

from eval.paper import sensitivity as sens
from eval.paper.common import Context, FigureResult, compare, figure, save

HEADING = 0.0
PAPER_CENTRE, PAPER_EDGE = 1.0, 1.2
EDGE_BAND = 0.25  # m from an anchor's line counts as "near the workspace edge"
TETHER_LABEL = {
    "left": "left tether",
    "worst": "worse of the two tethers",
    "sum": "both tethers, errors adding",
    "both": "both tethers, same error",
}


def stats(m: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> dict:
    """Centre, bottom-middle and edge values of a map, and whether the pattern matches."""
    lower = xs >= sens.X_TOP
    sub = m[lower]
    edge = (ys < EDGE_BAND) | (ys > sens.WIDTH - EDGE_BAND)
    middle = np.abs(ys - sens.WIDTH / 2) < sens.WIDTH / 6
    imin = np.unravel_index(int(np.argmin(sub)), sub.shape)
    x_min, y_min = xs[lower][imin[0]], ys[imin[1]]
    edge_max = float(sub[:, edge].max())
    lowest_middle = bool(abs(y_min - sens.WIDTH / 2) < sens.WIDTH / 6)
    highest_edges = bool(
        edge_max >= 0.95 * float(sub.max())
        and float(sub[:, middle].mean()) < float(sub[:, edge].mean())
    )
    centre = sens.value_at(m, xs, ys, 15.0, 2.5)
    return {
        "centre_15m": round(centre, 4),
        "bottom_middle_30m": round(sens.value_at(m, xs, ys, 30.0, 2.5), 4),
        "edge_max": round(edge_max, 4),
        "min": round(float(sub.min()), 4),
        "min_at_x_m": round(float(x_min), 2),
        "min_at_y_m": round(float(y_min), 2),
        "lowest_in_middle": lowest_middle,
        "highest_at_edges": highest_edges,
        "pattern_matches": lowest_middle and highest_edges,
        "centre_minus_paper": round(centre - PAPER_CENTRE, 4),
        "edge_minus_paper": round(edge_max - PAPER_EDGE, 4),
    }


def run(ctx: Context) -> FigureResult:
    """Fig. 9's map under each definition, and how close each comes to the paper's numbers."""
    X, Y = sens.grid(ctx.fast)
    xs, ys = X[:, 0], Y[0]
    rows, maps = [], {}
    for dphi_deg in (1.0, 10.0):
        for definition in sens.DEFINITIONS:
            for tether in sens.TETHERS:
                m = sens.sensitivity(X, Y, HEADING, math.radians(dphi_deg), tether, definition)
                maps[(definition, tether, dphi_deg)] = m
                rows.append(
                    {
                        "heading_deg": 0.0,
                        "definition": definition,
                        "tether": tether,
                        "dphi_deg": dphi_deg,
                        **stats(m, xs, ys),
                    }
                )
    ctx.tick("fig9")
    best = min(
        (r for r in rows if r["dphi_deg"] == 1.0),
        key=lambda r: abs(r["centre_minus_paper"]) + abs(r["edge_minus_paper"]),
    )
    primary = next(
        r
        for r in rows
        if (r["definition"], r["tether"], r["dphi_deg"]) == ("velocity", "left", 1.0)
    )

    shown = (
        (("velocity", "left", 1.0), "velocity error, left tether\n(the Fig. 10 definition)"),
        (("velocity", "worst", 1.0), "velocity error,\nworse of the two tethers"),
        (("velocity", "sum", 1.0), "velocity error, both tethers\n(errors add)"),
        (("angle", "left", 1.0), "angle of V_command, left tether\n(eq. 10 read literally)"),
    )
    fig, axes = figure(1, len(shown), figsize=(12.5, 5.2), sharey=True)
    levels = np.linspace(0.0, 1.5, 16)
    for ax, (key, title) in zip(axes, shown):
        cs = ax.contourf(
            Y, X, np.minimum(maps[key], 1.5), levels=levels, cmap="viridis", extend="max"
        )
        ln = ax.contour(
            Y, X, maps[key], levels=[0.25, 0.5, 0.75, 1.0, 1.1, 1.2], colors="w", linewidths=0.6
        )
        ax.clabel(ln, fontsize=6, fmt="%.2f")
        ax.axhline(sens.X_TOP, color="w", ls="--", lw=0.8)
        ax.set(title=title, xlabel="y across (m)")
        ax.invert_yaxis() if ax is axes[0] else None
    axes[0].set_ylabel("x down the slope (m); anchors at x = 0")
    fig.colorbar(cs, ax=axes, shrink=0.85, label="sensitivity (clipped at 1.5)")
    png = save(fig, ctx, "fig9.png")

    def line(r: dict) -> str:
        return f"centre {r['centre_15m']:.2f}, edges up to {r['edge_max']:.2f}"

    def label(r: dict) -> str:
        return f"{r['definition']} error, {TETHER_LABEL[r['tether']]}, δφ = {r['dphi_deg']:g}°"

    paper_text = "≈ 1 centre, up to 1.2 at the edges; lowest bottom middle"

    def diff(r: dict) -> str:
        return (
            f"{r['centre_minus_paper']:+.2f} / {r['edge_minus_paper']:+.2f}; pattern "
            f"{'matches' if r['pattern_matches'] else 'differs'}"
        )

    side = [compare(f"closest in value: {label(best)}", paper_text, line(best), diff(best))]
    side += [
        compare(label(r), paper_text, line(r), diff(r))
        for r in rows
        if r["dphi_deg"] == 1.0 and r is not best
    ]
    return FigureResult(
        key="fig9",
        title="Fig. 9: workspace sensitivity for zero-degree headings",
        paper="30 m × 5 m workspace, unit velocity straight down: sensitivity ≈ 1 at the centre, "
        "up to 1.2 near the edges, lowest in the bottom middle, highest below an anchor; "
        "undefined near the anchors (not shown).",
        side_by_side=side,
        rows=rows,
        notes=[
            "Commanded velocity from eq. 11-14 with stationary anchors (eq. 11 = eq. 12 solved "
            "for the two tether rotation rates): u_L·V = s_L, u_R·V = s_R with s_i from the "
            "erroneous angle; see eval/paper/sensitivity.py.",
            "Differences are ours minus the paper's (centre / edge). Statistics over x ≥ 5 m; "
            "above it, near the anchors, the maps rise steeply as the paper says.",
            f"Closest to the paper's numbers: {label(best)} ({line(best)}), a nearly uniform "
            "≈1 map whose pattern "
            f"{'matches' if best['pattern_matches'] else 'does not match'} the paper's. The "
            "velocity-error definition with the left tether (the one that reproduces Fig. 10) "
            f"gives {line(primary)}: the right value below the right anchor, half the paper's at "
            "the centre, and near 0 below the left anchor (an error of the left angle barely "
            "changes a left tether that is already parallel to the motion).",
            "Worse-of-the-two-tethers and both-tethers-same-sign maps do have the paper's "
            "pattern (lowest bottom middle, highest below either anchor), with about 0.5 (worst) "
            "or 0.1-0.2 (both) in the middle instead of 1.",
        ],
        png=png,
        checks={"some_definition_pattern_matches": any(r["pattern_matches"] for r in rows)},
        summary={
            "closest_definition": f"{best['definition']}/{best['tether']}",
            "closest_centre": best["centre_15m"],
            "closest_edge_max": best["edge_max"],
            "velocity_left_centre": primary["centre_15m"],
            "velocity_left_edge_max": primary["edge_max"],
        },
    )
