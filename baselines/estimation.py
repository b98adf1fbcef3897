"""Filtering and calibration of the tether-based position estimate (used by Motion to Goal).

Between steps the estimate is filtered (:func:`track_position`): it is predicted with the
rappeller's velocity from the winch encoders (eq. 18 solved for ``(x', y')`` from the two
payout speeds, which measure the motion the tethers allow even when the wheels slip) and
corrected toward the new fix with time constant ``position_tau``. The anchors' reported
positions are filtered the same way with their commanded velocities (:func:`filter_anchors`):
in the presets their noise (2 cm) is the largest error of the fix.

Calibration (:func:`angle_residuals`, :func:`remove_angle_bias`): while the tethers are
straight at the start, each angle channel's mean difference from the angle implied by the
lengths is its zero offset, subtracted from then on.
"""

from __future__ import annotations

import math

from baselines.communicate import AnchorReport, TeamState
from baselines.evolve import evolve
from baselines.motion_to_goal import Estimate, geometric_length
from baselines.params import TeamConfig
from cliffbot_env.geometry import position_from_lengths, tether_angle, tether_unit

Vec = tuple[float, float]
Pair = tuple[Vec, Vec]


def blend_gain(dt: float, tau: float) -> float:
    """Per-step gain ``1 - exp(-dt / tau)`` of a first-order filter (1 when ``tau <= 0``).

    Args:
        dt: control step (s).
        tau: time constant (s); 0 or less disables the filter.
    """
    return 1.0 if tau <= 0.0 else 1.0 - math.exp(-dt / tau)


def filter_anchors(
    state: TeamState, previous: Pair | None, commanded: Pair, dt: float, tau: float
) -> Pair:
    """The anchors' positions (m), predicted with their commands and corrected by the reports.

    Args:
        state: the team snapshot (reported anchor positions).
        previous: last step's filtered positions, ``None`` at an episode's start.
        commanded: the anchors' velocities commanded last step (m/s).
        dt: control step (s).
        tau: time constant (s) of the correction; 0 uses the reports as they are.
    """
    meas = ((state.left.x, state.left.y), (state.right.x, state.right.y))
    if previous is None:
        return meas
    g = blend_gain(dt, tau)
    out = []
    for (px, py), (vx, vy), (mx, my) in zip(previous, commanded, meas):
        qx, qy = px + vx * dt, py + vy * dt
        out.append((qx + g * (mx - qx), qy + g * (my - qy)))
    return out[0], out[1]


def with_anchors(state: TeamState, anchors: Pair) -> TeamState:
    """The snapshot with the anchors' positions replaced (e.g. by filtered ones).

    Args:
        state: the team snapshot.
        anchors: left and right anchor positions (m).
    """
    (lx, ly), (rx, ry) = anchors
    left: AnchorReport = evolve(state.left, x=lx, y=ly)
    right: AnchorReport = evolve(state.right, x=rx, y=ry)
    return evolve(state, left=left, right=right)


def tether_velocity(state: TeamState, anchors: Pair, slack_tension: float) -> Vec | None:
    """The rappeller's velocity (m/s) from the winch encoders: eq. 18 solved for ``(x', y')``.

    ``S_i' + v_anchor_i . u_i(anchor end) = v . u_i(rappeller end)`` for both tethers. ``None``
    when a tether is slack (its payout does not constrain the motion) or the tethers are
    nearly parallel.

    Args:
        state: the team snapshot (winch speeds, angles, load cells).
        anchors: the anchors' velocities (m/s).
        slack_tension: tension (N) below which a tether counts as slack.
    """
    rows, rhs = [], []
    for i in (0, 1):
        a = state.anchor(i)
        if a.tension < slack_tension:
            return None
        ux, uy = tether_unit(state.phi_rappeller(i), i)
        bx, by = tether_unit(a.phi_anchor, i)
        rows.append((ux, uy))
        rhs.append(a.winch_speed + anchors[i][0] * bx + anchors[i][1] * by)
    (a11, a12), (a21, a22) = rows
    det = a11 * a22 - a12 * a21
    if abs(det) < 0.05:
        return None
    return (rhs[0] * a22 - a12 * rhs[1]) / det, (a11 * rhs[1] - a21 * rhs[0]) / det


def track_position(
    previous: Estimate | None, fix: Estimate, velocity: Vec, dt: float, tau: float
) -> Estimate:
    """The filtered estimate: ``previous`` moved by ``velocity``, corrected toward ``fix``.

    Args:
        previous: last step's estimate (``None``: take the fix).
        fix: this step's estimate from the tethers.
        velocity: the rappeller's velocity over the last step (m/s).
        dt: control step (s).
        tau: time constant (s) of the correction; 0 returns the fix.
    """
    if previous is None or fix.source != "tethers" or not math.isfinite(previous.x):
        return fix
    qx, qy = previous.x + velocity[0] * dt, previous.y + velocity[1] * dt
    g = blend_gain(dt, tau)
    return Estimate(qx + g * (fix.x - qx), qy + g * (fix.y - qy))


Bias = tuple[float, float, float, float]  # phi_anchor_l, phi_rappeller_l, phi_anchor_r, phi_r_r


def angle_residuals(state: TeamState, config: TeamConfig) -> Bias | None:
    """Each angle reading minus the angle at the position the lengths give (rad).

    ``(anchor left, rappeller left, anchor right, rappeller right)``; ``None`` when the length
    circles do not meet. Valid while both tethers are straight and taut (at deployment).

    Args:
        state: the team snapshot.
        config: the tether properties for the stretch correction.
    """
    al, ar = (state.left.x, state.left.y), (state.right.x, state.right.y)
    p = position_from_lengths(
        al,
        geometric_length(state.left.length, state.left.tension, config),
        ar,
        geometric_length(state.right.length, state.right.tension, config),
    )
    if p is None:
        return None
    out = []
    for i in (0, 1):
        a = state.anchor(i)
        predicted = tether_angle(p[0], p[1], a.x, a.y, i)
        out.append(math.remainder(a.phi_anchor - predicted, math.tau))
        out.append(math.remainder(state.phi_rappeller(i) - predicted, math.tau))
    return out[0], out[1], out[2], out[3]


def remove_angle_bias(state: TeamState, bias: Bias) -> TeamState:
    """The snapshot with each angle channel's calibrated offset subtracted.

    Args:
        state: the team snapshot.
        bias: offsets (rad) in :func:`angle_residuals` order.
    """
    rap = evolve(
        state.rappeller,
        phi_l=state.rappeller.phi_l - bias[1],
        phi_r=state.rappeller.phi_r - bias[3],
    )
    left = evolve(state.left, phi_anchor=state.left.phi_anchor - bias[0])
    right = evolve(state.right, phi_anchor=state.right.phi_anchor - bias[2])
    return evolve(state, left=left, right=right, rappeller=rap)
