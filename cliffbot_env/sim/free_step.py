"""A whole control step of the teams that pymunk need not resolve, in one compiled call.

:meth:`cliffbot_env.sim.Sim.step_commanded` away from rocks runs
:func:`cliffbot_env.sim.begin.begin`, :func:`kernel.prepare`, :func:`kernel.advance` and
:func:`kernel.finish` one after the other; each call from Python costs about a microsecond
in numba's dispatcher, several percent of a single env's step (docs/speed.md, round 11).
:func:`free_step` is those four calls, compiled together: the same functions in the same
order, so the same numbers.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from cliffbot_env.compiled_cache import keep_fresh
from cliffbot_env.sim import kernel as kn
from cliffbot_env.sim.begin import begin


@njit(cache=True)
def free_step(state: np.ndarray, params: np.ndarray, n: np.ndarray) -> None:
    """The control step of every team ``j`` with ``n[j] > 0`` (its commands written), none of
    them near a rock: :func:`begin` (the substep counts into ``n``), then
    :func:`kernel.prepare`, :func:`kernel.advance` integrating the rappellers, and
    :func:`kernel.finish`."""
    begin(state, params, n)
    kn.prepare(state, params, n)
    kn.advance(state, params, n, True)
    kn.finish(state, params, n)


keep_fresh(globals())  # the caches follow the files they compile in (compiled_cache)
