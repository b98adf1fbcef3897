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
"""

from __future__ import annotations

import numpy as np

from eval.paper.common import (
    CONFIG_LABEL,
    CONFIGS,
    STYLE,
    Context,
    FigureResult,
    compare,
    episode_row,
    figure,
    run_episode,
    save,
)

ALPHAS = (30, 45, 60)
DIRECTIONS = ("vertical", "horizontal")


def run(ctx: Context) -> FigureResult:
    """Every direction and slope with both controller configurations, and without the bump."""
    rows, episodes = [], {}
    configs = ("paper",) if ctx.fast else tuple(CONFIGS)
    for direction in DIRECTIONS:
        for alpha in ALPHAS:
            preset = f"bump_{direction}_{alpha}"
            for config in configs:
                ep = run_episode(preset, config)
                flat = run_episode(preset, config, overrides={"bumps": ()})
                episodes[(direction, alpha, config)] = ep
                rows.append(
                    episode_row(
                        ep,
                        preset=preset,
                        direction=direction,
                        alpha_deg=float(alpha),
                        time_without_bump_s=round(float(flat.t[-1]), 2),
                        delay_s=round(float(ep.t[-1] - flat.t[-1]), 2),
                        max_deviation_without_bump_m=round(flat.max_deviation_m, 5),
                    )
                )
            ctx.tick("fig14")
    paper_rows = [r for r in rows if r["config"] == "paper"]

    def worst(key: str) -> dict:
        return max(paper_rows, key=lambda r: r[key])

    ranks = {key: worst(key) for key in ("delay_s", "max_deviation_m", "final_error_m")}
    by_delay = ranks["delay_s"]
    match = by_delay["direction"] == "horizontal" and by_delay["alpha_deg"] == 30.0

    fig, (a1, a2) = figure(1, 2, figsize=(11.0, 3.8), gridspec_kw={"width_ratios": [1.5, 1]})
    for direction, ls in (("vertical", "-"), ("horizontal", "--")):
        for alpha, colour in zip(ALPHAS, ("#1f77b4", "#ff7f0e", "#2ca02c")):
            ep = episodes[(direction, alpha, "paper")]
            s = ep.scenario
            start, goal = np.array(s.start), np.array(s.waypoints[0])
            along = (ep.pos - start) @ ((goal - start) / np.linalg.norm(goal - start))
            bump = np.array(s.bumps[0].center)
            at = float((bump - start) @ ((goal - start) / np.linalg.norm(goal - start)))
            a1.plot(
                ep.t, along - at, ls=ls, color=colour, lw=1.2, label=f"{direction}, α = {alpha}°"
            )
    b = episodes[("vertical", ALPHAS[0], "paper")].scenario.bumps[0]
    wheel = episodes[("vertical", ALPHAS[0], "paper")].scenario.rappeller.wheel_diameter / 2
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
        for j, config in enumerate(configs):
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
    png = save(fig, ctx, "fig14.png")

    def case(r: dict) -> str:
        return f"{r['direction']} at {r['alpha_deg']:g}°"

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
                "same" if match else "differs",
            ),
            compare(
                "worst case by max deviation",
                "horizontal at 30°",
                case(ranks["max_deviation_m"])
                + f" ({1000 * ranks['max_deviation_m']['max_deviation_m']:.1f} mm; all "
                f"{1000 * min(r['max_deviation_m'] for r in paper_rows):.1f}-"
                f"{1000 * max(r['max_deviation_m'] for r in paper_rows):.1f} mm)",
                "no discrimination",
            ),
            compare(
                "final errors",
                "-",
                f"{100 * min(r['final_error_m'] for r in paper_rows):.1f}-"
                f"{100 * max(r['final_error_m'] for r in paper_rows):.1f} cm, all reached",
                "the 2 cm tolerance",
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
            "(docs/physics.md: the load pushes back with N h / (h / tan 60° + r)); it does not "
            "deflect the rappeller sideways, so deviations from the line stay at the few mm the "
            "traverse has without the bump, and final errors at the 2 cm arrival tolerance. "
            "The bump shows as a delay: the 20 N motors stall on the face, the wheel encoders "
            "show it, Haul takes over and the winches pull the rappeller across.",
            "Across the slope (horizontal) at 30° the lines are nearly perpendicular to the "
            "motion and the load on the wheels (m g cos α) is largest, so the stall lasts "
            "longest: the paper's worst case and its explanation. Up the slope the lines pull "
            "along the motion. There the bump even shortens the traverse: on the open face the "
            "20 N motors climb at about 3 cm/s of the commanded 5 (too little difference for "
            "Haul), while on the bump's far face the load pushes the rappeller on at the full "
            "5 cm/s.",
        ],
        png=png,
        checks={"worst_case_horizontal_30_by_delay": match},
        summary={
            "worst_by_delay": case(by_delay),
            "worst_delay_s": by_delay["delay_s"],
            "worst_by_deviation": case(ranks["max_deviation_m"]),
        },
    )
