"""Static tether tension (section 3.3) and the quasi-static claim (section 4.1).

1. **Static tension.** A rappeller hanging at rest below the anchors' midpoint holds
   ``m g sin(alpha) / (2 cos(phi))`` in each tether. We build a frictionless hanging rappeller
   (wheel traction, lateral and rolling friction all 0, so the tethers alone hold it) at
   several slopes ``alpha`` and tether angles ``phi``, start it 2 mm off equilibrium, let the
   simulator settle for 30 s with the winches stopped, and compare the mean tension with the
   closed form at the settled position; off-centre points are compared with the exact
   two-tether balance (:func:`cliffbot_env.geometry.static_tensions`).
2. **Quasi-static claim** ("dynamic forces created by rappeller motion have been shown to be
   less than 2% of static tether tension"). *Dynamic tension* is defined as the tension during
   Velocity-Sync motion minus the static tension at the same place and time. The wheels'
   traction is switched off (``traction_mu = lateral_mu = rolling_mu = 0``): with traction
   the wheels carry an unknown share of the load and the static split between tethers and
   wheels is indeterminate; without it the static tensions are fixed by the position. The
   paper notes the coordination holds "even if the rappeller is on a frictionless cliff": the
   wheel encoders then read the commanded speed and Velocity Sync moves the rappeller by the
   winches. The paper's controller runs the lab triangle (Fig. 12) at 30, 45, 60 deg and the
   field cliff at 70 deg, noise off.

:func:`measure` runs both (no matplotlib), :func:`draw` makes the PNG, :func:`explain` writes
the rows and notes from the measurement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cliffbot_env import geometry
from cliffbot_env.scenario import Rappeller, Scenario
from cliffbot_env.sim import CONTROL_DT, Sim
from eval.paper.common import (
    WHEELS_OFF,
    Context,
    FigureResult,
    compare,
    run_episode,
    verdict,
)

IDLE = (0.0,) * 8
WIDTH = 1.0  # m, the lab's anchor spacing
SETTLE_S = 30.0  # s at rest before the tension is read...
OFFSET_M = 0.002  # ...starting with the tethers this much short of equilibrium
CRUISE_DV = 0.002  # m/s: a step whose velocity changed less than this is calm...
STEADY_STEPS = 10  # ...and one that follows 10 calm steps (1 s) is steady motion
BOUND_PCT = 2.0  # the paper's bound on dynamic over static tension


@dataclass
class Trace:
    """One Velocity-Sync run of the quasi-static test, per step after the first record.

    Attributes:
        t: time (s); tension, static: true and static tensions (N), (n, 2); pct: the larger
        tether's dynamic share (%); accel: the rappeller's acceleration over each step
        (m/s^2).
    """

    t: np.ndarray
    tension: np.ndarray
    static: np.ndarray
    pct: np.ndarray
    accel: np.ndarray


def hanging(alpha_deg: float, x: float, y: float, width: float = WIDTH) -> Scenario:
    """A frictionless rappeller at ``(x, y)`` below fixed winches at ``(0, 0)``, ``(0, w)``."""
    return Scenario(
        name="hanging",
        slope=((0.0, alpha_deg),),
        width=width,
        anchor_x=0.0,
        length=max(2.5, x + 1.0),
        start=(x, y),
        waypoints=((x, y),),
        rappeller=Rappeller(**WHEELS_OFF),
        substeps=10,
    )


def settle(s: Scenario, seconds: float = SETTLE_S) -> Sim:
    """The simulator after ``seconds`` at rest, started ``OFFSET_M`` short of equilibrium."""
    sim = Sim(s)
    sim.set_tether_lengths(*(length - OFFSET_M for length in sim.length))
    for _ in range(round(seconds / CONTROL_DT)):
        sim.step(*IDLE)
    return sim


def static_rows(ctx: Context) -> list[dict]:
    """Settled tension against the closed forms over a grid of slopes and tether angles."""
    alphas = (30.0, 60.0) if ctx.fast else (30.0, 45.0, 60.0, 70.0)
    phis = (30.0, 60.0) if ctx.fast else (10.0, 30.0, 45.0, 60.0, 75.0)
    rows = []
    for alpha in alphas:
        for phi in phis:
            sim = settle(hanging(alpha, 0.5 * WIDTH / math.tan(math.radians(phi)), 0.5 * WIDTH))
            px, py = sim.pos
            phi_now = math.atan2(py, px)
            m, g = sim.scenario.rappeller.mass, sim.scenario.gravity
            want = geometry.static_tension_midpoint(m, g, math.radians(alpha), phi_now)
            got = 0.5 * (sim.tension[0] + sim.tension[1])
            rows.append(
                {
                    "case": "midpoint",
                    "alpha_deg": alpha,
                    "phi_deg": round(math.degrees(phi_now), 3),
                    "x_m": round(px, 4),
                    "y_m": round(py, 4),
                    "closed_form_n": round(want, 3),
                    "sim_n": round(got, 3),
                    "rel_error_pct": float(f"{100 * (got / want - 1):.3g}"),
                }
            )
        ctx.tick("static tension")
    for alpha in alphas[:2]:
        sim = settle(hanging(alpha, 1.0, 0.25 * WIDTH))
        px, py = sim.pos
        phi_l, phi_r = geometry.tether_angles(px, py, WIDTH)
        m, g = sim.scenario.rappeller.mass, sim.scenario.gravity
        f_l, f_r = geometry.static_tensions(m, g, math.radians(alpha), phi_l, phi_r)
        for side, want, got in (("left", f_l, sim.tension[0]), ("right", f_r, sim.tension[1])):
            rows.append(
                {
                    "case": f"off-centre, {side}",
                    "alpha_deg": alpha,
                    "phi_deg": round(math.degrees(phi_l if side == "left" else phi_r), 3),
                    "x_m": round(px, 4),
                    "y_m": round(py, 4),
                    "closed_form_n": round(want, 3),
                    "sim_n": round(got, 3),
                    "rel_error_pct": float(f"{100 * (got / want - 1):.3g}"),
                }
            )
    return rows


def dynamic_rows(ctx: Context) -> tuple[list[dict], dict[str, Trace]]:
    """Dynamic over static tension along Velocity-Sync motions with the wheels' traction off."""
    presets = (
        ("lab_triangle_60",)
        if ctx.fast
        else (
            "lab_triangle_30",
            "lab_triangle_45",
            "lab_triangle_60",
            "field_cliff",
        )
    )
    rows, traces = [], {}
    for preset in presets:
        ep = run_episode(preset, "paper", 0, {"rappeller": WHEELS_OFF, "noise": {}})
        ten, sta = ep.tension[1:], ep.static[1:]
        rel = np.abs(ten - sta) / np.maximum(sta, 1e-9)
        vel = np.diff(ep.pos, axis=0) / CONTROL_DT
        dv = np.hypot(*np.diff(np.vstack([[0.0, 0.0], vel]), axis=0).T)
        calm = dv < CRUISE_DV
        steady = np.array([calm[max(0, i - STEADY_STEPS) : i + 1].all() for i in range(len(calm))])
        worst = rel.max(axis=1)
        rows.append(
            {
                "preset": preset,
                "alpha_deg": ep.scenario.slope[0][1],
                "steps": len(worst),
                "success": ep.success,
                "max_dynamic_over_static_pct": round(100 * float(worst.max()), 3),
                "p95_dynamic_over_static_pct": round(100 * float(np.percentile(worst, 95)), 3),
                "median_dynamic_over_static_pct": round(100 * float(np.median(worst)), 3),
                "steady_max_dynamic_over_static_pct": round(
                    100 * float(worst[steady].max()) if steady.any() else float("nan"), 3
                ),
                "share_of_steps_under_2pct": round(float(np.mean(worst < 0.02)), 4),
                "max_dynamic_n": round(float(np.abs(ten - sta).max()), 3),
            }
        )
        traces[preset] = Trace(ep.t[1:], ten, sta, 100 * worst, dv / CONTROL_DT)
        ctx.tick("quasi-static")
    return rows, traces


