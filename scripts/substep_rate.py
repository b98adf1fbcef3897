"""Nanoseconds per substep of the compiled kernel, for before/after pairs of two source trees.

    PYTHONPATH=TREE python scripts/substep_rate.py [N] [SUBSTEPS]

The kernel rows of ``N`` teams (default 64) of the batched env after 300 steps of seeded random
actions, then :func:`cliffbot_env.sim.kernel.advance` of ``SUBSTEPS`` (default 250) substeps
per team, four times from the same rows: the best of nine timings, per team substep. No Python
runs between the substeps, so this is the kernel alone. docs/speed.md (round 10) runs it on
the tree before and after a change, interleaved.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from batched_rate import warmed  # scripts/, beside this file

from cliffbot_env.sim import kernel as kn


def rate(n: int = 64, substeps: int = 250) -> float:
    """The best nanoseconds per team substep over nine timings."""
    venv, _ = warmed(n, warm_up=300)
    state, params, counts = venv.unwrapped.rows
    start = state.copy(), params.copy()
    steps = np.full(n, substeps, dtype=counts.dtype)
    best = np.inf
    for _ in range(9):
        st, pr = start[0].copy(), start[1].copy()
        kn.prepare(st, pr, steps)
        t = time.perf_counter()
        for _ in range(4):
            kn.advance(st, pr, steps, True)
        best = min(best, (time.perf_counter() - t) / (4 * steps.sum()))
    venv.close()
    return best * 1e9


if __name__ == "__main__":
    args = [int(a) for a in sys.argv[1:3]]
    print(f"{rate(*args):.1f} ns per team substep")
