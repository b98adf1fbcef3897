"""Substep convergence of the simulator, in three tables.

    python scripts/convergence.py [--steps 400] [--seed 1] [--tables paths energy snatch]

paths: for several presets, drives the team with the same random commands (held for 1 s each)
at each substep count and prints the largest distance between the rappeller positions and the
peak tensions, against the 40-substep reference, with the time per control step.
energy: the largest rise of mechanical energy (kinetic + elastic + gravity) after a 0.1 m/s push
in 8 directions from each preset's start, winches stopped and wheels frictionless, as a share
of the push's kinetic energy (it may only fall).
snatch: the peak tension when a rappeller at rest on slack lines drops 2-20 cm and the lines
catch it, against an ODE solve of the same point mass on two spring-damper lines
(tests/test_snatch.py holds the reference).
share: the share of control steps that run at snatch_substeps, over three episodes of random
commands and of the behavior controller per preset.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import math
import pathlib
import time

import numpy as np

from cliffbot_env.randomize import sample
from cliffbot_env.scenario import make_scenario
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


def energy_rise(s, push: tuple[float, float], steps: int = 100) -> float:
    """Largest rise of mechanical energy after ``push`` over the push's kinetic energy."""
    free = dataclasses.replace(s.rappeller, traction_mu=0.0, lateral_mu=0.0, rolling_mu=0.0)
    s = dataclasses.replace(s, rappeller=free, bumps=())
    sim = Sim(s)
    sim.body.velocity = sim.vel = push
    m = s.rappeller.mass
    edges = [x0 for x0, _ in s.slope] + [math.inf]
    sines = [math.sin(math.radians(deg)) for _, deg in s.slope]

    def energy() -> float:
        x = sim.pos[0]
        height = sum(sn * max(0.0, min(x, b) - a) for a, b, sn in zip(edges, edges[1:], sines))
        stretch = [sim.path_length(i) - sim.length[i] for i in (0, 1)]
        elastic = sum(0.5 * sim.stiffness(i) * max(0.0, stretch[i]) ** 2
                      for i in (0, 1) if not sim.broken[i])  # fmt: skip
        return 0.5 * m * (sim.vel[0] ** 2 + sim.vel[1] ** 2) + elastic - m * s.gravity * height

    start = top = energy()
    for _ in range(steps):
        sim.step(*(0.0,) * 8)
        top = max(top, energy())
    return (top - start) / (0.5 * m * (push[0] ** 2 + push[1] ** 2))


def snatch_reference():
    path = pathlib.Path(__file__).resolve().parents[1] / "tests" / "test_snatch.py"
    spec = importlib.util.spec_from_file_location("snatch_reference", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument(
        "--presets", nargs="+", default=["lab_triangle_60", "default", "field_cliff", "rock_field"]
    )
    parser.add_argument("--tables", nargs="+", default=["paths", "energy", "snatch"])
    args = parser.parse_args()
    for table in args.tables:
        tables = {"paths": paths_table, "energy": energy_table, "snatch": snatch_table}
        {**tables, "share": share_table}[table](args)
        print()


def energy_table(args) -> None:
    print("energy rise after a push, % of its kinetic energy (worst of 8 directions)")
    counts = (1, 2, 3, 5, 10, 20)
    print(f"{'preset':18s} " + " ".join(f"{n:>7d}" for n in counts))
    for name in args.presets:
        base = sample(make_scenario(name), np.random.default_rng(0))
        cells = []
        for n in counts:
            s = dataclasses.replace(base, substeps=n)
            worst = max(
                energy_rise(s, (0.1 * math.cos(a), 0.1 * math.sin(a)))
                for a in np.linspace(0.0, 2 * math.pi, 8, endpoint=False)
            )
            cells.append(f"{100 * worst:7.2f}")
        print(f"{name:18s} " + " ".join(cells))


def snatch_table(args) -> None:
    ref = snatch_reference()
    print(
        "snatch peak tension (N): ODE reference, then the sim at 5/10/20 substeps (% off), "
        "and at 5 without snatch_substeps"
    )
    for alpha in (30.0, 60.0, 70.0):
        for drop in (0.02, 0.05, 0.10, 0.20):
            expected = ref.ode_peak(ref.slack_drop(alpha, 5, 250), drop)
            cells = []
            for n, fine in ((5, 250), (10, 250), (20, 250), (5, 0)):
                peak = ref.sim_peak(ref.slack_drop(alpha, n, fine), drop)
                cells.append(f"{peak:6.1f} ({100 * (peak / expected - 1):+4.1f}%)")
            print(f"{alpha:4.0f} deg {100 * drop:3.0f} cm  {expected:6.1f}  " + "  ".join(cells))


def share_table(args) -> None:
    from baselines import BehaviorController
    from cliffbot_env import make_env

    print("share of control steps at snatch_substeps (3 episodes each)")
    for name in args.presets:
        env = make_env(name)
        for policy in ("random", "behavior"):
            fine = steps = 0
            for seed in range(3):
                obs, _ = env.reset(seed=seed)
                rng = np.random.default_rng(seed)
                ctrl = BehaviorController(env.unwrapped.scenario)
                done = False
                while not done:
                    if policy == "random":
                        action = rng.uniform(-1, 1, 8).astype(np.float32)
                    else:
                        action = ctrl.predict(obs, deterministic=True)[0]
                    obs, _, term, trunc, _ = env.step(action)
                    sim = env.unwrapped.sim
                    fine += sim.substeps_last == sim.scenario.snatch_substeps
                    steps += 1
                    done = term or trunc
            print(
                f"{name:18s} {policy:9s} {fine:5d} of {steps:5d} steps ({100 * fine / steps:.1f}%)"
            )
        env.close()


def paths_table(args) -> None:
    print("paths: max deviation from the 40-substep run")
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
