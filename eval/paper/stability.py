"""Controller stability (section 5.2, eq. 4-9): the energy rate along simulated motions.

**The corrected model.** The paper's assumptions: rigid tethers, no wheel forces
(``F_traction = F_transverse = 0``), desired rappeller velocity zero (the winches held). The
winch's proportional speed loop makes each tether force proportional to the line's stretch
rate. Eq. 4-5 as printed, ``F = k (dS_desired - dS_actual)``, would make a held line *push* when
the rappeller moves away; the physical law (docs/physics.md, misprint 3) is

    F_i = F_static,i(p) + k (dS_i,rappeller - dS_i,winch),   dS_i,winch = 0,

where ``F_static`` is the static share that balances down-slope gravity at the position
(section 3.3), so gravity and it cancel in the equations of motion, as in the paper's "after much
simplification". With ``u_i`` the unit vector from anchor ``i`` to the rappeller and
``dS_i = u_i . v`` (eq. 17-18):

    m dv/dt = -k sum_i (u_i . v) u_i,        V = |v|^2 / 2  (eq. 6),
    dV/dt = v . dv/dt = -(k/m) (dS_L^2 + dS_R^2) = -(1 / (k m)) (F_L^2 + F_R^2) <= 0.

(The printed eq. 8 divides by ``(x^2 + y^2)^(1/2)`` where the algebra gives ``x^2 + y^2``, and
writes ``k/m`` before the forces where ``1/(k m)`` belongs.) We integrate this small ODE
(classical RK4, step ``0.02 m / k``, :func:`integrate`) from 100 random states per case over
the lab (1 m x 2.5 m) and field (5 m x 30 m) workspaces for three gains, evaluate
``dV/dt = v . dv/dt`` along every trajectory, compare it with the corrected and the printed
closed forms, and also integrate the printed sign (``F = -k dS``) to show that it would be
unstable.

**Our simulator.** Its lines are spring-dampers, not the paper's rigid dampers; the matching
statement is that with the winches stopped and the wheel forces off, the mechanical energy
(kinetic + elastic + gravitational) never rises. We push the rappeller in several directions
from several presets' start positions and track that energy for 10 s.

:func:`measure` integrates and simulates (no matplotlib), :func:`draw` makes the PNG,
:func:`explain` writes the rows and notes from the measurement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cliffbot_env.sim import CONTROL_DT, Sim
from eval.paper.common import WHEELS_OFF, Context, FigureResult, compare, resolve, verdict

MASS = 10.0  # kg
GAINS = (10.0, 100.0, 1000.0)  # N s/m
PRINTED_GAIN = 10.0  # N s/m, the gain of the printed-sign run
WORKSPACES = {"lab": (1.0, (0.2, 2.5), 0.05), "field": (5.0, (1.0, 30.0), 0.25)}
SIM_CASES = ("lab_triangle_60", "sensor_90deg_low", "singularity_retreat", "field_cliff")
PUSH_M_S = 0.1  # speed of the push given to the simulator's rappeller
PUSH_STEPS = 100  # control steps the energy is tracked after the push


def units(x: float, y: float, w: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors from the left ``(0, 0)`` and right ``(0, w)`` anchors to ``(x, y)``."""
    ul = np.array([x, y]) / math.hypot(x, y)
    ur = np.array([x, y - w]) / math.hypot(x, w - y)
    return ul, ur


def rhs(z: np.ndarray, k: float, w: float, sign: float = 1.0) -> np.ndarray:
    """``d/dt (x, y, vx, vy)`` of the damper model for states ``z`` (n, 4); ``sign = -1`` is
    the printed eq. 4-5."""
    x, y, vx, vy = z.T
    sl, sr = np.hypot(x, y), np.hypot(x, w - y)
    ulx, uly, urx, ury = x / sl, y / sl, x / sr, (y - w) / sr
    dl, dr = ulx * vx + uly * vy, urx * vx + ury * vy  # dS_L, dS_R (eq. 17)
    c = -sign * k / MASS
    return np.stack([vx, vy, c * (dl * ulx + dr * urx), c * (dl * uly + dr * ury)], axis=1)


