"""Fig. 13: traverses with tether-angle errors, high and low in the workspace (section 7.1).

Paper (lab ramp, 60 deg, 40 cm traverses, errors in the left tether angle):

* (a) 0 deg traverse, ``0 <= dphi_L <= 10 deg``: final error 22% high, 19% low (ratio 1.1):
  "higher velocity synchronization errors higher in the workspace";
* (b) 90 deg traverse, ``-10 <= dphi_L <= 10 deg``: 41% high, 58% low (ratio 1.4): "higher
  errors lower in the workspace".

Presets ``sensor_{0,90}deg_{high,low}`` draw the error anew for every reading, uniformly in the
paper's range, on both of the left tether's gimbals. Four models of the experiment:

1. ``kinematic``: the sensitivity analysis in time (eq. 11-14). The rappeller drives its
   40 cm at the lab's 5 cm/s along the traverse heading, and moves with the velocity the two
   winch speeds allow, the left one computed from the erroneous angle (one reading per 0.1 s
   step, drawn as the preset draws it). No feedback: this is the mechanism the paper's
   sensitivity analysis describes, the "kinematic model" of docs/design.md.
2. ``sim open loop``: the same in the simulator. Wheels drive the traverse heading at 5 cm/s
   for 8 s; winches from the controller's Velocity Sync (:func:`baselines.velocity_sync.
   winch_speeds`) applied to the desired velocity, as in eq. 13 (the measured one would
   deadlock: the drive motors stall against held lines, which is why the paper has Haul), with
   the angles of the noisy observation.
3. ``sim, paper's controller``: the whole controller closing the loop, position from the
   tether angles (eq. 16) as the paper's Motion to Goal.
4. ``sim, default controller``: the shipped controller, whose estimator fuses the angles with
   the winch lengths and down-weights outliers.

Final error = ground-truth distance from the goal when the traverse ends, in % of 40 cm.

:func:`measure` runs the four models (no matplotlib), :func:`draw` makes the PNG,
:func:`explain` writes the rows and notes from the measurement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from baselines import Params
from baselines.arbitration import STILL
from baselines.communicate import snapshot
from baselines.velocity_sync import winch_speeds
from cliffbot_env import geometry
from cliffbot_env.envs.cliff_descent import CliffDescentEnv
from cliffbot_env.scenario import get_preset
from cliffbot_env.sim import CONTROL_DT, Sim
from eval.paper import sensitivity as sens
from eval.paper.common import (
    Context,
    FigureResult,
    compare,
    mean_sd,
    run_episode,
    verdict,
)

TRAVERSES = ("0deg_high", "0deg_low", "90deg_high", "90deg_low")
PAPER_PCT = {"0deg_high": 22.0, "0deg_low": 19.0, "90deg_high": 41.0, "90deg_low": 58.0}
MODELS = ("kinematic", "sim open loop", "sim, paper's controller", "sim, default controller")
DISTANCE = 0.4  # m


def kinematic(preset: str, seeds: int) -> tuple[list[float], np.ndarray]:
    """Final errors (% of 40 cm) of the open-loop eq. 11-14 model, and one mean path."""
    s = get_preset(preset)
    start, goal = np.array(s.start, float), np.array(s.waypoints[0], float)
    lo, hi = s.noise_for("phi_anchor_l").uniform
    heading = math.atan2(*(goal - start)[::-1])
    v = s.rappeller.max_speed
    steps = round(DISTANCE / v / CONTROL_DT)
    rng = np.random.default_rng(13)
    p = np.tile(start, (seeds, 1))
    path = [p.mean(axis=0)]
    w = s.width
    vdx, vdy = v * math.cos(heading), v * math.sin(heading)
    for _ in range(steps):
        d = rng.uniform(lo, hi, seeds)
        x, y = p[:, 0] - s.anchor_x, p[:, 1]
        pl, pr = np.arctan2(y, x), np.arctan2(w - y, x)
        s_l = vdx * np.cos(pl + d) + vdy * np.sin(pl + d)
        s_r = vdx * np.cos(pr) - vdy * np.sin(pr)
        det = -np.sin(pl + pr)
        vx = (-s_l * np.sin(pr) - np.sin(pl) * s_r) / det
        vy = (np.cos(pl) * s_r - np.cos(pr) * s_l) / det
        p = p + CONTROL_DT * np.stack([vx, vy], axis=1)
        path.append(p.mean(axis=0))
    err = 100 * np.hypot(*(p - goal).T) / DISTANCE
    return err.tolist(), np.array(path)


def open_loop(preset: str, seed: int) -> tuple[float, np.ndarray]:
    """Final error (%) and path of a wheels-plus-Velocity-Sync traverse in the simulator."""
    env = CliffDescentEnv(preset, waypoint_tolerance=0.001)
    s = env.base_scenario
    obs, _ = env.reset(seed=seed)
    goal = np.array(s.waypoints[0], float)
    heading = math.atan2(*(goal - np.array(s.start))[::-1])
    drive = (math.cos(heading), math.sin(heading))
    params = Params()
    desired = (s.rappeller.max_speed * drive[0], s.rappeller.max_speed * drive[1])
    path = [env.sim.pos]
    for _ in range(round(DISTANCE / s.rappeller.max_speed / CONTROL_DT)):
        state = snapshot(obs)
        w_l, w_r = winch_speeds(state, desired, STILL, (False, False), (True, True), params)
        action = np.array(
            [
                drive[0],
                drive[1],
                w_l / s.tether.winch_speed,
                w_r / s.tether.winch_speed,
                0,
                0,
                0,
                0,
            ],
            dtype=np.float32,
        )
        obs, _, term, trunc, info = env.step(action)
        path.append(env.sim.pos)
        if term or trunc:
            break
    env.close()
    return 100 * float(np.hypot(*(np.array(env.sim.pos) - goal))) / DISTANCE, np.array(path)


def ratio_check(m: dict[str, float]) -> dict[str, float | bool]:
    """Orderings and ratios of one model's mean errors, in the paper's sense."""
    r0 = m["0deg_high"] / m["0deg_low"]
    r90 = m["90deg_low"] / m["90deg_high"]
    return {
        "ratio_0deg_high_over_low": round(r0, 3),
        "ratio_90deg_low_over_high": round(r90, 3),
        "ordering_0deg_matches": bool(r0 > 1.0),
        "ordering_90deg_matches": bool(r90 > 1.0),
    }


def geometry_at_start(preset: str) -> dict[str, float]:
    """The physics the notes quote, read from the preset and a fresh simulator at its start.

    Returns the left line's stiffness ``EA / L`` (N/m) and length (m), the larger tether angle
    from the fall line (deg), the wheels' lateral friction ``mu m g cos(alpha)`` (N), the
    motor force (N), the mean and half-range of the left angle's error (deg), and the
    sensitivity (velocity error, left tether, 1 deg) of the traverse heading at the start.
    """
    s = get_preset(preset)
    sim = Sim(s)
    x, y = s.start[0] - s.anchor_x, s.start[1]
    lo, hi = s.noise_for("phi_anchor_l").uniform
    goal = np.array(s.waypoints[0]) - np.array(s.start)
    heading = math.atan2(goal[1], goal[0])
    dphi = math.radians(1.0)
    vx, vy = sens.commanded_velocity(np.array(x), np.array(y), heading, dphi, 0.0, s.width)
    r = s.rappeller
    return {
        "stiffness_n_per_m": sim.stiffness(0),
        "line_length_m": sim.path_length(0),
        "max_tether_angle_deg": math.degrees(max(geometry.tether_angles(x, y, s.width))),
        "lateral_friction_n": r.lateral_mu
        * r.mass
        * s.gravity
        * math.cos(math.radians(s.slope[0][1])),
        "motor_force_n": r.motor_force,
        "error_mean_deg": math.degrees((lo + hi) / 2),
        "error_half_range_deg": math.degrees((hi - lo) / 2),
        "sensitivity_at_start": float(
            np.hypot(vx - math.cos(heading), vy - math.sin(heading)) / dphi
        ),
        "steps": round(DISTANCE / r.max_speed / CONTROL_DT),
        "tolerance_pct": 100 * s.waypoint_tolerance / DISTANCE,
    }


@dataclass
class Fig13Data:
    """The four models on the four traverses.

    Attributes:
        results: ``traverse`` -> ``model`` -> final errors (% of 40 cm), one per run.
        belief: ``traverse`` -> controller model -> median estimate errors (%), one per run.
        paths: ``(traverse, model)`` -> up to three paths (m), (n, 2) each.
        physics: ``traverse`` -> :func:`geometry_at_start`.
    """

    results: dict[str, dict[str, list[float]]]
    belief: dict[str, dict[str, list[float]]]
    paths: dict[tuple[str, str], list[np.ndarray]]
    physics: dict[str, dict[str, float]]

    @property
    def means(self) -> dict[str, dict[str, float]]:
        """``model`` -> ``traverse`` -> mean final error (%)."""
        return {m: {t: mean_sd(self.results[t][m])[0] for t in TRAVERSES} for m in MODELS}

    def ratios(self) -> list[dict]:
        """The paper's orderings and ratios, then each model's."""
        means = self.means
        return [{"model": "paper (lab)", **ratio_check(PAPER_PCT)}] + [
            {"model": m, **ratio_check(means[m])} for m in MODELS
        ]


def measure(ctx: Context) -> Fig13Data:
    """The four models on the four traverses."""
    n_sim = 2 if ctx.fast else 20
    n_kin = 50 if ctx.fast else 400
    results: dict[str, dict[str, list[float]]] = {}
    belief: dict[str, dict[str, list[float]]] = {}
    paths: dict[tuple[str, str], list[np.ndarray]] = {}
    for trav in TRAVERSES:
        preset = f"sensor_{trav}"
        errs, kpath = kinematic(preset, n_kin)
        paths[(trav, "kinematic")] = [kpath]
        res = results[trav] = {"kinematic": errs}
        bel = belief[trav] = {}
        ol = [open_loop(preset, seed) for seed in range(n_sim)]
        res["sim open loop"] = [e for e, _ in ol]
        paths[(trav, "sim open loop")] = [p for _, p in ol[:3]]
        for label, config in (
            ("sim, paper's controller", "paper"),
            ("sim, default controller", "default"),
        ):
            eps = [run_episode(preset, config, seed) for seed in range(n_sim)]
            res[label] = [100 * ep.final_error_m / DISTANCE for ep in eps]
            bel[label] = [
                100 * float(np.median(np.hypot(*(ep.est - ep.pos).T))) / DISTANCE for ep in eps
            ]
            paths[(trav, label)] = [ep.pos for ep in eps[:3]]
        ctx.tick("fig13")
    physics = {t: geometry_at_start(f"sensor_{t}") for t in TRAVERSES}
    return Fig13Data(results, belief, paths, physics)


COLOURS = {
    "kinematic": "#7f7f7f",
    "sim open loop": "#2ca02c",
    "sim, paper's controller": "#1f77b4",
    "sim, default controller": "#d62728",
}
DASHES = {
    "kinematic": "-",
    "sim open loop": (0, (5, 1, 1, 1)),
    "sim, paper's controller": (0, (1.2, 1.2)),
    "sim, default controller": (0, (5, 2)),
}


def draw(d: Fig13Data, out: Path) -> str:
    """The paths of each traverse, and the mean final errors beside the paper's."""
    from eval.paper.plot import blank_figure, plot_path, save

    means = d.means
    fig = blank_figure(figsize=(12.5, 7.2))
    gs = fig.add_gridspec(2, 4, height_ratios=[1.0, 0.9], hspace=0.35, wspace=0.35)
    for k, trav in enumerate(TRAVERSES):
        ax = fig.add_subplot(gs[0, k])
        sp = get_preset(f"sensor_{trav}")
        for model in MODELS:
            for j, p in enumerate(d.paths[(trav, model)]):
                ax.plot(
                    p[:, 1],
                    p[:, 0],
                    color=COLOURS[model],
                    ls=DASHES[model],
                    lw=1.2,
                    alpha=0.95 if j == 0 else 0.4,
                    label=model if j == 0 else None,
                )
        plot_path(ax, sp)
        pts = np.vstack([p for m in MODELS for p in d.paths[(trav, m)]] + [[sp.start]])
        cx, cy = (pts.max(axis=0) + pts.min(axis=0)) / 2
        half = max(0.25, 0.55 * float((pts.max(axis=0) - pts.min(axis=0)).max()))
        ax.set(
            xlim=(cy - half, cy + half),
            ylim=(cx + half, cx - half),
            xlabel="y across (m)",
            title=f"{trav.replace('deg_', '° ')} (start x = {sp.start[0]:g} m)",
        )
        ax.set_aspect("equal")
        if k == 0:
            ax.set_ylabel("x down the slope (m)")
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=5, bbox_to_anchor=(0.5, 0.93))
    ax = fig.add_subplot(gs[1, :])
    labels = ["paper (lab)", *MODELS]
    width = 0.8 / len(labels)
    xs = np.arange(len(TRAVERSES))
    for i, label in enumerate(labels):
        vals = [PAPER_PCT[t] if label == "paper (lab)" else means[label][t] for t in TRAVERSES]
        ax.bar(
            xs + (i - (len(labels) - 1) / 2) * width,
            vals,
            width,
            color="k" if label == "paper (lab)" else COLOURS[label],
            label=label,
        )
    ax.set_xticks(xs, [t.replace("deg_", "° ") for t in TRAVERSES])
    ax.set(ylabel="final error (% of 40 cm), mean", title="Final position error")
    ax.legend(fontsize=7)
    return save(fig, out, "fig13.png")


