"""Fig. 4: the singularity retreat (section 4.1, Avoid Singularities).

"When the rappeller retreats up the cliff the tether angles become large and tether forces
increase. In this situation, the Avoid Singularities behavior commands the rappeller to halt
and the anchors retreat. The anchors payout tether as they retreat to maintain the rappeller's
position. These actions eliminate the singularities and the controller resumes normal
operation." The paper shows the manoeuvre with a superimposed graph of tension from its
simulation, without numbers.

We run the paper's controller on ``singularity_retreat``: anchors 4 m apart, 0.2 m behind the
edge; the rappeller climbs from 2 m down to a waypoint 15 cm below the edge, where the static
tension ``m g sin(alpha) / (2 cos(phi))`` with the anchors where they started would exceed
``F_max`` (the report gives both numbers).

:func:`measure` runs the episode and reduces it (no matplotlib), :func:`draw` makes the PNG,
:func:`explain` writes the verdicts from the measurement's checks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from baselines import Params
from cliffbot_env import geometry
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

PRESET = "singularity_retreat"
HELD_M = 0.01  # the rappeller counts as held when it drifts less than this during a retreat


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


@dataclass
class Fig4Data:
    """The retreat episode and what it shows.

    Attributes:
        episode: the controller episode on :data:`PRESET`.
        params: the controller's parameters (thresholds of Avoid Singularities).
        runs: ``(start, stop)`` step ranges won by Avoid Singularities.
        peak_n: the largest true tension (N), at record ``i_peak``.
        drift_m: largest distance of the rappeller from where it halted, over the retreats.
        retreat_s: time spent in retreats (s).
        payout_m: mean change of the tether lengths over the first retreat (m).
        anchor_back_m: how far the anchors went back up the slope (m).
        without_n: static tension at the goal with the anchors at their start (N).
        with_retreat_n: static tension at the final position with the anchors' final line (N).
        split_n: the largest difference between left and right tension (N).
    """

    episode: Episode
    params: Params
    runs: list[tuple[int, int]]
    peak_n: float
    i_peak: int
    drift_m: float
    retreat_s: float
    payout_m: float
    anchor_back_m: float
    without_n: float
    with_retreat_n: float
    split_n: float

    @property
    def f_max(self) -> float:
        """The tethers' safe working tension (N)."""
        return self.episode.scenario.tether.f_max

    def checks(self) -> dict[str, bool]:
        """The findings the paper describes, each as pass/fail."""
        return {
            "retreat_happened": bool(self.runs),
            "rappeller_held_within_1cm": bool(self.runs) and self.drift_m < HELD_M,
            "peak_under_f_max": self.peak_n < self.f_max,
            "goal_over_f_max_without_retreat": self.without_n > self.f_max,
            "goal_reached": self.episode.success,
        }


def measure(ctx: Context, **params: Any) -> Fig4Data:
    """Run the paper's controller on :data:`PRESET` and reduce the episode.

    Args:
        ctx: the run's context.
        **params: controller parameters on top of the paper's configuration (the tests switch
            Avoid Singularities off with a threshold it never reaches).
    """
    ep = run_episode(PRESET, "paper", **params)
    s = ep.scenario
    ctx.tick("fig4")
    runs = spans(np.array([m == "singularity" for m in ep.modes]))
    drift, retreat_s, payout = 0.0, 0.0, 0.0
    for a, b in runs:  # step a's command is applied between records a and a + 1
        p0 = ep.pos[a]
        drift = max(drift, float(np.max(np.hypot(*(ep.pos[a : b + 1] - p0).T))))
        retreat_s += float(ep.t[b] - ep.t[a])
    if runs:
        a, b = runs[0]
        payout = float(
            np.mean(
                np.hypot(*(ep.pos[b] - ep.anchors[b]).T) - np.hypot(*(ep.pos[a] - ep.anchors[a]).T)
            )
        )
    goal = s.waypoints[-1]
    alpha = math.radians(s.slope[0][1])
    phi_fixed = math.atan2(s.width / 2, goal[0] - s.anchor_x)
    phi_end = math.atan2(s.width / 2, ep.pos[-1, 0] - float(ep.anchors[-1, :, 0].mean()))
    m, g = s.rappeller.mass, s.gravity
    names = Params.names()
    return Fig4Data(
        episode=ep,
        params=Params(**{k: v for k, v in {**CONFIGS["paper"], **params}.items() if k in names}),
        runs=runs,
        peak_n=float(ep.tension.max()),
        i_peak=int(np.argmax(ep.tension.max(axis=1))),
        drift_m=drift,
        retreat_s=retreat_s,
        payout_m=payout,
        anchor_back_m=float(ep.anchors[0, 0, 0] - ep.anchors[:, 0, 0].min()),
        without_n=geometry.static_tension_midpoint(m, g, alpha, phi_fixed),
        with_retreat_n=geometry.static_tension_midpoint(m, g, alpha, phi_end),
        split_n=float(np.max(np.abs(ep.tension[:, 0] - ep.tension[:, 1]))),
    )


