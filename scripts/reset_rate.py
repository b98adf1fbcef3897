"""Reset time and a digest of what resets produce, for before/after pairs of two source trees.

    PYTHONPATH=TREE python scripts/reset_rate.py [SCENARIO ...]

For each scenario (default: ``default``, ``rock_field``, ``hard``): the best of five timings
of 500 ``CliffDescentEnv.reset(seed=i)`` calls (after 100 untimed ones), in ms per reset; the
best of five timings of 500 ``Sim(scenario)`` of one episode's scenario, in us; and a digest
(sha256, 16 hex digits) of 40 episodes' first observation and kernel rows and of up to 15
steps under seeded random actions after each reset. Equal digests in both trees: the change
left the resets' results as they were. docs/speed.md (rounds 9 and 10) runs it interleaved.
"""

from __future__ import annotations

import hashlib
import sys
import time

import numpy as np

from cliffbot_env.envs.cliff_descent import CliffDescentEnv
from cliffbot_env.sim import Sim


def digest(scenario: str) -> str:
    env = CliffDescentEnv(scenario)
    h = hashlib.sha256()
    rng = np.random.default_rng(0)
    for seed in range(40):
        obs, _ = env.reset(seed=seed)
        h.update(obs.tobytes())
        for rows in env.sim.rows:
            h.update(np.ascontiguousarray(rows).tobytes())
        for _ in range(15):
            obs, reward, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 8))
            h.update(obs.tobytes())
            h.update(np.float64(reward).tobytes())
            if terminated or truncated:
                break
    return h.hexdigest()[:16]


def reset_ms(scenario: str, n: int = 500) -> float:
    env = CliffDescentEnv(scenario)
    for i in range(100):
        env.reset(seed=i)
    best = float("inf")
    for _ in range(5):
        t = time.perf_counter()
        for i in range(n):
            env.reset(seed=i)
        best = min(best, (time.perf_counter() - t) / n)
    return 1e3 * best


def sim_us(scenario: str, n: int = 500) -> float:
    env = CliffDescentEnv(scenario)
    env.reset(seed=0)
    best = float("inf")
    for _ in range(5):
        t = time.perf_counter()
        for _ in range(n):
            Sim(env.scenario)
        best = min(best, (time.perf_counter() - t) / n)
    return 1e6 * best


if __name__ == "__main__":
    for name in sys.argv[1:] or ["default", "rock_field", "hard"]:
        print(
            f"{name:12s} reset {reset_ms(name):.3f} ms  Sim {sim_us(name):.0f} us  "
            f"digest {digest(name)}"
        )