def integrate(
    z0: np.ndarray, k: float, w: float, horizon: float, sign: float = 1.0, steps: int = 2500
) -> tuple[np.ndarray, np.ndarray]:
    """Classical fourth-order Runge-Kutta for all states ``z0`` (n, 4) at once.

    The step is ``horizon / steps``; with ``horizon = 50 m / k`` that is ``k h / m = 0.02``,
    where RK4's error per step is about ``1e-9`` of the state. Returns the times (steps + 1,)
    and the states (steps + 1, n, 4).
    """
    h = horizon / steps
    out = np.empty((steps + 1, *z0.shape))
    out[0] = z = z0
    for i in range(steps):
        k1 = rhs(z, k, w, sign)
        k2 = rhs(z + 0.5 * h * k1, k, w, sign)
        k3 = rhs(z + 0.5 * h * k2, k, w, sign)
        k4 = rhs(z + h * k3, k, w, sign)
        z = z + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        out[i + 1] = z
    return np.linspace(0.0, horizon, steps + 1), out


def rate_corrected(z: np.ndarray, k: float, w: float) -> np.ndarray:
    """Corrected eq. 8 for states ``z`` (..., 4): ``-(k/m) [(x x' + y y')^2 / (x^2 + y^2)
    + (x x' - (w - y) y')^2 / (x^2 + (w - y)^2)]``."""
    x, y, vx, vy = np.moveaxis(np.asarray(z), -1, 0)
    return -(k / MASS) * (
        (x * vx + y * vy) ** 2 / (x * x + y * y)
        + (x * vx - (w - y) * vy) ** 2 / (x * x + (w - y) ** 2)
    )


def rate_printed(z: np.ndarray, k: float, w: float) -> np.ndarray:
    """Eq. 8 as printed (square roots in the denominators), for states ``z`` (..., 4)."""
    x, y, vx, vy = np.moveaxis(np.asarray(z), -1, 0)
    return -(k / MASS) * (
        (x * vx + y * vy) ** 2 / np.sqrt(x * x + y * y)
        + (x * vx - (w - y) * vy) ** 2 / np.sqrt(x * x + (w - y) ** 2)
    )


def rate_along(z: np.ndarray, k: float, w: float) -> np.ndarray:
    """``dV/dt = v . dv/dt`` from the equations of motion, for states ``z`` (n, 4)."""
    d = rhs(z, k, w)
    return z[:, 2] * d[:, 2] + z[:, 3] * d[:, 3]


def ode_trajectories(ctx: Context) -> tuple[list[dict], dict]:
    """Integrate the damper model from random states; energy-rate statistics per case."""
    rng = np.random.default_rng(2004)
    n = 10 if ctx.fast else 100
    rows, curves = [], {}
    for name, (w, (x0, x1), edge) in WORKSPACES.items():
        for k in GAINS:
            horizon = 50.0 * MASS / k
            speed = rng.uniform(0.01, 0.1, n)
            ang = rng.uniform(-math.pi, math.pi, n)
            z0 = np.stack(
                [
                    rng.uniform(x0, x1, n),
                    rng.uniform(edge, w - edge, n),
                    speed * np.cos(ang),
                    speed * np.sin(ang),
                ],
                axis=1,
            )
            t, z = integrate(z0, k, w, horizon, steps=500 if ctx.fast else 2500)
            flat = z.reshape(-1, 4)
            v2 = (flat[:, 2] ** 2 + flat[:, 3] ** 2).reshape(z.shape[:2])
            energy = 0.5 * v2
            rate = rate_along(flat, k, w).reshape(v2.shape)
            closed = rate_corrected(flat, k, w).reshape(v2.shape)
            printed = rate_printed(flat, k, w).reshape(v2.shape)
            scale = (k / MASS) * np.maximum(v2, 1e-300)
            ok = np.abs(closed) > 1e-9 * scale
            curves[(name, k)] = (t, energy[:, 0] / energy[0, 0], rate[:, 0] / scale[:, 0])
            rows.append(
                {
                    "model": "corrected eq. 4-5 (F = F_static + k dS)",
                    "workspace": name,
                    "width_m": w,
                    "gain_n_s_per_m": k,
                    "trajectories": n,
                    "horizon_s": horizon,
                    "max_energy_rate_normalized": float(np.max(rate / scale)),
                    "max_energy_step_rise_over_v0": float(
                        np.max(np.diff(energy, axis=0) / energy[0])
                    ),
                    "max_rate_vs_corrected_eq8_normalized": float(
                        np.max(np.abs(rate - closed) / scale)
                    ),
                    "printed_eq8_over_true_min": float(np.min(printed[ok] / closed[ok])),
                    "printed_eq8_over_true_max": float(np.max(printed[ok] / closed[ok])),
                    "median_final_energy_over_initial": float(np.median(energy[-1] / energy[0])),
                }
            )
        ctx.tick("stability ODE")
    # the printed sign: F = k (0 - dS) pushes the rappeller along its motion
    k, w = PRINTED_GAIN, 1.0
    t, z = integrate(np.array([[1.0, 0.4, 0.03, 0.04]]), k, w, 5.0, sign=-1.0, steps=2500)
    e = 0.5 * (z[:, 0, 2] ** 2 + z[:, 0, 3] ** 2)
    curves["printed"] = (t, e / e[0])
    rows.append(
        {
            "model": "printed eq. 4-5 (F = -k dS)",
            "workspace": "lab",
            "width_m": w,
            "gain_n_s_per_m": k,
            "trajectories": 1,
            "horizon_s": 5.0,
            "energy_growth_factor": float(e[-1] / e[0]),
            "max_energy_step_rise_over_v0": float(np.max(np.diff(e)) / e[0]),
        }
    )
    return rows, curves