def draw(d: Fig4Data, out: Path) -> str:
    """Top view with the retreat, tension over time, rappeller and anchors over time."""
    from eval.paper.plot import cliff_axes, figure, save

    ep, s, runs, params = d.episode, d.episode.scenario, d.runs, d.params
    t, ten, f_max, goal = ep.t, ep.tension, d.f_max, s.waypoints[-1]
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
    return save(fig, out, "fig4.png")


def explain(d: Fig4Data, png: str) -> FigureResult:
    """The side-by-side rows, notes and checks, from the measurement."""
    ep, s, params, f_max = d.episode, d.episode.scenario, d.params, d.f_max
    checks = d.checks()
    retreat = checks["retreat_happened"]
    row = episode_row(
        ep,
        preset=PRESET,
        f_max_n=f_max,
        peak_tension_over_f_max=round(d.peak_n / f_max, 4),
        peak_time_s=round(float(ep.t[d.i_peak]), 2),
        retreat_episodes=len(d.runs),
        retreat_time_s=round(d.retreat_s, 2),
        rappeller_drift_during_retreat_m=round(d.drift_m, 4),
        anchor_retreat_m=round(d.anchor_back_m, 4),
        tether_payout_during_retreat_m=round(d.payout_m, 4),
        static_tension_at_goal_without_retreat_n=round(d.without_n, 2),
        static_tension_at_goal_after_retreat_n=round(d.with_retreat_n, 2),
    )
    avoided = checks["goal_over_f_max_without_retreat"] and d.with_retreat_n < f_max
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
                f"{verdict(retreat, 'yes', 'no')}: {len(d.runs)} retreat(s), "
                f"{d.retreat_s:.1f} s, anchors {d.anchor_back_m:.2f} m back",
                verdict(retreat, "as described", "no retreat"),
            ),
            compare(
                "rappeller held in place during the retreat",
                "yes",
                f"drift {1000 * d.drift_m:.1f} mm" if retreat else "no retreat",
                verdict(
                    checks["rappeller_held_within_1cm"],
                    "as described",
                    f"not held within {100 * HELD_M:g} cm" if retreat else "no retreat",
                ),
            ),
            compare(
                "peak tension",
                "below F_max (graph)",
                f"{d.peak_n:.0f} N = {d.peak_n / f_max:.2f} F_max",
                verdict(checks["peak_under_f_max"], "below F_max, as in the graph", "over F_max"),
            ),
            compare(
                "static tension at the goal, no retreat / after",
                "→ ∞ as φ → 90°",
                f"{d.without_n:.0f} N / {d.with_retreat_n:.0f} N (F_max {f_max:.0f} N)",
                verdict(avoided, "singularity avoided", "not avoided"),
            ),
            compare(
                "normal operation resumes, goal reached",
                "yes",
                f"{verdict(ep.success, 'yes', 'no')}, error {100 * ep.final_error_m:.1f} cm",
                verdict(ep.success, "as described", "goal not reached"),
            ),
        ],
        rows=[row],
        notes=[
            "Tensions are the simulator's (ground truth, mean over each control step); the "
            "dotted line is the controller's static model m g sin α / (2 cos φ) solved for two "
            "tethers from the measured angles, which is what Avoid Singularities compares with "
            f"{params.singular_enter:g} F_max (enter) and {params.singular_exit:g} F_max (exit).",
            "Drift is the largest distance of the rappeller from where it halted, over the "
            "retreat; payout is the mean change of the tether lengths over the retreat.",
            f"The left and right tensions differ by up to {d.split_n:.0f} N while the wheels "
            f"grip (traction μ = {s.rappeller.traction_mu:g}): the wheels take an indeterminate "
            "share of the load, so the split is not the symmetric closed form.",
        ],
        png=png,
        checks=checks,
        summary={
            "peak_tension_n": d.peak_n,
            "peak_tension_over_f_max": d.peak_n / f_max,
            "rappeller_drift_during_retreat_m": d.drift_m,
            "anchor_retreat_m": d.anchor_back_m,
        },
    )


def run(ctx: Context) -> FigureResult:
    """The retreat: tension over time, the rappeller held, the anchors retreating."""
    d = measure(ctx)
    return explain(d, draw(d, ctx.out))
