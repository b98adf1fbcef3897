"""Command fusion (``baselines.fusion``): the product of memberships, then the centre of gravity.

Expected headings are the centres of gravity of the continuous memberships, worked out by hand;
the grid's midpoint rule (0.5 deg bins) is within a few hundredths of a degree of them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.fusion import combine, fuse
from baselines.headings import GRID, triangle
from baselines.motion_to_goal import goal_membership
from baselines.params import Params

DEG = math.pi / 180.0


def half_plane(forbid_positive: bool = True) -> np.ndarray:
    """Maintain Safe Heading below the right anchor (Fig. 6): 0 < theta < 180 deg forbidden."""
    return np.where((GRID > 0.0) == forbid_positive, 0.0, 1.0)


def test_product_and_minimum_fusion_give_different_headings() -> None:
    """A triangle of half-width h on 0 fused with a membership of 1/2 left of 0 and 1 right of it.

    Product: the triangle's left half scaled by 1/2 (area h/4, centroid -h/3) and its right
    half (area h/2, centroid h/3): centre of gravity h/9. The minimum would cut the left half at
    1/2 instead (a trapezoid: area 3h/8, moment -7h^2/48), giving h/42.
    """
    h = 60.0
    tri = triangle(0.0, h * DEG)
    step = np.where(GRID < 0.0, 0.5, 1.0)
    heading, mu = fuse(tri, step)
    assert mu == pytest.approx(tri * step)
    assert math.degrees(heading) == pytest.approx(h / 9, abs=0.05)  # 6.67 deg; min: 1.43 deg
    # the product is commutative and 1 is its neutral element
    assert combine(step, tri) == pytest.approx(combine(tri, step))
    assert combine(tri, np.ones_like(GRID)) == pytest.approx(tri)


def test_two_triangles_multiply() -> None:
    """Triangles of half-width 40 deg on 0 and 20 deg: where both are non-zero (0..40 deg) the
    product is (1 - t/40)(1 - |t - 20|/20); its value at 10 deg is 0.75 x 0.5 = 0.375 (the
    minimum would give 0.5)."""
    a, b = triangle(0.0, 40 * DEG), triangle(20 * DEG, 20 * DEG)
    _, mu = fuse(a, b)
    k = int(np.argmin(np.abs(GRID - 10.25 * DEG)))  # a bin centre
    t = math.degrees(GRID[k])
    assert mu[k] == pytest.approx((1 - t / 40) * (1 - abs(t - 20) / 20))


@pytest.mark.parametrize("h", [5.0, 7.5, 10.0, 20.0])
def test_fig6_centre_of_gravity_is_minus_a_third_of_the_half_width(h: float) -> None:
    """The fused membership is the triangle's left half: centroid -h/3."""
    heading, _ = fuse(half_plane(), goal_membership(0.0, h))
    assert math.degrees(heading) == pytest.approx(-h / 3, abs=0.02)


def test_the_goal_half_width_is_calibrated_on_fig6() -> None:
    """The paper gives no width for Motion to Goal's triangle; Fig. 6 (the heading of -2.5 deg
    below the right anchor) is what fixes it: -h/3 = -2.5 deg, h = 7.5 deg. This is a check of
    that calibration against Fig. 6 itself, not an independent prediction. The tolerance, 0.03
    deg, tells 7.5 from 7.4 or 7.6 (-2.47, -2.53 deg)."""
    h = Params().goal_half_width_deg
    heading, _ = fuse(half_plane(), goal_membership(0.0, h))
    assert math.degrees(heading) == pytest.approx(-2.5, abs=0.03)
