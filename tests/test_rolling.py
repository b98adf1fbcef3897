"""Coulomb rolling resistance ``rolling_mu N``: where a weak motor stalls uphill or runs away.

Untethered, on a slope ``alpha``, with the actuator force ``F`` below the traction limit (so
the actuator is what limits the wheels). Driving *up*, the motor must beat gravity and rolling
resistance together: it climbs if ``F > m g (sin a + mu_r cos a)`` and stalls otherwise.
Driving *down* at a commanded speed, rolling resistance helps the brake (``brake_force``,
separate from the motor): it holds the speed if ``F > m g (sin a - mu_r cos a)`` and otherwise
runs away with acceleration ``g (sin a - mu_r cos a) - F / m``. Each case is tried 0.5 N on
either side of its threshold; the default ``mu_r = 0.02`` moves each threshold by about 2 N,
so a wrong coefficient (or sign) puts one of the four cases on the wrong side.
"""

from __future__ import annotations

import math

import pytest

from cliffbot_env.scenario import Rappeller, Scenario
from cliffbot_env.sim import Sim

MU_R = 0.02
MASS = 10.0
V = 0.05  # commanded speed (m/s)


def sim_on(alpha: float, motor: float, brake: float = 200.0) -> Sim:
    rp = Rappeller(mass=MASS, rolling_mu=MU_R, motor_force=motor, brake_force=brake,
                   traction_mu=1.0)  # fmt: skip
    s = Scenario(
        slope=((0.0, alpha),), length=20.0, start=(5.0, 0.5), waypoints=((6.0, 0.5),),
        tethered=False, rappeller=rp,
    )  # fmt: skip
    return Sim(s)


def thresholds(alpha: float, g: float) -> tuple[float, float]:
    a = math.radians(alpha)
    up = MASS * g * (math.sin(a) + MU_R * math.cos(a))
    down = MASS * g * (math.sin(a) - MU_R * math.cos(a))
    return up, down


@pytest.mark.parametrize("margin, climbs", [(0.5, True), (-0.5, False)])
def test_climb_or_stall_uphill(margin: float, climbs: bool) -> None:
    g = Scenario().gravity
    up, _ = thresholds(5.0, g)  # 8.55 N of gravity + 1.95 N of rolling resistance
    sim = sim_on(5.0, up + margin)
    x0 = sim.pos[0]
    for _ in range(80):  # steer round to -x (about 1 s), then climb
        sim.step(-V, 0.0, 0, 0, 0, 0, 0, 0)
    if climbs:
        assert sim.vel[0] == pytest.approx(-V, rel=1e-6)  # at the commanded speed
        assert sim.pos[0] < x0 - 0.1
    else:
        assert sim.vel[0] > 0.0  # stalled and rolling back
        assert sim.pos[0] > x0


@pytest.mark.parametrize("margin, holds", [(0.5, True), (-0.5, False)])
def test_hold_or_run_away_downhill(margin: float, holds: bool) -> None:
    g = Scenario().gravity
    _, down = thresholds(10.0, g)  # 17.0 N of gravity - 1.9 N of rolling resistance
    brake = down + margin
    sim = sim_on(10.0, 20.0, brake)
    vx = []
    for _ in range(60):
        sim.step(V, 0.0, 0, 0, 0, 0, 0, 0)
        vx.append(sim.vel[0])
    if holds:
        assert vx[-1] == pytest.approx(V, rel=1e-6)
    else:
        a = math.radians(10.0)
        accel = g * (math.sin(a) - MU_R * math.cos(a)) - brake / MASS  # 0.05 m/s^2
        assert vx[-1] > V + 0.2  # 0.05 m/s^2 for most of 6 s
        for v0, v1 in zip(vx[-10:], vx[-9:]):
            assert v1 - v0 == pytest.approx(accel * 0.1, rel=1e-6)
