"""Each reward term against its documented formula (``cliffbot_env.task``), on constructed cases.

The documented terms, with the default weights: progress ``5 (d_prev - d) / leg``; reach 5 when
within the waypoint tolerance; tension ``-max(0, peak / F_max - 0.8) / 0.2``; slack -0.05 per
slack tether on a slope steeper than 30 deg; anchor slip -20 per metre slid; time -0.01 per
step; failure -20 once, on the step that ends the episode in failure. The expectations come from
the scenario's geometry and the reported ground-truth positions (distances, displacements) or
from the closed-form static tension, never from the reward code's own bookkeeping; every step
also checks that the terms sum to the reward.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pytest

from cliffbot_env import make_env
from cliffbot_env.scenario import Anchor, Rappeller, Region, Scenario, Tether

IDLE = [0.0] * 8


def run(s: Scenario, actions: Sequence[Sequence[float]]) -> tuple[dict, list[tuple]]:
    """Reset (seed 0) and step; returns the reset info and (reward, terminated, info) per step."""
    env = make_env(s)
    try:
        _, info0 = env.reset(seed=0)
        steps = []
        for a in actions:
            _, reward, terminated, truncated, info = env.step(np.asarray(a, np.float32))
            steps.append((reward, terminated, info))
            assert sum(info["reward_terms"].values()) == pytest.approx(reward, abs=1e-12)
            if terminated or truncated:
                break
    finally:
        env.close()
    return info0, steps


def scenario(**kw: Any) -> Scenario:
    base: dict[str, Any] = dict(
        slope=((0.0, 60.0),), width=1.0, length=3.0, start=(0.5, 0.5), waypoints=((1.5, 0.5),)
    )
    base.update(kw)
    return Scenario(**base)


def terms(steps: list[tuple], name: str) -> list[float]:
    return [info["reward_terms"][name] for _, _, info in steps]


# ----------------------------------------------------------------------------- progress
@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_progress_is_the_distance_gained_over_the_leg(direction: float) -> None:
    """Down toward the waypoint (winches paying out) and up away from it (reeling in)."""
    s = scenario(start=(0.8, 0.5), waypoints=((2.3, 0.5),))  # leg 1.5 m
    info0, steps = run(s, [[direction, 0.0, direction, direction, 0, 0, 0, 0]] * 15)
    d_prev = math.dist(info0["position"], (2.3, 0.5))
    assert d_prev == pytest.approx(1.5)
    gained = 0.0
    for _, _, info in steps:
        d = math.dist(info["position"], (2.3, 0.5))
        assert info["reward_terms"]["progress"] == pytest.approx(5.0 * (d_prev - d) / 1.5, abs=1e-9)
        gained += d_prev - d
        d_prev = d
    assert gained * direction > 0.05  # it really moved toward (or away from) the waypoint
    assert sum(terms(steps, "progress")) * direction > 0.0


def test_reach_pays_once_and_the_next_leg_is_measured_from_the_next_waypoint() -> None:
    # start 2 cm from the first waypoint (tolerance 5 cm): reached on the first step
    s = scenario(waypoints=((0.52, 0.5), (1.5, 0.5)))
    info0, steps = run(s, [[1.0, 0.0, 1.0, 1.0, 0, 0, 0, 0]] * 8)
    reach = terms(steps, "reach")
    assert reach[0] == 5.0 and reach[1:] == [0.0] * (len(steps) - 1)
    # the first step's progress is toward the first waypoint, over the first leg (0.02 m, but
    # a leg counts at least 0.1 m)
    p1 = steps[0][2]["position"]
    d0, d1 = math.dist(info0["position"], (0.52, 0.5)), math.dist(p1, (0.52, 0.5))
    assert steps[0][2]["reward_terms"]["progress"] == pytest.approx(5 * (d0 - d1) / 0.1, abs=1e-9)
    # then toward the second, over the second leg (0.98 m)
    d_prev = math.dist(p1, (1.5, 0.5))
    for _, _, info in steps[1:]:
        d = math.dist(info["position"], (1.5, 0.5))
        assert info["reward_terms"]["progress"] == pytest.approx(5 * (d_prev - d) / 0.98, abs=1e-9)
        d_prev = d


# ----------------------------------------------------------------------------- tension
def static_tension(alpha_deg: float, x: float, w: float, m: float = 10.0) -> float:
    """m g sin(alpha) / (2 cos(phi)) for a rappeller at rest on the midline (section 3.3)."""
    cos_phi = x / math.hypot(x, w / 2)
    return m * 9.80665 * math.sin(math.radians(alpha_deg)) / (2 * cos_phi)


@pytest.mark.parametrize("ratio", [0.9, 0.95, 0.5])
def test_tension_penalty_above_0_8_f_max(ratio: float) -> None:
    t = static_tension(60.0, 0.5, 1.0)
    s = scenario(gravity=9.80665, tether=Tether(f_max=t / ratio))
    _, steps = run(s, [IDLE] * 3)
    expected = -max(0.0, ratio - 0.8) / 0.2  # -0.5, -0.75, 0
    for got in terms(steps, "tension"):
        assert got == pytest.approx(expected, abs=0.01)


# ----------------------------------------------------------------------------- slack
@pytest.mark.parametrize("alpha, penalised", [(45.0, True), (35.0, True), (20.0, False)])
def test_slack_penalty_per_slack_tether_only_on_steep_slopes(alpha: float, penalised: bool) -> None:
    """Wheels that hold the slope alone (traction 2 > tan 45 deg), winches paying out fast."""
    s = scenario(slope=((0.0, alpha),), rappeller=Rappeller(traction_mu=2.0))
    info0, steps = run(s, [[0.0, 0.0, 1.0, 1.0, 0, 0, 0, 0]] * 15)
    # the rappeller stays put while 0.2 m/s of tether is paid out: both lines go slack
    assert steps[-1][2]["position"] == pytest.approx(info0["position"], abs=1e-3)
    slack = terms(steps, "slack")
    assert slack[-5:] == [-0.1 if penalised else 0.0] * 5
    assert slack[0] == 0.0  # taut at the start: the static tension holds it


# ----------------------------------------------------------------------------- anchor slip
def test_anchor_slip_penalty_is_20_per_metre_slid() -> None:
    """Anchors with little traction (0.05 x 60 kg x g = 29 N) under about 60 N of pull slide."""
    s = scenario(anchor_x=-1.5, anchor=Anchor(traction_mu=0.05))
    info0, steps = run(s, [IDLE] * 10)
    prev = info0["anchor_positions"]
    moved = 0.0
    for _, _, info in steps:
        now = info["anchor_positions"]
        slid = math.dist(prev[0], now[0]) + math.dist(prev[1], now[1])  # commanded to stay
        expected = -20.0 * slid
        assert info["reward_terms"]["anchor_slip"] == pytest.approx(expected, rel=1e-3, abs=1e-9)
        moved += slid
        prev = now
    assert moved > 0.01
    # with the default traction (0.5 x 60 kg x g = 294 N) the anchors hold: no penalty
    _, steps = run(scenario(), [IDLE] * 10)
    assert terms(steps, "anchor_slip") == [0.0] * 10


# ----------------------------------------------------------------------------- time, failure
def test_time_costs_0_01_per_step_and_no_failure_term_without_failure() -> None:
    _, steps = run(scenario(), [IDLE] * 5)
    assert terms(steps, "time") == [-0.01] * 5
    assert terms(steps, "failure") == [0.0] * 5


def test_failure_penalty_once_on_the_step_that_ends_the_episode() -> None:
    """Driven down into an unsafe square that starts 0.2 m below the start."""
    square = Region(((0.7, 0.2), (1.2, 0.2), (1.2, 0.8), (0.7, 0.8)))
    s = scenario(unsafe=(square,))
    _, steps = run(s, [[1.0, 0.0, 1.0, 1.0, 0, 0, 0, 0]] * 100)
    inside = [0.7 < info["position"][0] < 1.2 for _, _, info in steps]
    first = inside.index(True)  # the first step that ends inside, from the positions
    assert first > 5 and len(steps) == first + 1
    reward, terminated, info = steps[-1]
    assert terminated and info["failure_reason"] == "unsafe_region"
    assert terms(steps, "failure") == [0.0] * first + [-20.0]
