"""Substep convergence of the simulator: trajectories at n substeps against a 40-substep run.

    python scripts/convergence.py [--steps 400] [--seed 1]

For several presets, drives the team with the same random commands (held for 1 s each) at
each substep count and prints the largest distance between the rappeller positions and the
peak tensions, against the 40-substep reference, with the time per control step.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from cliffbot_env.scenario import make_scenario, sample
from cliffbot_env.sim import Sim

SCALE = np.array([0.1, 0.1, 0.2, 0.2, 0.1, 0.1, 0.1, 0.1])


def trajectory(scenario, commands, steps: int) -> tuple[np.ndarray, float, float]:
    sim = Sim(scenario)
    out, peak = [], 0.0
    t0 = time.perf_counter()
    for j in range(steps):
        sim.step(*commands[(j // 10) % len(commands)])
        out.append(sim.pos)
        peak = max(peak, *sim.peak_tension)
    return np.array(out), peak, (time.perf_counter() - t0) / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument(
        "--presets", nargs="+", default=["lab_triangle_60", "default", "field_cliff", "rock_field"]
    )
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    commands = [tuple(map(float, rng.uniform(-1, 1, 8) * SCALE)) for _ in range(50)]
    print(
        f"{'preset':18s} {'substeps':>8s} {'max dev (mm)':>12s} {'peak N':>8s} "
        f"{'ref peak N':>10s} {'us/step':>8s}"
    )
    for name in args.presets:
        base = sample(make_scenario(name), np.random.default_rng(0))
        ref, ref_peak, _ = trajectory(dataclasses.replace(base, substeps=40), commands, args.steps)
        for n in (2, 4, 5, 10, 20):
            tr, peak, cost = trajectory(dataclasses.replace(base, substeps=n), commands, args.steps)
            dev = 1e3 * np.abs(tr - ref).max()
            print(f"{name:18s} {n:8d} {dev:12.1f} {peak:8.1f} {ref_peak:10.1f} {1e6 * cost:8.1f}")


if __name__ == "__main__":
    main()
