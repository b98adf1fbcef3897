"""Team steps per second of the batched env, for before/after pairs of two source trees.

    PYTHONPATH=TREE python scripts/batched_rate.py [N] [REPEATS]

``N`` teams (default 64) of ``gym.make_vec("CliffDescent-v0", vectorization_mode=
"vector_entry_point", full_info=False)`` under seeded random actions: 200 warm-up steps, then
the best of ``REPEATS`` (default 6) timings of 1,500 steps. docs/speed.md (round 6) runs it
on the tree before and after a change, interleaved, with ``PYTHONPATH`` naming each tree.
"""

from __future__ import annotations

import sys
import time

import gymnasium as gym
import numpy as np

import cliffbot_env  # noqa: F401  (registers the ids)


def warmed(n: int, warm_up: int = 200) -> tuple[gym.vector.VectorEnv, np.ndarray]:
    """The batched env of ``n`` teams reset with seed 0, after ``warm_up`` steps of its 64
    pre-drawn seeded random actions (``(64, n, 8)``, cycled through)."""
    venv = gym.make_vec(
        "CliffDescent-v0", num_envs=n, vectorization_mode="vector_entry_point", full_info=False
    )
    venv.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (64, n, 8)).astype(np.float32)
    for k in range(warm_up):
        venv.step(actions[k & 63])
    return venv, actions


def rate(n: int = 64, repeats: int = 6, steps: int = 1500) -> float:
    """The best team steps per second over ``repeats`` timings of ``steps`` steps."""
    venv, actions = warmed(n)
    best = 0.0
    for _ in range(repeats):
        t = time.perf_counter()
        for k in range(steps):
            venv.step(actions[k & 63])
        best = max(best, steps * n / (time.perf_counter() - t))
    venv.close()
    return best


if __name__ == "__main__":
    args = [int(a) for a in sys.argv[1:3]]
    print(f"N={args[0] if args else 64} best team steps/s {rate(*args):,.0f}")
