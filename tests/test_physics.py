"""The simulator against the paper's closed forms (sections 3.3, 5.1, Appendix eq. 15-18)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from cliffbot_env import geometry
from cliffbot_env.scenario import Rappeller, Rock, Scenario
from cliffbot_env.sensors import true_readings
from cliffbot_env.sim import Sim

FRICTIONLESS = Rappeller(traction_mu=0.0, lateral_mu=0.0, rolling_mu=0.0)
IDLE = (0.0,) * 8


def hanging(alpha: float, x: float, w: float = 1.0, **kw) -> Scenario:
    return Scenario(
        slope=((0.0, alpha),), width=w, length=max(2.5, x + 1), start=(x, w / 2),
        waypoints=((x, w / 2),), rappeller=kw.pop("rappeller", FRICTIONLESS), **kw,
    )  # fmt: skip


@pytest.mark.parametrize("alpha", [30.0, 45.0, 60.0, 70.0])
@pytest.mark.parametrize("x", [0.3, 0.8, 2.0])
def test_static_tension_below_midpoint(alpha: float, x: float) -> None:
    """At rest below the midpoint each tether holds m g sin(alpha) / (2 cos(phi))."""
    s = hanging(alpha, x)
    sim = Sim(s)
    sim.length = [length - 0.002 for length in sim.length]  # start off equilibrium
    for _ in range(300):
        sim.step(*IDLE)
    px, py = sim.pos
    phi = math.atan2(py, px)  # left anchor at (0, 0)
    expected = geometry.static_tension_midpoint(
        s.rappeller.mass, s.gravity, math.radians(alpha), phi
    )
    assert py == pytest.approx(0.5, abs=1e-6)
    for tension in sim.tension:
        assert tension == pytest.approx(expected, rel=1e-3)
    assert math.hypot(*sim.vel) < 1e-4


def test_static_tensions_off_centre() -> None:
    """Anywhere between the anchors the two tensions solve the static balance."""
    s = dataclasses.replace(hanging(60.0, 1.0), start=(1.0, 0.3))
    sim = Sim(s)
    for _ in range(400):
        sim.step(*IDLE)
    px, py = sim.pos
    phi_l, phi_r = geometry.tether_angles(px, py, s.width)
    f_l, f_r = geometry.static_tensions(10.0, s.gravity, math.radians(60.0), phi_l, phi_r)
    assert sim.tension[0] == pytest.approx(f_l, rel=1e-3)
    assert sim.tension[1] == pytest.approx(f_r, rel=1e-3)


def test_tethers_never_push() -> None:
    """Paying out faster than the rappeller moves leaves the line slack: zero tension."""
    s = hanging(30.0, 1.0, rappeller=Rappeller())  # wheels braked hold it on a 30 deg slope
    sim = Sim(s)
    rng = np.random.default_rng(0)
    for step in range(400):
        cmd = rng.uniform(-1, 1, 8) * 0.2 if step < 200 else (0.0, 0.0, 0.2, 0.2, 0, 0, 0, 0)
        sim.step(*map(float, cmd))
        assert min(sim.tension) >= 0.0 and min(sim.peak_tension) >= 0.0
        for i in (0, 1):
            if sim.path_length(i) < sim.length[i] - 0.05:  # slack through the whole step
                assert sim.tension[i] == 0.0
    assert max(sim.tension) == 0.0  # 200 steps of payout at 0.2 m/s: both slack


@pytest.mark.parametrize("xy", [(0.4, 0.2), (1.5, 0.5), (2.0, 0.9)])
def test_lengths_and_angles_match_eq_15_16(xy: tuple[float, float]) -> None:
    s = hanging(60.0, xy[0], anchor_x=0.0)
    s = dataclasses.replace(s, start=xy, waypoints=(xy,))
    sim = Sim(s)
    r = true_readings(sim)
    s_l, s_r = geometry.tether_lengths(*xy, s.width)
    phi_l, phi_r = geometry.tether_angles(*xy, s.width)
    assert sim.path_length(0) == pytest.approx(s_l, abs=1e-12)
    assert sim.path_length(1) == pytest.approx(s_r, abs=1e-12)
    assert r[0] == pytest.approx(phi_l, abs=1e-12) and r[2] == pytest.approx(phi_l, abs=1e-12)
    assert r[7] == pytest.approx(phi_r, abs=1e-12) and r[9] == pytest.approx(phi_r, abs=1e-12)
    # the paid-out lengths are the geometric lengths less the static stretch F / k
    assert r[4] == pytest.approx(s_l, rel=1e-2) and r[4] < s_l


def test_velocity_sync_rates_match_eq_17() -> None:
    """Eq. 18 (angles) equals eq. 17 (the time derivative of eq. 15), numerically."""
    w, x, y, vx, vy, dt = 1.0, 0.9, 0.3, 0.04, -0.03, 1e-6
    phi_l, phi_r = geometry.tether_angles(x, y, w)
    rates = geometry.tether_rates(phi_l, phi_r, vx, vy)
    before = geometry.tether_lengths(x, y, w)
    after = geometry.tether_lengths(x + vx * dt, y + vy * dt, w)
    for rate, s0, s1 in zip(rates, before, after):
        assert rate == pytest.approx((s1 - s0) / dt, rel=1e-5)


@pytest.mark.parametrize("alpha, mu", [(60.0, 0.5), (45.0, 0.3), (70.0, 0.9)])
def test_unassisted_slide_acceleration(alpha: float, mu: float) -> None:
    """Untethered, wheels braked along x: the rappeller slides at g (sin a - mu cos a)."""
    s = hanging(alpha, 0.5, tethered=False, rappeller=Rappeller(traction_mu=mu))
    s = dataclasses.replace(s, length=20.0, start=(0.5, 0.5))
    sim = Sim(s)
    for _ in range(10):
        sim.step(*IDLE)
    a = math.radians(alpha)
    expected = s.gravity * (math.sin(a) - mu * math.cos(a))
    t = sim.time
    n = round(t / sim.h)  # pymunk moves first, then accelerates: x = a h^2 n (n - 1) / 2
    assert sim.pos[0] - 0.5 == pytest.approx(expected * sim.h**2 * n * (n - 1) / 2, rel=1e-9)
    assert sim.vel[0] == pytest.approx(expected * t, rel=1e-9)
    assert sim.slipping


def test_no_slide_below_friction_angle() -> None:
    s = hanging(20.0, 0.5, tethered=False, rappeller=Rappeller(traction_mu=0.5))
    sim = Sim(s)
    for _ in range(20):
        sim.step(*IDLE)
    assert sim.pos == pytest.approx((0.5, 0.5), abs=1e-12)


def caught() -> Sim:
    """A rappeller driven across below a rock so that the left tether wraps its corner."""
    rock = Rock(((0.9, 0.45), (1.1, 0.45), (1.1, 0.55), (0.9, 0.55)))
    s = Scenario(
        slope=((0.0, 60.0),), width=2.0, anchor_x=-0.2, length=4.0, start=(1.6, 0.3),
        waypoints=((1.6, 1.5),), rocks=(rock,),
    )  # fmt: skip
    sim = Sim(s)
    for _ in range(120):  # drive +y with Velocity-Sync-like payout on both winches
        sim.step(0.0, 0.08, 0.0, -0.05, 0, 0, 0, 0)
    return sim


def test_tether_wraps_and_length_is_polyline() -> None:
    sim = caught()
    path = sim.paths[0]
    assert path.corners, "the left tether should be caught on the rock"
    pts = sim.tether_points(0)
    polyline = sum(math.dist(pts[i], pts[i + 1]) for i in range(len(pts) - 1))
    assert sim.path_length(0) == pytest.approx(polyline, abs=1e-12)
    # the physics uses that length: at rest, the tension is k (polyline - paid out)
    frozen = dataclasses.replace(sim.scenario, rappeller=FRICTIONLESS)
    sim.scenario = frozen
    for _ in range(300):
        sim.step(*IDLE)
    stretch = sim.path_length(0) - sim.length[0]
    assert sim.tension[0] == pytest.approx(sim.stiffness(0) * stretch, rel=1e-3)
    # the angle at the anchor differs from the angle at the rappeller: the catch signature
    r = true_readings(sim)
    assert abs(r[0] - r[2]) > math.radians(3.0)


def test_tether_unwraps_when_path_straightens() -> None:
    sim = caught()
    assert sim.paths[0].corners
    # drive back the way it came, the left winch paying out a little: with the friction
    # ellipse the wheels cannot both hold the caught line's sideways pull and drive against it
    for _ in range(200):
        sim.step(0.0, -0.08, 0.02, 0.05, 0, 0, 0, 0)
    assert not sim.paths[0].corners
    assert sim.paths[0].frees >= 1


@pytest.mark.parametrize("substeps, rise_tol", [(5, 0.01), (10, 1e-9), (20, 1e-9)])
def test_energy_never_rises_with_winches_stopped(substeps: int, rise_tol: float) -> None:
    """Stopped winches, no wheel forces: kinetic + elastic + gravity energy only decays.

    The line's damping dissipates; the first-order implicit update (its predictor uses the
    previous substep's forces) may overshoot by a fraction of the push's kinetic energy. Here,
    with 1 m lines, 0.6% at 5 substeps and none from 10 on; with the lab's shorter, stiffer
    lines more (``cliffbot paper``'s stability figure measures it), which is why the lab
    presets run at 10 substeps. docs/physics.md gives the numbers.
    """
    s = dataclasses.replace(hanging(60.0, 1.0), substeps=substeps)
    sim = Sim(s)
    sim.body.velocity = sim.vel = (0.05, 0.08)  # a push, then free motion on the lines
    m, g = s.rappeller.mass, s.gravity * math.sin(math.radians(60.0))
    kinetic = 0.5 * m * (0.05**2 + 0.08**2)

    def energy() -> float:
        spring = sum(0.5 * sim.stiffness(i) * max(0.0, sim.path_length(i) - sim.length[i]) ** 2
                     for i in (0, 1))  # fmt: skip
        return 0.5 * m * (sim.vel[0] ** 2 + sim.vel[1] ** 2) + spring - m * g * sim.pos[0]

    values = [energy()]
    for _ in range(100):
        sim.step(*IDLE)
        values.append(energy())
    assert np.diff(values).max() <= rise_tol * kinetic
    assert values[0] - values[-1] == pytest.approx(kinetic, rel=0.01)  # all of it dissipated


def test_inline_integration_equals_pymunk() -> None:
    """Away from rocks the hot loop applies pymunk's update itself: bit-identical to pymunk."""
    s = hanging(60.0, 1.0, rappeller=Rappeller())
    fast, solver = Sim(s), Sim(s)
    solver.contact_next = lambda: True  # force the pymunk path every substep (no rocks here)
    rng = np.random.default_rng(3)
    for _ in range(200):
        cmd = tuple(map(float, rng.uniform(-0.1, 0.1, 8)))
        fast.step(*cmd)
        solver.step(*cmd)
        assert fast.pos == solver.pos and fast.vel == solver.vel
    fast.sync_body()
    assert tuple(fast.body.position) == tuple(solver.body.position)


def test_anchor_slides_when_pulled_past_traction() -> None:
    """A climb toward the anchors' midpoint raises tension past the anchors' traction."""
    from cliffbot_env.scenario import Anchor

    s = Scenario(
        slope=((0.0, 70.0),), width=3.0, anchor_x=-0.5, length=4.0, start=(0.6, 1.5),
        waypoints=((0.6, 1.5),), rappeller=FRICTIONLESS, anchor=Anchor(traction_mu=0.1),
    )  # fmt: skip
    sim = Sim(s)
    traction = 0.1 * s.anchor.mass * s.gravity
    assert max(sim.static_tensions()) > traction
    for _ in range(20):
        sim.step(*IDLE)
    assert sum(sim.anchor_slip) > 0.01
    assert sim.anchor_pos[0][0] > -0.5  # dragged toward the edge


def test_anchor_falls_past_edge() -> None:
    from cliffbot_env.scenario import Anchor

    s = hanging(60.0, 1.0, anchor_x=-0.05, anchor=Anchor(max_speed=0.1))
    sim = Sim(s)
    for _ in range(20):
        sim.step(0, 0, 0, 0, 0.1, 0, 0, 0)
    assert sim.anchor_fell


def test_tether_breaks_above_breaking_force() -> None:
    from cliffbot_env.scenario import Tether

    s = hanging(60.0, 1.0, tether=Tether(f_max=20.0, breaking_force=40.0))
    sim = Sim(s)
    for _ in range(5):
        sim.step(0, 0, -0.2, -0.2, 0, 0, 0, 0)  # reel in hard against the load
    assert all(sim.broken)


def test_wheels_slip_against_a_rock_and_encoders_show_it() -> None:
    """Driving into a rock: the body stops, the wheels keep turning at the command (slipping).

    The encoders read the rim speed, so measured and actual velocity differ: Haul's trigger.
    """
    rock = Rock(((1.3, 0.2), (1.6, 0.2), (1.6, 0.8), (1.3, 0.8)))
    s = dataclasses.replace(hanging(30.0, 1.0, rappeller=Rappeller()), rocks=(rock,))
    sim = Sim(s)
    for _ in range(60):  # drive down into the rock; winches pay out to follow
        sim.step(0.1, 0.0, 0.1, 0.1, 0, 0, 0, 0)
    assert sim.pos[0] == pytest.approx(1.3 - s.rappeller.radius, abs=0.01)  # against the rock
    assert abs(sim.vel[0]) < 1e-3
    assert sim.wheel_speed == pytest.approx(0.1, rel=1e-6)


def test_motor_stall_on_a_bump_shows_as_low_encoder_speed() -> None:
    """A weak motor stalls on a bump face: wheels and body both slow below the command."""
    from cliffbot_env.scenario import Bump

    weak = Rappeller(motor_force=12.0, traction_mu=0.9)  # climbs 5 deg (8.5 N), not the bump
    bump = Bump(center=(0.8, 0.5), angle_deg=90.0, length=1.0)
    s = dataclasses.replace(hanging(5.0, 1.0, rappeller=weak), bumps=(bump,), tethered=False)
    sim = Sim(s)
    speeds = []
    for _ in range(40):
        sim.step(-0.05, 0.0, 0, 0, 0, 0, 0, 0)  # try to climb up the cliff (no tether help)
        speeds.append(sim.wheel_speed)
    # stalled on the face and rolled back: the encoders read it, not the +0.05 m/s command
    assert max(speeds[-10:]) < 0.0
    assert sim.wheel_speed == pytest.approx(-sim.vel[0], abs=0.01)  # heading is -x
