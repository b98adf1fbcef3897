"""Tether paths around rock corners (paper section 3.2 and 4.1, Avoid Tether Catch).

A tether runs from its winch, through the rock corners it is caught on, to the rappeller: a
polyline in the unrolled plane, whose length is the tether's geometric length. Corners are
frictionless pulleys, so the tension is the same along the whole path; the rappeller feels it
along its last segment and the anchor along its first. The angle at the anchor and the angle at
the rappeller then differ: that is how the paper detects a catch.

Wrapping is updated once per control step from the motion of both ends: a rock vertex swept by
the first segment as the anchor moves (inside the triangle first point, old anchor, new anchor)
or by the last segment as the rappeller moves (inside the triangle support, old position, new
position) becomes a corner; a corner is released when the path straightens there (the turn at
it changes sign). :meth:`TetherPath.lay` wraps a line whose straight start crosses a rock.
"""

from __future__ import annotations

import math

Point = tuple[float, float]


def _cross(ox: float, oy: float, ax: float, ay: float, bx: float, by: float) -> float:
    return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)


class TetherPath:
    """The corners one tether is caught on, with the turn direction at each."""

    __slots__ = ("corners", "signs", "fixed_length", "catches", "frees")

    def __init__(self) -> None:
        self.corners: list[Point] = []
        self.signs: list[float] = []
        self.fixed_length = 0.0  # length between the first and the last corner
        self.catches = 0  # corners caught so far in the episode
        self.frees = 0  # corners released so far

    def support(self, ax: float, ay: float) -> Point:
        """The point the rappeller's end of the tether pulls toward."""
        return self.corners[-1] if self.corners else (ax, ay)

    def first(self, px: float, py: float) -> Point:
        """The point the anchor's end of the tether pulls toward."""
        return self.corners[0] if self.corners else (px, py)

    def pull_geometry(self) -> tuple[float, ...]:
        """``(wrapped, support x, y, first corner x, y, fixed length)`` for the substep kernel
        (zeros where the line runs straight)."""
        c = self.corners
        if c:
            return (True, *c[-1], *c[0], self.fixed_length)
        return (False, 0.0, 0.0, 0.0, 0.0, self.fixed_length)

    def points(self, ax: float, ay: float, px: float, py: float) -> list[Point]:
        """The whole polyline, winch first."""
        return [(ax, ay), *self.corners, (px, py)]

    def length(self, ax: float, ay: float, px: float, py: float) -> float:
        """Geometric path length (m): the polyline's length."""
        pts = self.points(ax, ay, px, py)
        return sum(math.dist(pts[i], pts[i + 1]) for i in range(len(pts) - 1))

    def update(
        self,
        old_anchor: Point,
        anchor: Point,
        old: Point,
        new: Point,
        vertices: list[Point],
        boxes: list[tuple[float, float, float, float, int, int]],
    ) -> None:
        """Follow the anchor from ``old_anchor`` to ``anchor``, then the rappeller from ``old``
        to ``new``: at each end, release straightened corners, then catch the swept vertices.

        The anchor's end is the rappeller's mirror: the path is walked reversed for it.
        """
        if not self.corners and not (
            _box_near(boxes, old, old_anchor, anchor) or _box_near(boxes, anchor, old, new)
        ):
            return  # a straight line whose sweeps meet no rock's box catches nothing
        if old_anchor != anchor:
            self._reverse()
            self._follow_end(old, old_anchor, anchor, vertices, boxes)
            self._reverse()
        self._follow_end(anchor, old, new, vertices, boxes)
        self._refresh_fixed()

    def _reverse(self) -> None:
        """Walk the path from the other end: corners reversed, each turn's sign flipped."""
        self.corners.reverse()
        self.signs = [-sign for sign in reversed(self.signs)]

    def _follow_end(self, fixed: Point, old: Point, new: Point, vertices, boxes) -> None:
        """Move the path's last end from ``old`` to ``new``; ``fixed`` is its first end."""
        ax, ay = fixed
        nx, ny = new
        ox, oy = old
        while self.corners:
            cx, cy = self.corners[-1]
            px, py = self.corners[-2] if len(self.corners) > 1 else (ax, ay)
            c1 = _cross(px, py, cx, cy, nx, ny)
            if c1 * self.signs[-1] >= 0.0:
                break
            self.corners.pop()
            self.signs.pop()
            self.frees += 1
            # the straight line now sweeps on from where the path straightened
            c0 = _cross(px, py, cx, cy, ox, oy)
            t = c0 / (c0 - c1) if c0 != c1 else 0.0
            ox, oy = ox + t * (nx - ox), oy + t * (ny - oy)
        for _ in range(8):  # a step sweeps at most a few corners
            sx, sy = self.support(ax, ay)
            hit = self._first_swept(sx, sy, ox, oy, nx, ny, vertices, boxes)
            if hit is None:
                break
            vx, vy = hit
            self.corners.append(hit)
            self.signs.append(math.copysign(1.0, _cross(sx, sy, vx, vy, nx, ny)))
            self.catches += 1
            # the rest of the sweep pivots on the new corner, from where the line met it
            c0, c1 = _cross(sx, sy, vx, vy, ox, oy), _cross(sx, sy, vx, vy, nx, ny)
            t = c0 / (c0 - c1) if c0 != c1 else 1.0
            ox, oy = ox + t * (nx - ox), oy + t * (ny - oy)

    def lay(self, anchor: Point, start: Point, rocks: list[list[Point]], vertices, boxes) -> None:
        """Lay the line of a start whose straight path crosses a rock around it.

        The line is laid as if the rappeller had been lowered straight down the face from the
        anchor's level to its start: its end sweeps from ``(anchor x, start y)`` to ``start``
        and catches the corners on the way. A straight path clear of the rocks stays straight.
        """
        if not any(segment_crosses_polygon(anchor, start, hull) for hull in rocks):
            return
        (ax, _), (sx, sy) = anchor, start
        prev = (ax, sy)
        for j in range(1, 41):
            cur = (ax + (sx - ax) * j / 40, sy)
            self.update(anchor, anchor, prev, cur, vertices, boxes)
            prev = cur
        self.catches = self.frees = 0  # laid so before the episode: not catches of it

    @staticmethod
    def _first_swept(sx, sy, ox, oy, nx, ny, vertices, boxes) -> Point | None:
        lo_x, hi_x = min(sx, ox, nx), max(sx, ox, nx)
        lo_y, hi_y = min(sy, oy, ny), max(sy, oy, ny)
        turn = _cross(sx, sy, ox, oy, nx, ny)
        if abs(turn) < 1e-12:
            return None
        best, best_angle = None, math.inf
        for bx0, by0, bx1, by1, start, stop in boxes:
            if bx1 < lo_x or bx0 > hi_x or by1 < lo_y or by0 > hi_y:
                continue
            for vx, vy in vertices[start:stop]:
                if (vx, vy) == (sx, sy):
                    continue
                # strictly inside the triangle (support, old, new)
                a = _cross(sx, sy, ox, oy, vx, vy) * turn
                b = _cross(ox, oy, nx, ny, vx, vy) * turn
                c = _cross(nx, ny, sx, sy, vx, vy) * turn
                if a > 0 and b > 0 and c > 0:
                    angle = abs(
                        math.atan2(_cross(sx, sy, ox, oy, vx, vy),
                                   (ox - sx) * (vx - sx) + (oy - sy) * (vy - sy))
                    )  # fmt: skip
                    if angle < best_angle:
                        best, best_angle = (vx, vy), angle
        return best

    def _refresh_fixed(self) -> None:
        c = self.corners
        self.fixed_length = sum(math.dist(c[i], c[i + 1]) for i in range(len(c) - 1))


