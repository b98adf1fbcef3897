"""Fig. 14: straight motion over an obstacle, vertically and horizontally, at 30/45/60 deg.

Paper (section 7.1): "The rappeller was commanded to move in a straight line motion over an
obstacle with a height that is 40% of the wheel diameter. The obstacle was a regular trapezoid
in cross section with sides at 60 deg to the base. [...] the rappeller performs well in motion
up the cliff because the tethers are more directly assisting the rappeller motion. The largest
error occurs during horizontal motion at smaller slopes (30 deg). In this case the rappeller
receives little help from the tethers."

Presets ``bump_{vertical,horizontal}_{30,45,60}``: 8 cm trapezoid, 60 deg faces, 50 cm (up)
or 60 cm (across) traverses on the lab ramp, noise-free. For each we report the final error,
the largest deviation from the line, the time, and the *delay*: the time over the same traverse
without the bump. The paper does not say which error it compares; we rank the cases by each
measure.

:func:`measure` runs the episodes (no matplotlib), :func:`draw` makes the PNG, :func:`explain`
writes the rows and notes from the measurement.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from eval.paper.common import (
    CONFIG_LABEL,
    CONFIGS,
    Context,
    Episode,
    FigureResult,
    compare,
    episode_row,
    run_episode,
    verdict,
)

ALPHAS = (30, 45, 60)
DIRECTIONS = ("vertical", "horizontal")
PAPER_WORST = ("horizontal", 30.0)


def along_line(ep: Episode) -> np.ndarray:
    """Distance (m) of each recorded position along the line from start to goal."""
    start, goal = np.array(ep.scenario.start), np.array(ep.scenario.waypoints[0])
    return (ep.pos - start) @ ((goal - start) / np.linalg.norm(goal - start))


def cruise_speed(ep: Episode) -> float:
    """Median speed (m/s) along the line over the middle half of the traverse."""
    v = np.diff(along_line(ep)) / np.diff(ep.t)
    n = len(v)
    return float(np.median(v[n // 4 : max(3 * n // 4, n // 4 + 1)]))


def top_speed(ep: Episode) -> float:
    """Largest speed (m/s) along the line over a step."""
    return float(np.max(np.diff(along_line(ep)) / np.diff(ep.t)))


@dataclass
class Fig14Data:
    """The bump crossings and the same traverses without the bump.

    Attributes:
        configs: controller configurations run.
        episodes: ``(direction, alpha, config)`` -> the episode over the bump.
        flat: the same key -> the episode without the bump.
    """

    configs: tuple[str, ...]
    episodes: dict[tuple[str, int, str], Episode]
    flat: dict[tuple[str, int, str], Episode]

    def rows(self) -> list[dict]:
        """One row per episode over the bump, with the delay and the flat run's numbers."""
        out = []
        for (direction, alpha, config), ep in self.episodes.items():
            flat = self.flat[(direction, alpha, config)]
            out.append(
                episode_row(
                    ep,
                    preset=ep.scenario.name,
                    direction=direction,
                    alpha_deg=float(alpha),
                    time_without_bump_s=round(float(flat.t[-1]), 2),
                    delay_s=round(float(ep.t[-1] - flat.t[-1]), 2),
                    max_deviation_without_bump_m=round(flat.max_deviation_m, 5),
                )
            )
        return out


def measure(ctx: Context) -> Fig14Data:
    """Every direction and slope with the configurations, over the bump and without it."""
    episodes, flat = {}, {}
    configs = ("paper",) if ctx.fast else tuple(CONFIGS)
    for direction in DIRECTIONS:
        for alpha in ALPHAS:
            preset = f"bump_{direction}_{alpha}"
            for config in configs:
                episodes[(direction, alpha, config)] = run_episode(preset, config)
                flat[(direction, alpha, config)] = run_episode(
                    preset, config, overrides={"bumps": ()}
                )
            ctx.tick("fig14")
    return Fig14Data(configs, episodes, flat)


