"""Nanoseconds per substep of the rock field's contact path, for before/after pairs of trees.

    PYTHONPATH=TREE python scripts/contact_rate.py

``CliffDescentEnv("rock_field")`` driven down the slope into its rocks (seed 1) until pymunk
resolves a contact, then :meth:`cliffbot_env.sim.Sim.contact_substeps` of 250 substeps, 20
times from deep copies of that sim: the best of five timings per substep (the kernel's forces
and chipmunk's own ``cpSpaceStep``). Beside it, the same sim's free substeps
(:func:`cliffbot_env.sim.kernel.advance`, no chipmunk), so the difference is about chipmunk's
step; and the cost of a call of ``contact_substeps`` itself (no substeps: reaching chipmunk's
body and space, numba's dispatch), the best of seven timings of 20,000 calls. docs/speed.md
(rounds 10 and 11) runs it interleaved on two trees.
"""

from __future__ import annotations

import copy
import time
import timeit

import numpy as np

from cliffbot_env.envs.cliff_descent import CliffDescentEnv
from cliffbot_env.sim import kernel as kn

SUBSTEPS, CALLS = 250, 20


def in_contact() -> CliffDescentEnv:
    env = CliffDescentEnv("rock_field")
    env.reset(seed=1)
    actions = np.random.default_rng(1).uniform(-1, 1, (450, 8)).astype(np.float32)
    actions[:, 0], actions[:, 1] = 1.0, 0.0  # full speed down the slope, into the rocks
    for a in actions:
        env.step(a)
        if not env.sim._body_stale:  # pymunk resolved contacts in this step
            return env
    raise RuntimeError("no contact within 450 steps")


def per_substep(sim, run) -> float:
    best = float("inf")
    for _ in range(5):
        copies = [copy.deepcopy(sim) for _ in range(CALLS)]
        for c in copies:
            c.begin_step()
            kn.prepare(*c.rows)
        t = time.perf_counter()
        for c in copies:
            run(c)
        best = min(best, (time.perf_counter() - t) / (CALLS * SUBSTEPS))
    return 1e9 * best


def main() -> None:
    sim = in_contact().sim
    counts = np.full(1, SUBSTEPS, np.int64)
    contact = per_substep(sim, lambda c: c.contact_substeps(SUBSTEPS))
    free = per_substep(sim, lambda c: kn.advance(c.rows[0], c.rows[1], counts, True))
    calls = [timeit.timeit(lambda: sim.contact_substeps(0), number=20000) for _ in range(7)]
    call = 1e6 * min(calls) / 20000
    print(f"contact substep {contact:.0f} ns, free substep {free:.0f} ns, a call {call:.2f} us")


if __name__ == "__main__":
    main()
