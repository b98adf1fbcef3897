"""Fig. 10: workspace sensitivity for ninety-degree headings (section 6).

Paper: "Figure 10 shows the sensitivity for ninety degree rappeller headings relative to error
in the left tether vector. Here, sensitivity is lowest at the top (x_min) of the workspace and
increases by a factor of five near the bottom (x_max). Sensitivity varies primarily in the
x-direction."

Definition (stated, DESIGN.md section 8): the velocity error ``|V_command - V_desired| /
(|V_desired| dphi)`` with the error on the left tether, ``dphi = 1 deg``
(:mod:`eval.paper.sensitivity`). The top-to-bottom ratio compares the mean of the row at
``x = 30 m`` with the mean of the top row; the top is ``x = 5 m`` (one workspace width below the
anchors, the region Fig. 9 also uses), and the ratio for other tops is listed, since the paper
does not say where its map starts. "Varies primarily in x" is measured as the mean spread
across the slope (per row) over the spread down the slope (per column). The literal angle
definition (eq. 10) is computed for comparison.
"""

from __future__ import annotations

import math

import numpy as np

from eval.paper import sensitivity as sens
from eval.paper.common import Context, FigureResult, compare, figure, save

HEADING = math.pi / 2
PAPER_RATIO = 5.0
TOPS = (1.0, 2.5, 5.0)


def run(ctx: Context) -> FigureResult:
    """The 90-deg map and its top-to-bottom ratio under both definitions."""
    X, Y = sens.grid(ctx.fast)
    xs = X[:, 0]
    rows, maps = [], {}
    for definition in sens.DEFINITIONS:
        for dphi_deg in (1.0, 10.0):
            m = sens.sensitivity(X, Y, HEADING, math.radians(dphi_deg), "left", definition)
            maps[(definition, dphi_deg)] = m
            bottom = sens.row_mean(m, xs, sens.LENGTH)
            low = m[xs >= sens.X_TOP]
            across = float(np.mean(low.max(axis=1) - low.min(axis=1)))
            down = float(np.mean(low.max(axis=0) - low.min(axis=0)))
            row = {
                "heading_deg": 90.0,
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
            rows.append(row)
    ctx.tick("fig10")
    primary = rows[0]
    literal = next(r for r in rows if r["definition"] == "angle" and r["dphi_deg"] == 1.0)
    ratio = primary[f"ratio_bottom_over_top_x{sens.X_TOP:g}m"]
    ratio_lit = literal[f"ratio_bottom_over_top_x{sens.X_TOP:g}m"]

    fig, axes = figure(1, 2, figsize=(7.6, 5.2), sharey=True)
    for ax, key, title, vmax in (
        (axes[0], ("velocity", 1.0), "velocity error, left tether\n(our definition)", 7.0),
        (axes[1], ("angle", 1.0), "angle of V_command, left tether\n(eq. 10 read literally)", 7.0),
    ):
        m = maps[key]
        cs = ax.contourf(Y, X, np.minimum(m, vmax), levels=np.linspace(0, vmax, 15), cmap="viridis")
        ln = ax.contour(Y, X, m, levels=[0.5, 1, 2, 3, 4, 5, 6], colors="w", linewidths=0.6)
        ax.clabel(ln, fontsize=6, fmt="%g")
        ax.axhline(sens.X_TOP, color="w", ls="--", lw=0.8)
        ax.set(title=title, xlabel="y across (m)")
    axes[0].invert_yaxis()
    axes[0].set_ylabel("x down the slope (m); anchors at x = 0")
    fig.colorbar(cs, ax=axes, shrink=0.85, label="sensitivity")
    png = save(fig, ctx, "fig10.png")
    tops = ", ".join(
        f"{primary[f'ratio_bottom_over_top_x{t:g}m']:.1f} from x = {t:g} m" for t in TOPS
    )
    return FigureResult(
        key="fig10",
        title="Fig. 10: workspace sensitivity for ninety-degree headings",
        paper="Unit velocity across the slope, error in the left tether: lowest at the top, "
        "about five times higher at the bottom of the 30 m × 5 m workspace, varying primarily "
        "in x.",
        side_by_side=[
            compare(
                "top-to-bottom rise, velocity error (x = 5 m to 30 m)",
                "× 5",
                f"× {ratio:.2f}",
                f"{ratio - PAPER_RATIO:+.2f}",
            ),
            compare(
                "varies primarily in x (spread across / spread down)",
                "< 1",
                f"{primary['spread_across_over_down']:.2f}",
                "yes" if primary["spread_across_over_down"] < 1 else "no",
            ),
            compare(
                "top-to-bottom rise, literal angle definition",
                "× 5",
                f"× {ratio_lit:.2f}",
                f"varies across, not down (spread ratio {literal['spread_across_over_down']:.1f})",
            ),
            compare("rise for other tops of the map", "-", tops, "depends on where the map starts"),
        ],
        rows=rows,
        notes=[
            "Velocity error, left tether: S = cos φ_L / sin(φ_L + φ_R) to first order; at the "
            "centre line it is 1 / (2 sin φ), which grows as the tethers close toward the bottom.",
            "The ratio uses row means (the map hardly varies across the slope below x = 5 m). "
            "From x = 1 m the rise is larger, because near the top the centre of the workspace "
            "reaches 0.5 while the sides stay near 1: the paper's top is not given.",
            "With dφ = 10° (the lab's error) the shape is the same; the values are in the rows.",
        ],
        png=png,
        checks={
            "ratio_at_least_3": ratio >= 3.0,
            "varies_mainly_down": primary["spread_across_over_down"] < 1.0,
        },
        summary={
            "ratio_bottom_over_top": ratio,
            "paper_ratio": PAPER_RATIO,
            "spread_across_over_down": primary["spread_across_over_down"],
            "literal_ratio_bottom_over_top": ratio_lit,
        },
    )
