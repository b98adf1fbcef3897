"""Fig. 10: workspace sensitivity for ninety-degree headings (section 6).

Paper: "Figure 10 shows the sensitivity for ninety degree rappeller headings relative to error
in the left tether vector. Here, sensitivity is lowest at the top (x_min) of the workspace and
increases by a factor of five near the bottom (x_max). Sensitivity varies primarily in the
x-direction."

Definition (stated, docs/design.md): the velocity error ``|V_command - V_desired| /
(|V_desired| dphi)`` with the error on the left tether, ``dphi = 1 deg``
(:mod:`eval.paper.sensitivity`). The top-to-bottom ratio compares the mean of the row at
``x = 30 m`` with the mean of the top row; the top is ``x = 5 m`` (one workspace width below the
anchors, the region Fig. 9 also uses), and the ratio for other tops is listed, since the paper
does not say where its map starts. "Varies primarily in x" is measured as the mean spread
across the slope (per row) over the spread down the slope (per column). The literal angle
definition (eq. 10) is computed for comparison.

:func:`measure` computes the maps and their ratios (no matplotlib), :func:`draw` makes the PNG,
:func:`explain` writes the rows and notes from the measurement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from eval.paper import sensitivity as sens
from eval.paper.common import Context, FigureResult, compare, verdict

HEADING = math.pi / 2
PAPER_RATIO = 5.0
TOPS = (1.0, 2.5, 5.0)


def map_row(m: np.ndarray, xs: np.ndarray, definition: str, dphi_deg: float) -> dict:
    """Bottom-row mean, top-row means and ratios, and the across/down spread of a map."""
    bottom = sens.row_mean(m, xs, sens.LENGTH)
    low = m[xs >= sens.X_TOP]
    across = float(np.mean(low.max(axis=1) - low.min(axis=1)))
    down = float(np.mean(low.max(axis=0) - low.min(axis=0)))
    row = {
        "heading_deg": math.degrees(HEADING),
        "definition": definition,
        "tether": "left",
        "dphi_deg": dphi_deg,
        "bottom_row_mean": round(bottom, 4),
        "spread_across_over_down": round(across / max(down, 1e-12), 4),
    }
    for top in TOPS:
        t = sens.row_mean(m, xs, top)
        row[f"top_row_mean_x{top:g}m"] = round(t, 4)
        row[f"ratio_bottom_over_top_x{top:g}m"] = round(bottom / t, 4)
    return row


@dataclass
class Fig10Data:
    """The 90-deg maps and their statistics.

    Attributes:
        X, Y: the grid (m), rows down the slope.
        maps: ``(definition, dphi_deg)`` -> sensitivity map.
        rows: one :func:`map_row` per map, velocity definition first.
    """

    X: np.ndarray
    Y: np.ndarray
    maps: dict[tuple[str, float], np.ndarray]
    rows: list[dict]

    def row(self, definition: str, dphi_deg: float = 1.0) -> dict:
        """The statistics of one map."""
        return next(
            r for r in self.rows if r["definition"] == definition and r["dphi_deg"] == dphi_deg
        )

    def top_row(self, definition: str = "velocity", x: float = TOPS[0]) -> np.ndarray:
        """The map's grid row nearest to ``x`` (the top of the map for ``x = 1 m``)."""
        xs = self.X[:, 0]
        return self.maps[(definition, 1.0)][int(np.argmin(np.abs(xs - x)))]


def measure(ctx: Context) -> Fig10Data:
    """The 90-deg map under both definitions and both error sizes."""
    X, Y = sens.grid(ctx.fast)
    xs = X[:, 0]
    rows, maps = [], {}
    for definition in sens.DEFINITIONS:
        for dphi_deg in (1.0, 10.0):
            m = sens.sensitivity(X, Y, HEADING, math.radians(dphi_deg), "left", definition)
            maps[(definition, dphi_deg)] = m
            rows.append(map_row(m, xs, definition, dphi_deg))
    ctx.tick("fig10")
    return Fig10Data(X, Y, maps, rows)


