"""Geometry of tether catches: where a caught tether's corner is, and which ways sweep it.

A tether from a winch ``a`` caught on a rock corner ``c`` runs ``a -> c -> p``. It catches when
the rappeller ``p`` crosses the ray from ``a`` through ``c`` *beyond* ``c`` (the straight line
then sweeps over the corner), and it is freed when ``p`` crosses back. Passing the ray short of
the corner (on the anchor's side of the rock) changes nothing. The rock lies on the inside of the
turn the tether makes at the corner. Used by :mod:`baselines.avoid_tether_catch`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from baselines.params import Params
from cliffbot_env.geometry import tether_unit

Point = tuple[float, float]
CLEARANCE = 0.03  # m by which a straight tether must pass a known corner on its free side
SNAP_DISTANCE = 0.1  # m from the anchor-end ray within which a mapped vertex is the corner


@dataclass(frozen=True)
class Corner:
    """A rock corner a tether was caught on.

    Attributes:
        x: position down the slope (m).
        y: position across (m).
        tether: the tether that caught (0 left, 1 right).
        turn: +1 if the caught tether turned left (counter-clockwise) at the corner, else -1;
            the rock lies on the inside of the turn.
        catches: how many times this corner has caught the tether.
    """

    x: float
    y: float
    tether: int
    turn: float
    catches: int = 1


def estimate_corner(
    anchor: Point, phi_anchor: float, rappeller: Point, phi_rappeller: float, i: int
) -> Point | None:
    """Where the anchor-end ray meets the rappeller-end ray: the corner (m), or ``None``.

    Args:
        anchor: the winch position (m).
        phi_anchor: the tether angle at the anchor (rad).
        rappeller: the rappeller's position (m).
        phi_rappeller: the tether angle at the rappeller (rad).
        i: 0 left, 1 right.
    """
    ax, ay = tether_unit(phi_anchor, i)
    rx, ry = tether_unit(phi_rappeller, i)
    dx, dy = rappeller[0] - anchor[0], rappeller[1] - anchor[1]
    det = ax * ry - ay * rx  # s u_a + t u_r = p - a
    if abs(det) < 1e-9:
        return None
    s = (dx * ry - dy * rx) / det
    t = (ax * dy - ay * dx) / det
    if s <= 0.0 or t <= 0.0:
        return None
    return anchor[0] + s * ax, anchor[1] + s * ay


def snap_corner(
    corner: Point, anchor: Point, phi_anchor: float, i: int, vertices: tuple[Point, ...]
) -> Point:
    """The mapped rock vertex the tether most likely caught on, else the estimate itself.

    The rays of a slightly bent tether meet at a shallow angle, so the corner estimate is poor
    along the tether (a 5 deg bend turns 0.5 deg of angle noise into 10-20 cm). The anchor-end
    ray itself is accurate: with mapped rocks the corner is the vertex within
    ``SNAP_DISTANCE`` of that ray that lies closest to the estimate.

    Args:
        corner: the estimated corner (m).
        anchor: the winch position (m).
        phi_anchor: the tether angle at the anchor (rad).
        i: 0 left, 1 right.
        vertices: the mapped rocks' vertices (m).
    """
    ux, uy = tether_unit(phi_anchor, i)
    best, best_d = corner, math.inf
    for vx, vy in vertices:
        dx, dy = vx - anchor[0], vy - anchor[1]
        if dx * ux + dy * uy <= 0.0 or abs(dx * uy - dy * ux) > SNAP_DISTANCE:
            continue
        d = math.hypot(vx - corner[0], vy - corner[1])
        if d < best_d:
            best, best_d = (vx, vy), d
    return best


def plausible_corner(corner: Point, anchor: Point, rappeller: Point, min_distance: float) -> bool:
    """Whether an estimated corner can be a rock's: on the face (``x > 0``) and clear of both
    tether ends by ``corner_min_distance`` (a "corner" at an end is angle noise, not a rock).

    Args:
        corner: the estimated corner (m).
        anchor: the winch position (m).
        rappeller: the rappeller's position (m).
        min_distance: the least distance (m) from either end.
    """
    d = min_distance
    return corner[0] > 0.0 and math.dist(corner, anchor) > d and math.dist(corner, rappeller) > d


def clearance(anchor: Point, end: Point, corner: Corner) -> float:
    """Signed distance (m) by which the straight tether ``anchor -> end`` passes the corner.

    Positive: on the corner's free side (away from the rock, which lies on the inside of the
    catch's turn); negative: on the rock's side. ``inf`` when the corner is beyond the line's
    ends (the line cannot touch it).

    Args:
        anchor: the winch position (m).
        end: the rappeller's (or goal's) position (m).
        corner: the corner, with the side its rock lies on.
    """
    lx, ly = end[0] - anchor[0], end[1] - anchor[1]
    cx, cy = corner.x - anchor[0], corner.y - anchor[1]
    n2 = lx * lx + ly * ly
    if n2 < 1e-12:
        return math.inf
    t = (cx * lx + cy * ly) / n2
    if not 0.0 < t < 1.0:
        return math.inf
    return -corner.turn * (lx * cy - ly * cx) / math.sqrt(n2)


def blocked(anchor: Point, end: Point, corner: Corner, radius: float) -> bool:
    """Whether a straight tether ``anchor -> end`` would lie on the rock at ``corner``.

    The rock is only known by its corner: it is taken to reach at most ``2 radius`` from it, on
    the rock's side. A line passing the corner by less than ``CLEARANCE`` on its free side, or
    closer than that on the rock's side, is blocked.

    Args:
        anchor: the winch position (m).
        end: the rappeller's (or goal's) position (m).
        corner: the corner.
        radius: the obstacle radius (m) of the behavior's unsafe disc.
    """
    c = clearance(anchor, end, corner)
    return -2.0 * radius < c < CLEARANCE


def crosses_beyond(p: Point, goal: Point, anchor: Point, corner: Corner, margin: float) -> bool:
    """Whether the straight way ``p -> goal`` crosses the ray from the anchor through the corner
    beyond (or within ``margin`` of) the corner: there the tether sweeps the corner again.

    Args:
        p: the rappeller's position (m).
        goal: the goal (m).
        anchor: the winch of the tether that caught (m).
        corner: the corner.
        margin: distance (m) short of the corner that still counts as beyond it.
    """
    ux, uy = corner.x - anchor[0], corner.y - anchor[1]
    reach = math.hypot(ux, uy)
    ux, uy = ux / reach, uy / reach
    side_p = ux * (p[1] - anchor[1]) - uy * (p[0] - anchor[0])
    side_g = ux * (goal[1] - anchor[1]) - uy * (goal[0] - anchor[0])
    if side_p * side_g >= 0.0:
        return False
    t = side_p / (side_p - side_g)
    qx, qy = p[0] + t * (goal[0] - p[0]), p[1] + t * (goal[1] - p[1])
    return (qx - anchor[0]) * ux + (qy - anchor[1]) * uy > reach - margin


def encloses(left: Point, right: Point, goal: Point, corner: Corner) -> bool:
    """Whether the corner lies inside the triangle of the two anchors and the goal.

    Straight tethers to the goal would then hold the rock between them. Neither tether can come
    to that without sweeping over the rock (the triangle's third side, between the anchors,
    stays on the plateau), so a catch on it cannot be avoided on the way to this goal: it is
    accepted rather than freed again and again.

    Args:
        left: the left winch position (m).
        right: the right winch position (m).
        goal: the goal (m).
        corner: the corner.
    """
    pts = (left, right, goal)
    signs = []
    for k in range(3):
        (ax, ay), (bx, by) = pts[k], pts[(k + 1) % 3]
        cross = (bx - ax) * (corner.y - ay) - (by - ay) * (corner.x - ax)
        signs.append(cross / (math.hypot(bx - ax, by - ay) or 1e-9))
    return all(d > CLEARANCE for d in signs) or all(d < -CLEARANCE for d in signs)


def side(anchor: Point, corner: Corner, q: Point) -> float:
    """Which side of the line from the anchor through the corner ``q`` lies on (+1 left, -1 right).

    Args:
        anchor: the winch of the tether that caught (m).
        corner: the corner.
        q: the point (m).
    """
    ux, uy = corner.x - anchor[0], corner.y - anchor[1]
    return 1.0 if ux * (q[1] - anchor[1]) - uy * (q[0] - anchor[0]) >= 0.0 else -1.0


def offset_from_line(
    anchor: Point, corner: Corner, q: Point, sign: float, distance: float
) -> Point:
    """``q`` moved ``distance`` (m) off the anchor-corner line toward side ``sign`` (+1 left).

    Args:
        anchor: the winch position (m).
        corner: the corner.
        q: the point (m).
        sign: +1 for the line's left, -1 for its right.
        distance: how far to move (m).
    """
    ux, uy = corner.x - anchor[0], corner.y - anchor[1]
    n = math.hypot(ux, uy) or 1e-9
    return q[0] - sign * distance * uy / n, q[1] + sign * distance * ux / n


def mirror(anchor: Point, corner: Corner, q: Point) -> Point:
    """``q`` reflected across the line from the anchor through the corner.

    Args:
        anchor: the winch position (m).
        corner: the corner.
        q: the point (m).
    """
    ux, uy = corner.x - anchor[0], corner.y - anchor[1]
    n2 = ux * ux + uy * uy or 1e-9
    t = ((q[0] - anchor[0]) * ux + (q[1] - anchor[1]) * uy) / n2
    fx, fy = anchor[0] + t * ux, anchor[1] + t * uy
    return 2.0 * fx - q[0], 2.0 * fy - q[1]


def toward(c: Point, q: Point, distance: float) -> Point:
    """The point ``distance`` (m) from ``c`` toward ``q``.

    Args:
        c: the start (m).
        q: the direction's target (m).
        distance: how far from ``c`` (m).
    """
    dx, dy = q[0] - c[0], q[1] - c[1]
    d = math.hypot(dx, dy) or 1e-9
    return c[0] + distance * dx / d, c[1] + distance * dy / d


def field_heading(
    p: Point, subgoal: Point, repellers: list[tuple[Point, float]], params: Params
) -> float:
    """Descent direction (rad) of the potential field at ``p``.

    Args:
        p: the rappeller's position (m).
        subgoal: the attractive point (m).
        repellers: ``((x, y), radius)`` of each repulsive point; the distance is measured from
            the disc of that radius around it.
        params: ``field_goal_gain``, ``field_repulse_gain``, ``field_influence``.
    """
    gx, gy = subgoal[0] - p[0], subgoal[1] - p[1]
    dist = math.hypot(gx, gy) or 1e-9
    fx, fy = params.field_goal_gain * gx / dist, params.field_goal_gain * gy / dist
    rho0 = params.field_influence
    for (ox, oy), radius in repellers:
        dx, dy = p[0] - ox, p[1] - oy
        d = math.hypot(dx, dy)
        if d < 0.05:
            continue  # no defined direction at the point itself
        rho = max(d - radius, 0.02)
        if rho < rho0:
            mag = params.field_repulse_gain * (1.0 / rho - 1.0 / rho0) / (rho * rho)
            fx, fy = fx + mag * dx / d, fy + mag * dy / d
    return math.atan2(fy, fx)
