"""Fig. 9: workspace sensitivity for zero-degree headings (section 6).

Paper: "Sensitivity is lowest in the bottom middle of the workspace and highest when the
rappeller is below an anchor (y_min and y_max). [...] near the top of the workspace near the
anchors [it] becomes undefined. These areas are not shown [...]. The center of the workspace
has a sensitivity ~ 1 and increases to a maximum of 1.2 near the workspace edge."

Neither definition of :mod:`eval.paper.sensitivity` gives exactly that (docs/design.md);
we compute each, with each choice of erring tether, and report how close it comes: its value
at the centre ``(15 m, 2.5 m)``, its largest value within 0.25 m of the anchors' lines, and
whether its pattern matches: lowest in the middle third across the slope (where along ``x`` is
reported: the paper says the bottom), highest within 0.25 m of the anchors' lines. Statistics use
``x >= 5 m`` (one workspace width below the anchors, where the paper's map starts to be
readable); the maps show ``x >= 1 m``.

:func:`measure` computes the maps and their statistics (no matplotlib), :func:`draw` makes the
PNG, :func:`explain` writes the rows and notes from the measurement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from eval.paper import sensitivity as sens
from eval.paper.common import Context, FigureResult, compare, verdict

HEADING = 0.0
PAPER_CENTRE, PAPER_EDGE = 1.0, 1.2
EDGE_BAND = 0.25  # m from an anchor's line counts as "near the workspace edge"
TETHER_LABEL = {
    "left": "left tether",
    "worst": "worse of the two tethers",
    "sum": "both tethers, errors adding",
    "both": "both tethers, same error",
}
MapKey = tuple[str, str, float]  # (definition, tether, dphi in deg)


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


@dataclass
class Fig9Data:
    """The maps of Fig. 9 and their statistics.

    Attributes:
        X, Y: the grid (m), rows down the slope.
        maps: ``(definition, tether, dphi_deg)`` -> sensitivity map.
        rows: one row of :func:`stats` per map.
    """

    X: np.ndarray
    Y: np.ndarray
    maps: dict[MapKey, np.ndarray]
    rows: list[dict]

    def row(self, definition: str, tether: str, dphi_deg: float = 1.0) -> dict:
        """The statistics of one map."""
        return next(
            r
            for r in self.rows
            if (r["definition"], r["tether"], r["dphi_deg"]) == (definition, tether, dphi_deg)
        )

    def closest(self) -> dict:
        """The 1-deg map closest to the paper's centre and edge values."""
        return min(
            (r for r in self.rows if r["dphi_deg"] == 1.0),
            key=lambda r: abs(r["centre_minus_paper"]) + abs(r["edge_minus_paper"]),
        )


def measure(ctx: Context) -> Fig9Data:
    """Fig. 9's map under each definition, tether and error size, with its statistics."""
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
                        "heading_deg": math.degrees(HEADING),
                        "definition": definition,
                        "tether": tether,
                        "dphi_deg": dphi_deg,
                        **stats(m, xs, ys),
                    }
                )
    ctx.tick("fig9")
    return Fig9Data(X, Y, maps, rows)


SHOWN = (
    (("velocity", "left", 1.0), "velocity error, left tether\n(the Fig. 10 definition)"),
    (("velocity", "worst", 1.0), "velocity error,\nworse of the two tethers"),
    (("velocity", "sum", 1.0), "velocity error, both tethers\n(errors add)"),
    (("angle", "left", 1.0), "angle of V_command, left tether\n(eq. 10 read literally)"),
)


def draw(d: Fig9Data, out: Path) -> str:
    """Four of the maps, contoured."""
    from eval.paper.plot import figure, save

    X, Y = d.X, d.Y
    fig, axes = figure(1, len(SHOWN), figsize=(12.5, 5.2), sharey=True)
    levels = np.linspace(0.0, 1.5, 16)
    for ax, (key, title) in zip(axes, SHOWN):
        cs = ax.contourf(
            Y, X, np.minimum(d.maps[key], 1.5), levels=levels, cmap="viridis", extend="max"
        )
        ln = ax.contour(
            Y, X, d.maps[key], levels=[0.25, 0.5, 0.75, 1.0, 1.1, 1.2], colors="w", linewidths=0.6
        )
        ax.clabel(ln, fontsize=6, fmt="%.2f")
        ax.axhline(sens.X_TOP, color="w", ls="--", lw=0.8)
        ax.set(title=title, xlabel="y across (m)")
        ax.invert_yaxis() if ax is axes[0] else None
    axes[0].set_ylabel("x down the slope (m); anchors at x = 0")
    fig.colorbar(cs, ax=axes, shrink=0.85, label="sensitivity (clipped at 1.5)")
    return save(fig, out, "fig9.png")


