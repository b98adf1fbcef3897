"""Wheels, brakes, winches, drums and load cells against closed forms."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.stats import norm

from cliffbot_env.scenario import Noise, Rappeller, Scenario, Tether
from cliffbot_env.sensors import SensorSuite
from cliffbot_env.sim import Sim

IDLE = (0.0,) * 8
TENSION_L = 6  # load cell of the left line in the sensor vector


def face(alpha: float, x: float = 1.0, **kw) -> Scenario:
    return Scenario(
        slope=((0.0, alpha),), width=1.0, length=20.0, start=(x, 0.5), waypoints=((x, 0.5),), **kw
    )


@pytest.mark.parametrize("heading_deg", [0.0, 30.0, 45.0, 60.0, 90.0])
def test_braked_slide_follows_the_friction_ellipse(heading_deg: float) -> None:
    """Braked wheels at heading theta slide straight down at g sin(a) - R / m, where R is the
    ellipse's radius in the direction of the slope, R = N / sqrt((cos t / mu_t)^2 + (sin t /
    mu_l)^2): no sideways acceleration (the box limits gave +0.35 m/s^2 at 45 deg)."""
    rp = Rappeller(traction_mu=0.5, lateral_mu=0.6)
    s = face(60.0, tethered=False, rappeller=rp)
    sim = Sim(s)
    theta = math.radians(heading_deg)
    sim.steer = theta
    for _ in range(10):
        sim.step(*IDLE)
    a = math.radians(60.0)
    load = rp.mass * s.gravity * math.cos(a)
    radius = load / math.hypot(math.cos(theta) / 0.5, math.sin(theta) / 0.6)
    expected = s.gravity * math.sin(a) - radius / rp.mass
    assert sim.vel[0] == pytest.approx(expected * sim.time, rel=1e-9)
    assert sim.vel[1] == pytest.approx(0.0, abs=1e-12)


def test_brake_holds_a_downhill_crawl_that_the_motor_cannot() -> None:
    """Crawling downhill at 1 cm/s on 20 deg with slack lines: gravity (33.6 N) beats the 20 N
    motor, but the brake (200 N, within traction 46 N) holds the commanded speed."""
    s = face(20.0, tethered=False)
    sim = Sim(s)
    for _ in range(30):
        sim.step(0.01, 0.0, *IDLE[2:])
    assert sim.vel[0] == pytest.approx(0.01, abs=1e-9)
    assert sim.vel[1] == pytest.approx(0.0, abs=1e-12)


def test_a_weak_brake_lets_it_run_at_the_closed_form() -> None:
    """A 25 N brake: a = (m g sin a - rolling N - brake) / m once it overspeeds."""
    rp = Rappeller(brake_force=25.0)
    s = face(20.0, tethered=False, rappeller=rp)
    sim = Sim(s)
    sim.step(0.01, 0.0, *IDLE[2:])
    v0, t0 = sim.vel[0], sim.time
    for _ in range(10):
        sim.step(0.01, 0.0, *IDLE[2:])
    a = math.radians(20.0)
    load = rp.mass * s.gravity * math.cos(a)
    expected = (rp.mass * s.gravity * math.sin(a) - rp.rolling_mu * load - 25.0) / rp.mass
    assert (sim.vel[0] - v0) / (sim.time - t0) == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("rated, lifts", [(100.0, False), (300.0, True)])
def test_winch_cannot_reel_in_against_more_than_its_rated_pull(rated: float, lifts: bool) -> None:
    """30 kg at 60 deg below the midpoint needs 30 g sin(60) / (2 cos(26.6 deg)) = 143 N per
    line: a 100 N winch stalls (its brake holds), a 300 N winch lifts it."""
    heavy = Rappeller(mass=30.0, traction_mu=0.0, lateral_mu=0.0, rolling_mu=0.0)
    s = face(60.0, rappeller=heavy, tether=Tether(winch_force=rated, f_max=400.0,
                                                   breaking_force=1000.0))  # fmt: skip
    sim = Sim(s)
    x0 = sim.pos[0]
    for _ in range(40):
        sim.step(0.0, 0.0, -0.05, -0.05, 0, 0, 0, 0)
    if lifts:
        assert sim.pos[0] < x0 - 0.1
    else:
        assert sim.pos[0] == pytest.approx(x0, abs=2e-3)
        assert max(sim.tension) < 1.05 * 143.3


def test_drum_capacity_stops_payout_exactly() -> None:
    """A 1.5 m drum pays out 1.5 m, not more (it paid 3.10 m silently), and the sensor says so."""
    s = face(20.0, tether=Tether(max_length=1.5))
    sim = Sim(s)
    suite = SensorSuite(s)
    rng = np.random.default_rng(0)
    for _ in range(100):
        sim.step(0.0, 0.0, 0.2, 0.0, 0, 0, 0, 0)
    assert sim.length[0] == 1.5 and sim.winch_speed[0] == 0.0
    obs = suite.observe(sim, rng)
    assert obs[4] == np.float32(1.5) and obs[5] == 0.0


def test_length_floor_stops_reel_in_exactly() -> None:
    """Reeling in hard stops at min_length (0.3 m), not below it (0.267 m before)."""
    s = Scenario(slope=((0.0, 30.0),), width=0.2, length=2.0, start=(0.5, 0.1),
                 waypoints=((0.5, 0.1),))  # fmt: skip
    sim = Sim(s)
    seen = []
    for _ in range(60):
        sim.step(0.0, 0.0, -0.2, -0.2, 0, 0, 0, 0)
        seen += sim.length
    assert min(seen) == s.tether.min_length
    assert sim.winch_speed == [0.0, 0.0]


def test_load_cells_read_signed_noise_around_zero() -> None:
    """A slack line under 1 N load-cell noise reads 0 on average (clipped at 0 it read +0.39 N)
    and exceeds 0.5 N as often as a normal variable does: P = 1 - Phi(0.5) = 0.3085."""
    s = face(20.0, noise=(("tension_l", Noise(std=1.0)),))
    sim = Sim(s)
    sim.set_tether_lengths(sim.length[0] + 0.5, sim.length[1])
    sim.step(*IDLE)
    assert sim.tension[0] == 0.0
    suite, rng = SensorSuite(s), np.random.default_rng(1)
    readings = np.array([suite.observe(sim, rng)[TENSION_L] for _ in range(20000)])
    assert abs(readings.mean()) < 0.03
    assert (readings > 0.5).mean() == pytest.approx(norm.sf(0.5), abs=0.015)


def _frictionless_face() -> Scenario:
    rp = Rappeller(traction_mu=0.0, lateral_mu=0.0, rolling_mu=0.0)
    return face(60.0, rappeller=rp)


def _stored(sim: Sim) -> float:
    """Potential (gravity along the face) plus elastic energy of the lines (J)."""
    s = sim.scenario
    grav = -s.rappeller.mass * s.gravity * math.sin(math.radians(60.0)) * sim.pos[0]
    elastic = sum(0.5 * sim.tension[i] ** 2 / sim.stiffness(i) for i in (0, 1))
    return grav + elastic + 0.5 * s.rappeller.mass * (sim.vel[0] ** 2 + sim.vel[1] ** 2)


def test_winch_work_of_a_lift_and_a_descent() -> None:
    """Reeling in lifts the rappeller: the motors do the rise in stored energy (plus the small
    damping loss) and absorb nothing; paying out lowers it: the winches absorb the fall."""
    sim = Sim(_frictionless_face())
    for _ in range(10):  # settle
        sim.step(*IDLE)
    e0 = _stored(sim)
    for _ in range(40):
        sim.step(0.0, 0.0, -0.05, -0.05, 0, 0, 0, 0)
    for _ in range(10):
        sim.step(*IDLE)
    rise = _stored(sim) - e0
    assert rise > 5.0
    assert sim.winch_energy == pytest.approx(rise, rel=0.02)
    assert sim.winch_braking_energy < 1e-9

    down = Sim(_frictionless_face())
    for _ in range(10):
        down.step(*IDLE)
    e0 = _stored(down)
    for _ in range(40):
        down.step(0.0, 0.0, 0.05, 0.05, 0, 0, 0, 0)
    for _ in range(10):
        down.step(*IDLE)
    fall = e0 - _stored(down)
    assert fall > 5.0
    assert down.winch_braking_energy == pytest.approx(fall, rel=0.02)
    assert down.winch_energy < 1e-9


def test_info_reports_motoring_and_braking_work() -> None:
    import gymnasium as gym

    import cliffbot_env  # noqa: F401

    env = gym.make("CliffDescent-v0")
    env.reset(seed=0)
    info = {}
    for _ in range(30):
        *_, info = env.step(np.array([1, 0, 1, 1, 0, 0, 0, 0], dtype=np.float32))  # descend
    assert info["winch_braking_energy_j"] > 1.0
    assert info["winch_energy_j"] == pytest.approx(0.0, abs=1e-9)
    env.close()


def test_info_metrics_are_the_sims_and_tasks_own_readings() -> None:
    """The info reads the state and task rows at once (``Sim.readout``): each value must be
    what the sim's and the task's properties read one by one, on a hard cliff driven with
    random actions (slips, tensions, moving anchors)."""
    import gymnasium as gym

    import cliffbot_env  # noqa: F401

    env = gym.make("CliffDescentHard-v0")
    env.reset(seed=1)
    env.action_space.seed(1)
    for _ in range(40):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        sim, task = env.unwrapped.sim, env.unwrapped.task
        assert info["position"] == sim.pos and info["velocity"] == sim.vel
        assert info["anchor_positions"] == tuple(tuple(p) for p in sim.anchor_pos)
        assert info["anchor_slip_m"] == sum(sim.anchor_slip)
        assert info["tension_n"] == tuple(sim.tension)
        assert info["winch_energy_j"] == sim.winch_energy
        assert info["winch_braking_energy_j"] == sim.winch_braking_energy
        assert info["wheel_slip"] is sim.slipping and info["time_s"] == sim.time
        assert info["peak_tension_ratio"] == task.peak_ratio
        assert info["max_deviation_m"] == task.max_deviation
        assert info["slack_time_s"] == task.slack_time
        if terminated or truncated:
            break
    env.close()


def test_substep_counts_that_were_unstable_are_now_stable() -> None:
    """1-2 substeps blew up (energy x17-1000 of a push); the line stiffness now sets a floor."""
    s = dataclasses.replace(_frictionless_face(), substeps=1, snatch_substeps=0)
    sim = Sim(s)
    sim.body.velocity = sim.vel = (0.05, 0.08)
    m = s.rappeller.mass
    kinetic = 0.5 * m * (0.05**2 + 0.08**2)
    e0 = _stored(sim)
    for _ in range(100):
        sim.step(*IDLE)
        assert _stored(sim) <= e0 + 0.01 * kinetic
    assert sim.substeps_last >= 5


def test_a_start_beyond_the_drum_is_refused_in_one_line() -> None:
    from cliffbot_env.scenario import ScenarioError

    with pytest.raises(ScenarioError, match=r"beyond the 1.0 m on its drum") as err:
        face(20.0, x=2.0, tether=Tether(max_length=1.0))
    assert "\n" not in str(err.value)
