"""Avoid Tether Catch (paper sections 3.2 and 4.1, Fig. 5).

"Tether catches are detected, and obstacle location can be estimated, using tether angles at the
rappeller and at the anchor. This behavior creates an unsafe region based on the approximate
obstacle location. A sub-goal is then placed between the obstacle and the anchor robot with the
uncaught tether. A negative potential is then assigned to the rappeller, obstacle, and anchors.
A positive potential is placed at the sub goal and headings are chosen based on the resulting
potential field. [...] When the first sub goal is attained, other sub goals are placed to lead
the rappeller to the goal. The unsafe region is retained in the workspace map. If a tether catch
is not detected, this behavior's output is identical to the output of Motion to Goal."

* Detection (:func:`detect_catch`): a straight tether reads the same angle at both ends; a
  tether bent round a rock corner reads angles that differ by the bend. A difference above
  ``catch_threshold_deg`` for ``catch_confirm`` steps is a catch.
* Obstacle (:func:`estimate_corner`): the corner is where the anchor-end ray (from the anchor at
  ``phi_anchor``) meets the rappeller-end ray (back from the rappeller along ``phi_rappeller``);
  with mapped rocks it snaps to the rock vertex on the anchor-end ray (:func:`snap_corner`).
  A disc of ``obstacle_radius`` around it joins the workspace map for the rest of the episode.
* Sub-goal: ``subgoal_distance`` from the corner toward the anchor of the uncaught tether.
* Field (:func:`field_heading`): conic attraction to the sub-goal; Khatib repulsion (``1/rho``
  form, range ``field_influence``) from the obstacle disc, both anchors and the point where the
  catch was detected (our reading of "the rappeller": a rappeller's own potential has no
  gradient at itself). The heading membership is a triangle on the field's descent direction.
* "Other sub-goals": once the first is reached, the way on to the goal is checked for the same
  corner. If the straight tether from an anchor to the goal would pass the corner on the rock's
  side (the goal lies in the rock's "shadow"), a catch there cannot be avoided by the rappeller:
  mobile anchors then shift across until the line clears the corner (the rappeller waits), and
  fixed winches accept that catch (Velocity Sync uses the angle at the rappeller, which stays
  exact for a bent tether). A corner inside the triangle of the anchors and the goal
  (:func:`encloses`: no way to the goal avoids that catch), or caught ``MAX_CATCHES`` times,
  is accepted as well.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from baselines.communicate import TeamState
from baselines.evolve import evolve
from baselines.headings import triangle
from baselines.maintain_safe_heading import Disc, WorkspaceMap
from baselines.motion_to_goal import Estimate, goal_membership
from baselines.params import DEG, Params, TeamConfig
from baselines.tether_geometry import (
    CLEARANCE,
    Corner,
    blocked,
    clearance,
    crosses_beyond,
    encloses,
    estimate_corner,
    field_heading,
    mirror,
    offset_from_line,
    plausible_corner,
    side,
    snap_corner,
    toward,
)
from cliffbot_env.geometry import tether_unit

Point = tuple[float, float]
Vec = tuple[float, float]
MAX_CATCHES = 3  # catches of one corner before it is accepted
TIMEOUT_STEPS = 600  # a sub-goal not reached in 60 s is given up
NOISE_TAU = 3.0  # s over which the catch detector averages the angle noise


@dataclass(frozen=True)
class CatchMemory:
    """Avoid Tether Catch's state between steps.

    Attributes:
        counts: per tether, consecutive steps with a bend above the threshold.
        calibration: per tether, the sum of the bends read while calibrating.
        calibrated: steps of calibration done.
        bend: per tether, the low-pass filtered bend (rad).
        noise: per tether, the filtered absolute step-to-step change of the bend (rad).
        last: per tether, the last raw bend (rad).
        freeing: the corner being dealt with, or ``None``.
        plan: the remaining sub-goals (m).
        phase: 1 while freeing the tether, 2 while passing the corner on its anchor's side.
        catch_point: where the rappeller was when the catch was detected (m).
        steps: steps spent on the current sub-goal.
        straight: consecutive steps the caught tether has read straight again.
        corners: every corner found this episode (their discs stay in the map).
        accepted: corners whose catch is accepted (the goal lies in their shadow).
        pending: a corner whose shadow on the goal is still to be resolved.
        anchor_target: per anchor, the ``y`` it is shifting to, or ``None``.
        supports: per tether, the corner it is caught on now (for the position estimate).
    """

    counts: tuple[int, int] = (0, 0)
    calibration: tuple[float, float] = (0.0, 0.0)
    calibrated: int = 0
    bend: tuple[float, float] = (0.0, 0.0)
    noise: tuple[float, float] = (0.0, 0.0)
    last: tuple[float, float] | None = None
    freeing: Corner | None = None
    plan: tuple[Point, ...] = ()
    phase: int = 0
    catch_point: Point | None = None
    steps: int = 0
    straight: int = 0
    corners: tuple[Corner, ...] = ()
    accepted: tuple[Corner, ...] = ()
    pending: Corner | None = None
    anchor_target: tuple[float | None, float | None] = (None, None)
    supports: tuple[Point | None, Point | None] = (None, None)


@dataclass(frozen=True)
class CatchOutput:
    """What Avoid Tether Catch outputs this step.

    Attributes:
        membership: heading membership (the field's, or Motion to Goal's when no catch).
        heading: the centre of that membership (rad): field descent or goal direction.
        target: the point pursued (m): the sub-goal or the goal.
        freeing: whether a catch is being relieved.
        anchor_velocities: left and right anchor velocities (m/s) of a shift across.
        wait: the rappeller should hold still while the anchors shift.
    """

    membership: np.ndarray
    heading: float
    target: Point
    freeing: bool = False
    anchor_velocities: tuple[Vec, Vec] = ((0.0, 0.0), (0.0, 0.0))
    wait: bool = False


def bend(state: TeamState, i: int) -> float:
    """Tether ``i``'s bend (rad): angle at the rappeller minus angle at the anchor.

    Args:
        state: the team snapshot.
        i: 0 left, 1 right.
    """
    return math.remainder(state.phi_rappeller(i) - state.anchor(i).phi_anchor, math.tau)


def detect_catch(
    state: TeamState, memory: CatchMemory, params: Params, dt: float
) -> tuple[tuple[bool, bool], CatchMemory]:
    """Which tethers are caught: ``((left, right), memory with the detector's state updated)``.

    The bend (angle at the rappeller minus angle at the anchor) is zeroed over the episode's
    first ``calibration_steps`` steps, when the tethers are straight (the gimbals' relative bias
    is calibrated out, as at deployment), then low-pass filtered (time constant ``catch_tau``).
    A catch is a filtered bend beyond ``catch_threshold_deg``, or beyond ``catch_noise_k`` times
    the spread of the filtered, offset-corrected bend when the angle sensors are noisier than
    that (the noise is estimated from the step-to-step changes of the raw bend over
    ``NOISE_TAU``), for ``catch_confirm`` steps.

    Args:
        state: the team snapshot.
        memory: the detector's state from the last step.
        params: the detection parameters.
        dt: control step (s).
    """
    raw = (bend(state, 0), bend(state, 1))
    a = 1.0 - math.exp(-dt / params.catch_tau)
    a_noise = 1.0 - math.exp(-dt / NOISE_TAU)
    filt: tuple[float, ...]
    noise: tuple[float, ...]
    if memory.last is None:
        filt, noise = raw, (0.0, 0.0)
    else:
        filt = tuple(f + a * math.remainder(r - f, math.tau) for f, r in zip(memory.bend, raw))
        noise = tuple(
            n + a_noise * (abs(math.remainder(r - q, math.tau)) - n)
            for n, r, q in zip(memory.noise, raw, memory.last)
        )
    memory = evolve(memory, bend=(filt[0], filt[1]), noise=(noise[0], noise[1]), last=raw)
    n_cal = memory.calibrated
    if n_cal < params.calibration_steps:
        cal = (memory.calibration[0] + raw[0], memory.calibration[1] + raw[1])
        return (False, False), evolve(memory, calibration=cal, calibrated=n_cal + 1)
    counts = []
    for i in (0, 1):
        offset = memory.calibration[i] / max(n_cal, 1)
        # the raw bend's noise std from its mean step change (2 s / sqrt(pi) for white noise);
        # the filter keeps sqrt(a / (2 - a)) of it, the calibrated offset 1 / sqrt(n) of it
        sigma = math.sqrt(math.pi) / 2.0 * noise[i]
        spread = sigma * math.sqrt(a / (2.0 - a) + 1.0 / max(n_cal, 1))
        thr = max(params.catch_threshold_deg * DEG, params.catch_noise_k * spread)
        over = abs(math.remainder(filt[i] - offset, math.tau)) > thr
        counts.append(memory.counts[i] + 1 if over else 0)
    caught = (counts[0] >= params.catch_confirm, counts[1] >= params.catch_confirm)
    return caught, evolve(memory, counts=(counts[0], counts[1]))


def _clip(q: Point, wmap: WorkspaceMap, pad: float = 0.05) -> Point:
    x = min(max(q[0], wmap.x_min + pad), wmap.x_max - pad)
    return x, min(max(q[1], wmap.y_min + pad), wmap.y_max - pad)


def _same(c: Corner, x: float, y: float, i: int, radius: float) -> bool:
    return c.tether == i and math.hypot(c.x - x, c.y - y) < radius


def _start(state, est, goal, caught, memory, wmap, params, vertices) -> CatchMemory:
    """A new catch: estimate the corner, keep it, place the first sub-goal (Fig. 5)."""
    i = 0 if caught[0] and (not caught[1] or abs(bend(state, 0)) >= abs(bend(state, 1))) else 1
    a, other = state.anchor(i), state.anchor(1 - i)
    c = estimate_corner((a.x, a.y), a.phi_anchor, (est.x, est.y), state.phi_rappeller(i), i)
    if c is None or not plausible_corner(c, (a.x, a.y), (est.x, est.y), params.corner_min_distance):
        return memory
    c = snap_corner(c, (a.x, a.y), a.phi_anchor, i, vertices)
    if any(_same(k, c[0], c[1], i, params.obstacle_radius) for k in memory.accepted):
        return memory
    ax, ay = tether_unit(a.phi_anchor, i)
    rx, ry = tether_unit(state.phi_rappeller(i), i)
    corner = Corner(c[0], c[1], i, 1.0 if ax * ry - ay * rx > 0.0 else -1.0)
    corners = list(memory.corners)
    for k, old in enumerate(corners):
        if _same(old, c[0], c[1], i, params.obstacle_radius):
            corner = evolve(corner, catches=old.catches + 1)
            corners[k] = corner
            break
    else:
        corners.append(corner)
    if corner.catches >= MAX_CATCHES or encloses(
        (state.left.x, state.left.y), (state.right.x, state.right.y), goal, corner
    ):
        return evolve(memory, corners=tuple(corners), accepted=memory.accepted + (corner,))
    sub = toward(c, (other.x, other.y), params.subgoal_distance)
    anchor, p = (a.x, a.y), (est.x, est.y)
    if side(anchor, corner, sub) == side(anchor, corner, p):
        # the paper's sub-goal would not take the rappeller back over the anchor-corner line
        # (the tether went round the other way): mirror it onto the free side
        sub = mirror(anchor, corner, sub)
    sub = _clip(sub, wmap)
    return evolve(
        memory,
        freeing=corner,
        plan=(sub,),
        phase=1,
        catch_point=(est.x, est.y),
        steps=0,
        straight=0,
        corners=tuple(corners),
    )


def _route(state, est, goal, memory, wmap, params) -> CatchMemory:
    """After the first sub-goal: the next one, past the corner on its anchor's side, if the
    straight way to the goal would sweep the corner again; else on to the goal.

    The second sub-goal lies between the corner and the caught tether's anchor, offset to the
    rappeller's (free) side, so that the way to it and the way on to the goal both cross the
    anchor-corner line short of the corner (the tether then passes round the rock's near side).
    """
    corner = memory.freeing
    a = state.anchor(corner.tether)
    anchor, c, p = (a.x, a.y), (corner.x, corner.y), (est.x, est.y)
    r = params.obstacle_radius
    if crosses_beyond(p, goal, anchor, corner, r):
        here = side(anchor, corner, p)
        reach = math.dist(c, anchor)
        back = max(params.subgoal_distance, 2.0 * r)
        while back < reach - r:
            sub = _clip(offset_from_line(anchor, corner, toward(c, anchor, back), here, r), wmap)
            ok = not crosses_beyond(p, sub, anchor, corner, r)
            if ok and not crosses_beyond(sub, goal, anchor, corner, r) and wmap.is_safe(*sub):
                return evolve(memory, plan=(sub,), phase=2, steps=0)
            back += 0.5 * r
    return _finish(state, est, goal, memory, params)


def _finish(state, est, goal, memory, params) -> CatchMemory:
    """The catch is dealt with: check that the goal itself can be held without it."""
    corner = memory.freeing
    memory = evolve(memory, freeing=None, plan=(), phase=0, catch_point=None, steps=0)
    a = state.anchor(corner.tether)
    if not blocked((a.x, a.y), goal, corner, params.obstacle_radius):
        return memory
    return evolve(memory, pending=corner)


def _shadow(state, est, goal, corner, memory, config, params) -> CatchMemory:
    """The goal lies in the rock's shadow: mobile anchors shift across until the straight
    tether to the goal clears the corner; fixed winches accept the catch."""
    i = corner.tether
    a = state.anchor(i)
    memory = evolve(memory, pending=None)
    if not config.fixed_anchors:
        inner = max(goal[1], est.y) if i else min(goal[1], est.y)
        keep = params.side_margin + 0.05  # the goal and the rappeller stay inside the span
        for dy in np.arange(0.0, params.place_room, 0.01):
            for y in (a.y - dy, a.y + dy):
                inside = y >= inner + keep if i else y <= inner - keep
                c = clearance((a.x, y), goal, corner)
                if inside and (c >= 2 * CLEARANCE or c <= -2 * params.obstacle_radius - CLEARANCE):
                    targets = list(memory.anchor_target)
                    targets[i] = float(y)
                    return evolve(memory, anchor_target=(targets[0], targets[1]))
    return evolve(memory, accepted=memory.accepted + (corner,))


def _update_supports(state, est, caught, memory, params, vertices) -> CatchMemory:
    """Each caught tether's current corner (estimated once, when the catch is confirmed)."""
    sup = list(memory.supports)
    for i in (0, 1):
        if not caught[i]:
            sup[i] = None
        elif sup[i] is None:
            a = state.anchor(i)
            c = estimate_corner((a.x, a.y), a.phi_anchor, (est.x, est.y), state.phi_rappeller(i), i)
            if c is not None and plausible_corner(
                c, (a.x, a.y), (est.x, est.y), params.corner_min_distance
            ):
                sup[i] = snap_corner(c, (a.x, a.y), a.phi_anchor, i, vertices)
    return evolve(memory, supports=(sup[0], sup[1]))


def _corner_discs(memory: CatchMemory, params: Params) -> tuple[Disc, ...]:
    return tuple(Disc(c.x, c.y, params.obstacle_radius) for c in memory.corners)


def obstacle_discs(memory: CatchMemory, params: Params) -> tuple[Disc, ...]:
    """The unsafe discs this behavior keeps in the workspace map.

    Args:
        memory: the behavior's memory (its corners).
        params: ``obstacle_radius``.
    """
    return _corner_discs(memory, params)


def avoid_tether_catch(
    state: TeamState,
    est: Estimate,
    goal: Point,
    caught: tuple[bool, bool],
    memory: CatchMemory,
    wmap: WorkspaceMap,
    goal_half_width_deg: float,
    config: TeamConfig,
    params: Params,
    fix: Estimate | None = None,
) -> tuple[CatchOutput, CatchMemory]:
    """One step of Avoid Tether Catch: ``(output, new memory)``.

    Args:
        state: the team snapshot.
        est: the rappeller's estimated position.
        goal: the waypoint (m).
        caught: per tether, whether it is caught (from :func:`detect_catch`).
        memory: this behavior's memory (with the counts already updated).
        wmap: the workspace map (to keep sub-goals in the safe box).
        goal_half_width_deg: Motion to Goal's half-width, for the pass-through output.
        config: whether the anchors can move, their speed.
        params: the catch and field parameters.
        fix: this step's unfiltered position fix (without the caught tether), for the corner
            estimate: the filtered estimate still carries the bent tether's readings of the
            steps before the catch was confirmed. ``None``: use ``est``.
    """
    p = (est.x, est.y)
    vertices = tuple(v for rock in config.rocks for v in rock) if params.use_rock_map else ()
    memory = _update_supports(state, fix or est, caught, memory, params, vertices)
    if any(caught) and memory.phase != 1:
        memory = _start(state, fix or est, goal, caught, memory, wmap, params, vertices)
    if memory.freeing is not None:
        corner, sub = memory.freeing, memory.plan[0]
        reached = math.dist(p, sub) < params.subgoal_tolerance
        straight = memory.straight + 1 if not caught[corner.tether] else 0
        clear = math.dist(p, (corner.x, corner.y)) > params.obstacle_radius + 0.1
        freed = memory.phase == 1 and straight >= params.catch_confirm and clear
        memory = evolve(memory, steps=memory.steps + 1, straight=straight)
        if reached or freed or memory.steps >= TIMEOUT_STEPS:
            if memory.phase == 1:
                memory = _route(state, est, goal, memory, wmap, params)
            else:
                memory = _finish(state, est, goal, memory, params)
    if memory.pending is not None:
        memory = _shadow(state, est, goal, memory.pending, memory, config, params)
    if memory.freeing is not None:
        sub = memory.plan[0]
        repellers = [((c.x, c.y), params.obstacle_radius) for c in memory.corners]
        repellers += [((state.left.x, state.left.y), 0.0), ((state.right.x, state.right.y), 0.0)]
        assert memory.catch_point is not None  # set together with freeing
        repellers.append((memory.catch_point, 0.0))
        theta = field_heading(p, sub, repellers, params)
        mu = triangle(theta, params.field_half_width_deg * DEG)
        return CatchOutput(mu, theta, sub, freeing=True), memory
    theta = math.atan2(goal[1] - p[1], goal[0] - p[0])
    out = CatchOutput(goal_membership(theta, goal_half_width_deg), theta, goal)
    if any(t is not None for t in memory.anchor_target):
        vels, targets = [], list(memory.anchor_target)
        for i, t in enumerate(targets):
            y = state.anchor(i).y
            if t is None or abs(t - y) < 0.01:
                targets[i] = None
                vels.append((0.0, 0.0))
                continue
            v = max(-config.anchor_speed, min(config.anchor_speed, params.place_gain * (t - y)))
            vels.append((0.0, v))
        memory = evolve(memory, anchor_target=(targets[0], targets[1]))
        if any(t is not None for t in targets):
            out = evolve(out, anchor_velocities=(vels[0], vels[1]), wait=True)
    return out, memory
