"""The renderer's palette and scales: colours, tension and slope colour maps, grid steps.

Pure functions and constants (no pygame), so the colour scales can be tested and reused
without opening a display. :mod:`cliffbot_env.render` draws with them.

>>> tension_color(0.0, 200.0), tension_color(200.0, 200.0)
((40, 170, 70), (215, 35, 30))
>>> nice_step(100.0)
1.0
"""

from __future__ import annotations

Color = tuple[int, int, int]
Px = tuple[float, float]

# palette
PLATEAU = (196, 206, 178)
FACE_SHALLOW = (242, 230, 200)  # slope colour at 0 deg
FACE_STEEP = (112, 70, 44)  # slope colour at 90 deg
EDGE = (60, 44, 34)
GRID = (0, 0, 0)
ROCK = (92, 88, 86)
ROCK_LINE = (40, 38, 38)
BUMP_BASE = (178, 140, 96)
BUMP_TOP = (120, 86, 52)
UNSAFE = (214, 40, 40)
PATH = (28, 48, 128)
TRAIL = (255, 255, 255)
ANCHOR = (36, 52, 96)
RAPPELLER = (250, 250, 250)
RAPPELLER_LINE = (20, 24, 40)
WP_FUTURE = (70, 130, 235)
WP_CURRENT = (230, 40, 150)
WP_REACHED = (214, 214, 214)
BROKEN = (150, 0, 0)
PANEL = (34, 38, 48)
PANEL_TEXT = (232, 234, 240)
PANEL_DIM = (160, 166, 180)
GREEN, YELLOW, RED = (40, 170, 70), (235, 200, 30), (215, 35, 30)

PANEL_W = 200  # px
TRAIL_MAX = 4000  # points kept


def tension_color(tension: float, f_max: float) -> Color:
    """Green at 0 N, yellow at ``f_max / 2``, red at ``f_max`` and above."""
    r = min(max(tension / f_max, 0.0), 1.0) if f_max > 0 else 1.0
    a, b, t = (GREEN, YELLOW, 2 * r) if r < 0.5 else (YELLOW, RED, 2 * r - 1)
    return tuple(round(p + (q - p) * t) for p, q in zip(a, b))  # type: ignore[return-value]


def slope_color(deg: float) -> Color:
    """Face colour for a slope of ``deg`` degrees: pale when gentle, dark brown when steep."""
    t = min(max(deg / 90.0, 0.0), 1.0)
    return tuple(round(p + (q - p) * t) for p, q in zip(FACE_SHALLOW, FACE_STEEP))  # type: ignore[return-value]


def nice_step(span_px_per_m: float, min_px: float = 55.0) -> float:
    """The smallest 1-2-5 grid step (m) at least ``min_px`` pixels long."""
    for exp in range(-2, 4):
        for mant in (1.0, 2.0, 2.5, 5.0):
            step = mant * 10.0**exp
            if step * span_px_per_m >= min_px:
                return step
    return 1000.0


def fmt_m(v: float) -> str:
    """A length label: ``2.5 m``."""
    return f"{v:g} m"


def fmt_deg(deg: float) -> str:
    """An angle label without trailing zeros: ``60\u00b0``."""
    return f"{deg:.1f}".rstrip("0").rstrip(".") + "\u00b0"
