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

from cliffbot_env.compiled_cache import keep_fresh
from cliffbot_env.scenario import SENSOR_NAMES, Scenario
from cliffbot_env.sim import Sim
from cliffbot_env.sim import kernel as kn

N_READINGS = len(SENSOR_NAMES)


def true_readings(sim: Sim) -> list[float]:
    """Noise-free sensor values in :data:`SENSOR_NAMES` order."""
    state, params, _ = sim._rows
    out = np.empty((1, N_READINGS))
    _true_rows(state, params, out)
    return out[0].tolist()


def true_rows(state: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Noise-free sensor values of every team of a batch's kernel rows, ``(n, 22)``: row
    ``j`` is :func:`true_readings` of the sim whose rows are ``state[j]``, ``params[j]``."""
    out = np.empty((state.shape[0], N_READINGS))
    _true_rows(state, params, out)
    return out


@njit(cache=True)
def _true_rows(state: np.ndarray, params: np.ndarray, out: np.ndarray) -> None:
    for j in range(state.shape[0]):
        _true(state[j], params[j], out[j])


@njit(cache=True)
def _true(st: np.ndarray, pr: np.ndarray, x: np.ndarray) -> None:
    """One team's noise-free readings (its kernel state and parameter rows) into ``x``."""
    px, py = st[kn.S_PX], st[kn.S_PY]
    for i in range(2):
        t, q, k = kn.S_TETHER + i * kn.T_STRIDE, kn.P_TETHER + i * kn.Q_STRIDE, 7 * i
        sign = 1.0 if i == 0 else -1.0
        ax, ay = st[t + kn.T_AX], st[t + kn.T_AY]
        wrapped = pr[q + kn.Q_WRAPPED] != 0.0
        if wrapped:  # the path's first point after the anchor, its last before the rappeller
            fx, fy, sx, sy = pr[q + kn.Q_CX], pr[q + kn.Q_CY], pr[q + kn.Q_SX], pr[q + kn.Q_SY]
        else:
            fx, fy, sx, sy = px, py, ax, ay
        x[k] = math.atan2(sign * (fy - ay), fx - ax)  # phi at the anchor
        x[k + 2] = math.atan2(sign * (py - sy), px - sx)  # phi at the rappeller
        if st[t + kn.T_BROKEN]:
            x[k + 1] = x[k + 3] = -math.pi / 2
            x[k + 4] = x[k + 5] = x[k + 6] = 0.0
            continue
        beta = 0.0
        d = kn.norm(px - sx, py - sy)
        if wrapped:
            d += pr[q + kn.Q_FIXED_LENGTH] + kn.norm(fx - ax, fy - ay)
        length = st[t + kn.T_LENGTH]
        extra = length - d
        if extra > 0.0 and d > 0.0:
            beta = -math.atan(4.0 * math.sqrt(3.0 * d * extra / 8.0) / d)
        x[k + 1] = x[k + 3] = beta
        x[k + 4], x[k + 5], x[k + 6] = length, st[t + kn.T_SPEED], st[t + kn.T_TENSION]
    steer = st[kn.S_STEER]
    x[14], x[15], x[16] = st[kn.S_WHEEL], math.cos(steer), math.sin(steer)
    x[17] = math.atan2(st[kn.S_SIN], st[kn.S_COS])
    x[18], x[19] = st[kn.S_TETHER + kn.T_AX], st[kn.S_TETHER + kn.T_AY]
    x[20] = st[kn.S_TETHER + kn.T_STRIDE + kn.T_AX]
    x[21] = st[kn.S_TETHER + kn.T_STRIDE + kn.T_AY]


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


_NO_TASK, _NO_COLUMNS = np.zeros((1, 0)), np.zeros(0, np.int64)  # readings only


class SensorSuite:
    """Applies each channel's noise model (:class:`cliffbot_env.scenario.Noise`).

    Noise is drawn from the generator in blocks of :data:`BLOCK` readings (fewer calls, the
    same stream for the same seed). ``bounds`` (low, high) clip the readings, and any values
    appended after them by :meth:`observe`; by default :func:`sensor_bounds` of ``s``. Give
    the bounds of the observation space (built from the base scenario) so that readings
    always lie inside it.

    The noise terms, bounds, drawn blocks, last readings and counters are rows of arrays
    (:data:`NOISE_ROWS`) that :func:`observe_rows` reads for any number of suites: this
    suite's own (a batch of one), or a batched env's (:meth:`bind`).
    """

    def __init__(self, s: Scenario, bounds: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        models = s.noise_models(SENSOR_NAMES)
        self.std = np.array([m.std for m in models])
        self.bias = np.array([m.bias for m in models])
        self.lo = np.array([m.uniform[0] for m in models])
        self.span = np.array([m.uniform[1] - m.uniform[0] for m in models])
        self.dropout = np.array([m.dropout for m in models])
        self.offset = self.bias + self.lo
        self.low, self.high = sensor_bounds(s) if bounds is None else bounds
        gauss, uniform, drops = (bool(a.any()) for a in (self.std, self.span, self.dropout))
        self._flags = _GAUSS * gauss | _UNIFORM * uniform | _DROPS * drops  # the terms present
        self._rows = noise_rows(1, len(self.low))
        terms, clip, _, _, counters = self._rows
        terms[0] = self.offset, self.span, self.dropout
        clip[0] = self.low, self.high
        counters[0] = BLOCK, self._flags, 0  # BLOCK: draw a new block first; no last reading

    def bind(self, rows: tuple[np.ndarray, ...]) -> None:
        """Keep the noise rows in ``rows`` from now on (one-row views of a batch's
        :func:`noise_rows`; this suite's rows are copied there first)."""
        for mine, theirs in zip(self._rows, rows):
            theirs[:] = mine
        self._rows = rows

    def draw(self, rng: np.random.Generator) -> None:
        """Draw the next block of noise if the last one is used up (one call per term)."""
        counters = self._rows[4]
        if self._flags and counters[0, _ROW] == BLOCK:  # as used_up says for many suites
            blocks = self._rows[2]
            if self._flags & _GAUSS:
                blocks[0, :, 0] = rng.standard_normal((BLOCK, N_READINGS)) * self.std
            if self._flags & (_UNIFORM | _DROPS):
                blocks[0, :, 1:] = rng.random((BLOCK, 2, N_READINGS))
            counters[0, _ROW] = 0

    def observe(
        self, sim: Sim, rng: np.random.Generator, task: np.ndarray = _NO_TASK,
        columns: np.ndarray = _NO_COLUMNS,
    ) -> np.ndarray:  # fmt: skip
        """Noisy readings followed by the task's values (its row ``task[0]`` at ``columns``),
        as one fresh float32 vector."""
        self.draw(rng)
        state, params, _ = sim._rows
        return observe_rows(state, params, _ONE, task, columns, *self._rows)[0]


NOISE_ROWS = ("terms", "clip", "blocks", "last", "counters")
"""The noise rows of a suite: its terms (offset, span, dropout), bounds (low, high), drawn
blocks (gaussian, uniform and dropout draws per reading), last readings, and counters (the
next row of the block, the terms present, whether there is a last reading)."""
_ROW, _FLAGS, _HAS_LAST = 0, 1, 2  # the counters' columns
_GAUSS, _UNIFORM, _DROPS = 1, 2, 4  # the noise terms, as the counters' flags
_ONE = np.ones(1, np.int64)  # observe_rows's mask for a batch of one


def used_up(rows: tuple[np.ndarray, ...]) -> np.ndarray:
    """Per suite of the :data:`NOISE_ROWS` ``rows``: whether it has noise terms and its
    block is used up (:meth:`SensorSuite.draw` draws the next before it observes)."""
    counters = rows[4]
    return (counters[:, _ROW] == BLOCK) & (counters[:, _FLAGS] != 0)


def noise_rows(n: int, width: int) -> tuple[np.ndarray, ...]:
    """Zeroed :data:`NOISE_ROWS` for ``n`` suites whose bounds cover ``width`` values."""
    return (
        np.zeros((n, 3, N_READINGS)),
        np.zeros((n, 2, width)),
        np.zeros((n, BLOCK, 3, N_READINGS)),
        np.zeros((n, N_READINGS)),
        np.zeros((n, 3), np.int64),
    )


@njit(cache=True)
def observe_rows(
    state: np.ndarray, params: np.ndarray, active: np.ndarray, task: np.ndarray,
    columns: np.ndarray, terms: np.ndarray, clip: np.ndarray, blocks: np.ndarray,
    last: np.ndarray, counters: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """The observations of every team ``j`` with ``active[j] > 0`` (others' rows are zeros),
    as float32: its noise-free readings (from its kernel rows ``state[j]``, ``params[j]``) with
    their noise, then its task values (its task row ``task[j]`` at ``columns``), clipped. The
    noise, as the counters' flags say which terms are present: bias and uniform low end
    (``terms[j, 0]``), gaussian (the drawn block's row, scaled), uniform (``terms[j, 1]``, the
    span, times the uniform draw), dropout (the dropout draw ``< terms[j, 2]`` repeats the last
    reading, if any); every value then clipped to ``[clip[j, 0], clip[j, 1]]`` (as far as the
    bounds go)."""
    n_team, n = state.shape[0], N_READINGS
    width = n + columns.shape[0]
    out = np.zeros((n_team, width), np.float32)
    x = np.empty(width)
    for j in range(n_team):
        if active[j] <= 0:
            continue
        _true(state[j], params[j], x)
        for c in range(columns.shape[0]):
            x[n + c] = task[j, columns[c]]
        row, flags = counters[j, _ROW], counters[j, _FLAGS]
        if flags:
            counters[j, _ROW] = row + 1
        draws, tj = blocks[j, row if row < BLOCK else 0], terms[j]
        for i in range(n):
            v = x[i] + tj[0, i]
            if flags & _GAUSS:
                v += draws[0, i]
            if flags & _UNIFORM:
                v += tj[1, i] * draws[1, i]
            x[i] = v
        if flags & _DROPS and counters[j, _HAS_LAST]:
            for i in range(n):
                if draws[2, i] < tj[2, i]:
                    x[i] = last[j, i]
        m = clip.shape[2]
        for i in range(m):
            v = x[i]
            if v > clip[j, 1, i]:
                v = clip[j, 1, i]
            if v < clip[j, 0, i]:
                v = clip[j, 0, i]
            x[i] = v
            out[j, i] = v
        for i in range(m, width):
            out[j, i] = x[i]
        if flags & _DROPS:
            last[j] = x[:n]
            counters[j, _HAS_LAST] = 1
    return out


keep_fresh(globals())  # the caches follow the files they compile in (compiled_cache)
