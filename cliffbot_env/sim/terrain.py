"""Terrain of the unrolled cliff plane: slope profile, bumps and polygon tests.

Bumps (paper section 7, Fig. 14) are trapezoidal ridges of height ``h`` with faces at ``face_deg``.
A wheel of radius ``r`` rolling over such a face lifts its centre by ``h`` over a run of about
``h / tan(face) + r`` (it climbs onto the edge before its contact point reaches the top), so while
the rappeller is on a face its normal load ``N`` pushes it back down the face with the force
``N * grade``, ``grade = h / (h / tan(face) + r)``, and down the far face it pushes it on.
"""

from __future__ import annotations

import math

from cliffbot_env.scenario import Bump, Scenario

Polygon = tuple[tuple[float, float], ...]


class BumpField:
    """The force that the bumps of a scenario exert on the wheels, per unit normal load."""

    def __init__(self, bumps: tuple[Bump, ...], wheel_radius: float) -> None:
        self._bumps = []
        for b in bumps:
            a = math.radians(b.angle_deg)
            run = b.height / math.tan(math.radians(b.face_deg)) + wheel_radius
            self._bumps.append(
                (b.center[0], b.center[1], math.cos(a), math.sin(a), b.length / 2, b.top / 2,
                 run, b.height / run)
            )  # fmt: skip

    def force_per_load(self, x: float, y: float) -> tuple[float, float]:
        """Force on the rappeller at (x, y) divided by its normal load (dimensionless grade)."""
        fx = fy = 0.0
        for cx, cy, ca, sa, half_len, half_top, run, grade in self._bumps:
            dx, dy = x - cx, y - cy
            along = dx * ca + dy * sa
            if abs(along) > half_len:
                continue
            across = -dx * sa + dy * ca  # signed distance from the ridge line
            d = abs(across)
            if half_top < d <= half_top + run:
                s = grade if across > 0 else -grade  # pushes away from the ridge
                fx -= s * sa
                fy += s * ca
        return fx, fy

    def on_bump(self, x: float, y: float) -> bool:
        """Whether (x, y) lies on a bump (face or top)."""
        for cx, cy, ca, sa, half_len, half_top, run, _ in self._bumps:
            dx, dy = x - cx, y - cy
            if abs(dx * ca + dy * sa) <= half_len and abs(-dx * sa + dy * ca) <= half_top + run:
                return True
        return False


def point_in_polygon(x: float, y: float, poly: Polygon) -> bool:
    """Even-odd rule test of a point against a simple polygon."""
    inside = False
    n = len(poly)
    for i in range(n):
        x1, y1 = poly[i]
        x2, y2 = poly[(i + 1) % n]
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def slope_profile(s: Scenario) -> list[tuple[float, float, float]]:
    """The slope as ``(x_start, sin(alpha), cos(alpha))`` rows, the plateau first."""
    rows = [(-math.inf, 0.0, 1.0)]
    for x0, deg in s.slope:
        a = math.radians(deg)
        rows.append((x0, math.sin(a), math.cos(a)))
    return rows


def convex_hull(points: Polygon) -> Polygon:
    """Counter-clockwise convex hull (monotone chain) of a set of points."""
    pts = sorted(set(points))
    if len(pts) <= 2:
        return tuple(pts)

    def half(seq):
        out: list[tuple[float, float]] = []
        for p in seq:
            while len(out) >= 2 and _cross(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(reversed(pts))
    return tuple(lower[:-1] + upper[:-1])


def _cross(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
