"""Fig. 15: crossing a change in slope, vertically and diagonally (section 7.1).

Paper: "experiments were performed where the rappeller moved across a change in cliff slope.
These experiments were repeated for a vertical motion and a diagonal motion for changes in slope
of 15, 30, and 45 deg [...]. Here, the measurements of both tether angles (phi and beta) are
required. The rappeller navigated these transitions and accuracy did not depend on the
magnitude of the change."

Presets ``slope_change_{15,30,45}`` and ``slope_change_diag_{15,30,45}``: a 30 deg lab ramp that
steepens by the change at ``x = 1.2 m``, 80 cm vertical or 89 cm diagonal traverses across it,
noise-free; a reference run without the change (30 deg throughout) is added. Accuracy is the
final error and the largest deviation; its dependence on the change is the spread (largest
minus smallest) over the three changes.

:func:`measure` runs the episodes (no matplotlib), :func:`draw` makes the PNG, :func:`explain`
writes the rows and notes from the measurement.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from eval.paper.common import (
    CONFIGS,
    Context,
    Episode,
    FigureResult,
    compare,
    episode_row,
    run_episode,
    verdict,
)

CHANGES = (0, 15, 30, 45)
MOTIONS = ("vertical", "diagonal")
INDEPENDENT_M = 0.005  # accuracy counts as independent of the change when it spreads less


@dataclass
class Fig15Data:
    """The slope-change traverses.

    Attributes:
        episodes: ``(motion, change, config)`` -> the episode (change 0: no change).
        rows: one :func:`episode_row` per episode.
    """

    episodes: dict[tuple[str, int, str], Episode]
    rows: list[dict]

    def spread(self) -> dict[tuple[str, str], tuple[float, float]]:
        """``(motion, measure)`` -> (smallest, largest) over the changes, paper's controller."""
        out = {}
        for kind in MOTIONS:
            sel = [
                r
                for r in self.rows
                if r["motion"] == kind and r["config"] == "paper" and r["slope_change_deg"] > 0
            ]
            for key in ("final_error_m", "max_deviation_m"):
                vals = [r[key] for r in sel]
                out[(kind, key)] = (min(vals), max(vals))
        return out


def measure(ctx: Context) -> Fig15Data:
    """Each change, vertical and diagonal, with the configurations."""
    rows, episodes = [], {}
    configs = ("paper",) if ctx.fast else tuple(CONFIGS)
    for kind in MOTIONS:
        prefix = "slope_change_diag" if kind == "diagonal" else "slope_change"
        for change in CHANGES:
            preset = f"{prefix}_{change or 15}"
            overrides = {"slope": ((0.0, 30.0),)} if change == 0 else None
            for config in configs:
                ep = run_episode(preset, config, overrides=overrides)
                episodes[(kind, change, config)] = ep
                rows.append(
                    episode_row(ep, preset=preset, motion=kind, slope_change_deg=float(change))
                )
        ctx.tick("fig15")
    return Fig15Data(episodes, rows)


def draw(d: Fig15Data, out: Path) -> str:
    """Paths, deviation along the line and tension across the change."""
    from eval.paper.plot import cliff_axes, figure, plot_path, save

    fig, axes = figure(1, 3, figsize=(12.5, 3.8), gridspec_kw={"width_ratios": [0.8, 1, 1]})
    colours = {0: "#7f7f7f", 15: "#1f77b4", 30: "#ff7f0e", 45: "#2ca02c"}
    s = d.episodes[("diagonal", 45, "paper")].scenario
    x_change = s.slope[1][0]
    cliff_axes(axes[0], s)
    for kind in MOTIONS:
        plot_path(axes[0], d.episodes[(kind, 45, "paper")].scenario)
        for change in CHANGES:
            ep = d.episodes[(kind, change, "paper")]
            start = np.array(ep.scenario.start)
            goal = np.array(ep.scenario.waypoints[0])
            u = (goal - start) / np.linalg.norm(goal - start)
            rel = ep.pos - start
            along = rel @ u
            lateral = rel[:, 0] * u[1] - rel[:, 1] * u[0]
            base = ep.scenario.slope[0][1]
            label = f"{base:g}° → {base + change:g}°" if change else f"{base:g}° throughout"
            style = {"color": colours[change], "lw": 1.2, "ls": "-" if kind == "vertical" else "--"}
            axes[0].plot(ep.pos[:, 1], ep.pos[:, 0], **style)
            axes[1].plot(along, 1000 * lateral, label=f"{kind}, {label}", **style)
            axes[2].plot(ep.pos[:, 0], ep.tension.max(axis=1), label=f"{kind}, {label}", **style)
    axes[0].set(xlim=(0.1, 0.9), ylim=(1.75, 0.65), title="Paths (paper's controller)")
    axes[1].set(
        xlabel="distance along the line (m)",
        ylabel="deviation from the line (mm)",
        title="Deviation along the line, per change",
        ylim=(-5, 5),
    )
    axes[1].legend(fontsize=5.8, ncol=2, loc="upper left")
    axes[0].axhline(x_change, color="#8a7f66", ls=(0, (4, 3)), lw=0.8)
    axes[2].axvline(x_change, color="#8a7f66", ls=(0, (4, 3)), lw=0.8, label="slope change")
    axes[2].set(
        xlabel="x down the slope (m)",
        ylabel="larger tether tension (N)",
        title="Tether tension across the slope change",
    )
    return save(fig, out, "fig15.png")


