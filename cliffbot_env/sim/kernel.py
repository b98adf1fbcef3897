"""The substep kernel: tether, anchor, winch and wheel forces of a control step, compiled by numba.

One implementation of the hot loop, for any number of teams: row ``j`` of ``state`` is team
``j``'s state (the :data:`S_*` columns, the tethers' ``T_*`` columns at ``S_TETHER + i *
T_STRIDE``), kept there from step to step, and row ``j`` of ``params`` its constants (the
:data:`P_*` and, per tether, ``Q_*`` columns: this step's, then the episode's).
:class:`cliffbot_env.sim.Sim` is the batch of one. Plain IEEE arithmetic in the order the
equations are written (no fastmath, no fused multiply-add); lengths are
``sqrt(x * x + y * y)`` (:func:`norm`, the function :func:`cliffbot_env.geometry.norm`
compiled), as in the Python code: libm's ``hypot``, which numba calls, and CPython's
``math.hypot`` disagree in the last bit now and then, so neither is used. The compiled code
gives the same floating-point results as the same code run by the interpreter.

A control step of every team ``j`` with ``n[j] > 0`` substeps: :func:`prepare` (the substep,
winch and anchor command ramps, tether gains, from the step's wheel, heading and command
columns that :func:`cliffbot_env.sim.begin.begin` wrote), :func:`advance` or, for a team
near a rock, :func:`contact_advance`, then :func:`finish` (load cells, breaks, ringing,
encoders, clock, the slope at the rappeller).
``advance(state, params, n, free)`` runs ``n[j]`` substeps of team ``j``. With ``free`` set the
rappeller is integrated here with pymunk's semi-implicit Euler update (position first, then
velocity), bit for bit; without it a substep computes the forces and leaves the total force on
the rappeller in ``S_FX, S_FY`` for pymunk to integrate (:func:`contact_advance`, for the
teams near a rock, whose contacts pymunk resolves).
"""

from __future__ import annotations

import math

import numpy as np
from numba import carray, njit

from cliffbot_env import geometry
from cliffbot_env.compiled_cache import keep_fresh
from cliffbot_env.scenario import MAX_SLOPE_SEGMENTS
from cliffbot_env.sim.native import call_step, doubles

CONTROL_DT = 0.1  # s, the control step (the paper's 10 Hz)
RING_STEPS = 1  # steps after a line goes taut that still run at the snatch substeps

# ---- state columns (what the substeps change, and what a step carries to the next)
S_PX, S_PY, S_VX, S_VY = 0, 1, 2, 3  # rappeller position, velocity
S_FX, S_FY = 4, 5  # total force on the rappeller in the last substep (the implicit predictor)
S_MOTORING, S_BRAKING = 6, 7  # J of winch work, motoring and braking
S_RIM, S_SLIPS, S_TAUT = 8, 9, 10  # encoder sum, substeps slipping, a slack line went taut
S_TETHER = 11  # first tether column
T_FORCE, T_STRETCH, T_LENGTH, T_SPEED = 0, 1, 2, 3  # last force, stretch, paid out, winch speed
T_AX, T_AY, T_AVX, T_AVY, T_SLIP = 4, 5, 6, 7, 8  # anchor position, velocity, metres slid
T_STALLED, T_SUM, T_PEAK = 9, 10, 11  # winch stopped for the step, force sum and peak
T_CVX, T_CVY, T_DCVX, T_DCVY = 12, 13, 14, 15  # anchor velocity command and its ramp
T_BROKEN, T_TENSION, T_CMDX, T_CMDY = 16, 17, 18, 19  # parted; load cell; anchor's command
T_STRIDE = 20
S_STEER = S_TETHER + 2 * T_STRIDE  # rad, wheel heading
S_RING, S_TIME, S_WHEEL, S_SLIPPING = S_STEER + 1, S_STEER + 2, S_STEER + 3, S_STEER + 4
S_FELL, S_NLAST = S_STEER + 5, S_STEER + 6  # an anchor went over the edge; substeps last step
S_SIN, S_COS = S_STEER + 7, S_STEER + 8  # sin, cos of the slope at the rappeller (inclinometer)
N_STATE = S_STEER + 9