def sim_energy(ctx: Context) -> tuple[list[dict], dict]:
    """The simulator's mechanical energy with winches stopped, wheel forces off, after a push."""
    cases = SIM_CASES[:1] if ctx.fast else SIM_CASES
    pushes = 2 if ctx.fast else 8
    rows, traces = [], {}
    for preset in cases:
        base = resolve(preset, {"rappeller": WHEELS_OFF, "noise": {}})
        for substeps in sorted({base.substeps, 20}):
            s = resolve(base, {"substeps": substeps})
            worst, lost = -math.inf, []
            for j in range(pushes):
                sim = Sim(s)
                ang = -math.pi + 2 * math.pi * j / pushes
                sim.set_velocity(PUSH_M_S * math.cos(ang), PUSH_M_S * math.sin(ang))
                kinetic0 = 0.5 * s.rappeller.mass * PUSH_M_S**2
                values = [mechanical_energy(sim)]
                for _ in range(PUSH_STEPS):
                    sim.step(*(0.0,) * 8)
                    values.append(mechanical_energy(sim))
                e = np.array(values)
                worst = max(worst, float(np.max(np.diff(e))) / kinetic0)
                lost.append(float((e[0] - e[-1]) / kinetic0))
                if j == 0 and substeps == base.substeps:
                    traces[preset] = (np.arange(len(e)) * CONTROL_DT, (e - e[0]) / kinetic0)
            rows.append(
                {
                    "model": "simulator (spring-damper lines)",
                    "preset": preset,
                    "alpha_deg": s.slope[0][1],
                    "substeps": substeps,
                    "pushes": pushes,
                    "push_speed_m_s": PUSH_M_S,
                    "max_energy_step_rise_over_kinetic0": worst,
                    "min_energy_lost_over_kinetic0": float(min(lost)),
                }
            )
        ctx.tick("stability sim")
    return rows, traces


def mechanical_energy(sim: Sim) -> float:
    """Kinetic (rappeller and anchors) + elastic (lines) + gravitational energy (J).

    Single-slope scenarios: the potential is ``-m g sin(alpha) x`` on the face.
    """
    s = sim.scenario
    m = s.rappeller.mass
    sin_a = math.sin(math.radians(s.slope[0][1]))
    kinetic = 0.5 * m * (sim.vel[0] ** 2 + sim.vel[1] ** 2)
    kinetic += sum(0.5 * s.anchor.mass * (vx * vx + vy * vy) for vx, vy in sim.anchor_vel)
    elastic = sum(
        0.5 * sim.stiffness(i) * max(0.0, sim.path_length(i) - sim.length[i]) ** 2 for i in (0, 1)
    )
    return kinetic + elastic - m * s.gravity * sin_a * sim.pos[0]


