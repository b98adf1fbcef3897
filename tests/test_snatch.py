"""Snatch loads: a slack line that goes taut peaks at the same tension at any substep count.

The reference is an independent ODE solve (scipy, DOP853 at 1e-10) of the same point mass on two
spring-damper lines that never push, ``F = max(0, k s + b ds/dt)``, from fixed anchors.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cliffbot_env.scenario import Rappeller, Scenario
from cliffbot_env.sim import Sim

FRICTIONLESS = Rappeller(traction_mu=0.0, lateral_mu=0.0, rolling_mu=0.0)
IDLE = (0.0,) * 8


def slack_drop(alpha: float, substeps: int, snatch: int) -> Scenario:
    return Scenario(
        slope=((0.0, alpha),), width=1.0, length=2.5, start=(1.0, 0.5), waypoints=((1.0, 0.5),),
        rappeller=FRICTIONLESS, substeps=substeps, snatch_substeps=snatch,
    )  # fmt: skip


def released(s: Scenario, drop: float) -> Sim:
    """The rappeller at rest with both lines paid out ``drop`` beyond their path."""
    sim = Sim(s)
    sim.set_tether_lengths(*(sim.path_length(i) + drop for i in (0, 1)))
    return sim


def sim_peak(s: Scenario, drop: float, seconds: float = 1.5) -> float:
    sim = released(s, drop)
    peak = 0.0
    for _ in range(round(seconds / 0.1)):
        sim.step(*IDLE)
        peak = max(peak, *sim.peak_tension)
    return peak


def ode_peak(s: Scenario, drop: float, seconds: float = 1.5) -> float:
    sim = released(s, drop)
    lengths = list(sim.length)
    m, t = s.rappeller.mass, s.tether
    g = s.gravity * math.sin(math.radians(s.slope[0][1]))
    ks = [t.ea / max(L, t.min_length) for L in lengths]
    bs = [2 * t.damping_ratio * math.sqrt(k * m) for k in ks]
    anchors = ((0.0, 0.0), (0.0, s.width))
    lines = list(zip(anchors, lengths, ks, bs))

    def rhs(_t, y):
        x, yy, vx, vy = y
        ax_, ay_ = g, 0.0
        for (px, py), L, k, b in lines:
            dx, dy = x - px, yy - py
            d = math.sqrt(dx * dx + dy * dy)
            if d > L:  # taut: spring and damper, never pushing
                f = max(0.0, k * (d - L) + b * (vx * dx + vy * dy) / d) / (m * d)
                ax_, ay_ = ax_ - f * dx, ay_ - f * dy
        return [vx, vy, ax_, ay_]

    # max_step keeps the steps well inside the shortest taut pulse; at 2e-4 s (five times
    # finer, five times slower) the peaks of the 2, 10 and 20 cm drops below agree to 1e-8.
    sol = solve_ivp(rhs, (0.0, seconds), [*s.start, 0.0, 0.0], method="DOP853", rtol=1e-10,
                    atol=1e-12, max_step=1e-3, dense_output=True)  # fmt: skip
    x, yy, vx, vy = sol.sol(np.linspace(0.0, seconds, 60001))
    peak = 0.0
    for (px, py), L, k, b in lines:  # the same force law, over the dense samples at once
        dx, dy = x - px, yy - py
        d = np.sqrt(dx * dx + dy * dy)
        f = np.where(d > L, np.maximum(0.0, k * (d - L) + b * (vx * dx + vy * dy) / d), 0.0)
        peak = max(peak, float(f.max()))
    return peak


FAST_CASES = {(60.0, 0.02), (70.0, 0.20)}  # the rest are marked slow


@pytest.mark.parametrize(
    "alpha, drop",
    [
        pytest.param(a, d, marks=() if (a, d) in FAST_CASES else pytest.mark.slow)
        for a in (30.0, 60.0, 70.0)
        for d in (0.02, 0.05, 0.10, 0.20)
    ],
)
def test_snatch_peak_matches_ode_at_every_substep_count(alpha: float, drop: float) -> None:
    """Peak within 5% of the ODE at the presets' substep counts (it was 10-60% off)."""
    reference = ode_peak(slack_drop(alpha, 5, 250), drop)
    for substeps in (5, 10):
        peak = sim_peak(slack_drop(alpha, substeps, 250), drop)
        assert peak == pytest.approx(reference, rel=0.05), (substeps, peak, reference)


@pytest.mark.slow  # the fast loop leaves it to `make test`
def test_without_snatch_substeps_the_peak_depends_on_the_substep() -> None:
    """The defect being fixed: without snatch substeps a 2 cm drop at 60 deg peaks 11% high
    (at the 6 substeps that the line's stiffness asks for; 51% at a fixed 5)."""
    reference = ode_peak(slack_drop(60.0, 5, 0), 0.02)
    assert sim_peak(slack_drop(60.0, 5, 0), 0.02) > 1.08 * reference


def test_breaking_decision_converges() -> None:
    """Whether a line parts on a snatch no longer depends on the substep count."""
    s = slack_drop(60.0, 5, 250)
    strong = dataclasses.replace(s, tether=dataclasses.replace(s.tether, breaking_force=560.0))
    reference = ode_peak(s, 0.10)  # about 507 N: the line holds under 560 N, parts under 480 N
    assert reference < 0.95 * 560.0
    for substeps in (5, 10, 20):
        for breaking, parts in ((560.0, False), (480.0, True)):
            tether = dataclasses.replace(s.tether, breaking_force=breaking)
            sim = released(dataclasses.replace(strong, tether=tether, substeps=substeps), 0.10)
            for _ in range(15):
                sim.step(*IDLE)
            assert any(sim.broken) == parts, (substeps, breaking)


def test_rock_field_snatch_converges() -> None:
    """The rock field's catch: the line slides off a corner's slack and snatches."""
    from cliffbot_env.randomize import sample
    from cliffbot_env.scenario import make_scenario

    base = sample(make_scenario("rock_field"), np.random.default_rng(0))
    peaks = {}
    for substeps, snatch in ((5, 250), (10, 250), (1000, 0)):
        s = dataclasses.replace(base, substeps=substeps, snatch_substeps=snatch)
        sim = Sim(s)
        sim.set_tether_lengths(sim.length[0] + 0.05, sim.length[1] + 0.05)
        peak = 0.0
        for _ in range(15):
            sim.step(*IDLE)
            peak = max(peak, *sim.peak_tension)
        peaks[substeps] = peak
    assert peaks[5] == pytest.approx(peaks[1000], rel=0.05)
    assert peaks[10] == pytest.approx(peaks[1000], rel=0.05)
