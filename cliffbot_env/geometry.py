"""Closed forms of the paper's tether kinematics and statics (Appendix eq. 15-18, section 3.3).

Frame of the Appendix (Fig. 16): left winch at ``(0, 0)``, right winch at ``(0, w)``, ``x`` down
the slope, ``y`` across. For anchors elsewhere, subtract the left winch position first.

The second half gives the same equations for anchors anywhere (:func:`tether_unit`,
:func:`position_from_angles`, :func:`position_from_lengths`, :func:`tether_rates_moving`), the
form the behavior controller (:mod:`baselines`) and the Velocity Sync reference policy use.

Eq. 1 prints the tether unit vector as ``[-cos(phi), sin(phi)]``; with this frame the unit
vectors from the anchors to the rappeller are ``(cos phi_L, sin phi_L)`` and
``(cos phi_R, -sin phi_R)``, which is what the Appendix's eq. 18 uses. We use eq. 18.
"""

from __future__ import annotations

import math
from collections.abc import Sequence


def norm(x: float, y: float) -> float:
    """``sqrt(x * x + y * y)``: the length of ``(x, y)``, the same in Python and compiled code."""
    return math.sqrt(x * x + y * y)


def distance(a: Sequence[float], b: Sequence[float]) -> float:
    """The distance from ``a`` to ``b``: :func:`norm` of their difference."""
    return norm(b[0] - a[0], b[1] - a[1])


def tether_lengths(x: float, y: float, w: float) -> tuple[float, float]:
    """Eq. 15: straight tether lengths ``(S_L, S_R)`` to the rappeller at ``(x, y)``."""
    return math.hypot(x, y), math.hypot(x, w - y)


def tether_angles(x: float, y: float, w: float) -> tuple[float, float]:
    """Eq. 16: tether angles ``(phi_L, phi_R)`` (rad) from ``+x``, each toward the middle."""
    return math.atan2(y, x), math.atan2(w - y, x)


def tether_rates(phi_l: float, phi_r: float, vx: float, vy: float) -> tuple[float, float]:
    """Eq. 18: tether length rates ``(dS_L, dS_R)`` for rappeller velocity ``(vx, vy)``.

    This is the Velocity Sync law (eq. 2): winch speeds that match the rappeller's motion.
    """
    return (
        math.cos(phi_l) * vx + math.sin(phi_l) * vy,
        math.cos(phi_r) * vx - math.sin(phi_r) * vy,
    )


def static_tension_midpoint(mass: float, g: float, alpha: float, phi: float) -> float:
    """Section 3.3: tension in each tether, rappeller at rest below the anchors' midpoint.

    ``m g sin(alpha) / (2 cos(phi))`` (unbounded as ``phi -> 90 deg``: the singularity).
    """
    return mass * g * math.sin(alpha) / (2.0 * math.cos(phi))


def static_tensions(
    mass: float, g: float, alpha: float, phi_l: float, phi_r: float
) -> tuple[float, float]:
    """Tensions ``(F_L, F_R)`` holding the rappeller at rest anywhere between the anchors.

    Balance of ``F_L (-cos phi_L, -sin phi_L) + F_R (-cos phi_R, sin phi_R) + (m g sin a, 0)``,
    i.e. ``F_L = m g sin(a) sin(phi_R) / sin(phi_L + phi_R)`` and the same with ``L``, ``R``
    swapped; equal to :func:`static_tension_midpoint` when ``phi_L = phi_R``. Negative values
    mean the tether would have to push (the rappeller outside the anchors' span); ``inf`` when
    the tethers are parallel.

    >>> [round(f, 3) for f in static_tensions(10.0, 9.81, math.pi / 2, 0.0, 0.0)]
    [inf, inf]
    """
    load = mass * g * math.sin(alpha)
    ulx, uly = tether_unit(phi_l, 0)
    urx, ury = tether_unit(phi_r, 1)
    e0x, e0y, e1x, e1y = -ulx, -uly, -urx, -ury
    det = e0x * e1y - e0y * e1x
    if abs(det) < 1e-12:
        return math.inf, math.inf
    return (-load * e1y) / det, (load * e0y) / det


# ----------------------------------------------------------------------------- anchors anywhere
# The same equations for winches at any positions ``a_L``, ``a_R`` (mobile anchors), in the
# form the controller uses.
SIDE = (1.0, -1.0)  # eq. 16: phi_L from +x toward +y, phi_R from +x toward -y


def tether_unit(phi: float, i: int) -> tuple[float, float]:
    """Unit vector along tether ``i`` (0 left, 1 right) from its support toward the rappeller.

    >>> tether_unit(0.0, 1)
    (1.0, -0.0)
    """
    return math.cos(phi), SIDE[i] * math.sin(phi)


def tether_angle(x: float, y: float, ax: float, ay: float, i: int) -> float:
    """Eq. 16: angle ``phi_i`` of a straight tether from the winch ``(ax, ay)`` to ``(x, y)``."""
    return math.atan2(SIDE[i] * (y - ay), x - ax)


def tether_rates_moving(
    phi_rappeller: tuple[float, float],
    phi_anchor: tuple[float, float],
    v_rappeller: tuple[float, float],
    v_anchors: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0)),
) -> tuple[float, float]:
    """Eq. 18 with moving anchors: length rates (m/s, + pays out) of both tethers.

    The rappeller's velocity along each tether at its end, less each anchor's velocity along
    the tether at the anchor's end (the two angles differ when the tether bends round a rock).
    """
    out = []
    for i in (0, 1):
        ux, uy = tether_unit(phi_rappeller[i], i)
        ax, ay = tether_unit(phi_anchor[i], i)
        vax, vay = v_anchors[i]
        out.append(v_rappeller[0] * ux + v_rappeller[1] * uy - (vax * ax + vay * ay))
    return out[0], out[1]


def position_from_angles(
    al: tuple[float, float], phi_l: float, ar: tuple[float, float], phi_r: float
) -> tuple[float, float] | None:
    """Eq. 16: the rappeller where the two tether rays meet; ``None`` if they are parallel.

    ``p = a_L + r_L (cos phi_L, sin phi_L) = a_R + r_R (cos phi_R, -sin phi_R)``.
    """
    ulx, uly = tether_unit(phi_l, 0)
    urx, ury = tether_unit(phi_r, 1)
    dx, dy = ar[0] - al[0], ar[1] - al[1]
    det = -ulx * ury + urx * uly  # [u_L, -u_R] (r_L, r_R) = a_R - a_L
    if abs(det) < 1e-9:
        return None
    r_l = (-dx * ury + urx * dy) / det
    return al[0] + r_l * ulx, al[1] + r_l * uly


def position_from_lengths(
    al: tuple[float, float], s_l: float, ar: tuple[float, float], s_r: float
) -> tuple[float, float] | None:
    """Eq. 15 inverted: the rappeller where the two length circles meet, down the slope.

    Of the two intersections the one below the line through the winches (larger ``x`` for
    anchors level with each other) is the rappeller. ``None`` when the circles do not meet.
    """
    dx, dy = ar[0] - al[0], ar[1] - al[1]
    d = math.hypot(dx, dy)
    if d < 1e-9:
        return None
    a = (s_l * s_l - s_r * s_r + d * d) / (2.0 * d)
    h2 = s_l * s_l - a * a
    if h2 < 0.0:
        if h2 < -0.05 * s_l * s_l:
            return None
        h2 = 0.0
    h = math.sqrt(h2)
    mx, my = al[0] + a * dx / d, al[1] + a * dy / d
    # the normal (dy, -dx) / d points down the slope for a left anchor at lower y
    return mx + h * dy / d, my - h * dx / d