# ---- parameter columns: this step's (P_EXT_X to P_HM, the Q_ gains and ramp), then the
# episode's (from P_MOTOR on, and the tethers' geometry, written when their wraps change),
# then those of the start of a step (cliffbot_env.sim.begin; last, so that the columns
# sensors.py compiled in stay where they were)
P_EXT_X, P_EXT_Y, P_INV_ALONG, P_INV_ACROSS = 0, 1, 2, 3  # slope and bump force; 1 / grip
P_ROLL, P_V_CMD, P_UX, P_UY = 4, 5, 6, 7  # rolling; wheel speed command, heading
P_WINCH_L, P_WINCH_R, P_ANCHOR_L, P_ANCHOR_R = 8, 9, 10, 12  # commands (anchors: vx, vy)
P_H, P_HM = 14, 15  # substep, h / m
P_MOTOR, P_BRAKE, P_MASS, P_INV_M = 16, 17, 18, 19  # actuator limits; rappeller mass, 1 / m
P_LMIN, P_LMAX, P_PULL = 20, 21, 22  # tether floor and drum length, winch rated pull
P_TRACTION, P_TRACTION2, P_ANCHOR_MASS, P_FIXED = 23, 24, 25, 26  # anchors
P_EA, P_BZ, P_BREAKING = 27, 28, 29  # tether EA, damping 2 zeta sqrt(m), breaking force
P_WINCH_TOP, P_WINCH_DV, P_ANCHOR_TOP, P_ANCHOR_DV = 30, 31, 32, 33  # command limits
P_TETHER = 34
Q_LIVE, Q_WRAPPED, Q_SX, Q_SY, Q_CX, Q_CY = 0, 1, 2, 3, 4, 5  # support, first corner
Q_FIXED_LENGTH, Q_K, Q_B, Q_DWS = 6, 7, 8, 9  # corner-to-corner length; gains; winch ramp
Q_STRIDE = 10
P_DRIVE_X, P_DRIVE_Y, P_BUMP_X, P_BUMP_Y = 54, 55, 56, 57  # drive command; bump per load
P_SUBSTEPS, P_FINE, P_TURN, P_TOP_SPEED = 58, 59, 60, 61  # least and snatch substeps; steering
P_MG, P_GRAVITY, P_ENDS_ACCEL, P_BUMPY = 62, 63, 64, 65  # weight; the ends' accelerations
P_TRACTION_MU, P_LATERAL_MU, P_ROLLING_MU = 66, 67, 68  # the wheels' friction
P_NSLOPE, P_SLOPE = 69, 70  # the slope profile's rows, then (x_start, sin, cos) each, plateau first
SLOPE_ROWS = MAX_SLOPE_SEGMENTS + 1  # the plateau and the scenario's segments
N_PARAMS = P_SLOPE + 3 * SLOPE_ROWS
if P_TETHER + 2 * Q_STRIDE != P_DRIVE_X:
    raise ImportError("cliffbot: the kernel's parameter columns overlap")

norm = njit(cache=True)(geometry.norm)  # the length of (x, y), as the Python code computes it


@njit(cache=True)
def _clamp(v: float, top: float) -> float:
    return top if v > top else (-top if v < -top else v)