def _rows(d: Fig13Data) -> list[dict]:
    rows = []
    for trav in TRAVERSES:
        for model, values in d.results[trav].items():
            mean, sd = mean_sd(values)
            bel = d.belief[trav]
            rows.append(
                {
                    "traverse": trav,
                    "model": model,
                    "runs": len(values),
                    "final_error_pct_mean": round(mean, 3),
                    "final_error_pct_sd": round(sd, 3),
                    "final_error_pct_median": round(float(np.median(values)), 3),
                    "paper_final_error_pct": PAPER_PCT[trav],
                    "median_estimate_error_pct_mean": (
                        round(mean_sd(bel[model])[0], 3) if model in bel else None
                    ),
                }
            )
    return rows


def _notes(d: Fig13Data, ratios: list[dict]) -> list[str]:
    means = d.means
    kin, ol, ctrl = ratios[1], ratios[2], ratios[3]
    kin_match = bool(kin["ordering_0deg_matches"] and kin["ordering_90deg_matches"])
    hi0, lo0 = d.physics["0deg_high"], d.physics["0deg_low"]
    k0 = means["kinematic"]
    sens0 = sorted((hi0["sensitivity_at_start"], lo0["sensitivity_at_start"]))
    dflt = [m for t in TRAVERSES for m in d.results[t]["sim, default controller"]]
    tol_pct = hi0["tolerance_pct"]
    exaggerated = ol["ratio_0deg_high_over_low"] > kin["ratio_0deg_high_over_low"]
    return [
        f"Kinematic model: orderings {verdict(kin_match, 'match', 'differ')} (0°: higher error "
        "high in the workspace; 90°: higher error low), the paper's sensitivity analysis "
        f"predicting both. Its errors are {k0['0deg_high']:.1f}% and {k0['0deg_low']:.1f}% for "
        f"the 0° traverse (a mean error of {hi0['error_mean_deg']:g}° on the left angle, "
        f"sensitivity {sens0[0]:.2f}-{sens0[1]:.2f} at the starts) and "
        f"{k0['90deg_high']:.1f}% and {k0['90deg_low']:.1f}% for the 90° traverse, whose error "
        f"(±{d.physics['90deg_high']['error_half_range_deg']:g}°) has zero mean: with a fresh "
        f"draw every {CONTROL_DT:g} s the errors average out over the {hi0['steps']} steps of a "
        "traverse. The lab's "
        f"{min(PAPER_PCT.values()):g}-{max(PAPER_PCT.values()):g}% are far larger: its follower "
        "friction (section 6) makes the error persist, which per-reading draws do not, and the "
        "paper itself reports a large lab-simulation discrepancy for the 90° traverse from its "
        "'simplified model of the transverse wheel forces'.",
        "Simulator, open loop: high in the workspace the short, stiff lines (k = EA/L = "
        f"{hi0['stiffness_n_per_m']:.2g} N/m for the {hi0['line_length_m']:.2f} m left line) "
        f"overrule the wheels ({means['sim open loop']['0deg_high']:.1f}% vs "
        f"{k0['0deg_high']:.1f}% kinematic for 0° high); low in the workspace the "
        f"{lo0['line_length_m']:.2f} m lines are softer (k = {lo0['stiffness_n_per_m']:.2g} N/m) "
        "and the wheels' lateral friction "
        f"(μ m g cos α = {lo0['lateral_friction_n']:.0f} N) holds part of the sideways drift "
        f"back ({means['sim open loop']['0deg_low']:.1f}% vs {k0['0deg_low']:.1f}% for 0° low)"
        + verdict(exaggerated, ", which exaggerates the 0° ratio. ", ". ")
        + "Winch speeds use the desired velocity (eq. 13): with the measured one the "
        f"{hi0['motor_force_n']:g} N motors stall against held lines and nothing moves (the "
        "paper's reason for Haul).",
        "Paper's controller (closed loop, position from the angles): the error is then "
        "dominated by the position estimate, not by Velocity Sync (the rows give the median "
        "error of the estimate along the traverse). The controller stops at the first "
        f"estimate within {tol_pct * DISTANCE:g} cm of the goal, so the final error is that "
        f"estimate's error. Triangulating from a left angle that is {hi0['error_mean_deg']:g}° "
        "off on average (0° traverse) is ill-conditioned low in the lab workspace, where both "
        f"tethers are within {lo0['max_tether_angle_deg']:.1f}° of the fall line, so the low "
        f"traverse ends {means[MODELS[2]]['0deg_low']:.0f}% off "
        + verdict(
            not ctrl["ordering_0deg_matches"],
            "(its ordering is reversed); ",
            "(its ordering still matches); ",
        )
        + "for the 90° traverse the zero-mean error makes the estimate noisy, "
        + verdict(
            ctrl["ordering_90deg_matches"],
            "worst low in the workspace, as the paper found.",
            "here not worst low in the workspace, unlike the paper.",
        ),
        "Default controller: fusing the winch lengths and down-weighting a sticking angle "
        f"removes the effect; its final errors are {min(dflt):.1f}-{max(dflt):.1f}% of 40 cm, "
        + verdict(
            max(dflt) <= tol_pct,
            f"within the {tol_pct * DISTANCE:g} cm arrival tolerance ({tol_pct:g}%).",
            f"around the {tol_pct * DISTANCE:g} cm arrival tolerance ({tol_pct:g}%): it stops "
            "when its estimate is within it, and the estimate is not exact.",
        ),
    ]


