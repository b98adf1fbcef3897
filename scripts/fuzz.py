"""Long fuzz of the cliff physics: random, extreme and boundary actions on every preset.

    python scripts/fuzz.py --steps 20000 --seed 0
    python scripts/fuzz.py --presets default rock_field lab_triangle_60

Each preset runs ``--steps`` control steps, switching the action family (uniform random,
bang-bang +-1, boundary values: 0, +-1, tiny values and a hair outside [-1, 1]) every 50 steps
and resetting (without a seed, so the episodes differ) whenever an episode ends. Printed per
preset: steps, episodes, episode ends by reason, the peak tether tension (N, ground truth, over
the substeps) against the tether's breaking force, and whether any non-finite value appeared
in the observation, reward, position, velocity, tensions or anchor positions.

Exit code: 0 when everything stayed finite, 1 when any non-finite value appeared, 2 when a
preset could not be built or stepped (the error is printed), or for bad arguments.
"""

from __future__ import annotations

import argparse
import difflib
import math
import sys
import time
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

FAMILIES = ("random", "extreme", "boundary")
BLOCK = 50  # steps per action family before switching
BOUNDARY = np.array([0.0, -0.0, 1.0, -1.0, 1e-12, -1e-12, 1e-7, -1e-7, np.nextafter(1.0, 2.0)])


@dataclass
class Report:
    preset: str
    steps: int = 0
    episodes: int = 0
    ends: Counter = field(default_factory=Counter)
    max_tension: float = 0.0
    breaking_force: float = math.nan
    non_finite: int = 0
    first_non_finite: str = ""
    error: str = ""
    seconds: float = 0.0


def actions(family: str, rng: np.random.Generator, n: int) -> np.ndarray:
    if family == "random":
        return rng.uniform(-1.0, 1.0, (n, 8))
    if family == "extreme":
        return np.repeat(rng.choice([-1.0, 1.0], (n // 5 + 1, 8)), 5, axis=0)[:n]
    return rng.choice(BOUNDARY, (n, 8))


def _finite(obs: np.ndarray, reward: float, info: dict) -> bool:
    values = [reward, *info["position"], *info["velocity"], *info["tension_n"]]
    values += [c for a in info["anchor_positions"] for c in a]
    return bool(np.isfinite(obs).all()) and all(map(math.isfinite, values))


def fuzz(preset: str, steps: int, seed: int) -> Report:
    from cliffbot_env.envs.cliff_descent import CliffDescentEnv

    report = Report(preset)
    start = time.perf_counter()
    rng = np.random.default_rng([seed, sum(map(ord, preset))])
    try:
        env = CliffDescentEnv(preset)
        report.breaking_force = env.base_scenario.tether.breaking_force
        env.reset(seed=seed)
        report.episodes = 1
        batch: np.ndarray = np.empty((0, 8))
        for t in range(steps):
            if t % BLOCK == 0:
                batch = actions(FAMILIES[(t // BLOCK) % len(FAMILIES)], rng, BLOCK)
            obs, reward, terminated, truncated, info = env.step(batch[t % BLOCK])
            report.steps += 1
            report.max_tension = max(report.max_tension, *env.sim.peak_tension)
            if not _finite(obs, reward, info) or info["failure_reason"] == "unstable":
                report.non_finite += 1
                if not report.first_non_finite:
                    report.first_non_finite = f"step {t}: position {info['position']}"
            if terminated or truncated:
                reason = info["failure_reason"] or ("success" if info["is_success"] else None)
                report.ends[reason or "time_limit"] += 1
                env.reset()
                report.episodes += 1
        env.close()
    except Exception as e:  # report and go on with the other presets
        report.error = f"{type(e).__name__}: {e}".split("\n")[0]
    report.seconds = time.perf_counter() - start
    return report


def _print(r: Report) -> None:
    if r.error:
        print(f"{r.preset:24s} ERROR after {r.steps} steps: {r.error}")
        return
    ends = ", ".join(f"{k} {v}" for k, v in sorted(r.ends.items())) or "none"
    finite = f"non-finite: YES ({r.non_finite} steps, first {r.first_non_finite})"
    if not r.non_finite:
        finite = "non-finite: no"
    print(
        f"{r.preset:24s} steps {r.steps:7d}  episodes {r.episodes:4d}  "
        f"max tension {r.max_tension:8.1f} N (breaks at {r.breaking_force:g})  "
        f"{finite}  [{r.seconds:.1f} s]\n{'':24s} episode ends: {ends}"
    )


def main(argv: list[str] | None = None) -> int:
    from cliffbot_env.presets import PRESETS

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=5000, help="control steps per preset")
    parser.add_argument("--seed", type=int, default=0, help="seed of actions and resets")
    parser.add_argument(
        "--presets", nargs="+", default=list(PRESETS), metavar="NAME", help="default: all"
    )
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error("--steps must be at least 1")
    for name in args.presets:
        if name not in PRESETS:
            close = difflib.get_close_matches(name, list(PRESETS), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            parser.error(f"unknown preset {name!r}{hint}")

    reports = []
    for name in args.presets:
        reports.append(fuzz(name, args.steps, args.seed))
        _print(reports[-1])
        sys.stdout.flush()
    bad = [r.preset for r in reports if r.non_finite]
    broken = [r.preset for r in reports if r.error]
    print(f"\n{len(reports)} presets, {sum(r.steps for r in reports)} steps")
    if bad:
        print(f"non-finite values in: {', '.join(bad)}")
        return 1
    print("all values finite")
    if broken:
        print(f"could not run: {', '.join(broken)}")
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