@njit(cache=True)
def prepare(state: np.ndarray, params: np.ndarray, n: np.ndarray) -> None:
    """The constants of a control step of ``n[j]`` substeps for every team ``j`` with
    ``n[j] > 0`` (its wheel, heading and command columns written), in place: the substep, the
    winch ramps toward their limited commands, the tether gains of the implicit update, the
    anchor command ramps, and the step's sums and flags cleared.

    Gains: backward Euler on a line, ``F = k (s + h r') + b r'``, where the stretch rate at the
    end of the substep ``r' = r* - (h / m) F`` is the rate ``r*`` predicted from the other
    forces (those of the previous substep) less the line's own pull. Solved for ``F``:
    ``F = (k s + c r*) / (1 + c h / m)`` with ``c = k h + b``, i.e. ``F = K s + B r*``, with
    ``k = EA / max(L, min_length)`` and ``b = 2 zeta sqrt(k m)``. Stable at any substep for the
    stiff short lines of the lab, exactly ``k s`` at rest, and the explicit law as ``h -> 0``.
    """
    for j in range(state.shape[0]):
        steps = n[j]
        if steps <= 0:
            continue
        st, pr = state[j], params[j]
        h = CONTROL_DT / steps
        hm = h / pr[P_MASS]
        pr[P_H], pr[P_HM] = h, hm
        st[S_RIM] = st[S_SLIPS] = st[S_TAUT] = 0.0
        top, dv, lo, hi = pr[P_WINCH_TOP], pr[P_WINCH_DV], pr[P_LMIN], pr[P_LMAX]
        ea, bz = pr[P_EA], pr[P_BZ]
        a_top, a_dv, fixed = pr[P_ANCHOR_TOP], pr[P_ANCHOR_DV], pr[P_FIXED]
        for i in range(2):
            t, q = S_TETHER + i * T_STRIDE, P_TETHER + i * Q_STRIDE
            st[t + T_STALLED] = st[t + T_SUM] = st[t + T_PEAK] = 0.0
            pr[q + Q_LIVE] = 0.0 if st[t + T_BROKEN] else 1.0
            # winch: toward the limited command, within its acceleration
            length, w = st[t + T_LENGTH], st[t + T_SPEED]
            c = _clamp(pr[P_WINCH_L + i], top)
            if (length <= lo and c < 0.0) or (length >= hi and c > 0.0):
                c = 0.0  # the drum stops short of the gimbal, and at its end
            pr[q + Q_DWS] = _clamp(c - w, dv) / steps
            # gains (max(L, min_length) as Python's max takes it)
            k = ea / (lo if lo > length else length)
            cg = k * h + bz * math.sqrt(k)
            g = 1.0 / (1.0 + cg * hm)
            pr[q + Q_K], pr[q + Q_B] = k * g, cg * g
            # anchor: the command limited to its top speed, ramped within its acceleration
            if fixed:
                st[t + T_CVX] = st[t + T_CVY] = st[t + T_DCVX] = st[t + T_DCVY] = 0.0
                continue
            cx, cy = pr[P_ANCHOR_L + 2 * i], pr[P_ANCHOR_L + 2 * i + 1]
            sp = norm(cx, cy)
            if sp > a_top:
                cx, cy = cx * a_top / sp, cy * a_top / sp
            vx, vy = st[t + T_CMDX], st[t + T_CMDY]
            ddx, ddy = cx - vx, cy - vy
            dd = norm(ddx, ddy)
            if dd > a_dv:
                ddx, ddy = ddx * a_dv / dd, ddy * a_dv / dd
            st[t + T_CMDX], st[t + T_CMDY] = vx + ddx, vy + ddy
            st[t + T_CVX], st[t + T_CVY] = vx, vy
            st[t + T_DCVX], st[t + T_DCVY] = ddx / steps, ddy / steps


