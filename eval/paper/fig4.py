"""Fig. 4: the singularity retreat (section 4.1, Avoid Singularities).

"When the rappeller retreats up the cliff the tether angles become large and tether forces
increase. In this situation, the Avoid Singularities behavior commands the rappeller to halt
and the anchors retreat. The anchors payout tether as they retreat to maintain the rappeller's
position. These actions eliminate the singularities and the controller resumes normal
operation." The paper shows the manoeuvre with a superimposed graph of tension from its
simulation, without numbers.

We run the paper's controller on ``singularity_retreat``: anchors 4 m apart, 0.2 m behind the
edge; the rappeller climbs from 2 m down to a waypoint 15 cm below the edge, where the static
tension ``m g sin(alpha) / (2 cos(phi))`` would be about 245 N, over ``F_max`` = 200 N.
"""

from __future__ import annotations

import math

import numpy as np

from baselines import Params
from cliffbot_env import geometry
from eval.paper.common import (
    Context,
    FigureResult,
    cliff_axes,
    compare,
    episode_row,
    figure,
    run_episode,
    save,
)

PRESET = "singularity_retreat"


def spans(active: np.ndarray) -> list[tuple[int, int]]:
    """``(start, stop)`` index ranges where ``active`` is true."""
    out, start = [], None
    for i, a in enumerate(active):
        if a and start is None:
            start = i
        if not a and start is not None:
            out.append((start, i))
            start = None
    if start is not None:
        out.append((start, len(active)))
    return out