@dataclass
class StabilityData:
    """The ODE and the simulator runs.

    Attributes:
        ode: one row per workspace and gain, then the printed-sign run.
        curves: ``(workspace, gain)`` -> (t, V / V(0), normalised rate) of the first
            trajectory; ``"printed"`` -> (t, V / V(0)).
        sim: one row per preset and substep count.
        traces: preset -> (t, (E - E(0)) / kinetic(0)) of the first push.
    """

    ode: list[dict]
    curves: dict
    sim: list[dict]
    traces: dict


def measure(ctx: Context) -> StabilityData:
    """The energy rate of the damper ODE and the simulator's mechanical energy."""
    orows, curves = ode_trajectories(ctx)
    srows, traces = sim_energy(ctx)
    return StabilityData(orows, curves, srows, traces)


def draw(d: StabilityData, out: Path) -> str:
    """Energy and energy rate of the ODE; the simulator's energy after a push."""
    from eval.paper.plot import figure, save

    curves = d.curves
    fig, (a1, a2, a3) = figure(1, 3, figsize=(12.5, 3.6))
    for (name, k), (t, e, _r) in ((key, c) for key, c in curves.items() if key != "printed"):
        a1.plot(t * k / MASS, e, lw=1.0, label=f"{name}, k = {k:g} N s/m")
    a1.plot(
        curves["printed"][0] * PRINTED_GAIN / MASS,
        curves["printed"][1],
        "k--",
        lw=1.0,
        label=f"printed sign F = −k dS (k = {PRINTED_GAIN:g})",
    )
    a1.set(
        yscale="log",
        ylim=(1e-4, 1e3),
        xlim=(0, 50),
        xlabel="time × k / m",
        ylabel="V / V(0)",
        title="Kinetic energy V of eq. 6, damper model",
    )
    a1.legend(fontsize=6.5)
    for (name, k), (t, _e, r) in ((key, c) for key, c in curves.items() if key != "printed"):
        a2.plot(t * k / MASS, r, lw=1.0, label=f"{name}, k = {k:g}")
    a2.axhline(0.0, color="k", lw=0.7)
    a2.set(
        xlim=(0, 50),
        ylim=(-2.05, 0.1),
        xlabel="time × k / m",
        ylabel="dV/dt / ((k/m) |v|²)  (in [−2, 0])",
        title="Energy rate along the motion",
    )
    for preset, (t, de) in d.traces.items():
        a3.plot(t, de, lw=1.0, label=preset)
    a3.axhline(0.0, color="k", lw=0.7)
    a3.set(
        xlim=(0, 2),
        xlabel="time (s)",
        ylabel="(E − E(0)) / kinetic(0)",
        title="Simulator: mechanical energy, winches stopped",
    )
    a3.legend(fontsize=6.5)
    return save(fig, out, "stability.png")


