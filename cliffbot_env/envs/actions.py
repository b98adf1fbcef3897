"""A team's action as the step's physical commands, compiled over the batch.

The action space is eight numbers in [-1, 1] (:mod:`cliffbot_env.layout`): the rappeller's
desired velocity (x, y), the two winches' payout speeds and the two anchors' velocities
(x, y each). :func:`command_rows` scales them by the limits in each team's parameter row
(:mod:`cliffbot_env.sim.kernel`: the rappeller's top speed, the winches' top payout speed,
the anchors' top speed) and writes the commands there, for
:func:`cliffbot_env.sim.begin.begin`. The single env runs it on its batch of one, the batched
env once over all its teams: one copy of the mapping. :func:`command_checked` checks and
clips the single env's action on the way (a NumPy action of floats; others go through
:func:`cliffbot_env.envs.cliff_descent.check_action` first).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cliffbot_env.compiled_cache import keep_fresh
from cliffbot_env.sim import kernel as kn


@njit(cache=True)
def command_rows(params: np.ndarray, n: np.ndarray, actions: np.ndarray) -> None:
    """Write the physical commands of every team ``j`` with ``n[j] > 0`` from its checked
    action ``actions[j]`` (floats in [-1, 1]) into its parameter row ``params[j]``."""
    for j in range(params.shape[0]):
        if n[j] <= 0:
            continue
        pr, a = params[j], actions[j]
        v, w, u = pr[kn.P_TOP_SPEED], pr[kn.P_WINCH_TOP], pr[kn.P_ANCHOR_TOP]
        pr[kn.P_DRIVE_X], pr[kn.P_DRIVE_Y] = v * a[0], v * a[1]
        pr[kn.P_WINCH_L], pr[kn.P_WINCH_R] = w * a[2], w * a[3]
        pr[kn.P_ANCHOR_L], pr[kn.P_ANCHOR_L + 1] = u * a[4], u * a[5]
        pr[kn.P_ANCHOR_R], pr[kn.P_ANCHOR_R + 1] = u * a[6], u * a[7]


_ONE = np.ones(1, np.int64)  # the batch of one


@njit(cache=True)
def command_checked(params: np.ndarray, action: np.ndarray) -> int:
    """:func:`command_rows` for a batch of one (``params``: its ``(1, N_PARAMS)`` rows) from an
    unchecked ``action`` of 8 floats: values outside [-1, 1] clipped, as ``check_action`` does.
    Returns -1, or the index of the first value that is not finite (nothing written then)."""
    a = np.empty((1, action.shape[0]))
    for i in range(action.shape[0]):
        v = float(action[i])
        if not -1.0 <= v <= 1.0:  # rare: NaN, infinity or out of range
            if not math.isfinite(v):
                return i
            v = 1.0 if v > 1.0 else -1.0
        a[0, i] = v
    command_rows(params, _ONE, a)
    return -1


keep_fresh(globals())  # the caches follow the files they compile in (compiled_cache)
