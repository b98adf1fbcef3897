"""Throughput of the PettingZoo team env, beside PettingZoo's ``multiwalker_v9`` when installed.

``run(duration_s)`` returns one row per env, ``{"env": ..., "cycles_per_s": ...}``; when
multiwalker is importable the cliff row also carries ``"vs_multiwalker"`` (its cycles/s over
multiwalker's, timed in alternating slices: the issue's floor is 3, the aim 5).
A cycle is one parallel ``step`` of all agents. Random actions are drawn before the timed loop
(``Box.sample`` costs about 20 us); both envs run the same loop: build the action dict from the
pre-drawn actions, step, reset when the episode ends. Run it as
``python -m eval.bench_multiagent [seconds]``.
"""

from __future__ import annotations

import statistics
import sys
import time
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

POOL = 4096  # pre-drawn actions per agent, cycled through


def _cycles_per_s(make: Callable[[], Any], duration_s: float, seed: int = 0) -> dict[str, float]:
    """Step a parallel env with pre-drawn random actions for ``duration_s`` seconds."""
    env = make()
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    pool = {}
    for agent in env.possible_agents:
        space = env.action_space(agent)
        low, high = (
            np.broadcast_to(space.low, space.shape),
            np.broadcast_to(space.high, space.shape),
        )
        pool[agent] = rng.uniform(low, high, (POOL, *space.shape)).astype(space.dtype)
    for k in range(20):  # warm up
        env.step({a: pool[a][k] for a in env.agents})
        if not env.agents:
            env.reset()
    env.reset(seed=seed)
    cycles = episodes = 0
    start = time.perf_counter()
    deadline = start + duration_s
    while True:
        k = cycles % POOL
        env.step({a: pool[a][k] for a in env.agents})
        cycles += 1
        if not env.agents:
            episodes += 1
            env.reset()
        if cycles % 64 == 0 and time.perf_counter() >= deadline:
            break
    elapsed = time.perf_counter() - start
    env.close()
    return {"cycles_per_s": cycles / elapsed, "cycles": cycles, "episodes": episodes}


def _multiwalker() -> Callable[[], Any] | None:
    """A constructor of multiwalker_v9's parallel env, or None when it cannot be imported."""
    try:
        import pettingzoo

        with warnings.catch_warnings():
            # Box2D's SWIG module warns at import; as an error (-W error) it segfaults.
            warnings.simplefilter("ignore", DeprecationWarning)
            import Box2D  # noqa: F401
        if hasattr(pettingzoo, "make"):
            pettingzoo.make("parallel", "sisl/multiwalker_v9").close()
            return lambda: pettingzoo.make("parallel", "sisl/multiwalker_v9")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            from pettingzoo.sisl import multiwalker_v9
        return multiwalker_v9.parallel_env
    except Exception:  # missing pettingzoo, box2d, or an older layout
        return None


def run(duration_s: float = 3.0, rounds: int = 3) -> list[dict[str, Any]]:
    """Cycles per second of ``cliff_descent_v0`` (parallel) and of multiwalker_v9 if
    importable, in ``rounds`` alternating slices (:func:`eval.bench.paired`): the ratio is the
    median of each slice of ours over multiwalker's slice just before it."""
    from cliffbot_env import cliff_descent_v0
    from eval.bench import paired

    walker = _multiwalker()
    rate, ratio, seen = paired(
        lambda s: _cycles_per_s(cliff_descent_v0.parallel_env, s)["cycles_per_s"],
        None if walker is None else lambda s: _cycles_per_s(walker, s)["cycles_per_s"],
        duration_s,
        rounds,
    )
    rows: list[dict[str, Any]] = [{"env": "cliff_descent_v0 (parallel)", "cycles_per_s": rate}]
    if ratio is not None:
        rows[0]["vs_multiwalker"] = ratio
        rows.append({"env": "multiwalker_v9 (parallel)", "cycles_per_s": statistics.median(seen)})
    return rows


def main(argv: list[str] | None = None) -> None:
    """Print the rows of :func:`run` (optional argument: seconds per env)."""
    args = sys.argv[1:] if argv is None else argv
    for row in run(float(args[0]) if args else 3.0):
        extra = f"  ({row['vs_multiwalker']:.1f}x multiwalker)" if "vs_multiwalker" in row else ""
        print(f"{row['env']:32s} {row['cycles_per_s']:9.0f} cycles/s{extra}")


if __name__ == "__main__":
    main()
