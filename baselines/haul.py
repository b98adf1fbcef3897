"""Haul (paper section 4.1): the tethers pull the rappeller when its wheels cannot.

"The haul behavior becomes active when the desired rappeller velocity is distinctly different
from the actual rappeller velocity measured by its wheel sensors [...] at low rappeller speeds
when coulomb friction is significant, or when the rappeller contacts an obstacle and the wheels
stall. The haul behavior uses the desired rappeller velocity rather than the measured velocity to
determine the tether winch speeds (with a low pass filter to prevent jerk in the transition)."

Activation: ``|v_desired - v_measured| > max(haul_abs, haul_rel |v_desired|)`` for
``haul_confirm`` consecutive steps, while the wheels point within ``haul_align_deg`` of the
desired heading (a turn in place also makes the two differ, and must not be hauled).

Filter: a first-order low-pass ``v_f <- v_f + a (target - v_f)``, ``a = 1 - exp(-dt / tau)``
(the exact discretisation of ``tau v_f' = target - v_f``). Its target is the desired velocity
while Haul is active and the measured one otherwise, so on activation the winch speeds move
smoothly from following the wheels to following the command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from baselines.params import DEG, Params

Vec = tuple[float, float]


@dataclass(frozen=True)
class HaulMemory:
    """Haul's state between steps.

    Attributes:
        filtered: the low-pass filtered velocity (m/s).
        count: consecutive steps of discrepancy seen.
    """

    filtered: Vec = (0.0, 0.0)
    count: int = 0


@dataclass(frozen=True)
class HaulOutput:
    """What Haul proposes this step.

    Attributes:
        active: whether Haul is active.
        velocity: the filtered velocity (m/s) for Velocity Sync while active.
    """

    active: bool
    velocity: Vec


def filter_gain(dt: float, tau: float) -> float:
    """The first-order filter's per-step gain ``1 - exp(-dt / tau)``.

    Args:
        dt: control step (s).
        tau: time constant (s).
    """
    return 1.0 - math.exp(-dt / tau)


def discrepancy(v_desired: Vec, v_measured: Vec, steer: float, params: Params) -> bool:
    """Whether desired and measured velocities differ distinctly, with the wheels aligned.

    Args:
        v_desired: desired rappeller velocity (m/s).
        v_measured: velocity from the wheel encoders (m/s).
        steer: measured steering angle (rad).
        params: ``haul_rel``, ``haul_abs``, ``haul_align_deg``.
    """
    speed = math.hypot(*v_desired)
    if speed <= params.haul_abs:
        return False
    heading = math.atan2(v_desired[1], v_desired[0])
    if abs(math.remainder(steer - heading, math.tau)) > params.haul_align_deg * DEG:
        return False
    gap = math.hypot(v_desired[0] - v_measured[0], v_desired[1] - v_measured[1])
    return gap > max(params.haul_abs, params.haul_rel * speed)


def haul(
    v_desired: Vec, v_measured: Vec, steer: float, memory: HaulMemory, params: Params, dt: float
) -> tuple[HaulOutput, HaulMemory]:
    """One step of Haul: ``(output, new memory)``.

    Args:
        v_desired: desired rappeller velocity (m/s) from the fused heading and speed.
        v_measured: velocity from the wheel encoders (m/s).
        steer: measured steering angle (rad).
        memory: Haul's memory from the last step.
        params: activation thresholds and ``haul_tau``.
        dt: control step (s).
    """
    count = memory.count + 1 if discrepancy(v_desired, v_measured, steer, params) else 0
    active = count >= params.haul_confirm
    target = v_desired if active else v_measured
    a = filter_gain(dt, params.haul_tau)
    fx, fy = memory.filtered
    filtered = (fx + a * (target[0] - fx), fy + a * (target[1] - fy))
    return HaulOutput(active, filtered), HaulMemory(filtered, count)
