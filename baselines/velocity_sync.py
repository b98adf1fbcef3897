"""Velocity Sync (paper section 4.1, eq. 2 with the Appendix's eq. 18 signs).

The winch speeds are the projection of the rappeller's velocity on the tether unit vectors:

    S_L' = cos(phi_L) x' + sin(phi_L) y'        S_R' = cos(phi_R) x' - sin(phi_R) y'     (eq. 18)

(eq. 1 prints ``T = [-cos phi, sin phi]``, a misprint: docs/physics.md). In normal operation
the velocity is the *measured* one, "measured by averaging wheel encoders": the encoder speed
along the steering angle. With moving anchors the line also shortens by the anchor's velocity
along the tether, so ``S_i' = v_rappeller . u_i - v_anchor_i . u_i``.

Which angle: the rappeller's motion changes the tether's last segment and the anchor's motion
its first, so the rappeller term uses the angle at the rappeller gimbal and the anchor term the
angle at the anchor gimbal. For a straight tether the two read the same line, and their mean
halves the noise; for a tether caught on a rock (the two differ) this keeps the sync exact.

A tether that reads slack although the static model says it carries load is reeled in at
``take_up_speed`` on top: the winch's keep-tension loop (stability requirement 1, section 3.1).
"""

from __future__ import annotations

import math

from baselines.communicate import TeamState
from baselines.params import Params
from cliffbot_env.geometry import tether_rates_moving as tether_rates

Vec = tuple[float, float]


def sync_angles(state: TeamState, i: int, caught: bool) -> tuple[float, float]:
    """(angle for the rappeller term, angle for the anchor term) of tether ``i`` (rad).

    Args:
        state: the team snapshot.
        i: 0 left, 1 right.
        caught: whether the tether is caught (bent): then each end's own angle is used,
            otherwise the mean of the two readings of the one straight line.
    """
    phi_a, phi_r = state.anchor(i).phi_anchor, state.phi_rappeller(i)
    if caught:
        return phi_r, phi_a
    mean = phi_a + 0.5 * math.remainder(phi_r - phi_a, math.tau)
    return mean, mean


def winch_speeds(
    state: TeamState,
    v_rappeller: Vec,
    v_anchors: tuple[Vec, Vec],
    caught: tuple[bool, bool],
    loaded: tuple[bool, bool],
    params: Params,
) -> tuple[float, float]:
    """Velocity Sync's winch commands (m/s, + pays out) for this step.

    Args:
        state: the team snapshot (tether angles, load cells).
        v_rappeller: the rappeller velocity to follow (measured, or Haul's filtered one).
        v_anchors: the anchors' commanded velocities (m/s).
        caught: per tether, whether it is caught (Avoid Tether Catch).
        loaded: per tether, whether the static model says it carries load (take-up allowed).
        params: ``take_up_speed``, ``slack_tension``.
    """
    pr, pa = zip(*(sync_angles(state, i, caught[i]) for i in (0, 1)))
    rates = list(tether_rates(pr, pa, v_rappeller, v_anchors))
    for i in (0, 1):
        if loaded[i] and state.anchor(i).tension < params.slack_tension:
            rates[i] -= params.take_up_speed
    return rates[0], rates[1]
