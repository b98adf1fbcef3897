"""Whether a rock is within reach this step: compiled checks on the state row.

A face with rocks asks two questions every control step: before the substeps, whether the
rappeller can touch a rock within the step (then pymunk resolves its contacts,
:meth:`cliffbot_env.sim.Sim.contact_next`), and after them, whether the lines' sweeps can
have caught a rock corner (then the wraps are updated, :meth:`Sim.end_step`). Both compare
boxes. Asked in Python they read the state row into floats first: together about a seventh
of a rock-field step (``scripts/step_parts.py``, docs/speed.md round 11, with the step's start);
here they read the row in place, with the same comparisons in the same order, so the same
answers.

``boxes`` rows are ``(x0, y0, x1, y1)``: the box around all rocks first, then each rock's.
``ends`` holds the step's start: the rappeller's position, then each anchor's.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from cliffbot_env.compiled_cache import keep_fresh
from cliffbot_env.sim import kernel as kn

_A0, _A1 = kn.S_TETHER + kn.T_AX, kn.S_TETHER + kn.T_STRIDE + kn.T_AX  # the anchors' x
MARGIN = 0.05  # m beyond the rappeller's radius and twice the distance it covers in a step


@njit(cache=True)
def _within(b: np.ndarray, k: int, px: float, py: float, reach: float) -> bool:
    return b[k, 0] - reach <= px <= b[k, 2] + reach and b[k, 1] - reach <= py <= b[k, 3] + reach


@njit(cache=True)
def contact_possible(st: np.ndarray, boxes: np.ndarray, radius: float, ends: np.ndarray) -> bool:
    """Whether the rappeller (state row ``st``, ``radius``) can touch a rock within the next
    control step: within ``radius + MARGIN`` plus twice the step's distance at its speed of a
    rock's box. The ends of the step's start go into ``ends``."""
    px, py = st[kn.S_PX], st[kn.S_PY]
    ends[0], ends[1] = px, py
    ends[2], ends[3], ends[4], ends[5] = st[_A0], st[_A0 + 1], st[_A1], st[_A1 + 1]
    reach = radius + MARGIN + 2.0 * kn.norm(st[kn.S_VX], st[kn.S_VY]) * kn.CONTROL_DT
    if not _within(boxes, 0, px, py, reach):
        return False  # out of reach of the box around all rocks: out of reach of each
    for k in range(1, boxes.shape[0]):
        if _within(boxes, k, px, py, reach):
            return True
    return False


@njit(cache=True)
def sweeps_clear(st: np.ndarray, boxes: np.ndarray, ends: np.ndarray) -> bool:
    """Whether the box around both ends of both straight lines, at the step's start (``ends``)
    and now (``st``), misses the box around all rocks: no sweep can have met a rock."""
    xs = (ends[0], st[kn.S_PX], ends[2], ends[4], st[_A0], st[_A1])
    ys = (ends[1], st[kn.S_PY], ends[3], ends[5], st[_A0 + 1], st[_A1 + 1])
    x0, y0, x1, y1 = boxes[0, 0], boxes[0, 1], boxes[0, 2], boxes[0, 3]
    return x1 < min(xs) or x0 > max(xs) or y1 < min(ys) or y0 > max(ys)


keep_fresh(globals())  # the caches follow the files they compile in (compiled_cache)