@njit(cache=True)
def finish(state: np.ndarray, params: np.ndarray, n: np.ndarray) -> None:
    """After the ``n[j]`` substeps of every team ``j`` with ``n[j] > 0``: the load cells (the
    step's mean pull), the lines that parted (peak over the breaking force), the snatch
    ringing, the encoders, the clock, whether an anchor went over the edge and the slope at
    the rappeller."""
    for j in range(state.shape[0]):
        steps = n[j]
        if steps <= 0:
            continue
        st, pr = state[j], params[j]
        breaking = pr[P_BREAKING]
        for i in range(2):
            t = S_TETHER + i * T_STRIDE
            if not pr[P_TETHER + i * Q_STRIDE + Q_LIVE]:
                st[t + T_TENSION] = st[t + T_PEAK] = 0.0
                continue
            st[t + T_TENSION] = st[t + T_SUM] / steps
            if st[t + T_PEAK] > breaking:
                st[t + T_BROKEN] = 1.0
        ring = st[S_RING]
        st[S_RING] = RING_STEPS if st[S_TAUT] else (ring - 1.0 if ring else 0.0)
        st[S_NLAST] = steps
        st[S_TIME] += CONTROL_DT
        st[S_WHEEL] = st[S_RIM] / steps
        st[S_SLIPPING] = 1.0 if st[S_SLIPS] > steps // 2 else 0.0
        if st[S_TETHER + T_AX] > 0.0 or st[S_TETHER + T_STRIDE + T_AX] > 0.0:
            st[S_FELL] = 1.0
        st[S_SIN], st[S_COS] = slope_at(pr, st[S_PX])  # the inclinometer's slope


@njit(cache=True)
def slope_at(pr: np.ndarray, x: float) -> tuple[float, float]:
    """``(sin alpha, cos alpha)`` at down-slope position ``x`` from the profile in the
    parameter row (the last segment that starts at or before ``x``)."""
    for k in range(int(pr[P_NSLOPE]) - 1, -1, -1):
        c = P_SLOPE + 3 * k
        if x >= pr[c]:
            return pr[c + 1], pr[c + 2]
    return 0.0, 1.0


@njit(cache=True)
def advance(state: np.ndarray, params: np.ndarray, n: np.ndarray, free: bool) -> None:
    """Run ``n[j]`` substeps of every team ``j`` (rows of ``state`` and ``params``), in place."""
    for j in range(state.shape[0]):
        _substeps(state[j], params[j], n[j], free)