def draw(d: Fig14Data, rows: list[dict], out: Path) -> str:
    """Progress over the bump against time, and the delays."""
    from eval.paper.plot import STYLE, figure, save

    fig, (a1, a2) = figure(1, 2, figsize=(11.0, 3.8), gridspec_kw={"width_ratios": [1.5, 1]})
    for direction, ls in (("vertical", "-"), ("horizontal", "--")):
        for alpha, colour in zip(ALPHAS, ("#1f77b4", "#ff7f0e", "#2ca02c")):
            ep = d.episodes[(direction, alpha, "paper")]
            s = ep.scenario
            start, goal = np.array(s.start), np.array(s.waypoints[0])
            bump = np.array(s.bumps[0].center)
            at = float((bump - start) @ ((goal - start) / np.linalg.norm(goal - start)))
            a1.plot(
                ep.t,
                along_line(ep) - at,
                ls=ls,
                color=colour,
                lw=1.2,
                label=f"{direction}, α = {alpha}°",
            )
    s0 = d.episodes[("vertical", ALPHAS[0], "paper")].scenario
    b, wheel = s0.bumps[0], s0.rappeller.wheel_diameter / 2
    reach = b.top / 2 + b.height / np.tan(np.radians(b.face_deg)) + wheel
    a1.axhspan(-reach, reach, color="#eee", zorder=0, label="wheels on the bump")
    a1.set(
        xlabel="time (s)",
        ylabel="distance along the line from the bump (m)",
        title="Progress over the bump (paper's controller)",
    )
    a1.legend(fontsize=6.5, ncol=2)
    xs = np.arange(len(ALPHAS))
    for k, direction in enumerate(DIRECTIONS):
        for j, config in enumerate(d.configs):
            vals = [
                next(
                    r["delay_s"]
                    for r in rows
                    if r["direction"] == direction and r["alpha_deg"] == a and r["config"] == config
                )
                for a in ALPHAS
            ]
            a2.bar(
                xs + (2 * k + j - 1.5) * 0.2,
                vals,
                0.2,
                color=STYLE[config]["color"],
                alpha=1.0 if direction == "horizontal" else 0.45,
                label=f"{direction}, {CONFIG_LABEL[config].split(' (')[0]}",
            )
    a2.axhline(0, color="k", lw=0.6)
    a2.set_xticks(xs, [f"{a}°" for a in ALPHAS])
    a2.set(
        xlabel="slope α",
        ylabel="delay over the same traverse without the bump (s)",
        title="Delay caused by the bump",
    )
    a2.legend(fontsize=6)
    return save(fig, out, "fig14.png")


def case(r: dict) -> str:
    """``"horizontal at 30°"`` for a row."""
    return f"{r['direction']} at {r['alpha_deg']:g}°"


