"""Command fusion (paper section 4.2, Fig. 6): product of heading memberships, centre of gravity.

"The outputs of Maintain Safe Heading and Avoid Tether Catch are first combined (multiplied) and
the resulting function is 'defuzzified' using a Center of Gravity method." Fig. 6: below the
right anchor Maintain Safe Heading forbids ``0 < theta < 180 deg``; Motion to Goal (through Avoid
Tether Catch) is a triangle of half-width 7.5 deg on 0 deg; the product is the triangle's left
half and its centre of gravity is -2.5 deg.

The centre of gravity is taken over the *lobe* of the product that holds its maximum (the
connected run of non-zero headings, on the circle). A plain centre of gravity of two separate
lobes can fall between them, on a forbidden heading; with one lobe, as in Fig. 6, the two agree.
When every heading has zero membership there is no acceptable heading: the caller aborts and
holds ("the system will abort and wait for outside instruction").
"""

from __future__ import annotations

import math

import numpy as np

from baselines.headings import BIN_DEG, GRID


def combine(*memberships: np.ndarray) -> np.ndarray:
    """The fused membership: the product of the behaviors' heading memberships.

    Args:
        memberships: arrays over :data:`baselines.headings.GRID`, values in [0, 1].
    """
    out = np.ones_like(GRID)
    for m in memberships:
        out = out * m
    return out


def centre_of_gravity(mu: np.ndarray, floor: float = 1e-9) -> float | None:
    """Defuzzify: the centre of gravity (rad) of the lobe of ``mu`` that holds its maximum.

    Returns ``None`` when no heading has membership above ``floor``.

    Args:
        mu: fused membership over :data:`baselines.headings.GRID`.
        floor: memberships at or below this count as zero.
    """
    k = int(np.argmax(mu))
    if mu[k] <= floor:
        return None
    n = len(mu)
    mid = n // 2
    rolled = np.roll(mu, mid - k)
    zero = np.flatnonzero(rolled <= floor)
    lo = zero[zero < mid]
    hi = zero[zero > mid]
    start = lo[-1] + 1 if len(lo) else 0
    stop = hi[0] if len(hi) else n
    w = rolled[start:stop]
    rel = (np.arange(start, stop) - mid) * math.radians(BIN_DEG)
    theta = float(GRID[k] + np.dot(w, rel) / np.sum(w))
    return math.remainder(theta, math.tau)


def fuse(*memberships: np.ndarray) -> tuple[float | None, np.ndarray]:
    """Fuse memberships and defuzzify: ``(heading or None, fused membership)``.

    Args:
        memberships: the behaviors' heading memberships.
    """
    mu = combine(*memberships)
    return centre_of_gravity(mu), mu