def explain(d: Fig15Data, png: str) -> FigureResult:
    """The side-by-side rows, notes and checks, from the measurement."""
    rows, spread = d.rows, d.spread()
    worst_spread = max(hi - lo for lo, hi in spread.values())
    independent = worst_spread < INDEPENDENT_M
    paper_rows = [r for r in rows if r["config"] == "paper"]
    tol = d.episodes[("vertical", 15, "paper")].scenario.waypoint_tolerance
    errors = [r["final_error_m"] for r in rows]
    all_reached = all(r["success"] for r in rows)

    def width(kind: str, key: str) -> float:
        lo, hi = spread[(kind, key)]
        return hi - lo

    side = (
        [
            compare(
                f"{kind}: final error over 15/30/45°",
                "independent of the change",
                f"{100 * spread[(kind, 'final_error_m')][0]:.2f}-"
                f"{100 * spread[(kind, 'final_error_m')][1]:.2f} cm",
                f"spread {1000 * width(kind, 'final_error_m'):.1f} mm",
            )
            for kind in MOTIONS
        ]
        + [
            compare(
                f"{kind}: max deviation over 15/30/45°",
                "independent of the change",
                f"{1000 * spread[(kind, 'max_deviation_m')][0]:.1f}-"
                f"{1000 * spread[(kind, 'max_deviation_m')][1]:.1f} mm",
                f"spread {1000 * width(kind, 'max_deviation_m'):.1f} mm",
            )
            for kind in MOTIONS
        ]
        + [
            compare(
                f"{r['motion']}, change {r['slope_change_deg']:g}°: error / deviation / time",
                "-",
                f"{100 * r['final_error_m']:.2f} cm / {1000 * r['max_deviation_m']:.1f} mm "
                f"/ {r['time_s']:.1f} s",
                "",
            )
            for r in paper_rows
        ]
    )
    return FigureResult(
        key="fig15",
        title="Fig. 15: change in slope",
        paper="Vertical and diagonal traverses across slope changes of 15°, 30° and 45°: the "
        "rappeller navigated every transition and accuracy did not depend on the change.",
        side_by_side=side,
        rows=rows,
        notes=[
            verdict(
                independent,
                "As in the paper, accuracy does not depend on the change",
                "Accuracy varies with the change",
            )
            + f": the largest spread over the changes is {1000 * worst_spread:.1f} mm "
            f"(independent below {1000 * INDEPENDENT_M:g} mm).",
            "Why, in the simulator: the face is unrolled into a plane and the lines lie on it "
            "(docs/physics.md), so a change in slope alters only the gravity and the wheel load "
            "along the traverse, not the tether geometry; the position from the in-plane "
            "angles stays exact and no β correction is needed. The paper's lab needed both φ "
            "and β because its gimbals measure in 3-D, where a line over a slope change bends "
            "out of the plane of the anchors.",
            f"Final errors are {100 * min(errors):.2f}-{100 * max(errors):.2f} cm against the "
            f"{100 * tol:g} cm arrival tolerance of the lab presets; "
            + verdict(all_reached, "every traverse arrived.", "not every traverse arrived."),
        ],
        png=png,
        checks={"independent_of_change": independent, "all_reached": all_reached},
        summary={"largest_spread_m": worst_spread},
    )


def run(ctx: Context) -> FigureResult:
    """Each change, vertical and diagonal, both controller configurations."""
    d = measure(ctx)
    return explain(d, draw(d, ctx.out))
