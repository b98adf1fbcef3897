"""Procedural cliffs: the draws of :class:`cliffbot_env.scenario.Randomization` beyond the basics.

:func:`sample` draws the slope shift, the width, the start, the waypoints,
the wheel traction and the tether-angle bias, then calls :func:`draw_more` for the rest, in this
order (each only when its field is set, so a scenario that does not use a field draws nothing
for it): slope breaks, gravity, the rappeller's mass and motor force, the anchors' mass, traction
and setback, rocks, bumps, the tether-angle noise and dropout, the load cells' noise, the team
radio's latency and dropout.

Rocks are irregular convex polygons: ``k`` corners on an ellipse (half axes ``a`` and
``a * aspect``, ``aspect`` in [0.5, 1], turned by a random angle), at angles spread evenly
around it and jittered by up to 40% of their spacing, so the corners stay in order and the
polygon stays convex. A drawn rock or bump is redrawn (up to :data:`TRIES` times, then left out)
until it keeps clear of the start and of every waypoint by the rappeller's radius, the waypoint
tolerance and :data:`CLEARANCE`, and each rock also of every other rock by the rappeller's
diameter plus :data:`CLEARANCE` (the rappeller fits between any two) and of the straight lines
from both winches to the start (the episode starts unwrapped).

:func:`static_check` is the solvability check of a concrete scenario: the static tensions that
hold the rappeller at rest at the start and at each waypoint on straight tethers (section 3.3)
are below ``F_max`` and below the anchors' traction ``mu_a M g``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from cliffbot_env.geometry import static_tensions, tether_angle
from cliffbot_env.scenario import (
    _NO_NOISE,
    COUNT_LIMITS,
    GRAVITY,
    RANGE_LIMITS,
    Bump,
    Point,
    Randomization,
    Rock,
    Scenario,
)

TRIES = 50  # draws of one rock or bump before it is left out
CLEARANCE = 0.1  # m, beyond the rappeller's radius and the waypoint tolerance
MIN_BREAK_GAP = 0.3  # m between two breaks of the slope profile
ANGLES = ("phi_anchor_l", "phi_anchor_r", "phi_rappeller_l", "phi_rappeller_r")
TENSIONS = ("tension_l", "tension_r")


def sample(s: Scenario, rng: Any) -> Scenario:
    """A concrete scenario drawn from ``s.randomize`` with the generator ``rng`` (numpy).

    Without randomisation ``s`` itself is returned. Waypoints are drawn down the face, sorted by
    ``x``, each leg at least 0.5 m long and each waypoint clear of the rocks by the rappeller's
    radius, the waypoint tolerance and 5 cm (redrawn up to 50 times). The fields added later
    (slope breaks, the team, rocks, bumps, sensor ranges) draw after these, in that order, and
    only when set, so a scenario that does not use them draws what it drew before.
    """
    r = s.randomize
    if r is None:
        return s
    u = rng.uniform
    changes: dict[str, Any] = {"randomize": None}
    if r.slope_deg is not None:
        shift = u(*r.slope_deg) - s.slope[0][1]
        changes["slope"] = tuple((x0, min(90.0, max(1.0, d + shift))) for x0, d in s.slope)
    width = u(*r.width) if r.width is not None else s.width
    changes["width"] = width
    sx = u(*r.start_x) if r.start_x is not None else s.start[0]
    sy = width * u(*r.start_y_frac) if r.start_y_frac is not None else min(s.start[1], width)
    changes["start"] = (sx, sy)
    if r.waypoints is not None:
        lo, hi = (r.waypoints, r.waypoints) if isinstance(r.waypoints, int) else r.waypoints
        count = int(rng.integers(lo, hi + 1))
        clearance = s.rappeller.radius + s.waypoint_tolerance + 0.05
        for _try in range(50):  # redraw until legs are >= 0.5 m and waypoints clear of rocks
            points = sorted((u(*r.waypoint_x), width * u(*r.waypoint_y_frac)) for _ in range(count))
            legs = zip([(sx, sy), *points], points)
            clear = all(
                distance_to_polygon(p, rock.vertices) > clearance
                for p in points
                for rock in s.rocks
            )
            if clear and all(math.dist(a, b) >= 0.5 for a, b in legs):
                break
        changes["waypoints"] = tuple(points)
    if r.traction_mu is not None:
        changes["rappeller"] = dataclasses.replace(s.rappeller, traction_mu=u(*r.traction_mu))
    if r.phi_bias_deg is not None:
        noise = dict(s.noise)
        for name in ("phi_anchor_l", "phi_anchor_r", "phi_rappeller_l", "phi_rappeller_r"):
            bias = math.radians(u(*r.phi_bias_deg))
            noise[name] = dataclasses.replace(noise.get(name, _NO_NOISE), bias=bias)
        changes["noise"] = tuple(noise.items())
    return draw_more(dataclasses.replace(s, **changes), r, rng)


def distance_to_polygon(p: Point, vertices: tuple[Point, ...]) -> float:
    """Distance from ``p`` to a convex polygon (either winding), 0 inside."""
    (px, py), edges = p, list(zip(vertices, vertices[1:] + vertices[:1]))
    sides = [(bx - ax) * (py - ay) - (by - ay) * (px - ax) for (ax, ay), (bx, by) in edges]
    if all(c >= 0.0 for c in sides) or all(c <= 0.0 for c in sides):
        return 0.0
    best = math.inf
    for (ax, ay), (bx, by) in edges:
        dx, dy = bx - ax, by - ay
        t = max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy or 1.0)))
        best = min(best, math.hypot(px - ax - t * dx, py - ay - t * dy))
    return best


def _count(value: int | tuple[int, int], rng: Any) -> int:
    lo, hi = (value, value) if isinstance(value, int) else value
    return int(rng.integers(lo, hi + 1))


def convex_rock(center: Point, size: float, corners: int, rng: Any) -> Rock:
    """An irregular convex rock of ``corners`` corners whose larger half axis is ``size`` m."""
    aspect = rng.uniform(0.5, 1.0)
    turn = rng.uniform(0.0, math.pi)
    spacing = 2.0 * math.pi / corners
    cx, cy = center
    c, s = math.cos(turn), math.sin(turn)
    vertices = []
    for k in range(corners):
        t = k * spacing + rng.uniform(-0.4, 0.4) * spacing
        ex, ey = size * math.cos(t), size * aspect * math.sin(t)
        vertices.append((cx + c * ex - s * ey, cy + s * ex + c * ey))
    return Rock(tuple(vertices))


def segment_distance(a: Point, b: Point, vertices: tuple[Point, ...]) -> float:
    """Distance from the segment ``a b`` to a convex polygon, 0 where they touch."""
    if distance_to_polygon(a, vertices) == 0.0 or distance_to_polygon(b, vertices) == 0.0:
        return 0.0
    edges = list(zip(vertices, vertices[1:] + vertices[:1]))
    if any(_crosses(a, b, p, q) for p, q in edges):
        return 0.0
    best = min(distance_to_polygon(a, vertices), distance_to_polygon(b, vertices))
    for v in vertices:
        best = min(best, _point_segment(v, a, b))
    return best


def _cross(o: Point, p: Point, q: Point) -> float:
    return (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0])


def _crosses(a: Point, b: Point, p: Point, q: Point) -> bool:
    d1, d2 = _cross(p, q, a), _cross(p, q, b)
    d3, d4 = _cross(a, b, p), _cross(a, b, q)
    return d1 * d2 < 0.0 and d3 * d4 < 0.0


def _point_segment(p: Point, a: Point, b: Point) -> float:
    dx, dy = b[0] - a[0], b[1] - a[1]
    t = ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy or 1.0)
    t = max(0.0, min(1.0, t))
    return math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy)


def _breaks(s: Scenario, r: Randomization, rng: Any) -> tuple[tuple[float, float], ...]:
    """The profile with ``r.slope_breaks`` breaks added (too close ones are left out)."""
    profile = list(s.slope)
    lo, hi = r.slope_limits_deg
    for _ in range(_count(r.slope_breaks, rng)):  # type: ignore[arg-type]
        x = rng.uniform(*r.slope_break_x)
        delta = rng.uniform(*r.slope_break_deg)
        if min(abs(x - x0) for x0, _ in profile) < MIN_BREAK_GAP:
            continue
        before = [deg for x0, deg in profile if x0 < x][-1]
        profile.append((x, min(hi, max(lo, before + delta))))
        profile.sort()
    return tuple(profile)


def _clear_of_points(s: Scenario, vertices: tuple[Point, ...]) -> bool:
    room = s.rappeller.radius + s.waypoint_tolerance + CLEARANCE
    return all(distance_to_polygon(p, vertices) > room for p in (s.start, *s.waypoints))


def _rocks(s: Scenario, r: Randomization, rng: Any) -> tuple[Rock, ...]:
    rocks = list(s.rocks)
    winches = ((s.anchor_x, 0.0), (s.anchor_x, s.width))
    gap = 2.0 * s.rappeller.radius + CLEARANCE
    for _ in range(_count(r.rocks, rng)):  # type: ignore[arg-type]
        for _try in range(TRIES):
            center = (rng.uniform(*r.rock_x), s.width * rng.uniform(*r.rock_y_frac))
            corners = int(rng.integers(r.rock_corners[0], r.rock_corners[1] + 1))
            rock = convex_rock(center, rng.uniform(*r.rock_size), corners, rng)
            v = rock.vertices
            if (
                _clear_of_points(s, v)
                and all(segment_distance(w, s.start, v) > CLEARANCE for w in winches)
                and all(_polygon_gap(v, o.vertices) > gap for o in rocks)
            ):
                rocks.append(rock)
                break
    return tuple(rocks)


def _polygon_gap(a: tuple[Point, ...], b: tuple[Point, ...]) -> float:
    """Distance between two convex polygons (0 where they touch)."""
    edges = list(zip(b, b[1:] + b[:1]))
    return min(segment_distance(p, q, a) for p, q in edges)


def _bumps(s: Scenario, r: Randomization, rng: Any) -> tuple[Bump, ...]:
    bumps = list(s.bumps)
    for _ in range(_count(r.bumps, rng)):  # type: ignore[arg-type]
        for _try in range(TRIES):
            center = (rng.uniform(*r.rock_x), s.width * rng.uniform(*r.rock_y_frac))
            angle = rng.uniform(-90.0, 90.0)
            length, height = rng.uniform(*r.bump_length), rng.uniform(*r.bump_height)
            bump = Bump(center=center, angle_deg=angle, length=length, height=height)
            if _clear_of_points(s, bump_outline(bump)):
                bumps.append(bump)
                break
    return tuple(bumps)


def bump_outline(b: Bump) -> tuple[Point, ...]:
    """The footprint of a bump: a rectangle of its length by its base width (m)."""
    half_w = b.top / 2.0 + b.height / math.tan(math.radians(b.face_deg))
    ux, uy = math.cos(math.radians(b.angle_deg)), math.sin(math.radians(b.angle_deg))
    (cx, cy), h = b.center, b.length / 2.0
    return tuple(
        (cx + i * h * ux - j * half_w * uy, cy + i * h * uy + j * half_w * ux)
        for i, j in ((-1, -1), (1, -1), (1, 1), (-1, 1))
    )


def _gravity(value: str | float) -> float:
    return GRAVITY[value.lower()] if isinstance(value, str) else float(value)


def draw_more(s: Scenario, r: Randomization, rng: Any) -> Scenario:
    """Draw the fields of ``r`` beyond the basics into ``s`` (see the module docstring)."""
    u = rng.uniform
    changes: dict[str, Any] = {}
    if r.slope_breaks is not None:
        changes["slope"] = _breaks(s, r, rng)
    if r.gravity is not None:
        changes["gravity"] = _gravity(r.gravity[int(rng.integers(len(r.gravity)))])
    rappeller = {}
    if r.rappeller_mass is not None:
        rappeller["mass"] = u(*r.rappeller_mass)
    if r.motor_force is not None:
        rappeller["motor_force"] = u(*r.motor_force)
    if rappeller:
        changes["rappeller"] = dataclasses.replace(s.rappeller, **rappeller)
    anchor = {}
    if r.anchor_mass is not None:
        anchor["mass"] = u(*r.anchor_mass)
    if r.anchor_mu is not None:
        anchor["traction_mu"] = u(*r.anchor_mu)
    if anchor:
        changes["anchor"] = dataclasses.replace(s.anchor, **anchor)
    if r.anchor_setback is not None:
        changes["anchor_x"] = -u(*r.anchor_setback)
    if changes:
        s = dataclasses.replace(s, **changes)
    changes = {}
    if r.rocks is not None:
        changes["rocks"] = _rocks(s, r, rng)
    if r.bumps is not None:
        changes["bumps"] = _bumps(s, r, rng)
    noise = dict(s.noise)
    for name in ANGLES:
        if r.angle_noise_std_deg is not None:
            std = math.radians(u(*r.angle_noise_std_deg))
            noise[name] = dataclasses.replace(noise.get(name, _NO_NOISE), std=std)
        if r.angle_dropout is not None:
            noise[name] = dataclasses.replace(
                noise.get(name, _NO_NOISE), dropout=u(*r.angle_dropout)
            )
    if r.tension_noise_std is not None:
        for name in TENSIONS:
            std = u(*r.tension_noise_std)
            noise[name] = dataclasses.replace(noise.get(name, _NO_NOISE), std=std)
    if noise != dict(s.noise):
        changes["noise"] = tuple(noise.items())
    radio = {}
    if r.radio_latency_s is not None:
        radio["latency_s"] = u(*r.radio_latency_s)
    if r.radio_dropout is not None:
        radio["dropout"] = u(*r.radio_dropout)
    if radio:
        changes["radio"] = dataclasses.replace(s.radio, **radio)
    return dataclasses.replace(s, **changes) if changes else s


#: The ranges :func:`widen` stretches about their midpoints: the face, the team, the sensors
#: and the radio.
WIDENED = (
    "slope_deg", "width", "traction_mu", "phi_bias_deg", "slope_break_deg", "slope_limits_deg",
    "rock_size", "rappeller_mass", "motor_force", "anchor_mass", "anchor_mu", "anchor_setback",
    "angle_noise_std_deg", "angle_dropout", "tension_noise_std", "radio_latency_s",
    "radio_dropout",
)  # fmt: skip
#: The counts whose upper end :func:`widen` raises.
RAISED = ("slope_breaks", "rocks", "bumps")


def widen(s: Scenario, scale: float) -> Scenario:
    """``s`` with a wider randomisation: each range of :data:`WIDENED` that ``s`` sets,
    stretched about its midpoint to ``scale`` times its width and clamped to
    ``RANGE_LIMITS`` (the anchors' setback also to ``-s.anchor_x``, the largest setback the
    scenario declares, which its observation bounds are built from), and each count of
    :data:`RAISED` from ``(lo, hi)`` to ``(lo, lo + round(scale * (hi - lo)))`` within
    ``COUNT_LIMITS``. Kept as they are: where things go (the start, the waypoints, the regions
    of rocks and breaks), the number of waypoints (the episode's time budget is the
    scenario's) and the gravity list. ``scale`` 1 (or no randomisation) returns ``s`` itself.
    """
    r = s.randomize
    if r is None or scale == 1.0:
        return s
    if not scale >= 1.0:
        raise ValueError(f"widen: scale must be >= 1, got {scale}")
    changes: dict[str, Any] = {}
    for name in WIDENED:
        value = getattr(r, name)
        if value is None:
            continue
        lo, hi = value
        mid, half = (lo + hi) / 2.0, scale * (hi - lo) / 2.0
        low, high = RANGE_LIMITS[name]
        if name == "anchor_setback":
            high = min(high, max(hi, -s.anchor_x))
        changes[name] = (max(low, min(lo, mid - half)), min(high, max(hi, mid + half)))
    for name in RAISED:
        value = getattr(r, name)
        if value is None:
            continue
        lo, hi = (value, value) if isinstance(value, int) else value
        changes[name] = (lo, min(COUNT_LIMITS[name], lo + math.floor(scale * (hi - lo) + 0.5)))
    return dataclasses.replace(s, randomize=dataclasses.replace(r, **changes))


def static_check(s: Scenario) -> str | None:
    """Why a concrete scenario cannot be held at rest on straight tethers; ``None`` if it can.

    At the start and at every waypoint, both static tensions (section 3.3, with the winches at
    ``(anchor_x, 0)`` and ``(anchor_x, width)`` and the slope at that point) must be
    non-negative, below ``tether.f_max`` and below the anchors' traction ``mu_a M g``. The
    wheels' own grip is left out, so the check is on the safe side.
    """
    traction = s.anchor.traction_mu * s.anchor.mass * s.gravity
    limit = min(s.tether.f_max, traction)
    for label, (x, y) in [("start", s.start)] + [
        (f"waypoint {i}", p) for i, p in enumerate(s.waypoints)
    ]:
        phi_l = tether_angle(x, y, s.anchor_x, 0.0, 0)
        phi_r = tether_angle(x, y, s.anchor_x, s.width, 1)
        f_l, f_r = static_tensions(s.rappeller.mass, s.gravity, s.slope_at(x), phi_l, phi_r)
        worst = max(f_l, f_r)
        if min(f_l, f_r) < 0.0 or worst >= limit:
            return (
                f"{label} ({x:.2f}, {y:.2f}) needs {worst:.0f} N on a tether, above "
                f"min(F_max, anchor traction) = {limit:.0f} N"
            )
    return None
