"""The task's score of a step, compiled: every team's reward terms and failure in one pass.

Row ``j`` of ``task`` is team ``j``'s task (the ``K_*`` columns: its current leg, the
episode's running maxima and sums, this step's outcome, the scenario's constants and the
reward weights, the ``W_*`` columns); :class:`cliffbot_env.task.Task` keeps it (one row of
its own, or a row of a batched env's array) and does the rest in Python: the leg switch after
a reach, the failure's name, the terms as a dict. :func:`score` reads the kernel's state row
(:mod:`cliffbot_env.sim.kernel`) of each team whose ``n[j] > 0`` (it stepped). Plain IEEE
arithmetic in the order the equations are written, as in the kernel.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cliffbot_env.compiled_cache import keep_fresh
from cliffbot_env.sim import SLACK_TENSION
from cliffbot_env.sim import kernel as kn

SIN_STEEP = math.sin(math.radians(30.0))

# ---- the current leg: the distance to its waypoint, its length and line, the waypoint
K_D, K_LEG, K_AX, K_AY, K_DX, K_DY, K_L2, K_WX, K_WY = 0, 1, 2, 3, 4, 5, 6, 7, 8
# ---- the episode so far: largest deviation and peak tension ratio, slack seconds, slip
K_MAX_DEVIATION, K_PEAK_RATIO, K_SLACK_TIME, K_SLIP = 9, 10, 11, 12
# ---- this step: a waypoint reached, the failure code, the reward; in an unsafe region (input)
K_REACHED, K_FAILURE, K_REWARD, K_UNSAFE = 13, 14, 15, 16
# ---- the episode's constants: tolerance, F_max, tethered, the workspace's bounds
K_TOLERANCE, K_F_MAX, K_TETHERED, K_X_MAX, K_MARGIN, K_Y_MAX = 17, 18, 19, 20, 21, 22
# ---- the weights (Weights' order), then this step's terms in the same order
W_PROGRESS, W_REACH, W_TENSION, W_SLACK, W_ANCHOR_SLIP, W_TIME, W_FAILURE = range(23, 30)
K_TERMS = 30
# ---- the episode's clock (steps scored, the step budget), whether the current leg is the
#      last, every waypoint reached; this step's end flags and the time left (an observation)
K_STEP, K_BUDGET, K_LAST, K_DONE, K_TERMINATED, K_TRUNCATED, K_LEFT = range(37, 44)
N_TASK = 44
OBSERVED = np.array([K_WX, K_WY, K_LEFT])  # the columns of the observation's task values
_T0, _T1 = kn.S_TETHER, kn.S_TETHER + kn.T_STRIDE  # the tethers' first state columns


@njit(cache=True)
def seg_distance(
    px: float, py: float, ax: float, ay: float, dx: float, dy: float, L2: float
) -> float:
    """Distance of ``(px, py)`` from the segment from ``(ax, ay)`` along ``(dx, dy)``
    (``L2 = dx * dx + dy * dy``)."""
    t = 0.0
    if L2 != 0.0:  # max(0.0, min(1.0, t)) as Python's min and max take it
        t = ((px - ax) * dx + (py - ay) * dy) / L2
        t = t if t < 1.0 else 1.0
        t = t if t > 0.0 else 0.0
    return kn.norm(px - ax - t * dx, py - ay - t * dy)


@njit(cache=True)
def score(state: np.ndarray, task: np.ndarray, n: np.ndarray) -> None:
    """Score the step just simulated of every team ``j`` with ``n[j] > 0``: its reward terms
    (``K_TERMS`` on), their sum (``K_REWARD``), whether it reached its waypoint, its failure
    code (``cliffbot_env.task.failure_code``), its clock, end flags and time left, in place."""
    for j in range(state.shape[0]):
        if n[j] > 0:
            _score(state[j], task[j])


@njit(cache=True)
def _score(st: np.ndarray, k: np.ndarray) -> None:
    px, py = st[kn.S_PX], st[kn.S_PY]
    d = kn.norm(k[K_WX] - px, k[K_WY] - py)
    progress = k[W_PROGRESS] * (k[K_D] - d) / k[K_LEG]
    deviation = seg_distance(px, py, k[K_AX], k[K_AY], k[K_DX], k[K_DY], k[K_L2])
    if deviation > k[K_MAX_DEVIATION]:
        k[K_MAX_DEVIATION] = deviation
    reach = 0.0
    k[K_REACHED] = 0.0
    if d <= k[K_TOLERANCE]:
        reach = k[W_REACH]
        k[K_REACHED] = 1.0  # the task then moves on to the next leg
    k[K_D] = d
    p0, p1 = st[_T0 + kn.T_PEAK], st[_T1 + kn.T_PEAK]
    ratio = (p0 if p0 > p1 else p1) / k[K_F_MAX]
    if ratio > k[K_PEAK_RATIO]:
        k[K_PEAK_RATIO] = ratio
    slack = 0
    if st[kn.S_SIN] > SIN_STEEP:  # the slope at the rappeller
        t0, t1 = st[_T0 + kn.T_TENSION], st[_T1 + kn.T_TENSION]
        b0, b1 = st[_T0 + kn.T_BROKEN] != 0.0, st[_T1 + kn.T_BROKEN] != 0.0
        slack = (t0 < SLACK_TENSION and not b0) + (t1 < SLACK_TENSION and not b1)
        if slack:
            k[K_SLACK_TIME] += 0.1
    slip = st[_T0 + kn.T_SLIP] + st[_T1 + kn.T_SLIP]
    k[K_FAILURE] = failure = _failure(st, k)
    over = ratio - 0.8
    terms = (
        progress,
        reach,
        -k[W_TENSION] * (over if over > 0.0 else 0.0) / 0.2,
        -k[W_SLACK] * slack,
        -k[W_ANCHOR_SLIP] * (slip - k[K_SLIP]),
        -k[W_TIME],
        -k[W_FAILURE] if failure else 0.0,
    )
    k[K_SLIP] = slip
    reward = 0.0  # summed from 0 in the terms' order, as sum() adds them
    for i in range(7):
        k[K_TERMS + i] = terms[i]
        reward += terms[i]
    k[K_REWARD] = reward
    k[K_STEP] += 1.0
    if k[K_REACHED] != 0.0 and k[K_LAST] != 0.0:
        k[K_DONE] = 1.0  # the last waypoint: the episode ends (a success without a failure)
    terminated = k[K_DONE] != 0.0 or failure != 0
    k[K_TERMINATED] = terminated
    k[K_TRUNCATED] = k[K_STEP] >= k[K_BUDGET] and not terminated  # the scenario's time budget
    left = 1.0 - k[K_STEP] / k[K_BUDGET]
    k[K_LEFT] = left if left > 0.0 else 0.0  # max(0.0, left)


@njit(cache=True)
def _failure(st: np.ndarray, k: np.ndarray) -> int:
    """The failure code: 0 none, else 1 + ``cliffbot_env.task.FAILURE_REASONS``' index."""
    px, py, vx, vy = st[kn.S_PX], st[kn.S_PY], st[kn.S_VX], st[kn.S_VY]
    t0, t1 = st[_T0 + kn.T_TENSION], st[_T1 + kn.T_TENSION]
    l0, l1 = st[_T0 + kn.T_LENGTH], st[_T1 + kn.T_LENGTH]
    if not math.isfinite(px + py + vx + vy + t0 + t1 + l0 + l1):
        return 5  # unstable
    if k[K_TETHERED] and (st[_T0 + kn.T_BROKEN] != 0.0 or st[_T1 + kn.T_BROKEN] != 0.0):
        return 1  # tether_broken
    if st[kn.S_FELL] != 0.0:
        return 2  # anchor_fell
    margin = k[K_MARGIN]
    if px < 0.0 or px > k[K_X_MAX] or not -margin <= py <= k[K_Y_MAX]:
        return 3  # left_workspace
    if k[K_UNSAFE]:
        return 4  # unsafe_region
    return 0


keep_fresh(globals())  # the caches follow the files they compile in (compiled_cache)
