"""The heading domain shared by the fuzzy behaviors (paper section 4.2, Fig. 6).

A heading is ``theta = atan2(y_dot, x_dot)`` in radians: 0 is straight down the slope, +90 deg is
toward the right anchor (``+y``), +-180 deg straight up. A heading *membership* is a numpy array of
values in [0, 1] over :data:`GRID`: 1 fully acceptable, 0 forbidden.

:data:`GRID` holds the centres of 720 bins of 0.5 deg, ``-179.75 ... 179.75`` deg. Bin centres (not
edges) make the centre-of-gravity sum a midpoint rule, exact for linear memberships and within
0.02 deg for the Fig. 6 triangle, and they never sit on a boundary such as ``theta = 0`` where an
open interval of forbidden headings begins.
"""

from __future__ import annotations

import math

import numpy as np

BIN_DEG = 0.5
GRID = np.radians((np.arange(int(360 / BIN_DEG)) + 0.5) * BIN_DEG - 180.0)
COS = np.cos(GRID)
SIN = np.sin(GRID)


def wrap(angle: float | np.ndarray) -> float | np.ndarray:
    """An angle (rad), or an array of them, wrapped into ``[-pi, pi)``.

    Args:
        angle: angle or array of angles in radians.
    """
    if isinstance(angle, np.ndarray):
        return (angle + math.pi) % math.tau - math.pi
    return (angle + math.pi) % math.tau - math.pi


def triangle(center: float, half_width: float) -> np.ndarray:
    """Triangular membership: 1 at ``center``, falling linearly to 0 at ``+-half_width``.

    Args:
        center: heading of full membership (rad).
        half_width: half the base of the triangle (rad), > 0.
    """
    d = np.abs(wrap(GRID - center))
    return np.clip(1.0 - d / half_width, 0.0, 1.0)


def heading_of(vx: float, vy: float) -> float:
    """The heading ``atan2(vy, vx)`` (rad) of a velocity or direction.

    Args:
        vx: component down the slope.
        vy: component across the slope (toward the right anchor).
    """
    return math.atan2(vy, vx)
