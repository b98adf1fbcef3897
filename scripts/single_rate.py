"""Steps per second of the single env, for before/after pairs of two source trees.

    PYTHONPATH=TREE python scripts/single_rate.py [SECONDS]

``gym.make`` of ``CliffDescent-v0`` (default scenario), ``CliffDescent-v0`` on ``rock_field``
and ``CliffDescentHard-v0``, each under seeded random actions: 300 untimed warm-up steps, then
``SECONDS`` (default 3) of timed steps, resetting at episode end. docs/speed.md (round 7) runs
it on the tree before and after a change, interleaved, with ``PYTHONPATH`` naming each tree.
"""

from __future__ import annotations

import sys
import time

import gymnasium as gym

import cliffbot_env  # noqa: F401  (registers the ids)

CASES = (("CliffDescent-v0", {}), ("CliffDescent-v0", {"scenario": "rock_field"}),
         ("CliffDescentHard-v0", {}))  # fmt: skip


def rate(env_id: str, kwargs: dict, seconds: float = 3.0) -> float:
    """Steps per second of ``gym.make(env_id, **kwargs)`` after 300 untimed steps."""
    env = gym.make(env_id, **kwargs)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(1024)]
    env.reset(seed=0)
    for k in range(300):
        if any(env.step(actions[k])[2:4]):
            env.reset()
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for _ in range(256):
            if any(env.step(actions[n & 1023])[2:4]):
                env.reset()
            n += 1
    env.close()
    return n / (time.perf_counter() - t0)


if __name__ == "__main__":
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 3.0
    rates = [rate(env_id, kwargs, seconds) for env_id, kwargs in CASES]
    print("default / rock field / hard steps/s: " + " / ".join(f"{r:,.0f}" for r in rates))