@njit(cache=True)
def _substeps(st: np.ndarray, pr: np.ndarray, n: int, free: bool) -> None:
    """``n`` substeps of one team (``st``, ``pr``: its rows): each tether's pull, then its
    anchor and winch, then the wheels; the total force on the rappeller into ``S_FX, S_FY`` and,
    with ``free``, pymunk's update of the rappeller (position first, then velocity), bit for bit.

    Only this function reads and writes the rows; its helpers take and return numbers. numba
    counts the references of every array it passes to a function, and while the tethers and the
    wheels were functions of the rows those counts took a third of each substep (docs/speed.md,
    round 10)."""
    h, inv_m, hm, m = pr[P_H], pr[P_INV_M], pr[P_HM], pr[P_MASS]
    v_cmd, ux, uy, roll = pr[P_V_CMD], pr[P_UX], pr[P_UY], pr[P_ROLL]
    for _ in range(n):
        fx, fy = pr[P_EXT_X], pr[P_EXT_Y]
        for i in range(2):
            t, q = S_TETHER + i * T_STRIDE, P_TETHER + i * Q_STRIDE
            f = ex0 = ey0 = 0.0
            ax, ay = st[t + T_AX], st[t + T_AY]
            if pr[q + Q_LIVE]:
                px, py, vx, vy = st[S_PX], st[S_PY], st[S_VX], st[S_VY]
                if pr[q + Q_WRAPPED]:
                    sx, sy = pr[q + Q_SX], pr[q + Q_SY]
                    ex0, ey0 = pr[q + Q_CX] - ax, pr[q + Q_CY] - ay
                    d0 = math.sqrt(ex0 * ex0 + ey0 * ey0)
                    ex0 /= d0
                    ey0 /= d0
                else:
                    sx, sy = ax, ay
                    d0 = 0.0
                ex, ey = sx - px, sy - py
                d = math.sqrt(ex * ex + ey * ey)
                ex /= d
                ey /= d
                if not d0:
                    ex0, ey0 = -ex, -ey
                stretch = d + d0 + pr[q + Q_FIXED_LENGTH] - st[t + T_LENGTH]
                if stretch > 0.0:
                    if st[t + T_STRETCH] <= 0.0:
                        st[S_TAUT] = 1.0
                    avx, avy = st[t + T_AVX], st[t + T_AVY]
                    if d0:
                        rate = -(vx * ex + vy * ey) - (avx * ex0 + avy * ey0) - st[t + T_SPEED]
                    else:
                        rate = -((vx - avx) * ex + (vy - avy) * ey) - st[t + T_SPEED]
                    rate -= hm * (st[S_FX] * ex + st[S_FY] * ey - st[t + T_FORCE])  # predicted: r*
                    f = pr[q + Q_K] * stretch + pr[q + Q_B] * rate
                    if f < 0.0:
                        f = 0.0
                    else:
                        fx += f * ex
                        fy += f * ey
                        if f > st[t + T_PEAK]:
                            st[t + T_PEAK] = f
                        st[t + T_SUM] += f
                st[t + T_STRETCH] = stretch
                st[t + T_FORCE] = f
            if not pr[P_FIXED]:  # the anchor
                st[t + T_CVX] += st[t + T_DCVX]
                st[t + T_CVY] += st[t + T_DCVY]
                pull_x, pull_y = (f * ex0, f * ey0) if f else (0.0, 0.0)
                avx, avy, slid = _anchor(
                    st[t + T_CVX], st[t + T_CVY], st[t + T_AVX], st[t + T_AVY], pull_x, pull_y,
                    pr[P_ANCHOR_MASS], pr[P_TRACTION], pr[P_TRACTION2], h,
                )  # fmt: skip
                st[t + T_SLIP] += slid
                st[t + T_AVX], st[t + T_AVY] = avx, avy
                st[t + T_AX] = ax + avx * h
                st[t + T_AY] = ay + avy * h
            # winch: ramps toward its command; stops at the drum's end, at the floor, and
            # when reeling in against more than its rated pull (its brake then holds)
            if st[t + T_STALLED]:
                continue
            length, lmin, lmax = st[t + T_LENGTH], pr[P_LMIN], pr[P_LMAX]
            w = st[t + T_SPEED] + pr[q + Q_DWS]
            if w < 0.0 and f > pr[P_PULL]:
                st[t + T_STALLED], st[t + T_SPEED] = 1.0, 0.0
                continue
            L = length + w * h
            if L > lmax and w > 0.0:
                L, w, st[t + T_STALLED] = lmax, 0.0, 1.0
            elif L < lmin and w < 0.0:
                L, w, st[t + T_STALLED] = (length if length < lmin else lmin), 0.0, 1.0
            if f:
                if w < 0.0:
                    st[S_MOTORING] -= f * w * h
                else:
                    st[S_BRAKING] += f * w * h
            st[t + T_SPEED], st[t + T_LENGTH] = w, L
        fx, fy, slipped, rim = _wheels(
            st[S_VX], st[S_VY], fx, fy, m, h, v_cmd, ux, uy, roll,
            pr[P_INV_ALONG], pr[P_INV_ACROSS], pr[P_MOTOR], pr[P_BRAKE],
        )  # fmt: skip
        if slipped:
            st[S_SLIPS] += 1.0
        st[S_RIM] += rim  # encoders
        if free:
            st[S_PX] = st[S_PX] + st[S_VX] * h
            st[S_PY] = st[S_PY] + st[S_VY] * h
            st[S_VX] = st[S_VX] + (fx * inv_m) * h
            st[S_VY] = st[S_VY] + (fy * inv_m) * h
        st[S_FX], st[S_FY] = fx, fy