def run(ctx: Context) -> FigureResult:
    """The retreat: tension over time, the rappeller held, the anchors retreating."""
    ep = run_episode(PRESET, "paper")
    s = ep.scenario
    ctx.tick("fig4")
    params = Params()
    f_max = s.tether.f_max
    active = np.array([m == "singularity" for m in ep.modes])
    runs = spans(active)
    t = ep.t
    ten = ep.tension
    peak = float(ten.max())
    i_peak = int(np.argmax(ten.max(axis=1)))
    drift = 0.0
    retreat_s = 0.0
    payout = 0.0
    for a, b in runs:  # step a's command is applied between records a and a + 1
        p0 = ep.pos[a]
        drift = max(drift, float(np.max(np.hypot(*(ep.pos[a : b + 1] - p0).T))))
        retreat_s += (b - a) * 0.1
    anchor_back = float(ep.anchors[0, 0, 0] - ep.anchors[:, 0, 0].min())
    goal = s.waypoints[-1]
    alpha = math.radians(s.slope[0][1])
    phi_fixed = math.atan2(s.width / 2, goal[0] - s.anchor_x)
    without = geometry.static_tension_midpoint(s.rappeller.mass, s.gravity, alpha, phi_fixed)
    ax_end = float(ep.anchors[-1, :, 0].mean())
    phi_end = math.atan2(s.width / 2, ep.pos[-1, 0] - ax_end)
    with_retreat = geometry.static_tension_midpoint(s.rappeller.mass, s.gravity, alpha, phi_end)
    if runs:
        a, b = runs[0]
        payout = float(
            np.mean(
                np.hypot(*(ep.pos[b] - ep.anchors[b]).T) - np.hypot(*(ep.pos[a] - ep.anchors[a]).T)
            )
        )
    row = episode_row(
        ep,
        preset=PRESET,
        f_max_n=f_max,
        peak_tension_over_f_max=round(peak / f_max, 4),
        peak_time_s=round(float(t[i_peak]), 2),
        retreat_episodes=len(runs),
        retreat_time_s=round(retreat_s, 2),
        rappeller_drift_during_retreat_m=round(drift, 4),
        anchor_retreat_m=round(anchor_back, 4),
        tether_payout_during_retreat_m=round(payout, 4),
        static_tension_at_goal_without_retreat_n=round(without, 2),
        static_tension_at_goal_after_retreat_n=round(with_retreat, 2),
    )

    fig, (a1, a2, a3) = figure(
        1, 3, figsize=(12.5, 3.9), gridspec_kw={"width_ratios": [1.25, 1.6, 1.2]}
    )
    cliff_axes(a1, s, margin=0.05)
    a1.plot(ep.pos[:, 1], ep.pos[:, 0], ":", color="#1f77b4", lw=1.6, label="rappeller")
    for i, (a, b) in enumerate(runs[:1]):
        for j in (0, 1):
            a1.annotate(
                "",
                xy=(ep.anchors[b, j, 1], ep.anchors[b, j, 0]),
                xytext=(ep.anchors[a, j, 1], ep.anchors[a, j, 0]),
                arrowprops={"arrowstyle": "-|>", "color": "#d62728", "lw": 1.6},
            )
        for idx, ls, lab in ((a, "-", "tethers at halt"), (b, "--", "tethers after retreat")):
            for j in (0, 1):
                a1.plot(
                    [ep.anchors[idx, j, 1], ep.pos[idx, 1]],
                    [ep.anchors[idx, j, 0], ep.pos[idx, 0]],
                    ls,
                    color="#777",
                    lw=0.8,
                    label=lab if j == 0 and i == 0 else None,
                )
    a1.plot(ep.anchors[0, :, 1], ep.anchors[0, :, 0], "s", color="#444", ms=5, label="anchors")
    a1.plot(
        ep.anchors[-1, :, 1],
        ep.anchors[-1, :, 0],
        "s",
        mfc="none",
        color="#d62728",
        ms=5,
        label="anchors, end",
    )
    a1.plot(goal[1], goal[0], "*", color="k", ms=8, label="waypoint")
    a1.set_ylim(1.0, min(ep.anchors[:, 0, 0].min(), 0) - 0.15)
    a1.set_xlim(-0.3, s.width + 0.3)
    a1.set_aspect("auto")
    a1.legend(loc="lower center", fontsize=6.5, ncol=2)
    a1.set_title("Top view near the edge (retreat arrows)")
    for a, b in runs:
        for ax in (a2, a3):
            ax.axvspan(t[a], t[b], color="#fde0dd", zorder=0)
    a2.plot(t, ten[:, 0], color="#1f77b4", lw=1.1, label="left tether (sim)")
    a2.plot(t, ten[:, 1], color="#ff7f0e", lw=1.1, label="right tether (sim)")
    a2.plot(t[1:], ep.force[1:], "k:", lw=1.0, label="controller's static model (max)")
    a2.axhline(f_max, color="#d62728", lw=1.0, label="F_max")
    a2.axhline(
        params.singular_enter * f_max,
        color="#d62728",
        lw=0.7,
        ls="--",
        label=f"enter {params.singular_enter:g} F_max / exit {params.singular_exit:g}",
    )
    a2.axhline(params.singular_exit * f_max, color="#d62728", lw=0.7, ls="--")
    a2.set(xlabel="time (s)", ylabel="tension (N)", title="Tether tension (shaded: retreat)")
    a2.legend(fontsize=6.5, loc="upper left")
    a3.plot(t, ep.pos[:, 0], color="#1f77b4", lw=1.2, label="rappeller x")
    a3.plot(t, ep.anchors[:, 0, 0], color="#d62728", lw=1.2, label="anchors x")
    a3.axhline(0.0, color="#8a7f66", lw=0.8)
    a3.set(xlabel="time (s)", ylabel="x down the slope (m)", title="Rappeller held, anchors back")
    a3.invert_yaxis()
    a3.legend(fontsize=6.5)
    png = save(fig, ctx, "fig4.png")
    return FigureResult(
        key="fig4",
        title="Fig. 4: anchors retreat to eliminate a singularity",
        paper="Approaching the anchors' line the tension rises; Avoid Singularities halts the "
        "rappeller and the anchors retreat, paying out tether to hold the rappeller in place; "
        "the singularity is eliminated and normal operation resumes (qualitative; no numbers).",
        side_by_side=[
            compare(
                "rappeller halts, anchors retreat",
                "yes",
                f"yes: {len(runs)} retreat(s), {retreat_s:.1f} s, anchors {anchor_back:.2f} m back",
                "as described",
            ),
            compare(
                "rappeller held in place during the retreat",
                "yes",
                f"drift {1000 * drift:.1f} mm",
                "as described",
            ),
            compare(
                "peak tension",
                "below F_max (graph)",
                f"{peak:.0f} N = {peak / f_max:.2f} F_max",
                "no paper number",
            ),
            compare(
                "static tension at the goal, no retreat / after",
                "→ ∞ as φ → 90°",
                f"{without:.0f} N / {with_retreat:.0f} N",
                "singularity avoided",
            ),
            compare(
                "normal operation resumes, goal reached",
                "yes",
                f"{'yes' if ep.success else 'no'}, error {100 * ep.final_error_m:.1f} cm",
                "",
            ),
        ],
        rows=[row],
        notes=[
            "Tensions are the simulator's (ground truth, mean over each 0.1 s step); the dotted "
            "line is the controller's static model m g sin α / (2 cos φ) solved for two tethers "
            "from the measured angles, which is what Avoid Singularities compares with "
            f"{params.singular_enter:g} F_max (enter) and {params.singular_exit:g} F_max (exit).",
            "Drift is the largest distance of the rappeller from where it halted, over the "
            "retreat; payout is the mean change of the tether lengths over the retreat.",
            "The left and right tensions differ while the wheels grip (traction 0.5): the wheels "
            "take an indeterminate share of the load, so the split is not the symmetric closed "
            "form; their x-components still balance m g sin α.",
        ],
        png=png,
        checks={
            "retreat_happened": bool(runs),
            "rappeller_held_within_1cm": drift < 0.01,
            "peak_under_f_max": peak < f_max,
            "goal_reached": ep.success,
        },
        summary={
            "peak_tension_n": peak,
            "peak_tension_over_f_max": peak / f_max,
            "rappeller_drift_during_retreat_m": drift,
            "anchor_retreat_m": anchor_back,
        },
    )
