"""The cliff world: rappeller, two tethers on winches, two mobile anchors, rocks and bumps.

Model (paper section 5.1; docs/physics.md), with the paper's misprints corrected:

* Rappeller: a non-rotating point mass ``m`` (a pymunk body with infinite moment, colliding with
  the rocks). Down-slope gravity is ``m g sin(alpha)`` along ``+x`` and the normal load is
  ``N = m g cos(alpha)`` (eq. 3 prints ``g cos`` and ``mu g sin``: swapped, see docs/physics.md).
* Wheels: steered to the heading ``theta`` (rate-limited) and speed-controlled. Each substep the
  wheels supply the force that would bring the velocity along the heading to the commanded
  speed and the velocity across it to zero, within the friction ellipse
  ``(F_along / traction_mu N)^2 + (F_across / lateral_mu N)^2 <= 1`` (past it the wheels slip)
  and, along the heading, the motor force while driving forward or the brake force while
  holding or overspeeding. Coulomb rolling resistance ``rolling_mu N`` opposes rolling.
  Encoders read the wheel rim speed: the commanded speed while the wheels slip, the body's
  speed otherwise (so a stall or slip shows).
* Tethers: ``F = max(0, k stretch + b stretch_rate)`` along the path, zero when slack (no damping
  then), ``k = EA / max(L, min_length)``, ``b = 2 zeta sqrt(k m)``; ``L`` is the paid-out length.
  Winches follow their commanded speed within speed and acceleration limits, stop at the drum's
  end and at the floor, and cannot reel in against more than their rated pull. A tether parts
  above its breaking force.
* Anchors: on flat ground with traction ``mu_a M g``; they move at their commanded velocity
  unless the tether pulls harder than the traction, and then they slide. Past the edge they fall.
  Anchors with ``max_speed = 0`` are fixed winches (the lab).

Forces are ours, computed every substep by the compiled kernel of
:mod:`cliffbot_env.sim.kernel` (the hot loop, and the step's constants and load cells; the
state lives in the kernel's rows) and of :mod:`cliffbot_env.sim.begin` (the step's substep
count, steering and slope forces); this class writes the commands, reads the state from the
row and keeps the tether wraps; pymunk integrates the rappeller and resolves its contacts with the
rocks. In a control step where no rock is within reach, no
contact can occur and the kernel applies pymunk's own semi-implicit Euler update inline (the
same floating-point operations, bit for bit; a test holds it to pymunk) on ``pos`` and ``vel``,
and the body is brought up to date before pymunk next steps (:meth:`Sim.sync_body`): the solver
is skipped only when it has nothing to solve. The anchors
collide with nothing, so they are integrated here. Slope and bump forces are evaluated once per
control step (the rappeller moves about 1 cm in one). A step runs ``substeps`` substeps, more
where the stiffest line needs them to stay stable, and ``snatch_substeps`` where a slack line
may go taut (:func:`cliffbot_env.sim.begin.substeps`; docs/physics.md gives the figures).
"""

from __future__ import annotations

import math

import numpy as np
import pymunk

from cliffbot_env.geometry import norm
from cliffbot_env.scenario import Scenario
from cliffbot_env.sim import chipmunk
from cliffbot_env.sim import kernel as kn
from cliffbot_env.sim.begin import begin
from cliffbot_env.sim.free_step import free_step
from cliffbot_env.sim.reach import contact_possible, sweeps_clear
from cliffbot_env.sim.terrain import BumpField, convex_hull, point_in_polygon, slope_profile
from cliffbot_env.sim.tether_path import TetherPath

CONTROL_DT = kn.CONTROL_DT  # s, the paper's 10 Hz
SLACK_TENSION = 0.5  # N, below this a tether counts as slack
_T0, _T1 = kn.S_TETHER, kn.S_TETHER + kn.T_STRIDE  # the tethers' first state columns
_SIN, _COS = kn.S_SIN, kn.S_COS