def draw(d: Fig10Data, out: Path) -> str:
    """The velocity-error map and the literal angle map."""
    from eval.paper.plot import figure, save

    X, Y = d.X, d.Y
    fig, axes = figure(1, 2, figsize=(7.6, 5.2), sharey=True)
    for ax, key, title, vmax in (
        (axes[0], ("velocity", 1.0), "velocity error, left tether\n(our definition)", 7.0),
        (axes[1], ("angle", 1.0), "angle of V_command, left tether\n(eq. 10 read literally)", 7.0),
    ):
        m = d.maps[key]
        cs = ax.contourf(Y, X, np.minimum(m, vmax), levels=np.linspace(0, vmax, 15), cmap="viridis")
        ln = ax.contour(Y, X, m, levels=[0.5, 1, 2, 3, 4, 5, 6], colors="w", linewidths=0.6)
        ax.clabel(ln, fontsize=6, fmt="%g")
        ax.axhline(sens.X_TOP, color="w", ls="--", lw=0.8)
        ax.set(title=title, xlabel="y across (m)")
    axes[0].invert_yaxis()
    axes[0].set_ylabel("x down the slope (m); anchors at x = 0")
    fig.colorbar(cs, ax=axes, shrink=0.85, label="sensitivity")
    return save(fig, out, "fig10.png")


def explain(d: Fig10Data, png: str) -> FigureResult:
    """The side-by-side rows, notes and checks, from the measurement."""
    primary, literal = d.row("velocity"), d.row("angle")
    coarse = d.row("velocity", 10.0)
    top = f"ratio_bottom_over_top_x{sens.X_TOP:g}m"
    ratio, ratio_lit = primary[top], literal[top]
    mainly_down = primary["spread_across_over_down"] < 1.0
    lit_across = literal["spread_across_over_down"] > 1.0
    tops = ", ".join(
        f"{primary[f'ratio_bottom_over_top_x{t:g}m']:.1f} from x = {t:g} m" for t in TOPS
    )
    first = d.top_row()
    ys = d.Y[0]
    centre_top = float(first[int(np.argmin(np.abs(ys - sens.WIDTH / 2)))])
    sides_top = float(max(first[0], first[-1]))
    return FigureResult(
        key="fig10",
        title="Fig. 10: workspace sensitivity for ninety-degree headings",
        paper="Unit velocity across the slope, error in the left tether: lowest at the top, "
        "about five times higher at the bottom of the 30 m × 5 m workspace, varying primarily "
        "in x.",
        side_by_side=[
            compare(
                f"top-to-bottom rise, velocity error (x = {sens.X_TOP:g} m to {sens.LENGTH:g} m)",
                "× 5",
                f"× {ratio:.2f}",
                f"{ratio - PAPER_RATIO:+.2f}",
            ),
            compare(
                "varies primarily in x (spread across / spread down)",
                "< 1",
                f"{primary['spread_across_over_down']:.2f}",
                verdict(mainly_down, "yes", "no"),
            ),
            compare(
                "top-to-bottom rise, literal angle definition",
                "× 5",
                f"× {ratio_lit:.2f}",
                verdict(lit_across, "varies across, not down", "varies down")
                + f" (spread ratio {literal['spread_across_over_down']:.1f})",
            ),
            compare("rise for other tops of the map", "-", tops, "depends on where the map starts"),
        ],
        rows=d.rows,
        notes=[
            "Velocity error, left tether: S = cos φ_L / sin(φ_L + φ_R) to first order; at the "
            "centre line it is 1 / (2 sin φ), which grows as the tethers close toward the bottom.",
            f"The ratio uses row means (below x = {sens.X_TOP:g} m the spread across the slope "
            f"is {primary['spread_across_over_down']:.2f} of the spread down it). From "
            f"x = {TOPS[0]:g} m the rise is larger, because near the top the centre of the "
            f"workspace reaches {centre_top:.2f} while the sides stay near {sides_top:.2f}: the "
            "paper's top is not given.",
            f"With dφ = {coarse['dphi_deg']:g}° (the lab's error) the rise from "
            f"x = {sens.X_TOP:g} m is × {coarse[top]:.2f} (× {ratio:.2f} at 1°); all values are "
            "in the rows.",
        ],
        png=png,
        checks={"ratio_at_least_3": ratio >= 3.0, "varies_mainly_down": mainly_down},
        summary={
            "ratio_bottom_over_top": ratio,
            "paper_ratio": PAPER_RATIO,
            "spread_across_over_down": primary["spread_across_over_down"],
            "literal_ratio_bottom_over_top": ratio_lit,
        },
    )


def run(ctx: Context) -> FigureResult:
    """The 90-deg map and its top-to-bottom ratio under both definitions."""
    d = measure(ctx)
    return explain(d, draw(d, ctx.out))
