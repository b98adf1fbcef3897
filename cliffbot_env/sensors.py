"""What the robots can measure (paper sections 1, 3.1, 4.1; docs/design.md), with noise.

Channels, in observation order (:data:`cliffbot_env.scenario.SENSOR_NAMES`):

=====  ==================  ====  =================================================================
index  channel             unit  meaning
=====  ==================  ====  =================================================================
0-3    phi/beta (left)     rad   tether angle in the plane (phi) and off it (beta) at the anchor
                                 gimbal, then at the rappeller gimbal; Appendix eq. 16 convention
4      length_l            m     paid-out tether (winch encoder)
5      winch_speed_l       m/s   winch payout speed (+ pays out)
6      tension_l           N     load cell, mean over the control step
7-13   ... (right)               the same for the right tether (``phi_R`` measured from ``+x``
                                 toward ``-y``, as in eq. 16)
14     wheel_speed         m/s   wheel encoders: rim speed along the wheel heading
15-16  steer_cos/sin       -     steering angle theta as cos and sin
17     inclinometer        rad   local slope alpha at the rappeller
18-21  anchor_{l,r}_{x,y}  m     anchor positions ("the anchor robots know their position")
=====  ==================  ====  =================================================================

``beta`` is 0 for a taut tether lying on the surface; a slack tether sags (parabola of span
``d`` and length ``L``: sag ``sqrt(3 d (L - d) / 8)``) and the gimbals read ``beta < 0``, the
paper's slack signature (section 3.1).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cliffbot_env.geometry import norm
from cliffbot_env.scenario import SENSOR_NAMES, Scenario
from cliffbot_env.sim import Sim


def true_readings(sim: Sim) -> list[float]:
    """Noise-free sensor values in :data:`SENSOR_NAMES` order."""
    px, py = sim.pos
    atan2, hypot = math.atan2, norm
    out: list[float] = []
    for i, sign in ((0, 1.0), (1, -1.0)):
        ax, ay = sim.anchor_pos[i]
        path = sim.paths[i]
        corners = path.corners
        if corners:  # the path's first point after the anchor, its last before the rappeller
            (fx, fy), (sx, sy) = corners[0], corners[-1]
        else:
            fx, fy, sx, sy = px, py, ax, ay
        phi_a = atan2(sign * (fy - ay), fx - ax)
        phi_r = atan2(sign * (py - sy), px - sx)
        if sim.broken[i]:
            out += [phi_a, -math.pi / 2, phi_r, -math.pi / 2, 0.0, 0.0, 0.0]
            continue
        beta = 0.0
        d = hypot(px - sx, py - sy)
        if corners:
            d += path.fixed_length + hypot(fx - ax, fy - ay)
        length = sim.length[i]
        extra = length - d
        if extra > 0.0 and d > 0.0:
            beta = -math.atan(4.0 * math.sqrt(3.0 * d * extra / 8.0) / d)
        out += [phi_a, beta, phi_r, beta, length, sim.winch_speed[i], sim.tension[i]]
    sin_a, cos_a = sim.slope_at(px)
    steer = sim.steer
    out += [sim.wheel_speed, math.cos(steer), math.sin(steer), atan2(sin_a, cos_a)]
    out += sim.anchor_pos[0]
    out += sim.anchor_pos[1]
    return out


def workspace_reach(s: Scenario) -> float:
    """A distance (m) that bounds every position of the scenario, randomised ones included."""
    width, length = s.width, max(s.length, *(p[0] for p in s.waypoints))
    if s.randomize is not None:
        width = max(width, s.randomize.width[1] if s.randomize.width else 0.0)
        length = max(length, s.randomize.waypoint_x[1])
    return abs(s.anchor_x) + length + width + 2 * s.margin


def sensor_bounds(s: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Finite (low, high) bounds of every channel; readings are clipped into them.

    They hold for every episode of the scenario, randomised ones included.
    """
    t, r = s.tether, s.rappeller
    side = [math.pi, math.pi / 2, math.pi, math.pi / 2, t.max_length, 2 * t.winch_speed,
            2 * t.breaking_force]  # fmt: skip
    side_lo = [-math.pi, -math.pi / 2, -math.pi, -math.pi / 2, 0.0, -2 * t.winch_speed,
               -2 * t.breaking_force]  # fmt: skip
    reach = workspace_reach(s)
    hi = side + side + [4 * r.max_speed + 1.0, 1.5, 1.5, math.pi / 2] + [reach] * 4
    lo = side_lo + side_lo + [-(4 * r.max_speed + 1.0), -1.5, -1.5, -0.1] + [-reach] * 4
    return np.array(lo, dtype=np.float64), np.array(hi, dtype=np.float64)