def explain(d: Fig14Data, rows: list[dict], png: str) -> FigureResult:
    """The side-by-side rows, notes and checks, from the measurement."""
    paper_rows = [r for r in rows if r["config"] == "paper"]

    def worst(key: str) -> dict:
        return max(paper_rows, key=lambda r: r[key])

    def is_paper_worst(r: dict) -> bool:
        return (r["direction"], r["alpha_deg"]) == PAPER_WORST

    ranks = {key: worst(key) for key in ("delay_s", "max_deviation_m", "final_error_m")}
    by_delay, by_dev = ranks["delay_s"], ranks["max_deviation_m"]
    match = is_paper_worst(by_delay)
    s0 = d.episodes[("vertical", ALPHAS[0], "paper")].scenario
    tol, motor = s0.waypoint_tolerance, s0.rappeller.motor_force
    v_cmd, face = s0.rappeller.max_speed, s0.bumps[0].face_deg
    devs = [1000 * r["max_deviation_m"] for r in paper_rows]
    bump_effect_mm = 1000 * max(
        abs(r["max_deviation_m"] - r["max_deviation_without_bump_m"]) for r in paper_rows
    )
    errors = [r["final_error_m"] for r in paper_rows]
    all_reached = all(r["success"] for r in rows)
    within_tol = max(r["final_error_m"] for r in rows) <= tol
    up = [r for r in paper_rows if r["direction"] == "vertical"]
    climb = [cruise_speed(d.flat[("vertical", a, "paper")]) for a in ALPHAS]
    over = [top_speed(d.episodes[("vertical", a, "paper")]) for a in ALPHAS]
    haul = max(r["haul_share"] for r in paper_rows)
    shorter = all(r["delay_s"] < 0 for r in up)
    up_note = (
        "Up the slope the lines pull along the motion. There the bump even shortens the "
        f"traverse (delays {min(r['delay_s'] for r in up):+.1f} to "
        f"{max(r['delay_s'] for r in up):+.1f} s): on the open face the {motor:g} N motors "
        f"climb at {100 * min(climb):.1f}-{100 * max(climb):.1f} cm/s of the commanded "
        f"{100 * v_cmd:g} (median over the middle of the traverse without the bump), while "
        f"over the bump the rappeller reaches {100 * min(over):.1f}-{100 * max(over):.1f} cm/s "
        "as the load on its far face pushes it on."
        if shorter
        else "Up the slope the lines pull along the motion; the bump delays the vertical "
        f"traverses by {min(r['delay_s'] for r in up):+.1f} to "
        f"{max(r['delay_s'] for r in up):+.1f} s."
    )
    return FigureResult(
        key="fig14",
        title="Fig. 14: rappeller over an obstacle",
        paper="Vertical motion performs well (the tethers assist); the largest error occurs "
        "for horizontal motion at the smallest slope (30°).",
        side_by_side=[
            compare(
                "worst case by delay",
                "horizontal at 30°",
                case(by_delay) + f" (+{by_delay['delay_s']:.1f} s)",
                verdict(match, "same", "differs"),
            ),
            compare(
                "worst case by max deviation",
                "horizontal at 30°",
                case(by_dev) + f" ({1000 * by_dev['max_deviation_m']:.1f} mm; all "
                f"{min(devs):.1f}-{max(devs):.1f} mm)",
                verdict(
                    is_paper_worst(by_dev),
                    "same",
                    f"no discrimination: the bump changes the deviation by at most "
                    f"{bump_effect_mm:.1f} mm",
                ),
            ),
            compare(
                "final errors",
                "-",
                f"{100 * min(errors):.1f}-{100 * max(errors):.1f} cm, "
                + verdict(
                    all_reached,
                    "all reached",
                    f"{sum(not r['success'] for r in rows)} of {len(rows)} not reached",
                ),
                verdict(
                    within_tol,
                    f"within the {100 * tol:g} cm tolerance",
                    f"over the {100 * tol:g} cm tolerance",
                ),
            ),
        ]
        + [
            compare(
                f"{case(r)}: delay / deviation",
                "-",
                f"{r['delay_s']:+.1f} s / {1000 * r['max_deviation_m']:.1f} mm",
                "",
            )
            for r in paper_rows
        ],
        rows=rows,
        notes=[
            "In the simulator the bump resists the wheels along its crossing direction only "
            f"(docs/physics.md: the load pushes back with N h / (h / tan {face:g}° + r)); it "
            "does not deflect the rappeller sideways: the largest deviation from the line "
            f"changes by at most {bump_effect_mm:.1f} mm from the traverse without the bump, "
            f"and final errors are {100 * min(errors):.1f}-{100 * max(errors):.1f} cm against the "
            f"{100 * tol:g} cm arrival tolerance. The bump shows as a delay: the {motor:g} N "
            "motors stall on the face, the wheel encoders show it, Haul takes over (up to "
            f"{100 * haul:.0f}% of the steps) and the winches pull the rappeller across.",
            (
                "Across the slope (horizontal) at 30° the lines are nearly perpendicular to the "
                "motion and the load on the wheels (m g cos α) is largest, so the stall lasts "
                "longest: the paper's worst case and its explanation. "
                if match
                else f"The longest delay is {case(by_delay)}, not the paper's horizontal at 30°: "
                "which slope delays a horizontal traverse most depends on how the wheels "
                "brake on the bump's far face (docs/physics.md, Fig. 14), which the paper does "
                "not give; that a horizontal traverse is the worst case, as the paper says, "
                "is the check. "
            )
            + up_note,
        ],
        png=png,
        checks={
            "worst_case_horizontal_by_delay": by_delay["direction"] == "horizontal",
            "all_reached": all_reached,
            "final_error_within_tolerance": within_tol,
        },
        summary={
            "worst_by_delay": case(by_delay),
            "worst_delay_s": by_delay["delay_s"],
            "worst_by_deviation": case(by_dev),
        },
    )


def run(ctx: Context) -> FigureResult:
    """Every direction and slope with both controller configurations, and without the bump."""
    d = measure(ctx)
    rows = d.rows()
    return explain(d, rows, draw(d, rows, ctx.out))