def explain(d: Fig13Data, png: str) -> FigureResult:
    """The side-by-side rows, notes and checks, from the measurement."""
    means, ratios = d.means, d.ratios()
    side = []
    for r in ratios[1:]:
        side.append(
            compare(
                f"{r['model']}: ratio 0° high/low, 90° low/high",
                f"{ratios[0]['ratio_0deg_high_over_low']:.2f}, "
                f"{ratios[0]['ratio_90deg_low_over_high']:.2f}",
                f"{r['ratio_0deg_high_over_low']:.2f}, {r['ratio_90deg_low_over_high']:.2f}",
                f"orderings {'✓' if r['ordering_0deg_matches'] else '✗'} 0°, "
                f"{'✓' if r['ordering_90deg_matches'] else '✗'} 90°",
            )
        )
    for trav in TRAVERSES:
        side.append(
            compare(
                f"{trav.replace('deg_', '° ')} final error",
                f"{PAPER_PCT[trav]:g}%",
                " / ".join(f"{means[m][trav]:.1f}%" for m in MODELS),
                "kinematic / open loop / paper's ctrl / default ctrl",
            )
        )
    kin = ratios[1]
    return FigureResult(
        key="fig13",
        title="Fig. 13: sensor-error traverses high and low in the workspace",
        paper="0° traverse with 0 ≤ δφ_L ≤ 10°: 22% (high) vs 19% (low), ratio 1.1; 90° "
        "traverse with −10° ≤ δφ_L ≤ 10°: 41% (high) vs 58% (low), ratio 1.4.",
        side_by_side=side,
        rows=_rows(d) + ratios,
        notes=_notes(d, ratios),
        png=png,
        checks={
            "kinematic_orderings_match": bool(
                kin["ordering_0deg_matches"] and kin["ordering_90deg_matches"]
            ),
        },
        summary={
            "mean_final_error_pct": {m: means[m] for m in MODELS},
            "paper_final_error_pct": PAPER_PCT,
            "ratios": ratios,
            "physics_at_start": d.physics,
        },
    )


def run(ctx: Context) -> FigureResult:
    """The four models on the four traverses: errors, orderings and ratios."""
    d = measure(ctx)
    return explain(d, draw(d, ctx.out))
