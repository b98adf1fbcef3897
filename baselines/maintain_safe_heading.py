"""Maintain Safe Heading (paper section 4.1): headings into unsafe regions are forbidden.

"Tether angles are used to determine the rappeller's position and a workspace map is used to
determine the location of obstacles. The workspace map classifies areas as either safe or
unsafe. Unsafe regions can include workspace constraints (rappeller cannot move outside the two
anchors), be identified with a priori knowledge or identified with rappeller sensors."

The map (:class:`WorkspaceMap`) is, for the rappeller's centre:

* the workspace box: between the anchors' lines ``y_L + m < y < y_R - m`` (from the anchors'
  *measured* positions, so it follows a randomised or changing spacing), below the cliff edge
  ``x > edge_margin`` and above the end of the mapped face ``x < length``;
* the a priori unsafe regions (and, with ``use_rock_map``, the rocks), grown by the rappeller's
  radius plus a clearance;
* the discs Avoid Tether Catch keeps around the corners it has found.

The output is a binary membership over headings (Fig. 6, top right): 0 where moving
``look_ahead`` metres along the heading enters an unsafe region, 1 elsewhere. From inside an
unsafe region (noise, a region just learned) only headings that get no deeper are forbidden, so
the rappeller can always leave. For a half-plane the test is exact: from a distance ``delta``
inside it, headings with ``n . u < -delta / look_ahead`` are forbidden, which at the boundary is
the open half of headings pointing out (Fig. 6: ``0 < theta < 180 deg`` below the right anchor).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from baselines.communicate import TeamState
from baselines.headings import COS, SIN
from baselines.params import Params, Polygon, TeamConfig

SAMPLES = (0.25, 0.5, 0.75, 1.0)  # fractions of the look-ahead tested along each heading ray


@dataclass(frozen=True)
class ConvexRegion:
    """A convex polygon grown by ``grow`` metres, as outward edge normals and offsets.

    Attributes:
        normals: (E, 2) outward unit normals of the edges.
        offsets: (E,) ``n . v`` of each edge.
        grow: clearance (m): points whose signed distance is below it are unsafe.
    """

    normals: np.ndarray
    offsets: np.ndarray
    grow: float

    @classmethod
    def from_polygon(cls, vertices: Polygon, grow: float) -> ConvexRegion:
        """Build from polygon vertices (any order; the convex hull is used).

        Args:
            vertices: the polygon's corners (m).
            grow: clearance added around it (m).
        """
        pts = np.array(sorted(set(map(tuple, vertices))), dtype=float)
        hull = _hull(pts)
        nxt = np.roll(hull, -1, axis=0)
        edge = nxt - hull
        normals = np.stack([edge[:, 1], -edge[:, 0]], axis=1)  # outward for a CCW hull
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        return cls(normals, np.einsum("ij,ij->i", normals, hull), grow)

    def distance(self, px: np.ndarray, py: np.ndarray) -> np.ndarray:
        """Signed distance (m) of points from the polygon (its largest edge excess).

        Args:
            px: x of the points (any shape).
            py: y of the points (same shape).
        """
        d = px[..., None] * self.normals[:, 0] + py[..., None] * self.normals[:, 1]
        return np.max(d - self.offsets, axis=-1)


@dataclass(frozen=True)
class Disc:
    """A disc the rappeller's centre must not enter (an obstacle estimated from a catch).

    Attributes:
        x: centre down the slope (m).
        y: centre across (m).
        radius: radius (m).
    """

    x: float
    y: float
    radius: float

    def distance(self, px: np.ndarray, py: np.ndarray) -> np.ndarray:
        """Distance (m) of points from the centre.

        Args:
            px: x of the points.
            py: y of the points.
        """
        return np.hypot(px - self.x, py - self.y)

    @property
    def grow(self) -> float:
        """The disc's radius: points closer than it are unsafe."""
        return self.radius


@dataclass(frozen=True)
class WorkspaceMap:
    """The safe/unsafe classification of the face for the rappeller's centre.

    Attributes:
        x_min: upper edge of the safe box (m), below the cliff edge.
        x_max: lower edge (m), the end of the mapped face.
        y_min: left edge (m), inside the left anchor's line.
        y_max: right edge (m), inside the right anchor's line.
        regions: unsafe convex regions and discs.
    """

    x_min: float
    x_max: float
    y_min: float
    y_max: float
    regions: tuple[ConvexRegion | Disc, ...] = ()

    def is_safe(self, x: float, y: float) -> bool:
        """Whether a point is in the safe part of the map.

        Args:
            x: down the slope (m).
            y: across (m).
        """
        if not (self.x_min <= x <= self.x_max and self.y_min <= y <= self.y_max):
            return False
        px, py = np.array(x), np.array(y)
        return all(float(r.distance(px, py)) >= r.grow for r in self.regions)