BLOCK = 64  # readings of noise drawn per generator call


class SensorSuite:
    """Applies each channel's noise model (:class:`cliffbot_env.scenario.Noise`).

    Noise is drawn from the generator in blocks of :data:`BLOCK` readings (fewer calls, the
    same stream for the same seed). ``bounds`` (low, high) clip the readings, and any values
    appended after them by :meth:`observe`; by default :func:`sensor_bounds` of ``s``. Give
    the bounds of the observation space (built from the base scenario) so that readings
    always lie inside it.
    """

    def __init__(self, s: Scenario, bounds: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        models = [s.noise_for(name) for name in SENSOR_NAMES]
        self.std = np.array([m.std for m in models])
        self.bias = np.array([m.bias for m in models])
        self.lo = np.array([m.uniform[0] for m in models])
        self.span = np.array([m.uniform[1] - m.uniform[0] for m in models])
        self.dropout = np.array([m.dropout for m in models])
        self.offset = self.bias + self.lo
        self.low, self.high = sensor_bounds(s) if bounds is None else bounds
        gauss, uniform, drops = (bool(a.any()) for a in (self.std, self.span, self.dropout))
        self._flags = _GAUSS * gauss | _UNIFORM * uniform | _DROPS * drops  # the terms present
        self._terms = np.array([self.offset, self.span, self.dropout])  # rows of _noisy
        self._clip = np.array([self.low, self.high])
        self._last: np.ndarray | None = None
        self._normal = _NO_BLOCK  # pre-drawn noise blocks, once drawn
        self._unit = _NO_BLOCKS
        self._row = BLOCK  # next row of the pre-drawn noise; BLOCK: draw a new block

    def observe(self, sim: Sim, rng: np.random.Generator, task: list[float]) -> np.ndarray:
        """Noisy readings followed by the ``task`` values, as one fresh float32 vector."""
        x = np.array(true_readings(sim) + task)
        flags, row, last = self._flags, self._row, self._last
        if flags:
            if row == BLOCK:  # draw noise for BLOCK readings at a time (one call each)
                n = len(SENSOR_NAMES)
                if flags & _GAUSS:
                    self._normal = rng.standard_normal((BLOCK, n)) * self.std
                if flags & (_UNIFORM | _DROPS):
                    self._unit = rng.random((BLOCK, 2, n))
                row = 0
            self._row = row + 1
        out = _noisy(x, self._terms, self._clip, self._normal, self._unit, row, flags,
                     _NO_LAST if last is None else last)  # fmt: skip
        if flags & _DROPS:
            self._last = x[: len(SENSOR_NAMES)].copy()
        return out


_GAUSS, _UNIFORM, _DROPS = 1, 2, 4  # the noise terms, as _noisy's flags
_NO_LAST, _NO_BLOCK, _NO_BLOCKS = np.empty(0), np.empty((0, 0)), np.empty((0, 0, 0))


@njit(cache=True)
def _noisy(
    x: np.ndarray, terms: np.ndarray, clip: np.ndarray, normal: np.ndarray, unit: np.ndarray,
    row: int, flags: int, last: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """The readings ``x`` (the sensors' channels, then other values) with their noise, in place,
    as ``flags`` says which terms are present: bias and uniform low end (``terms[0]``), gaussian
    (``normal[row]``, scaled), uniform (``terms[1]``, the span, times ``unit[row, 0]``), dropout
    (``unit[row, 1] < terms[2]`` repeats ``last``, if any); every value then clipped to
    ``[clip[0], clip[1]]``. Returns them as float32."""
    n = terms.shape[1]
    for i in range(n):
        v = x[i] + terms[0, i]
        if flags & _GAUSS:
            v += normal[row, i]
        if flags & _UNIFORM:
            v += terms[1, i] * unit[row, 0, i]
        x[i] = v
    if flags & _DROPS and last.size:
        for i in range(n):
            if unit[row, 1, i] < terms[2, i]:
                x[i] = last[i]
    out = np.empty(x.size, np.float32)
    m = clip.shape[1]
    for i in range(m):
        v = x[i]
        if v > clip[1, i]:
            v = clip[1, i]
        if v < clip[0, i]:
            v = clip[0, i]
        x[i] = v
        out[i] = v
    for i in range(m, x.size):
        out[i] = x[i]
    return out