def _box_near(boxes, a: Point, b: Point, c: Point) -> bool:
    """Whether the bounding box of the triangle ``a b c`` meets a rock's box (the test by which
    :meth:`TetherPath._first_swept` skips a rock)."""
    (ax, ay), (bx, by), (cx, cy) = a, b, c
    lo_x, hi_x = (ax, bx) if ax < bx else (bx, ax)
    lo_y, hi_y = (ay, by) if ay < by else (by, ay)
    lo_x, hi_x = (cx if cx < lo_x else lo_x), (cx if cx > hi_x else hi_x)
    lo_y, hi_y = (cy if cy < lo_y else lo_y), (cy if cy > hi_y else hi_y)
    for bx0, by0, bx1, by1, _, _ in boxes:
        if not (bx1 < lo_x or bx0 > hi_x or by1 < lo_y or by0 > hi_y):
            return True
    return False


def segment_crosses_polygon(a: Point, b: Point, hull: list[Point]) -> bool:
    """Whether the segment ``a b`` passes through the inside of a convex polygon.

    Clips the segment to each edge's inner half-plane (Cyrus-Beck); touching an edge or a
    corner is not crossing.
    """
    n = len(hull)
    turn = sum(_cross(*hull[0], *hull[j], *hull[j + 1]) for j in range(1, n - 1))
    orient = 1.0 if turn > 0.0 else -1.0
    lo, hi = 0.0, 1.0
    for j in range(n):
        p, q = hull[j], hull[(j + 1) % n]
        c0, c1 = orient * _cross(*p, *q, *a), orient * _cross(*p, *q, *b)
        if c0 <= 0.0 and c1 <= 0.0:
            return False
        if c0 < 0.0 or c1 < 0.0:  # the segment enters or leaves through this edge
            t = c0 / (c0 - c1)
            lo, hi = (max(lo, t), hi) if c0 < 0.0 else (lo, min(hi, t))
    return hi - lo > 1e-12