@dataclass
class StaticData:
    """Both measurements.

    Attributes:
        static: settled tension against the closed forms, one row per case.
        dynamic: dynamic over static tension, one row per preset.
        traces: preset -> its :class:`Trace`.
        hanging: the scenario of the first hanging case (its mass, gravity, width).
    """

    static: list[dict]
    dynamic: list[dict]
    traces: dict[str, Trace]
    hanging: Scenario


def measure(ctx: Context) -> StaticData:
    """Static tension against the closed form, and dynamic against static tension."""
    srows = static_rows(ctx)
    drows, traces = dynamic_rows(ctx)
    return StaticData(srows, drows, traces, hanging(30.0, 1.0, 0.5 * WIDTH))


def draw(d: StaticData, out: Path) -> str:
    """Static tension against the closed form, its relative error, and the dynamic share."""
    from eval.paper.plot import figure, save

    srows = d.static
    fig, (a1, a2, a3) = figure(1, 3, figsize=(12.5, 3.6), gridspec_kw={"width_ratios": [1, 1, 1.6]})
    mid = [r for r in srows if r["case"] == "midpoint"]
    for alpha in sorted({r["alpha_deg"] for r in mid}):
        rr = [r for r in mid if r["alpha_deg"] == alpha]
        a1.plot(
            [r["closed_form_n"] for r in rr],
            [r["sim_n"] for r in rr],
            "o",
            ms=4,
            label=f"α = {alpha:g}°",
        )
        a2.plot(
            [r["phi_deg"] for r in rr],
            [r["rel_error_pct"] for r in rr],
            "o-",
            ms=3.5,
            label=f"α = {alpha:g}°",
        )
    lim = [0, 1.05 * max(r["closed_form_n"] for r in srows)]
    a1.plot(lim, lim, "k-", lw=0.7, label="equal")
    a1.set(
        xlabel="m g sin α / (2 cos φ)  (N)",
        ylabel="simulated tension (N)",
        title="Static tension below the midpoint",
    )
    a1.legend()
    a2.axhspan(-1, 1, color="#d9ead3", zorder=0, label="±1%")
    a2.axhline(0, color="k", lw=0.6)
    a2.set(
        xlabel="tether angle φ (deg)",
        ylabel="sim / closed form − 1  (%)",
        title="Relative difference",
        ylim=(-1.2, 1.2),
    )
    a2.legend(loc="lower left")
    for preset, tr in d.traces.items():
        a3.plot(tr.t, tr.pct, lw=0.9, label=preset)
    a3.axhline(BOUND_PCT, color="k", ls="--", lw=0.8, label=f"{BOUND_PCT:g}% (paper)")
    a3.set(
        yscale="log",
        ylim=(1e-3, 50),
        xlabel="time (s)",
        ylabel="|T − T_static| / T_static  (%)",
        title="Dynamic share of the tension, Velocity Sync, wheels' traction off",
    )
    a3.legend(ncol=2, loc="upper right")
    return save(fig, out, "static_tension.png")


