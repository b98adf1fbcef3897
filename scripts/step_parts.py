"""Where the single env's step goes: timers around its parts, for one scenario.

    python scripts/step_parts.py [SCENARIO] [STEPS]

``gym.make("CliffDescent-v0", scenario=SCENARIO)`` (default ``rock_field``) under seeded
random actions: 300 untimed steps, then ``STEPS`` (default 3,000) timed ones, with timers
around the sim's parts (whether a rock is within reach, :meth:`Sim.contact_next`; a step near
one: its start, :func:`begin.begin`, and its contact substeps; a
step away from rocks, :func:`free_step.free_step`; the wraps, :meth:`Sim.end_step`) and the
env's score, observation and info; the rest is what is left of the step. docs/speed.md
(rounds 10 and 11) quotes it.
"""

from __future__ import annotations

import sys
import time

import gymnasium as gym

import cliffbot_env  # noqa: F401  (registers the ids)
from cliffbot_env.envs import cliff_descent
from cliffbot_env.sim import world

PARTS = (
    (world.Sim, "contact_next"), (world, "begin"), (world.Sim, "contact_substeps"),
    (world, "free_step"), (world.Sim, "end_step"),
    (cliff_descent.CliffDescentEnv, "score"), (cliff_descent.CliffDescentEnv, "_observe"),
    (cliff_descent.CliffDescentEnv, "_info"),
)  # fmt: skip


def timed(owner: object, name: str, totals: dict[str, float]) -> None:
    inner = getattr(owner, name)

    def wrapper(*args, **kwargs):
        t = time.perf_counter()
        out = inner(*args, **kwargs)
        totals[name] = totals.get(name, 0.0) + time.perf_counter() - t
        return out

    setattr(owner, name, wrapper)


def main(scenario: str = "rock_field", steps: int = 3000) -> None:
    totals: dict[str, float] = {}
    for owner, name in PARTS:
        timed(owner, name, totals)
    env = gym.make("CliffDescent-v0", scenario=scenario)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(1024)]
    env.reset(seed=0)

    def run(n: int) -> None:
        for k in range(n):
            _, _, terminated, truncated, _ = env.step(actions[k & 1023])
            if terminated or truncated:
                env.reset()

    run(300)
    totals.clear()
    t = time.perf_counter()
    run(steps)
    wall = time.perf_counter() - t
    print(f"{scenario}: {steps / wall:,.0f} steps/s, {1e6 * wall / steps:.0f} us a step")
    for name, spent in sorted(totals.items(), key=lambda kv: -kv[1]):
        print(f"  {name:18s} {1e6 * spent / steps:6.1f} us  {100 * spent / wall:4.1f}%")
    rest = wall - sum(totals.values())
    print(f"  {'rest':18s} {1e6 * rest / steps:6.1f} us  {100 * rest / wall:4.1f}%")


if __name__ == "__main__":
    main(*(sys.argv[1:2] or ["rock_field"]), *[int(a) for a in sys.argv[2:3]])