@njit(cache=True, inline="always")
def _anchor(
    cvx: float, cvy: float, avx: float, avy: float, pull_x: float, pull_y: float,
    mass: float, traction: float, traction2: float, h: float,
) -> tuple:  # fmt: skip
    """An anchor's velocity after a substep, and the metres it slid: rigid at its commanded
    velocity ``cv`` unless the force that takes, beside the line's pull, beats its traction
    (``traction2`` its square); then it slides within it."""
    rx = mass * (cvx - avx) / h - pull_x
    ry = mass * (cvy - avy) / h - pull_y
    req2 = rx * rx + ry * ry
    if req2 <= traction2:
        return cvx, cvy, 0.0
    s = traction / math.sqrt(req2)
    avx += h * (pull_x + rx * s) / mass
    avy += h * (pull_y + ry * s) / mass
    return avx, avy, h * norm(avx - cvx, avy - cvy)


@njit(cache=True, inline="always")
def _wheels(
    vx: float, vy: float, fx: float, fy: float, m: float, h: float, v_cmd: float, ux: float,
    uy: float, roll: float, inv_along: float, inv_across: float, motor: float, brake: float,
) -> tuple:  # fmt: skip
    """The wheels' force that reaches the command this substep, within the actuator (motor when
    driving, brake when holding or overspeeding) and the friction ellipse: the total force,
    whether the wheels slipped or the actuator limited them, and the encoders' wheel speed."""
    vu = vx * ux + vy * uy
    vt = vy * ux - vx * uy
    fu = fx * ux + fy * uy + roll
    ft = fy * ux - fx * uy
    drive = m * (v_cmd - vu) / h - fu
    side = -m * vt / h - ft
    qa, qs = drive * inv_along, side * inv_across
    q = qa * qa + qs * qs
    scale = 1.0 / math.sqrt(q) if q > 1.0 else 1.0  # onto the ellipse, same direction
    cap = motor if drive > 0.0 and v_cmd else brake
    limited = abs(drive * scale) > cap
    if limited:  # the actuator, not the ground, limits: sideways grip gets the rest
        drive = cap if drive > 0.0 else -cap
        qa = drive * inv_along
        room = 1.0 - qa * qa
        grip = math.sqrt(room) / inv_across if room > 0.0 else 0.0
        slipped = abs(side) > grip
        if slipped:
            side = grip if side > 0.0 else -grip
    else:
        slipped = q > 1.0  # outside the ellipse: the wheels slip, along its boundary
        drive *= scale
        side *= scale
    fu += drive
    fx = fu * ux - (ft + side) * uy
    fy = fu * uy + (ft + side) * ux
    # encoders: slipping wheels spin at the command; otherwise they roll with the body
    return fx, fy, slipped or limited, v_cmd if slipped else vu + h * fu / m


@njit(cache=True)
def contact_advance(
    st: np.ndarray, pr: np.ndarray, n: int, body_at: int, offsets: np.ndarray, space: int,
    space_step: int,
) -> None:  # fmt: skip
    """``n`` substeps of one team (``st``, ``pr``: its rows) with chipmunk integrating the
    rappeller and resolving its contacts: ``body_at`` is the address of the chipmunk body's
    memory (:func:`cliffbot_env.sim.chipmunk.body_address`, position, velocity and force at
    ``offsets``), ``space_step`` the address of chipmunk's ``cpSpaceStep`` and ``space`` the
    space's (:mod:`cliffbot_env.sim.native`)."""
    body = carray(doubles(body_at), offsets.max() + 2)  # through the last vector used
    p, v, f = offsets[0], offsets[1], offsets[2]
    h = pr[P_H]
    for _ in range(n):  # the forces at chipmunk's position and velocity, then its step
        st[S_PX], st[S_PY], st[S_VX], st[S_VY] = body[p], body[p + 1], body[v], body[v + 1]
        _substeps(st, pr, 1, False)
        body[f], body[f + 1] = st[S_FX], st[S_FY]
        call_step(space_step, space, h)
    st[S_PX], st[S_PY], st[S_VX], st[S_VY] = body[p], body[p + 1], body[v], body[v + 1]


keep_fresh(globals())  # the caches follow the files they compile in (compiled_cache)
