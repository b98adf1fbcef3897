"""Waypoint Navigation (paper section 4.1, Fig. 3): the top behavior, moving the team to a goal.

"This behavior commands the three robots to move the rappeller to a desired location. The
outputs of this behavior are velocity vectors for the rappeller robot, anchor robots, and
tethers. The Communicate and Velocity Sync behaviors contribute to the Waypoint Navigation
behavior."

:func:`navigate` is one control step of the whole hierarchy, a pure function of the team
snapshot and the memory of the last step:

1. Avoid Tether Catch detects catches (the caught tethers' readings leave the estimate);
2. Motion to Goal estimates the position (Appendix) and its heading membership;
3. Avoid Tether Catch replaces it by a potential-field membership while freeing a tether;
4. Maintain Safe Heading forbids headings into the workspace map's unsafe regions (looking
   ahead ``look_ahead``, or only as far as the target when it is nearer: the team stops there);
5. fusion multiplies the memberships and takes the centre of gravity (widening Motion to Goal's
   triangle, then aborting, when nothing is acceptable);
6. arbitration: Avoid Singularities, then Haul, then the fused output;
7. Velocity Sync turns the winner into winch speeds.

The goal is the mission's current waypoint (observation 22-23); the environment advances it
when the rappeller arrives. A waypoint in an unsafe part of the map (beside a rock, outside the
anchors' span) is replaced by the nearest safe point: the team goes as close as it may.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from baselines.anchor_placement import anchor_placement
from baselines.arbitration import STILL, arbitrate
from baselines.avoid_singularities import avoid_singularities
from baselines.avoid_tether_catch import (
    CatchMemory,
    avoid_tether_catch,
    detect_catch,
    obstacle_discs,
)
from baselines.communicate import TeamState
from baselines.estimation import (
    Bias,
    angle_residuals,
    filter_anchors,
    remove_angle_bias,
    tether_velocity,
    track_position,
    with_anchors,
)
from baselines.fusion import fuse
from baselines.haul import HaulMemory, haul
from baselines.headings import triangle
from baselines.maintain_safe_heading import (
    ConvexRegion,
    nearest_safe,
    safe_heading_membership,
    workspace_map,
)
from baselines.motion_to_goal import Estimate, estimate_position, goal_speed
from baselines.params import DEG, Params, TeamConfig
from baselines.velocity_sync import winch_speeds

Vec = tuple[float, float]
LOOK_FLOOR = 1e-3  # m: Maintain Safe Heading's shortest look-ahead (at the target itself)


@dataclass(frozen=True)
class Memory:
    """What the team remembers between steps of one episode (all behaviors' memories).

    Attributes:
        estimate: last position estimate (for dead reckoning).
        haul: Haul's filter and counter.
        catch: Avoid Tether Catch's corners, sub-goal and counters.
        singular: whether Avoid Singularities was active (hysteresis).
        start_y: the anchors' ``y`` at the first step (anchor placement's reference).
        anchors: the anchors' filtered positions (m).
        anchor_command: the anchors' velocities commanded last step (m/s).
        angle_sum: sums of the angle channels' calibration residuals (rad).
        angle_count: calibration steps summed so far.
    """

    estimate: Estimate | None = None
    haul: HaulMemory = field(default_factory=HaulMemory)
    catch: CatchMemory = field(default_factory=CatchMemory)
    singular: bool = False
    start_y: tuple[float, float] | None = None
    anchors: tuple[Vec, Vec] | None = None
    anchor_command: tuple[Vec, Vec] = STILL
    angle_sum: Bias = (0.0, 0.0, 0.0, 0.0)
    angle_count: int = 0


@dataclass(frozen=True)
class TeamCommand:
    """The team's command for one step, in physical units.

    Attributes:
        mode: the arbitration winner (``"fusion"``, ``"haul"``, ``"singularity"``, ``"abort"``).
        drive: rappeller desired velocity (m/s).
        winch: left and right winch payout speeds (m/s, + pays out).
        anchors: left and right anchor velocities (m/s).
        estimate: the rappeller's estimated position.
        heading: the fused heading (rad), ``None`` if none was acceptable.
        target: the point pursued (goal or sub-goal, m).
        caught: which tethers are caught.
        force: the larger static tether force (N).
    """

    mode: str
    drive: Vec
    winch: tuple[float, float]
    anchors: tuple[Vec, Vec]
    estimate: Estimate
    heading: float | None = None
    target: tuple[float, float] = (0.0, 0.0)
    caught: tuple[bool, bool] = (False, False)
    force: float = 0.0

    def to_action(self, config: TeamConfig) -> np.ndarray:
        """The ``CliffDescent-v0`` action (8,), float32 in [-1, 1].

        Args:
            config: the speed limits that scale each action component.
        """
        a_scale = config.anchor_speed if config.anchor_speed > 0.0 else math.inf
        (lx, ly), (rx, ry) = self.anchors
        a = np.array(
            [
                self.drive[0] / config.max_speed,
                self.drive[1] / config.max_speed,
                self.winch[0] / config.winch_speed,
                self.winch[1] / config.winch_speed,
                lx / a_scale,
                ly / a_scale,
                rx / a_scale,
                ry / a_scale,
            ],
            dtype=np.float32,
        )
        return np.clip(a, -1.0, 1.0)


def _fused_heading(msh, catch_out, params: Params) -> float | None:
    heading, _ = fuse(msh, catch_out.membership)
    if heading is None:
        for width in params.goal_widening_deg:
            heading, _ = fuse(msh, triangle(catch_out.heading, width * DEG))
            if heading is not None:
                break
    return heading


def navigate(
    state: TeamState,
    memory: Memory,
    config: TeamConfig,
    params: Params,
    regions: tuple[ConvexRegion, ...] = (),
    anchor_placement_on: bool = False,
) -> tuple[TeamCommand, Memory]:
    """One step of the behavior hierarchy: ``(command, new memory)``.

    Args:
        state: the team snapshot (Communicate).
        memory: the memory of the last step (``Memory()`` at an episode's start).
        config: what the team knows a priori.
        params: the controller's parameters.
        regions: the a priori unsafe regions, grown (:func:`static_regions`).
        anchor_placement_on: move the anchors by the section 6 rules.
    """
    rap = state.rappeller
    start_y = memory.start_y or (state.left.y, state.right.y)
    dt = config.dt
    anchor_pos = filter_anchors(state, memory.anchors, memory.anchor_command, dt, params.anchor_tau)
    state = with_anchors(state, anchor_pos)
    caught, catch_mem = detect_catch(state, memory.catch, params, dt)
    angle_sum, angle_count = memory.angle_sum, memory.angle_count
    if params.calibrate_angles:
        if angle_count < params.calibration_steps:
            res = angle_residuals(state, config)
            if res is not None:
                angle_sum = tuple(s + r for s, r in zip(angle_sum, res))  # type: ignore[assignment]
                angle_count += 1
        else:
            sl, sa, sr, sb = angle_sum
            bias = (sl / angle_count, sa / angle_count, sr / angle_count, sb / angle_count)
            state = remove_angle_bias(state, bias)
    fix = estimate_position(state, caught, memory.estimate, config, params, memory.catch.supports)
    measured = rap.velocity
    moved = tether_velocity(state, memory.anchor_command, params.slack_tension) or measured
    est = track_position(memory.estimate, fix, moved, dt, params.position_tau)
    goal = (rap.goal_x, rap.goal_y)
    singular = avoid_singularities(state, memory.singular, config, params, caught)
    heading, desired, anchors, target = None, None, STILL, goal
    if math.isfinite(est.x) and math.isfinite(est.y):
        wmap = workspace_map(state, config, params, regions + obstacle_discs(catch_mem, params))
        if not wmap.is_safe(*goal):
            goal = nearest_safe(goal[0], goal[1], wmap)
        catch_out, catch_mem = avoid_tether_catch(
            state, est, goal, caught, catch_mem, wmap, params.goal_half_width_deg, config, params,
            fix,
        )  # fmt: skip
        target = catch_out.target
        # no further than the target: a heading that stops there enters nothing beyond it
        reach = min(params.look_ahead, max(math.dist((est.x, est.y), target), LOOK_FLOOR))
        msh = safe_heading_membership(est.x, est.y, wmap, reach)
        heading = _fused_heading(msh, catch_out, params)
        if heading is not None:
            speed = 0.0 if catch_out.wait else goal_speed(math.dist((est.x, est.y), target),
                                                           config, params)  # fmt: skip
            desired = (speed * math.cos(heading), speed * math.sin(heading))
        if catch_out.wait:
            anchors = catch_out.anchor_velocities
        elif anchor_placement_on:
            anchors = anchor_placement(state, est, goal, start_y, config, params)
    haul_out, haul_mem = haul(desired or (0.0, 0.0), measured, rap.steer, memory.haul, params, dt)
    decision = arbitrate(singular, haul_out, desired, measured, anchors)
    f_l, f_r = singular.tensions
    loaded = (f_l > 2.0 * params.slack_tension, f_r > 2.0 * params.slack_tension)
    winch = winch_speeds(state, decision.follow, decision.anchors, caught, loaded, params)
    command = TeamCommand(
        decision.mode, decision.drive, winch, decision.anchors, est, heading, target, caught,
        singular.force,
    )  # fmt: skip
    new = Memory(
        est, haul_mem, catch_mem, singular.active, start_y, anchor_pos, decision.anchors,
        angle_sum, angle_count,
    )  # fmt: skip
    return command, new