def nearest_safe(
    x: float, y: float, wmap: WorkspaceMap, iterations: int = 8
) -> tuple[float, float]:
    """A safe point near ``(x, y)``: the point itself if safe, else pushed out of the box and
    regions it violates (for a goal the rappeller's centre cannot reach, such as a waypoint
    beside a rock: the team heads for the closest point it may stand on).

    Args:
        x: down the slope (m).
        y: across (m).
        wmap: the workspace map.
        iterations: push-out rounds (regions can overlap).
    """
    eps = 1e-3
    for _ in range(iterations):
        x = min(max(x, wmap.x_min + eps), wmap.x_max - eps)
        y = min(max(y, wmap.y_min + eps), wmap.y_max - eps)
        moved = False
        for r in wmap.regions:
            d = float(r.distance(np.array(x), np.array(y)))
            if d >= r.grow:
                continue
            if isinstance(r, Disc):
                dx, dy = x - r.x, y - r.y
                n = math.hypot(dx, dy) or 1.0
                nx, ny = (dx / n, dy / n) if n > 1e-9 else (1.0, 0.0)
            else:
                k = int(np.argmax(r.normals @ np.array([x, y]) - r.offsets))
                nx, ny = r.normals[k]
            x, y = x + (r.grow - d + eps) * nx, y + (r.grow - d + eps) * ny
            moved = True
        if not moved:
            break
    return x, y


def static_regions(config: TeamConfig, params: Params) -> tuple[ConvexRegion, ...]:
    """The a priori unsafe regions (and mapped rocks) grown for the rappeller's body.

    Args:
        config: the a priori map and the rappeller's radius.
        params: ``body_clearance`` and ``use_rock_map``.
    """
    grow = config.radius + params.body_clearance
    polys = config.unsafe + (config.rocks if params.use_rock_map else ())
    return tuple(ConvexRegion.from_polygon(p, grow) for p in polys)


def workspace_map(
    state: TeamState,
    config: TeamConfig,
    params: Params,
    regions: tuple[ConvexRegion | Disc, ...] = (),
) -> WorkspaceMap:
    """The map for this step: the box from the anchors' measured positions plus ``regions``.

    Args:
        state: the team snapshot (anchor positions).
        config: the mapped face's length.
        params: ``side_margin`` and ``edge_margin``.
        regions: unsafe regions (a priori ones from :func:`static_regions`, learned discs).
    """
    return WorkspaceMap(
        x_min=params.edge_margin,
        x_max=config.length,
        y_min=state.left.y + params.side_margin,
        y_max=state.right.y - params.side_margin,
        regions=regions,
    )


def safe_heading_membership(
    x: float, y: float, wmap: WorkspaceMap, look_ahead: float
) -> np.ndarray:
    """Maintain Safe Heading's output: 1 for headings that stay safe, 0 for forbidden ones.

    Args:
        x: rappeller position down the slope (m).
        y: rappeller position across (m).
        wmap: the workspace map.
        look_ahead: distance (m) tested along each heading.
    """
    mu = np.ones_like(COS)
    for nx, ny, c in (
        (1.0, 0.0, wmap.x_min),
        (-1.0, 0.0, -wmap.x_max),
        (0.0, 1.0, wmap.y_min),
        (0.0, -1.0, -wmap.y_max),
    ):
        inside = nx * x + ny * y - c  # distance inside the half-plane n . q >= c
        limit = -min(max(inside, 0.0), look_ahead) / look_ahead
        mu[nx * COS + ny * SIN < limit] = 0.0
    if wmap.regions:
        steps = look_ahead * np.array(SAMPLES)
        qx = x + COS[:, None] * steps  # (headings, samples)
        qy = y + SIN[:, None] * steps
        here_x, here_y = np.array([x]), np.array([y])
        for region in wmap.regions:
            now = float(region.distance(here_x, here_y)[0])
            d = region.distance(qx, qy)
            bad = (d < region.grow) & (d < now)
            mu[bad.any(axis=1)] = 0.0
    return mu


def _hull(pts: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (monotone chain) of sorted unique points."""

    def half(seq: np.ndarray) -> list[np.ndarray]:
        """One chain of the hull (lower for sorted points, upper for reversed)."""
        out: list[np.ndarray] = []
        for p in seq:
            while len(out) >= 2 and _cross(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out

    if len(pts) < 3:
        raise ValueError("an unsafe region needs at least 3 distinct vertices")
    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))
