"""Fig. 12: the triangle traverse on the lab ramp at 30, 45 and 60 deg (section 7.1).

"The rappeller was given waypoints at each corner. After achieving a waypoint the rappeller
stopped at each corner and turned in place. This traverse required heading angles of 90 deg
for 30 cm, 0 deg for 40 cm, and -143 deg for 50 cm. For the laboratory system, the maximum
deviation from the desired path was 3.6 cm. The rappeller achieved each waypoint with a maximum
error of 3.6 cm or 7.2% (of distance traveled)."

Presets ``lab_triangle_{30,45,60}`` (fixed winches 1 m apart, 5 cm/s, 2 cm arrival tolerance,
noise-free sensors). Waypoint error is the ground-truth distance from the corner when the
controller judged it reached, in cm, in % of that leg, and in % of the 50 cm leg (3.6 cm of
the 50 cm leg is the paper's 7.2%, so the paper's % is the error over the longest leg);
deviation is the largest distance from the planned triangle.

:func:`measure` runs the episodes (no matplotlib), :func:`draw` makes the PNG, :func:`explain`
writes the rows and notes from the measurement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from baselines import Params
from eval.paper.common import (
    CONFIG_LABEL,
    CONFIGS,
    Context,
    Episode,
    FigureResult,
    compare,
    episode_row,
    path_distance,
    run_episode,
    verdict,
)

ALPHAS = (30, 45, 60)
PAPER_DEVIATION_M = 0.036
PAPER_ERROR_M = 0.036
PAPER_ERROR_PCT = 7.2


def deviation_from_corner(ep: Episode) -> float:
    """Distance (m) from the point of largest deviation to the nearest corner of the path."""
    path = ep.path
    i = int(np.argmax([path_distance(p, path) for p in ep.pos]))
    return float(min(math.dist(ep.pos[i], c) for c in path[1:]))


@dataclass
class Fig12Data:
    """The triangle traverses.

    Attributes:
        episodes: ``(alpha, config)`` -> the episode.
        rows: one :func:`episode_row` per episode, with each waypoint's error.
    """

    episodes: dict[tuple[int, str], Episode]
    rows: list[dict]


def measure(ctx: Context) -> Fig12Data:
    """Each slope, both controller configurations: deviation and waypoint errors."""
    rows, episodes = [], {}
    for alpha in ALPHAS:
        for config in CONFIGS:
            ep = run_episode(f"lab_triangle_{alpha}", config)
            episodes[(alpha, config)] = ep
            row = episode_row(ep, alpha_deg=float(alpha), preset=f"lab_triangle_{alpha}")
            for a in ep.arrivals:
                row[f"waypoint_{a['waypoint'] + 1}_error_m"] = round(a["error_m"], 5)
                row[f"waypoint_{a['waypoint'] + 1}_error_pct"] = round(a["error_pct"], 3)
            rows.append(row)
        ctx.tick("fig12")
    return Fig12Data(episodes, rows)


def draw(d: Fig12Data, out: Path) -> str:
    """The paths at each slope, both configurations."""
    from eval.paper.plot import STYLE, cliff_axes, figure, plot_path, save

    fig, axes = figure(1, len(ALPHAS), figsize=(11.5, 4.0), sharey=True)
    for ax, alpha in zip(axes, ALPHAS):
        s = d.episodes[(alpha, "paper")].scenario
        cliff_axes(ax, s)
        plot_path(ax, s)
        for config in CONFIGS:
            ep = d.episodes[(alpha, config)]
            ax.plot(ep.pos[:, 1], ep.pos[:, 0], label=CONFIG_LABEL[config], **STYLE[config])
        ax.set(xlim=(0.25, 0.75), ylim=(1.27, 0.73), title=f"α = {alpha}°")
        ax.set_aspect("equal")
        if ax is not axes[0]:
            ax.set_ylabel("")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=3)
    return save(fig, out, "fig12.png")


def explain(d: Fig12Data, png: str) -> FigureResult:
    """The side-by-side rows, notes and checks, from the measurement."""
    rows = d.rows
    paper_rows = [r for r in rows if r["config"] == "paper"]
    dev = max(r["max_deviation_m"] for r in paper_rows)
    err = max(r["max_waypoint_error_m"] or float("inf") for r in paper_rows)
    pct = max(r["max_waypoint_error_pct"] or float("inf") for r in paper_rows)
    dflt = [r for r in rows if r["config"] == "default"]
    dev_d = max(r["max_deviation_m"] for r in dflt)
    leg_dev = max(r["max_leg_deviation_m"] for r in paper_rows)
    err_d = max(r["max_waypoint_error_m"] or float("inf") for r in dflt)
    s = d.episodes[(ALPHAS[0], "paper")].scenario
    tol, r_ = s.waypoint_tolerance, s.rappeller
    min_speed = Params().min_speed_frac * r_.max_speed
    noise_free = all(not ep.scenario.noise for ep in d.episodes.values())
    at_tolerance = err <= tol
    corner = max(deviation_from_corner(d.episodes[(a, "paper")]) for a in ALPHAS)
    devs = [r["max_deviation_m"] for r in paper_rows]
    slope_spread = max(devs) - min(devs)
    return FigureResult(
        key="fig12",
        title="Fig. 12: triangle traverse at 30°, 45°, 60°",
        paper="Lab: maximum deviation from the path 3.6 cm; each waypoint reached within 3.6 cm, "
        "7.2% of the distance travelled.",
        side_by_side=[
            compare(
                "max deviation from the path",
                "3.6 cm (lab)",
                f"{100 * dev:.1f} cm (paper's controller), {100 * dev_d:.1f} cm (default)",
                f"{100 * (dev - PAPER_DEVIATION_M):+.1f} cm",
            ),
            compare(
                "max waypoint error, cm and % of the 50 cm leg (the paper's 3.6/50)",
                "3.6 cm = 7.2%",
                f"{100 * err:.1f} cm = {200 * err:.1f}% (paper's), {100 * err_d:.1f} cm (default)",
                f"{100 * (err - PAPER_ERROR_M):+.1f} cm / {200 * err - PAPER_ERROR_PCT:+.1f} "
                "points",
            ),
            compare("max waypoint error, % of its own leg", "-", f"{pct:.1f}%", ""),
            compare(
                "max distance from the leg being driven (the env's max_deviation_m)",
                "-",
                f"{100 * leg_dev:.1f} cm",
                f"the stop point up to {100 * tol:g} cm short of a corner, seen from the next leg",
            ),
        ]
        + [
            compare(
                f"α = {r['alpha_deg']:g}°: deviation / max waypoint error",
                "3.6 / 3.6 cm",
                f"{100 * r['max_deviation_m']:.1f} / "
                f"{100 * (r['max_waypoint_error_m'] or float('nan')):.1f} cm",
                "",
            )
            for r in paper_rows
        ],
        rows=rows,
        notes=[
            verdict(
                noise_free,
                "Ours is a noise-free simulation: the sensors read the exact tether angles, so "
                "the position estimate is exact",
                "The presets have sensor noise",
            )
            + verdict(
                at_tolerance,
                f" and every waypoint error is within the {100 * tol:g} cm arrival tolerance of "
                "the lab presets (the controller stops as soon as its estimate is within it, "
                f"approaching at its {100 * min_speed:g} cm/s minimum speed).",
                f"; the largest waypoint error, {100 * err:.1f} cm, exceeds the "
                f"{100 * tol:g} cm arrival tolerance.",
            )
            + " The lab's 3.6 cm also holds what the simulation lacks: gimbal friction and "
            "encoder resolution, tether sag, a real ramp's wheel slip. The paper does not give "
            "its arrival tolerance.",
            "Deviation is the distance from the planned triangle (the polyline). Its largest "
            f"value lies within {100 * corner:.1f} cm of a corner: the controller declares the "
            f"corner reached up to {100 * tol:g} cm before it, turns in place (steering at "
            f"{r_.steer_rate:g} rad/s) and heads straight for the next corner, cutting the "
            "corner.",
            f"Over the three slopes the largest deviation varies by {1000 * slope_spread:.1f} mm "
            "(paper's controller): Velocity Sync keeps the lines matched to the wheels at every "
            "slope.",
        ],
        png=png,
        checks={
            "deviation_within_lab": dev <= PAPER_DEVIATION_M,
            "waypoint_error_within_lab": err <= PAPER_ERROR_M,
            "all_reached": all(r["success"] for r in rows),
        },
        summary={
            "max_deviation_m": dev,
            "max_waypoint_error_m": err,
            "max_waypoint_error_pct_of_own_leg": pct,
            "max_waypoint_error_pct_of_50cm": 200 * err,
            "paper_max_deviation_m": PAPER_DEVIATION_M,
            "paper_max_waypoint_error_pct": PAPER_ERROR_PCT,
        },
    )


def run(ctx: Context) -> FigureResult:
    """Each slope, both controller configurations: deviation and waypoint errors."""
    d = measure(ctx)
    return explain(d, draw(d, ctx.out))