def explain(d: StaticData, png: str) -> FigureResult:
    """The side-by-side rows, notes and checks, from the measurement."""
    srows, drows = d.static, d.dynamic
    max_err = max(abs(r["rel_error_pct"]) for r in srows)
    steady = max(r["steady_max_dynamic_over_static_pct"] for r in drows)
    p95 = max(r["p95_dynamic_over_static_pct"] for r in drows)
    peak = max(r["max_dynamic_over_static_pct"] for r in drows)
    share = min(r["share_of_steps_under_2pct"] for r in drows)
    h = d.hanging
    mass = h.rappeller.mass
    accel = max(float(tr.accel.max()) for tr in d.traces.values())
    st_lo = min(float(tr.static.min()) for tr in d.traces.values())
    st_hi = max(float(tr.static.max()) for tr in d.traces.values())
    holds = steady < BOUND_PCT
    notes = [
        f"Static: frictionless hanging rappeller (m = {mass:g} kg, g = {h.gravity:g} m/s², "
        f"anchors {h.width:g} m apart), settled {SETTLE_S:g} s from {1000 * OFFSET_M:g} mm off "
        f"equilibrium; tension is the mean over the last {CONTROL_DT:g} s step; phi is measured "
        "at the settled position.",
        "Dynamic tension = tension during Velocity-Sync motion minus the sim's static tension "
        "(sim.static_tensions()) at the same place, with traction_mu = lateral_mu = rolling_mu = "
        "0 so the static split is determinate. 'Steady' steps are those whose velocity vector "
        f"changed by less than {CRUISE_DV * 1000:g} mm/s over the step and the {STEADY_STEPS} "
        f"steps before ({STEADY_STEPS * CONTROL_DT:g} s of steady motion).",
        verdict(
            holds,
            f"The {BOUND_PCT:g}% bound holds in steady motion: no step over it is steady (the "
            "rappeller starts, stops or turns there)",
            f"The {BOUND_PCT:g}% bound fails even in steady motion",
        )
        + f". The worst step reaches {peak:.1f}%; there m a adds to the static load "
        f"(m = {mass:g} kg, accelerations up to {accel:.2g} m/s² from the change of the mean "
        f"velocity between steps, static tensions {st_lo:.0f}-{st_hi:.0f} N in these runs). "
        "The paper states the claim without its conditions (Mumm 2002).",
    ]
    return FigureResult(
        key="static_tension",
        title="Static tether tension and the quasi-static claim (sections 3.3, 4.1)",
        paper="Static tether force m g sin(α) / (2 cos φ) (section 3.3); 'dynamic forces created "
        "by rappeller motion have been shown to be less than 2% of static tether tension' "
        "(section 4.1).",
        side_by_side=[
            compare(
                "static tension vs m g sin α / (2 cos φ)",
                "closed form",
                f"max |diff| {max_err:.1e}% over {len(srows)} cases",
                verdict(max_err < 1, "within 1%", "over 1%"),
            ),
            compare(
                "dynamic / static, steady motion",
                "< 2%",
                f"max {steady:.2f}%",
                verdict(holds, "holds", "exceeds"),
            ),
            compare(
                "dynamic / static, 95th percentile of steps",
                "< 2%",
                f"{p95:.2f}%",
                verdict(p95 < BOUND_PCT, "holds", "exceeds"),
            ),
            compare(
                "dynamic / static, worst step (start/stop/turn)",
                "< 2%",
                f"{peak:.1f}%",
                f"{share:.0%} of steps under 2%",
            ),
        ],
        rows=srows + drows,
        notes=notes,
        png=png,
        checks={"static_within_1pct": max_err < 1.0, "steady_dynamic_under_2pct": holds},
        summary={
            "static_max_abs_error_pct": max_err,
            "dynamic_steady_max_pct": steady,
            "dynamic_p95_pct": p95,
            "dynamic_max_pct": peak,
            "dynamic_share_under_2pct": share,
        },
    )


def run(ctx: Context) -> FigureResult:
    """Static tension against the closed form, and dynamic against static tension."""
    d = measure(ctx)
    return explain(d, draw(d, ctx.out))
