"""The start of a control step, compiled: every team's substep count, steering, slope and bump
forces and wheel grip, from its kernel rows (:mod:`cliffbot_env.sim.kernel`).

The step's commands are in each team's parameter row (the envs' compiled
:func:`cliffbot_env.envs.actions.command_rows`, or :meth:`cliffbot_env.sim.Sim.command` for
physical commands), with, on a bumpy face, the bump force at the rappeller
(:meth:`cliffbot_env.sim.Sim.write_bumps`); :func:`begin` then derives, for every team
``j`` with ``n[j] > 0``, the step's substep count (into ``n[j]``), the wheel heading (into the
state row) and the wheel and slope columns that :func:`cliffbot_env.sim.kernel.prepare` and
the substeps read. The single env runs it on its batch of one, the batched env once over all
its teams. Plain IEEE arithmetic in the order the equations are written, as in the kernel.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cliffbot_env.compiled_cache import keep_fresh
from cliffbot_env.sim import kernel as kn

# Largest omega h (omega = sqrt(k / m), h the substep) at which the linearly implicit tether
# update returns no energy to a pushed rappeller (measured: 0% up to 0.73, 19% at 0.79).
STABLE_OMEGA_H = 0.75
SNATCH_HORIZON = 2 * kn.CONTROL_DT  # s ahead that a slack line is watched for going taut
NO_GRIP = 1e150  # inverse friction limit of frictionless wheels (finite: 0 * it is 0)
_T0, _T1 = kn.S_TETHER, kn.S_TETHER + kn.T_STRIDE  # the tethers' first state columns


@njit(cache=True)
def remainder(x: float, y: float) -> float:
    """``math.remainder(x, y)`` for finite ``x`` and ``y > 0`` (IEEE: ``x - q y`` with ``q``
    the integer nearest ``x / y``, ties to even; exact), from the exact ``fmod``."""
    r = np.fmod(x, y)
    twice = 2.0 * abs(r)
    if twice > y or (twice == y and round((x - r) / y) % 2 != 0):
        r -= y if r > 0.0 else -y  # exact: y / 2 <= |r| < y
    return r


@njit(cache=True)
def begin(state: np.ndarray, params: np.ndarray, n: np.ndarray) -> None:
    """The start of a control step of every team ``j`` with ``n[j] > 0`` (its commands
    written): its substep count into ``n[j]``, its steering and wheel columns, in place."""
    for j in range(state.shape[0]):
        if n[j] <= 0:
            continue
        st, pr = state[j], params[j]
        n[j] = substeps(st, pr)
        _wheels(st, pr, _steering(st, pr))


@njit(cache=True)
def substeps(st: np.ndarray, pr: np.ndarray) -> int:
    """Substeps of the next control step: ``substeps``, more where the stiffest line needs
    them to stay stable (``omega h <= STABLE_OMEGA_H``, ``omega = sqrt(k / m)``), and
    ``snatch_substeps`` while a slack line can go taut within two steps, or rings.

    Two steps: the free fall before a snatch must be integrated finely too, or the line
    catches a rappeller that fell a little too fast (first order in the substep).
    """
    n, fine = int(pr[kn.P_SUBSTEPS]), int(pr[kn.P_FINE])
    l0, l1 = st[_T0 + kn.T_LENGTH], st[_T1 + kn.T_LENGTH]
    b0, b1 = st[_T0 + kn.T_BROKEN], st[_T1 + kn.T_BROKEN]
    if b0:
        shortest = math.inf if b1 else l1
    else:
        shortest = l0 if b1 or not l1 < l0 else l1
    lmin, mass = pr[kn.P_LMIN], pr[kn.P_MASS]
    stiff = pr[kn.P_EA] / (lmin if lmin > shortest else shortest)  # the stiffest line's k
    stable = math.ceil(kn.CONTROL_DT * math.sqrt(stiff / mass) / STABLE_OMEGA_H)
    if stable > n:
        n = stable
    if fine <= n:
        return n
    if st[kn.S_RING]:
        return fine
    speed = kn.norm(st[kn.S_VX], st[kn.S_VY])
    # a bound on the line ends' relative acceleration (the wheels only brake a fall)
    acc = pr[kn.P_GRAVITY] + (st[_T0 + kn.T_TENSION] + st[_T1 + kn.T_TENSION]) / mass
    acc += pr[kn.P_ENDS_ACCEL]
    horizon = SNATCH_HORIZON
    reach = 0.5 * acc * horizon * horizon
    for i in range(2):
        t = kn.S_TETHER + i * kn.T_STRIDE
        stretch = st[t + kn.T_STRETCH]
        if st[t + kn.T_BROKEN] or stretch > 0.0:
            continue
        rel = speed + kn.norm(st[t + kn.T_AVX], st[t + kn.T_AVY]) + abs(st[t + kn.T_SPEED])
        if -stretch < rel * horizon + reach:
            return fine
    return n


@njit(cache=True)
def _steering(st: np.ndarray, pr: np.ndarray) -> float:
    """Steer toward the commanded direction; writes the heading, returns the wheel speed.

    The wheels turn at most ``steer_rate`` per step and drive at the commanded speed
    times the cosine of the remaining steering error (0 while more than 90 deg off).
    """
    drive_x, drive_y = pr[kn.P_DRIVE_X], pr[kn.P_DRIVE_Y]
    speed = kn.norm(drive_x, drive_y)
    top = pr[kn.P_TOP_SPEED]
    if speed > top:
        speed = top
    steer = st[kn.S_STEER]
    v_cmd = 0.0
    if speed > 1e-9:
        err = remainder(math.atan2(drive_y, drive_x) - steer, math.tau)
        turn = pr[kn.P_TURN]
        turn = err if -turn <= err <= turn else (turn if err > 0.0 else -turn)
        st[kn.S_STEER] = steer = remainder(steer + turn, math.tau)
        cos_e = math.cos(err - turn)
        v_cmd = speed * cos_e if cos_e > 0.0 else 0.0
    pr[kn.P_V_CMD], pr[kn.P_UX], pr[kn.P_UY] = v_cmd, math.cos(steer), math.sin(steer)
    return v_cmd


@njit(cache=True)
def _wheels(st: np.ndarray, pr: np.ndarray, v_cmd: float) -> None:
    """Slope and bump forces on the rappeller and its wheels' limits for this step: the
    inverse axes of the friction ellipse ``(F_along / mu_t N)^2 + (F_across / mu_l N)^2 <= 1``
    and the rolling resistance (the actuator limits are constants of the episode)."""
    mg = pr[kn.P_MG]
    load = mg * st[kn.S_COS]  # the slope at the rappeller
    ext_x, ext_y = mg * st[kn.S_SIN], 0.0
    if pr[kn.P_BUMPY]:
        ext_x, ext_y = ext_x + load * pr[kn.P_BUMP_X], load * pr[kn.P_BUMP_Y]
    along, across = pr[kn.P_TRACTION_MU] * load, pr[kn.P_LATERAL_MU] * load
    pr[kn.P_EXT_X], pr[kn.P_EXT_Y] = ext_x, ext_y
    pr[kn.P_INV_ALONG] = 1.0 / along if along > 0.0 else NO_GRIP
    pr[kn.P_INV_ACROSS] = 1.0 / across if across > 0.0 else NO_GRIP
    froll = -pr[kn.P_ROLLING_MU] * load if v_cmd else 0.0  # rolling wheels, braked ones do not
    pr[kn.P_ROLL] = froll


keep_fresh(globals())  # the caches follow the files they compile in (compiled_cache)