def line(r: dict) -> str:
    """``centre ..., edges up to ...`` for a row."""
    return f"centre {r['centre_15m']:.2f}, edges up to {r['edge_max']:.2f}"


def label(r: dict) -> str:
    """The definition, tether and error of a row, in words."""
    return f"{r['definition']} error, {TETHER_LABEL[r['tether']]}, δφ = {r['dphi_deg']:g}°"


def _middle(r: dict) -> str:
    lo, hi = sorted((r["centre_15m"], r["bottom_middle_30m"]))
    return f"{lo:.2f}-{hi:.2f}"


def explain(d: Fig9Data, png: str) -> FigureResult:
    """The side-by-side rows, notes and checks, from the measurement."""
    best, primary = d.closest(), d.row("velocity", "left")
    worst, both = d.row("velocity", "worst"), d.row("velocity", "both")
    paper_text = "≈ 1 centre, up to 1.2 at the edges; lowest bottom middle"

    def diff(r: dict) -> str:
        return (
            f"{r['centre_minus_paper']:+.2f} / {r['edge_minus_paper']:+.2f}; pattern "
            f"{verdict(r['pattern_matches'], 'matches', 'differs')}"
        )

    side = [compare(f"closest in value: {label(best)}", paper_text, line(best), diff(best))]
    side += [
        compare(label(r), paper_text, line(r), diff(r))
        for r in d.rows
        if r["dphi_deg"] == 1.0 and r is not best
    ]
    at_left = primary["min_at_y_m"] < EDGE_BAND
    patterned = [r for r in (worst, both) if r["pattern_matches"]]
    return FigureResult(
        key="fig9",
        title="Fig. 9: workspace sensitivity for zero-degree headings",
        paper="30 m × 5 m workspace, unit velocity straight down: sensitivity ≈ 1 at the centre, "
        "up to 1.2 near the edges, lowest in the bottom middle, highest below an anchor; "
        "undefined near the anchors (not shown).",
        side_by_side=side,
        rows=d.rows,
        notes=[
            "Commanded velocity from eq. 11-14 with stationary anchors (eq. 11 = eq. 12 solved "
            "for the two tether rotation rates): u_L·V = s_L, u_R·V = s_R with s_i from the "
            "erroneous angle; see eval/paper/sensitivity.py.",
            "Differences are ours minus the paper's (centre / edge). Statistics over "
            f"x ≥ {sens.X_TOP:g} m; above it, near the anchors, the maps rise steeply as the "
            "paper says.",
            f"Closest to the paper's numbers: {label(best)} ({line(best)}), whose pattern "
            f"{verdict(best['pattern_matches'], 'matches', 'does not match')} the paper's. The "
            "velocity-error definition with the left tether (the one that reproduces Fig. 10) "
            f"gives {line(primary)}: {primary['centre_15m'] / PAPER_CENTRE:.2f} of the paper's "
            f"value at the centre, and its lowest, {primary['min']:.2f}, at "
            f"y = {primary['min_at_y_m']:g} m"
            + verdict(
                at_left,
                ", below the left anchor (an error of the left angle barely changes a left "
                "tether that is already parallel to the motion).",
                ".",
            ),
            (
                " and ".join(TETHER_LABEL[r["tether"]] for r in patterned).capitalize()
                + " maps have the paper's pattern (lowest bottom middle, highest below either "
                "anchor), "
                if patterned
                else "Neither the worse-tether nor the same-error map has the paper's pattern; "
            )
            + f"with {_middle(worst)} (worst) and {_middle(both)} (both, same error) in the "
            f"middle (x = 15 m and 30 m) instead of {PAPER_CENTRE:g}.",
        ],
        png=png,
        checks={"some_definition_pattern_matches": any(r["pattern_matches"] for r in d.rows)},
        summary={
            "closest_definition": f"{best['definition']}/{best['tether']}",
            "closest_centre": best["centre_15m"],
            "closest_edge_max": best["edge_max"],
            "velocity_left_centre": primary["centre_15m"],
            "velocity_left_edge_max": primary["edge_max"],
        },
    )


def run(ctx: Context) -> FigureResult:
    """Fig. 9's map under each definition, and how close each comes to the paper's numbers."""
    d = measure(ctx)
    return explain(d, draw(d, ctx.out))
