"""Closed forms of the paper's tether kinematics and statics (Appendix eq. 15-18, section 3.3).

Frame of the Appendix (Fig. 16): left winch at ``(0, 0)``, right winch at ``(0, w)``, ``x`` down
the slope, ``y`` across. For anchors elsewhere, subtract the left winch position first.

Eq. 1 prints the tether unit vector as ``[-cos(phi), sin(phi)]``; with this frame the unit
vectors from the anchors to the rappeller are ``(cos phi_L, sin phi_L)`` and
``(cos phi_R, -sin phi_R)``, which is what the Appendix's eq. 18 uses. We use eq. 18.
"""

from __future__ import annotations

import math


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


def position_from_angles(phi_l: float, phi_r: float, w: float) -> tuple[float, float]:
    """The rappeller position from the two tether angles and the anchor spacing (triangulation).

    From ``y = x tan(phi_L)`` and ``w - y = x tan(phi_R)``: ``x = w / (tan phi_L + tan phi_R)``.
    """
    x = w / (math.tan(phi_l) + math.tan(phi_r))
    return x, x * math.tan(phi_l)


def position_from_lengths(s_l: float, s_r: float, w: float) -> tuple[float, float]:
    """The rappeller position from the two tether lengths (eq. 15 inverted, ``x >= 0``)."""
    y = (s_l * s_l - s_r * s_r + w * w) / (2.0 * w)
    return math.sqrt(max(s_l * s_l - y * y, 0.0)), y


def static_tension_midpoint(mass: float, g: float, alpha: float, phi: float) -> float:
    """Section 3.3: tension in each tether, rappeller at rest below the anchors' midpoint.

    ``m g sin(alpha) / (2 cos(phi))`` (unbounded as ``phi -> 90 deg``: the singularity).
    """
    return mass * g * math.sin(alpha) / (2.0 * math.cos(phi))


def static_tensions(
    mass: float, g: float, alpha: float, phi_l: float, phi_r: float
) -> tuple[float, float]:
    """Tensions ``(F_L, F_R)`` holding the rappeller at rest anywhere between the anchors.

    Balance of ``F_L (-cos phi_L, -sin phi_L) + F_R (-cos phi_R, sin phi_R) + (m g sin a, 0)``;
    equal to :func:`static_tension_midpoint` when ``phi_L = phi_R``.
    """
    load = mass * g * math.sin(alpha)
    det = math.sin(phi_l + phi_r)
    return load * math.sin(phi_r) / det, load * math.sin(phi_l) / det