def explain(d: StabilityData, png: str) -> FigureResult:
    """The side-by-side rows, notes and checks, from the measurement."""
    orows, srows = d.ode, d.sim
    corrected = [r for r in orows if r["model"].startswith("corrected")]
    max_rate = max(r["max_energy_rate_normalized"] for r in corrected)
    max_rise = max(r["max_energy_step_rise_over_v0"] for r in corrected)
    mismatch = max(r["max_rate_vs_corrected_eq8_normalized"] for r in corrected)
    pmin = min(r["printed_eq8_over_true_min"] for r in corrected)
    pmax = max(r["printed_eq8_over_true_max"] for r in corrected)
    growth = orows[-1]["energy_growth_factor"]
    worst = max(srows, key=lambda r: r["max_energy_step_rise_over_kinetic0"])
    sim_rise = worst["max_energy_step_rise_over_kinetic0"]
    sim_rise_fine = max(
        r["max_energy_step_rise_over_kinetic0"] for r in srows if r["substeps"] >= 20
    )
    worst_line = Sim(resolve(worst["preset"])).path_length(0)
    never_positive = max_rate <= 1e-12
    printed_off = pmin < 0.99 or pmax > 1.01
    fine_ok = sim_rise_fine <= 1e-6
    notes = [
        "Model integrated: m dv/dt = −k Σ_i (u_i·v) u_i (eq. 3 with F_traction = F_transverse "
        "= 0, rigid lines, the winch loop's force F_i = F_static,i + k (dS_i − 0) with the "
        f"corrected sign; the static share balances gravity). m = {MASS:g} kg, anchors at "
        "(0, 0) and (0, w); random start positions inside the workspace, speeds 1-10 cm/s in "
        "random directions; the line force is not clipped at zero, as in the paper's analysis.",
        "Energy rate normalized by (k/m)|v|²: it lies in [−2, 0] by the corrected eq. 8. "
        f"v·dv/dt agrees with the corrected closed form to {mismatch:.1e}; the printed eq. 8 is "
        f"{pmin:.2f}-{pmax:.2f} times the true rate (its square roots leave a factor of a "
        "tether length in metres), "
        + verdict(pmin > 0, "so its sign is right and its size is not.", "and even its sign."),
        f"With the printed sign of eq. 4-5 (F = −k dS) the energy grows {growth:.3g}-fold in "
        f"5 s (k = {PRINTED_GAIN:g} N s/m)"
        + verdict(growth > 1, ": the misprint, not the law, would be unstable.", "."),
        "Simulator: traction_mu = lateral_mu = rolling_mu = 0, winches and anchors commanded "
        f"still, a {PUSH_M_S:g} m/s push in {worst['pushes']} directions; E = rappeller and "
        "anchor kinetic + Σ ½ k_i stretch_i² − m g sin α x, each preset at its own substeps "
        "and at 20. The linearly implicit line update (docs/physics.md) is first order: in a "
        f"step it can return up to {100 * sim_rise:.1g}% of the push's kinetic energy (largest "
        f"for {worst['preset']} at {worst['substeps']} substeps, whose left line starts "
        f"{worst_line:.2f} m long); at 20 substeps "
        + verdict(
            fine_ok,
            "every rise is round-off.",
            f"the energy still rises by up to {sim_rise_fine:.1e} of the push's energy.",
        ),
    ]
    return FigureResult(
        key="stability",
        title="Controller stability: the energy rate of eq. 6-8 (section 5.2)",
        paper="Under rigid tethers and no traction, dV/dt = −(k/m)(F_R² + F_L²) (eq. 8) is "
        "negative for all positions, velocities and positive gains; the Velocity Sync law is "
        "asymptotically stable (eq. 9).",
        side_by_side=[
            compare(
                "max dV/dt / ((k/m)|v|²), corrected model, "
                f"{sum(r['trajectories'] for r in corrected)} trajectories",
                "≤ 0 (eq. 8)",
                f"{max_rate:.2e}",
                verdict(never_positive, "never positive", "POSITIVE"),
            ),
            compare(
                "largest step rise of V / V(0) along the ODE",
                "none",
                f"{max_rise:.1e}",
                verdict(max_rise <= 1e-9, "monotone", "rises"),
            ),
            compare(
                "printed eq. 8 / true dV/dt",
                "1 (as printed)",
                f"{pmin:.2f} to {pmax:.2f}",
                verdict(printed_off, "misprint: (x²+y²)^(1/2) should be x²+y²", "as printed"),
            ),
            compare(
                "energy with the printed sign F = −k dS",
                "-",
                f"×{growth:.3g} in 5 s",
                verdict(growth > 1, "sign misprint of eq. 4-5", "does not grow"),
            ),
            compare(
                "simulator: max energy rise / initial kinetic, winches stopped",
                "-",
                f"{sim_rise:.1e} (presets' substeps), {sim_rise_fine:.1e} (20 substeps)",
                verdict(sim_rise <= 1e-6, "never rises", "small numerical overshoot"),
            ),
        ],
        rows=orows + srows,
        notes=notes,
        png=png,
        checks={
            "ode_energy_rate_never_positive": never_positive,
            "ode_matches_corrected_eq8": mismatch <= 1e-9,
            "sim_energy_never_rises_at_20_substeps": fine_ok,
            "sim_energy_rise_under_1pct_of_push": sim_rise <= 0.01,
        },
        summary={
            "ode_max_energy_rate_normalized": max_rate,
            "ode_max_energy_rise_over_v0": max_rise,
            "printed_eq8_over_true": [pmin, pmax],
            "printed_sign_energy_growth": growth,
            "sim_max_energy_rise_over_kinetic0": sim_rise,
            "sim_max_energy_rise_over_kinetic0_20_substeps": sim_rise_fine,
        },
    )


def run(ctx: Context) -> FigureResult:
    """The energy rate of eq. 6-8 along simulated motions, and the simulator's energy."""
    d = measure(ctx)
    return explain(d, draw(d, ctx.out))
