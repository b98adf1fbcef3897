"""Motion to Goal (paper section 4.1, Appendix): where the rappeller is, and a heading to the goal.

Position from the tether measurements (Appendix, Fig. 16), for anchors at ``a_L``, ``a_R``; the
equations themselves are in :mod:`cliffbot_env.geometry`:

* eq. 16 (angles): ``p = a_L + r_L (cos phi_L, sin phi_L) = a_R + r_R (cos phi_R, -sin phi_R)``,
  two rays that meet at the rappeller (:func:`position_from_angles`);
* eq. 15 (lengths): ``S_L = |p - a_L|``, ``S_R = |p - a_R|``, two circles
  (:func:`position_from_lengths`), with the paid-out length corrected for the line's stretch,
  ``S = L + T max(L, L_min) / EA`` (:func:`geometric_length`).

:func:`estimate_position` combines them by weighted least squares (Gauss-Newton, Huber weights)
over every reading of the tethers that are not caught: both ends' angles and the length. Angles
alone fix the position poorly far down a narrow workspace (the rays become parallel); lengths
alone poorly near the top (the circles become tangent); together they are well conditioned
everywhere. The paper's controller (``position_from="angles"``, ``robust_k=None``) fits the
angles alone, every reading at full weight. A caught tether (its angles at the two ends differ,
Avoid Tether Catch) bends round a rock: its anchor-end angle is left out, and its rappeller-end
angle and its length past the corner are used from the corner Avoid Tether Catch estimated.
With no usable reading the estimate is dead-reckoned from the wheel encoders. With noise-free
readings every variant returns the true position.

The estimate is filtered between steps and the angles calibrated in
:mod:`baselines.estimation`.

The behavior's output is a triangular heading membership centred on the goal direction
(Fig. 6, middle right).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from baselines.communicate import TeamState
from baselines.headings import triangle
from baselines.params import DEG, Params, TeamConfig
from cliffbot_env.geometry import (
    SIDE,
    position_from_angles,
    position_from_lengths,
    tether_unit,
)

Point = tuple[float, float]


@dataclass(frozen=True)
class Estimate:
    """An estimate of the rappeller's position.

    Attributes:
        x: down the slope (m).
        y: across the slope (m).
        source: ``"tethers"`` or ``"dead_reckoning"``.
    """

    x: float
    y: float
    source: str = "tethers"


def geometric_length(length: float, tension: float, config: TeamConfig) -> float:
    """Length of the tether path (m) from the paid-out length and the load cell.

    The line stretches by ``T / k`` with ``k = EA / max(L, L_min)`` (the simulator's line and a
    real one alike); at 200 N and 2.5 m that is 2.5 cm, the lab's whole tolerance.

    Args:
        length: paid-out length (m).
        tension: measured tension (N); negative readings count as zero.
        config: the tether's EA and minimum length.
    """
    return length + max(tension, 0.0) * max(length, config.min_length) / config.ea


def _readings(state, caught, supports, config, params) -> list[tuple]:
    """``(kind, tether, value, sigma, origin x, origin y)`` rows of the readings the estimator
    uses: a straight tether's two angles and length, from its anchor; a caught tether's angle
    at the rappeller and its length past the corner, from a known corner."""
    rows = []
    sig_phi, sig_len = params.sigma_phi_deg * DEG, params.sigma_length
    for i in (0, 1):
        a = state.anchor(i)
        path = geometric_length(a.length, a.tension, config)
        angles: tuple[float, ...]
        if caught[i]:
            c = supports[i]
            if c is None:
                continue
            ox, oy, angles = c[0], c[1], (state.phi_rappeller(i),)
            path -= math.hypot(c[0] - a.x, c[1] - a.y)
        else:
            ox, oy, angles = a.x, a.y, (a.phi_anchor, state.phi_rappeller(i))
        if params.position_from != "lengths":
            rows += [("phi", i, phi, sig_phi, ox, oy) for phi in angles]
        if params.position_from != "angles" and path > 0.0:
            rows.append(("len", i, path, sig_len, ox, oy))
    return rows


def _initial_guess(state, caught, rows, config, params):
    if not any(caught):
        al, ar = (state.left.x, state.left.y), (state.right.x, state.right.y)
        if params.position_from == "angles":
            p = position_from_angles(al, state.left.phi_anchor, ar, state.right.phi_anchor)
        else:
            p = position_from_lengths(
                al,
                geometric_length(state.left.length, state.left.tension, config),
                ar,
                geometric_length(state.right.length, state.right.tension, config),
            )
        if p is not None:
            return p
    for i in (0, 1):  # one tether: its angle and length from its origin (polar)
        phis = [z for kind, j, z, _, _, _ in rows if kind == "phi" and j == i]
        lens = [(z, ox, oy) for kind, j, z, _, ox, oy in rows if kind == "len" and j == i]
        if lens:
            d, ox, oy = lens[0]
            ux, uy = tether_unit(phis[-1] if phis else state.phi_rappeller(i), i)
            return ox + d * ux, oy + d * uy
    return None


def estimate_position(
    state: TeamState,
    caught: tuple[bool, bool],
    previous: Estimate | None,
    config: TeamConfig,
    params: Params,
    supports: tuple[Point | None, Point | None] = (None, None),
    iterations: int = 8,
) -> Estimate:
    """The rappeller's position from the tether readings (Appendix eq. 15-16).

    Args:
        state: the team snapshot.
        caught: per tether, whether it is caught on a rock (its anchor-end readings are then
            skipped).
        previous: last step's estimate, for dead reckoning when no tether can be used.
        config: a priori tether properties (for the stretch correction).
        params: ``position_from``, ``sigma_phi_deg``, ``sigma_length``, ``robust_k``.
        supports: per tether, the corner it is caught on if known (Avoid Tether Catch's
            estimate): its angle at the rappeller and its length past the corner still fix the
            position.
        iterations: Gauss-Newton iterations (2 unknowns; 3-4 converge to 1e-9 m).
    """
    rows = _readings(state, caught, supports, config, params)
    guess = _initial_guess(state, caught, rows, config, params) if rows else None
    if guess is None:
        if previous is None:
            return Estimate(float("nan"), float("nan"), "dead_reckoning")
        vx, vy = state.rappeller.velocity
        return Estimate(previous.x + vx * config.dt, previous.y + vy * config.dt, "dead_reckoning")
    x, y = guess
    k = params.robust_k
    for _ in range(iterations):
        h11 = h12 = h22 = g1 = g2 = 0.0
        for kind, i, z, sigma, ox, oy in rows:
            dx, dy = x - ox, y - oy
            r2 = dx * dx + dy * dy
            if r2 < 1e-12:
                continue
            if kind == "phi":
                s = SIDE[i]
                res = math.remainder(z - math.atan2(s * dy, dx), math.tau)
                jx, jy = -s * dy / r2, s * dx / r2
            else:
                r = math.sqrt(r2)
                res = z - r
                jx, jy = dx / r, dy / r
            e = abs(res) / sigma
            w = (1.0 if k is None or e <= k else k / e) / (sigma * sigma)
            h11 += w * jx * jx
            h12 += w * jx * jy
            h22 += w * jy * jy
            g1 += w * jx * res
            g2 += w * jy * res
        det = h11 * h22 - h12 * h12
        if det <= 1e-12 * max(h11 * h22, 1e-300):
            break
        step_x = (h22 * g1 - h12 * g2) / det
        step_y = (h11 * g2 - h12 * g1) / det
        x, y = x + step_x, y + step_y
        if step_x * step_x + step_y * step_y < 1e-20:
            break
    return Estimate(x, y)


def goal_heading(est: Estimate, goal: tuple[float, float]) -> tuple[float, float]:
    """Heading (rad) and distance (m) from the estimated position to the goal.

    Args:
        est: the rappeller's estimated position.
        goal: the goal (m).
    """
    dx, dy = goal[0] - est.x, goal[1] - est.y
    return math.atan2(dy, dx), math.hypot(dx, dy)


def goal_membership(heading: float, half_width_deg: float) -> np.ndarray:
    """Motion to Goal's output: a triangle of the given half-width centred on ``heading``.

    Args:
        heading: direction to the goal (rad).
        half_width_deg: the triangle's half-width (deg); 7.5 reproduces Fig. 6.
    """
    return triangle(heading, half_width_deg * DEG)


def goal_speed(distance: float, config: TeamConfig, params: Params) -> float:
    """Drive speed (m/s): cruise far from the goal, a linear ramp down within ``slow_radius``
    (none when it is 0).

    Args:
        distance: distance to the goal (m).
        config: the rappeller's top speed.
        params: ``speed_frac``, ``slow_radius``, ``min_speed_frac``.
    """
    if params.slow_radius <= 0.0:
        return config.max_speed * params.speed_frac
    ramp = min(1.0, max(params.min_speed_frac, distance / params.slow_radius))
    return config.max_speed * params.speed_frac * ramp
