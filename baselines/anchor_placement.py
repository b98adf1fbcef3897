"""Anchor placement from the sensitivity rules of paper section 6 (the paper's future work).

"When descending and ascending the cliff (theta = 0 and 180 deg), the rappeller should operate in
the center of the workspace and wide workspaces should be avoided [...]. Second, for general
rappeller motions (e.g., theta = 90 deg) avoid narrow workspaces. This will keep tether angles
high (i.e. phi_i not close to 0 deg)." and "The anchors can be relocated to maintain low
sensitivity based on desired rappeller motion."

For the current leg (estimated position to goal):

* a "0 deg traverse" (within ``place_vertical_deg`` of straight down or up): the anchors close in
  about the leg, to a half-span that gives ``place_narrow_phi_deg`` at the leg's lower end;
* any other leg: they spread to a half-span that gives ``place_general_phi_deg`` (45 deg) at the
  leg's middle.

The half-span is at least ``place_min_half_span``; the rappeller and the goal stay
``place_margin`` inside the span; the anchors move only across the slope (never toward the edge),
at most ``place_room`` beyond their start positions, with a proportional law of gain
``place_gain`` limited to their top speed. Off by default (``anchor_placement=False``).
"""

from __future__ import annotations

import math

from baselines.communicate import TeamState
from baselines.motion_to_goal import Estimate
from baselines.params import DEG, Params, TeamConfig

Point = tuple[float, float]
Vec = tuple[float, float]


def placement_targets(
    state: TeamState, est: Estimate, goal: Point, start_y: tuple[float, float], params: Params
) -> tuple[float, float]:
    """Target ``y`` (m) of the left and right anchors for the leg ``est -> goal``.

    Args:
        state: the team snapshot (anchor positions).
        est: the rappeller's estimated position.
        goal: the goal (m).
        start_y: the anchors' ``y`` at the start of the episode (m), for ``place_room``.
        params: the ``place_*`` parameters.
    """
    x_a = 0.5 * (state.left.x + state.right.x)
    heading = math.atan2(goal[1] - est.y, goal[0] - est.x)
    vertical = abs(math.sin(heading)) <= math.sin(params.place_vertical_deg * DEG)
    if vertical:
        reach = max(est.x, goal[0]) - x_a
        half = reach * math.tan(params.place_narrow_phi_deg * DEG)
    else:
        reach = 0.5 * (est.x + goal[0]) - x_a
        half = reach * math.tan(params.place_general_phi_deg * DEG)
    half = max(half, params.place_min_half_span)
    centre = 0.5 * (est.y + goal[1])
    low, high = min(est.y, goal[1]), max(est.y, goal[1])
    y_l = min(centre - half, low - params.place_margin)
    y_r = max(centre + half, high + params.place_margin)
    y_l = max(y_l, start_y[0] - params.place_room)
    y_r = min(y_r, start_y[1] + params.place_room)
    return y_l, y_r


def anchor_placement(
    state: TeamState,
    est: Estimate,
    goal: Point,
    start_y: tuple[float, float],
    config: TeamConfig,
    params: Params,
) -> tuple[Vec, Vec]:
    """The anchors' velocities (m/s) toward their placement targets.

    Args:
        state: the team snapshot.
        est: the rappeller's estimated position.
        goal: the goal (m).
        start_y: the anchors' ``y`` at the start of the episode (m).
        config: the anchors' top speed (zero for fixed winches: no motion).
        params: the ``place_*`` parameters.
    """
    if config.fixed_anchors:
        return (0.0, 0.0), (0.0, 0.0)
    targets = placement_targets(state, est, goal, start_y, params)
    out = []
    for i, target in enumerate(targets):
        v = params.place_gain * (target - state.anchor(i).y)
        out.append((0.0, max(-config.anchor_speed, min(config.anchor_speed, v))))
    return out[0], out[1]