class Sim:
    """The world of one episode of a scenario (build a new one on every reset); pymunk's
    space and body when first needed (:attr:`body`).

    The state the substeps change lives in the kernel's rows (:mod:`cliffbot_env.sim.kernel`:
    one state row, one parameter row, the substep count); the attributes read by the task,
    the infos, the renderer and the controllers (``pos``, ``tension``, ...) read the row
    when read (Python floats, lists and bools; ``pos``, ``vel``, ``length`` and ``steer``
    write it when set). A batched env keeps the rows of all its teams in its own arrays
    (:meth:`bind`).
    """

    def __init__(self, scenario: Scenario) -> None:
        self._rows = (np.zeros((1, kn.N_STATE)), np.zeros((1, kn.N_PARAMS)), np.zeros(1, np.int64))
        self._st, self._pr = self._rows[0][0], self._rows[1][0]
        s = self._scenario = scenario
        r, a = s.rappeller, s.anchor
        self.n_sub = s.substeps  # the least substeps of a step (see begin.substeps)
        self.h = CONTROL_DT / s.substeps  # the longest substep (s)
        self._mg = r.mass * s.gravity
        self._turn = r.steer_rate * CONTROL_DT
        self._write_slope()  # before pos is set: its setter reads the slope there
        self._ea, self._lmin = s.tether.ea, s.tether.min_length
        self._bz = 2.0 * s.tether.damping_ratio * math.sqrt(r.mass)  # b = bz sqrt(k)
        self._bumps = BumpField(s.bumps, r.wheel_diameter / 2)
        self._unsafe = [convex_hull(reg.vertices) for reg in s.unsafe]

        self.pos = (float(s.start[0]), float(s.start[1]))  # rappeller state, in the row
        self._world: tuple[pymunk.Space, pymunk.Body] | None = None  # pymunk's, when needed
        self._body_stale = False  # True while the body lags pos/vel (steps with no contact)
        self._vertices: list[tuple[float, float]] = []
        self._boxes = []
        for rock in s.rocks:
            hull = convex_hull(rock.vertices)
            xs, ys = [p[0] for p in hull], [p[1] for p in hull]
            start = len(self._vertices)
            self._vertices.extend(hull)
            self._boxes.append((min(xs), min(ys), max(xs), max(ys), start, len(self._vertices)))

        boxes = self._boxes
        bounds = (  # the box around all rocks (an empty one without rocks)
            min([b[0] for b in boxes], default=math.inf),
            min([b[1] for b in boxes], default=math.inf),
            max([b[2] for b in boxes], default=-math.inf),
            max([b[3] for b in boxes], default=-math.inf),
        )
        self._box_rows = np.array([bounds, *(b[:4] for b in boxes)], np.float64)  # (reach)
        self._before = np.zeros(6)  # the ends at the step's start, for the wraps (reach)

        # anchors (index 0 left at y = 0, 1 right at y = w) and winches
        st = self._st
        st[_T0 + kn.T_AX], st[_T0 + kn.T_AY] = s.anchor_x, 0.0
        st[_T1 + kn.T_AX], st[_T1 + kn.T_AY] = s.anchor_x, s.width
        st[_T0 + kn.T_BROKEN] = st[_T1 + kn.T_BROKEN] = not s.tethered
        self._traction = a.traction_mu * a.mass * s.gravity
        self.fixed_anchors = a.max_speed == 0.0
        self.paths = [TetherPath(), TetherPath()]
        # a start whose straight line crosses a rock starts wrapped
        hulls = [self._vertices[a:b] for *_, a, b in self._boxes]
        for path, (ax, ay) in zip(self.paths, self.anchor_pos):
            path.lay((ax, ay), self.pos, hulls, self._vertices, self._boxes)
        self._winch_force = s.tether.winch_force
        self.steer = 0.0  # rad, wheel heading (0 = down the slope)
        static, broken = self.static_tensions(), self.broken
        spans = [self.path_length(i) for i in (0, 1)]  # each line's path, winch to rappeller
        self.length = [self._static_length(spans[i], static[i], broken[i]) for i in (0, 1)]
        tension = [0.0 if b else f for f, b in zip(static, broken)]
        for i, t in ((0, _T0), (1, _T1)):
            st[t + kn.T_STRETCH] = spans[i] - self.length[i]  # last substep's
            # last substep's tether force (the implicit predictor): the static tension
            st[t + kn.T_TENSION] = st[t + kn.T_FORCE] = tension[i]
        st[kn.S_NLAST] = s.substeps
        self._set_constants()
        self._write_paths()

    def _write_paths(self) -> None:
        """The tethers' corners as the kernel reads them (after the wraps change)."""
        pr = self._pr
        for i, path in enumerate(self.paths):
            q = kn.P_TETHER + i * kn.Q_STRIDE
            pr[q + kn.Q_WRAPPED : q + kn.Q_FIXED_LENGTH + 1] = path.pull_geometry()

    def bind(self, state: np.ndarray, params: np.ndarray, counts: np.ndarray) -> None:
        """Keep the rows in ``state``, ``params`` and ``counts`` from now on (one-row views
        of a batch's arrays; the rows are copied there first)."""
        state[:], params[:], counts[:] = self._rows
        self._rows = (state, params, counts)
        self._st, self._pr = state[0], params[0]

    @property
    def rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The sim's kernel rows (state, parameters, substeps; views of a batch's arrays when
        bound)."""
        return self._rows

    def __getstate__(self) -> dict:
        d = dict(self.__dict__)
        d["_rows"] = tuple(np.array(a) for a in self._rows)  # own copies, not a batch's views
        del d["_st"], d["_pr"]
        return d

    def __setstate__(self, d: dict) -> None:
        self.__dict__.update(d)
        self._st, self._pr = self._rows[0][0], self._rows[1][0]

    @property
    def scenario(self) -> Scenario:
        """The scenario (replacing it writes its constants and slope profile into the
        parameter row)."""
        return self._scenario

    @scenario.setter
    def scenario(self, value: Scenario) -> None:
        self._scenario = value
        self._write_slope()
        st = self._st
        st[_SIN], st[_COS] = self.slope_at(float(st[kn.S_PX]))  # the new profile's, here
        self._set_constants()

    # The state's readers (the task, the infos, the renderer, the controllers) read it from the
    # row on demand: Python floats, lists and bools, as of the last write to the row.
    @property
    def pos(self) -> tuple[float, float]:
        """Rappeller position (m)."""
        st = self._st
        return float(st[kn.S_PX]), float(st[kn.S_PY])

    @pos.setter
    def pos(self, value: tuple[float, float]) -> None:
        st = self._st
        st[kn.S_PX], st[kn.S_PY] = px, _ = (float(value[0]), float(value[1]))
        st[_SIN], st[_COS] = self.slope_at(px)

    @property
    def vel(self) -> tuple[float, float]:
        """Rappeller velocity (m/s)."""
        st = self._st
        return float(st[kn.S_VX]), float(st[kn.S_VY])

    @vel.setter
    def vel(self, value: tuple[float, float]) -> None:
        self._st[kn.S_VX], self._st[kn.S_VY] = value

    @property
    def length(self) -> list[float]:
        """Paid-out tether lengths (m)."""
        return self._pair(kn.T_LENGTH)

    @length.setter
    def length(self, value: list[float]) -> None:
        self._st[_T0 + kn.T_LENGTH], self._st[_T1 + kn.T_LENGTH] = value

    @property
    def steer(self) -> float:
        """Wheel heading (rad, 0 = down the slope)."""
        return float(self._st[kn.S_STEER])

    @steer.setter
    def steer(self, value: float) -> None:
        self._st[kn.S_STEER] = float(value)

    @property
    def winch_speed(self) -> list[float]:
        """m/s, + pays out."""
        return self._pair(kn.T_SPEED)

    @property
    def anchor_pos(self) -> list[list[float]]:
        """The anchors' positions (m; 0 the left one, at y = 0)."""
        st = self._st
        return [st[t + kn.T_AX : t + kn.T_AY + 1].tolist() for t in (_T0, _T1)]

    @property
    def anchor_vel(self) -> list[list[float]]:
        """The anchors' velocities (m/s)."""
        st = self._st
        return [st[t + kn.T_AVX : t + kn.T_AVY + 1].tolist() for t in (_T0, _T1)]

    @property
    def anchor_slip(self) -> list[float]:
        """m each anchor slid against its commanded motion."""
        return self._pair(kn.T_SLIP)

    @property
    def tension(self) -> list[float]:
        """N, the last step's mean (load cells)."""
        return self._pair(kn.T_TENSION)

    @property
    def peak_tension(self) -> list[float]:
        """N, the last step's substeps' max."""
        return self._pair(kn.T_PEAK)

    @property
    def broken(self) -> list[bool]:
        """Whether each tether has parted."""
        return [value != 0.0 for value in self._pair(kn.T_BROKEN)]

    @property
    def time(self) -> float:
        """s simulated."""
        return float(self._st[kn.S_TIME])

    @property
    def substeps_last(self) -> int:
        """Substeps of the last control step."""
        return int(self._st[kn.S_NLAST])

    @property
    def wheel_speed(self) -> float:
        """m/s, encoder rim speed averaged over the last step."""
        return float(self._st[kn.S_WHEEL])

    @property
    def slipping(self) -> bool:
        """The wheels slipped in the last step."""
        return float(self._st[kn.S_SLIPPING]) != 0.0

    @property
    def anchor_fell(self) -> bool:
        """An anchor went over the edge."""
        return float(self._st[kn.S_FELL]) != 0.0

    def readout(self) -> tuple:
        """The quantities the task's metrics report, read from the state row at once:
        ``(pos, vel, anchor positions, anchor slip summed, tensions, winch energy, braking
        energy, slipping, time)``, the values the properties above read one by one."""
        st = self._st.tolist()
        a, b = _T0, _T1
        return (
            (st[kn.S_PX], st[kn.S_PY]),
            (st[kn.S_VX], st[kn.S_VY]),
            ((st[a + kn.T_AX], st[a + kn.T_AY]), (st[b + kn.T_AX], st[b + kn.T_AY])),
            st[a + kn.T_SLIP] + st[b + kn.T_SLIP],
            (st[a + kn.T_TENSION], st[b + kn.T_TENSION]),
            st[kn.S_MOTORING],
            st[kn.S_BRAKING],
            st[kn.S_SLIPPING] != 0.0,
            st[kn.S_TIME],
        )

    def _pair(self, column: int) -> list[float]:
        """Both tethers' values of a tether column."""
        st = self._st
        return [float(st[_T0 + column]), float(st[_T1 + column])]

    # ----------------------------------------------------------------- geometry
    def slope_at(self, x: float) -> tuple[float, float]:
        """``(sin alpha, cos alpha)`` at down-slope position ``x``."""
        return kn.slope_at(self._pr, float(x))

    def _write_slope(self) -> None:
        """The scenario's slope profile into the parameter row (:func:`kernel.slope_at`)."""
        profile = slope_profile(self._scenario)
        pr = self._pr
        pr[kn.P_NSLOPE] = len(profile)
        pr[kn.P_SLOPE : kn.P_SLOPE + 3 * len(profile)] = [v for row in profile for v in row]

    def tether_points(self, i: int) -> list[tuple[float, float]]:
        """Tether ``i``'s polyline from winch to rappeller (m)."""
        px, py = self.pos
        ax, ay = self.anchor_pos[i]
        return self.paths[i].points(ax, ay, px, py)

    def path_length(self, i: int) -> float:
        px, py = self.pos
        ax, ay = self.anchor_pos[i]
        return self.paths[i].length(ax, ay, px, py)

    def stiffness(self, i: int) -> float:
        """Stiffness ``k = EA / max(L, min_length)`` (N/m) of tether ``i`` at its length."""
        t = self.scenario.tether
        return t.ea / max(self.length[i], t.min_length)

    def _static_length(self, d: float, f: float, broken: bool) -> float:
        """Paid-out length that holds the start position in static equilibrium (no wheel help):
        of a tether whose path is ``d`` m long and whose static tension is ``f``."""
        if broken:
            return d
        t = self.scenario.tether
        length = d / (1.0 + f / t.ea)
        if length < t.min_length:
            length = d - f * t.min_length / t.ea
        return length

    def static_tensions(self) -> tuple[float, float]:
        """Tensions that balance down-slope gravity at the current position (paper section 3.3).

        Solves ``F_L e_L + F_R e_R = -(m g sin alpha, 0)`` for unit vectors toward the supports;
        below the anchors' midpoint it is ``m g sin(alpha) / (2 cos(phi))`` in each tether.
        """
        px, py = self.pos
        g = self.scenario.rappeller.mass * self.scenario.gravity * self.slope_at(px)[0]
        (e0x, e0y), (e1x, e1y) = (self._unit_to_support(i, px, py) for i in (0, 1))
        det = e0x * e1y - e0y * e1x
        if abs(det) < 1e-12:
            return (math.inf, math.inf)
        f0 = (-g * e1y) / det
        f1 = (g * e0y) / det
        return (max(f0, 0.0), max(f1, 0.0))

    def _unit_to_support(self, i: int, px: float, py: float) -> tuple[float, float]:
        ax, ay = self.anchor_pos[i]
        sx, sy = self.paths[i].support(ax, ay)
        dx, dy = sx - px, sy - py
        d = norm(dx, dy) or 1e-12
        return dx / d, dy / d

    # ----------------------------------------------------------------- stepping
    def step(
        self, drive_x: float, drive_y: float, winch_l: float, winch_r: float,
        anchor_lx: float, anchor_ly: float, anchor_rx: float, anchor_ry: float,
    ) -> None:  # fmt: skip
        """Advance one control step (0.1 s) under physical commands.

        ``drive_*``: desired rappeller velocity (m/s); ``winch_*``: desired payout speed (m/s,
        positive pays out); ``anchor_*``: desired anchor velocities (m/s). Commands beyond the
        limits are limited here, as the robots' low-level controllers would.

        A step in which a slack line may go taut (a snatch) runs ``snatch_substeps`` substeps
        instead of ``substeps``, as do the steps while the line rings after one, so that the
        peak tension (and whether the line parts) does not depend on the substep count.
        """
        self.command(drive_x, drive_y, winch_l, winch_r, anchor_lx, anchor_ly, anchor_rx, anchor_ry)
        self.step_commanded()

    def step_commanded(self) -> None:
        """:meth:`step` once the step's commands are in the parameter row (:meth:`command`, or
        an env's compiled write, :func:`cliffbot_env.envs.actions.command_rows`)."""
        state, params, counts = self._rows
        if self._start():
            begin(state, params, counts)
            kn.prepare(state, params, counts)
            self.contact_substeps(int(counts[0]))
            kn.finish(state, params, counts)
        else:  # the same four compiled functions in one call
            free_step(state, params, counts)
        self.end_step()

    def begin_step(self) -> tuple[int, bool]:
        """The start of a step's parts run one by one (tests and scripts that check them):
        :meth:`write_bumps` and :meth:`contact_next`, then :func:`cliffbot_env.sim.begin.begin`
        on the sim's rows (this step's substep count, steering, slope and bump forces); returns
        the substep count and whether pymunk must resolve contacts. Then
        :func:`kernel.prepare` derives the rest of the step's constants, :func:`kernel.advance`
        (with ``free``) or :meth:`contact_substeps` runs the substeps, :func:`kernel.finish`
        reads the load cells and :meth:`end_step` the wraps: :meth:`step_commanded` (away from
        rocks, in one call: :func:`cliffbot_env.sim.free_step.free_step`); a batched env runs
        each of the compiled functions over all its teams."""
        contact = self._start()
        state, params, counts = self._rows
        begin(state, params, counts)
        return int(counts[0]), contact

    def _start(self) -> bool:
        """The Python start of a step (before :func:`cliffbot_env.sim.begin.begin`, which moves
        nothing that it reads): the bump force, one substep asked for (``begin`` writes the
        count), and :meth:`contact_next`."""
        self.write_bumps()
        self._rows[2][0] = 1
        return self.contact_next()

    def command(
        self, drive_x: float, drive_y: float, winch_l: float, winch_r: float,
        anchor_lx: float, anchor_ly: float, anchor_rx: float, anchor_ry: float,
    ) -> None:  # fmt: skip
        """Write the step's physical commands into the parameter row (then
        :meth:`step_commanded`)."""
        pr = self._pr
        pr[kn.P_DRIVE_X], pr[kn.P_DRIVE_Y] = drive_x, drive_y
        pr[kn.P_WINCH_L : kn.P_H] = (winch_l, winch_r, anchor_lx, anchor_ly, anchor_rx, anchor_ry)

    @property
    def has_bumps(self) -> bool:
        """Whether the face has bumps (without, :meth:`write_bumps` writes nothing: the
        batched env calls it only for the sims with bumps)."""
        return self._has_bumps

    def write_bumps(self) -> None:
        """On a bumpy face, the bump force at the rappeller into the parameter row, for
        :func:`cliffbot_env.sim.begin.begin`."""
        if self._has_bumps:
            pr = self._pr
            pr[kn.P_BUMP_X], pr[kn.P_BUMP_Y] = self._bumps.force_per_load(*self.pos)

    @property
    def has_rocks(self) -> bool:
        """Whether the face has rocks (without, :meth:`contact_next` is never true: the batched
        env asks only the sims with rocks)."""
        return bool(self._vertices)

    def contact_next(self) -> bool:
        """Whether pymunk must resolve contacts in this step (a rock within reach; the body
        brought up to date then), and the positions the wraps start from."""
        if not self._vertices:
            self._body_stale = True  # no contact: the body (if built) lags
            return False
        radius = self._scenario.rappeller.radius
        contact = contact_possible(self._st, self._box_rows, radius, self._before)
        if contact and self._body_stale:
            self.sync_body()
        self._body_stale = not contact
        return contact

    def contact_substeps(self, n: int) -> None:
        """Run the ``n`` substeps of the sim's rows with chipmunk (pymunk's C library)
        integrating the rappeller and resolving its contacts; the kernel uses chipmunk's body
        fields and step directly (cliffbot_env.sim.chipmunk)."""
        space, body = self._world or self._build_world()
        kn.contact_advance(
            self._st, self._pr, n, chipmunk.body_address(body), chipmunk.OFFSETS,
            chipmunk.space_address(space), chipmunk.SPACE_STEP,
        )  # fmt: skip

    def end_step(self) -> None:
        """The last part of :meth:`step`: the tether wraps (on a face with rocks; the batched
        env calls it only for those)."""
        if self._vertices:
            self._update_wraps()

    def _set_constants(self) -> None:
        """The parameter columns the scenario fixes for the episode (again if ``scenario`` is
        replaced)."""
        s = self._scenario
        r, t, a = s.rappeller, s.tether, s.anchor
        self._has_bumps = bool(s.bumps)
        traction = self._traction
        self._pr[kn.P_MOTOR : kn.P_TETHER] = (
            r.motor_force, r.brake_force, r.mass, 1.0 / r.mass, self._lmin, t.max_length,
            self._winch_force, traction, traction * traction, a.mass, self.fixed_anchors,
            self._ea, self._bz, t.breaking_force,
            t.winch_speed, t.winch_accel * CONTROL_DT, a.max_speed, a.accel * CONTROL_DT,
        )  # fmt: skip
        self._pr[kn.P_SUBSTEPS : kn.P_NSLOPE] = (
            self.n_sub, s.snatch_substeps, self._turn, r.max_speed,
            self._mg, s.gravity, t.winch_accel + a.accel, self._has_bumps,
            r.traction_mu, r.lateral_mu, r.rolling_mu,
        )  # fmt: skip

    @property
    def winch_energy(self) -> float:
        """J of work done by the winch motors reeling in under tension (motoring)."""
        return float(self._st[kn.S_MOTORING])

    @property
    def winch_braking_energy(self) -> float:
        """J absorbed by the winches paying out under tension (braking), e.g. in a descent."""
        return float(self._st[kn.S_BRAKING])

    def set_tether_lengths(self, left: float, right: float) -> None:
        """Set the paid-out lengths (m), the winches stopped: tensions follow from the stretch
        (e.g. to start a rest test off equilibrium, or on slack lines)."""
        self.length = [float(left), float(right)]
        st = self._st
        for i, t in ((0, _T0), (1, _T1)):
            stretch = self.path_length(i) - self.length[i]
            tension = 0.0 if self.broken[i] else max(0.0, self.stiffness(i) * stretch)
            st[t + kn.T_STRETCH], st[t + kn.T_SPEED] = stretch, 0.0
            st[t + kn.T_TENSION] = st[t + kn.T_FORCE] = tension
        st[kn.S_FX] = st[kn.S_FY] = 0.0

    @property
    def space(self) -> pymunk.Space:
        """pymunk's world: the rappeller's body, then the rocks (:meth:`body`)."""
        return (self._world or self._build_world())[0]

    @property
    def body(self) -> pymunk.Body:
        """The rappeller's pymunk body, which integrates it and resolves its contacts in the
        steps near a rock. pymunk's world is built when first needed (on a face without
        rocks, never: it cost a third of a reset), at ``pos`` and ``vel`` then."""
        return (self._world or self._build_world())[1]

    def _build_world(self) -> tuple[pymunk.Space, pymunk.Body]:
        r = self._scenario.rappeller
        space = pymunk.Space()
        space.collision_slop = 0.002
        body = pymunk.Body(r.mass, float("inf"))
        body.position, body.velocity = self.pos, self.vel
        space.add(body, pymunk.Circle(body, r.radius))
        for *_, a, b in self._boxes:
            space.add(pymunk.Poly(space.static_body, self._vertices[a:b]))
        self._world = (space, body)
        return self._world

    def sync_body(self) -> None:
        """Write ``pos`` and ``vel`` to the pymunk body (stale while no contact is possible)."""
        self.body.position = self.pos
        self.body.velocity = self.vel
        self._body_stale = False

    def _ends(self) -> tuple:
        """``(px, py, vx, vy, left anchor, right anchor)`` from one read of the state row."""
        st, a, b = self._st.tolist(), _T0 + kn.T_AX, _T1 + kn.T_AX
        return (st[kn.S_PX], st[kn.S_PY], st[kn.S_VX], st[kn.S_VY], st[a : a + 2], st[b : b + 2])

    def _update_wraps(self) -> None:
        p0, p1 = self.paths
        if not (p0.corners or p1.corners) and sweeps_clear(self._st, self._box_rows, self._before):
            return  # straight lines, and every sweep's box misses every rock's box
        nx, ny, _, _, a0, a1 = self._ends()
        ox, oy, o0x, o0y, o1x, o1y = self._before.tolist()
        old, new = (ox, oy), (nx, ny)
        p0.update((o0x, o0y), tuple(a0), old, new, self._vertices, self._boxes)
        p1.update((o1x, o1y), tuple(a1), old, new, self._vertices, self._boxes)
        self._write_paths()

    # ----------------------------------------------------------------- state queries
    def in_unsafe_region(self) -> bool:
        if not self._unsafe:
            return False
        px, py = self.pos
        return any(point_in_polygon(px, py, poly) for poly in self._unsafe)

    def left_workspace(self) -> bool:
        """The rappeller climbed back over the edge or left the mapped face."""
        s = self.scenario
        px, py = self.pos
        return px < 0.0 or px > s.length + s.margin or not -s.margin <= py <= s.width + s.margin

    def is_finite(self) -> bool:
        (px, py), (vx, vy) = self.pos, self.vel
        t0, t1 = self.tension
        return math.isfinite(px + py + vx + vy + t0 + t1 + self.length[0] + self.length[1])

    # ----------------------------------------------------------------- public access for analyses
    def set_velocity(self, vx: float, vy: float) -> None:
        """Set the rappeller's velocity (m/s), e.g. to push it; the pymunk body follows."""
        self.vel = (float(vx), float(vy))
        self.body.velocity = self.vel
