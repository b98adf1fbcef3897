"""Scenarios: validated, frozen descriptions of one cliff, one team and one task.

A :class:`Scenario` holds everything a simulation needs (geometry, slope profile, rocks, bumps,
unsafe regions, masses, gravity, limits, sensor noise, waypoints, the team radio) plus optional
randomisation ranges. It can be given as a preset name, a dict, a dataclass or a YAML file path; see
:func:`make_scenario`. Every field is checked at construction, and an unknown key or an
out-of-range value is rejected with one line naming the field (and the closest valid name).

Frame (docs/design.md, docs/physics.md): the cliff surface unrolled into a plane, ``x`` down
the slope (m), ``y`` across (m); the cliff edge is ``x = 0``; the anchors stand on the plateau
at ``x < 0``.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import os
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

Point = tuple[float, float]
Range = tuple[float, float]

GRAVITY = {"earth": 9.81, "mars": 3.71, "moon": 1.62}


class ScenarioError(ValueError):
    """A scenario is invalid; the message names the field."""


_RANGES: dict[type, tuple[tuple[str, Any, Any, str], ...]] = {}


def _ranges(cls: type) -> tuple[tuple[str, Any, Any, str], ...]:
    """Each field of a dataclass with its documented range, ``(name, lo, hi, doc)`` (read
    once per class: every scenario a reset draws is checked)."""
    ranges = _RANGES.get(cls)
    if ranges is None:
        ranges = _RANGES[cls] = tuple(
            (f.name, f.metadata.get("lo"), f.metadata.get("hi"), f.metadata.get("doc", ""))
            for f in dataclasses.fields(cls)
        )
    return ranges


def _validate(obj: Any, where: str) -> None:
    for field_name, lo, hi, doc in _ranges(type(obj)):
        v = getattr(obj, field_name)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            continue
        if not math.isfinite(v):
            raise ScenarioError(f"{where}.{field_name} must be finite, got {v}")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise ScenarioError(f"{where}.{field_name}={v} is out of range [{lo}, {hi}] ({doc})")
    check = getattr(obj, "_check", None)
    if check is not None:
        check(where)


class _Checked:
    """Frozen dataclasses whose numeric fields are range-checked on construction."""

    def __post_init__(self) -> None:
        _validate(self, type(self).__name__.lower())


def _rng(lo: float | None = None, hi: float | None = None, doc: str = "") -> dict:
    return {"lo": lo, "hi": hi, "doc": doc}


def _f(default: Any, lo: float | None = None, hi: float | None = None, doc: str = "") -> Any:
    """A dataclass field with a documented valid range."""
    if isinstance(default, (list, dict, tuple)) and not isinstance(default, tuple):
        raise TypeError("use tuples for defaults")
    return field(default=default, metadata=_rng(lo, hi, doc))


@dataclass(frozen=True)
class Noise(_Checked):
    """Noise model of one sensor channel, applied as ``reading = truth + bias + e``.

    ``e`` is gaussian (``std``) plus uniform in ``uniform`` (drawn anew each reading: the paper's
    ``0 <= dphi_L <= 10 deg`` is ``uniform=(0, 0.1745)``). With probability ``dropout`` a reading
    is lost and the sensor repeats its last value. Units are the sensor's (rad, m, m/s, N).
    """

    std: float = _f(0.0, 0.0, None, "gaussian standard deviation")
    bias: float = _f(0.0, None, None, "constant offset")
    uniform: Range = _f((0.0, 0.0), None, None, "uniform offset range (lo, hi), per reading")
    dropout: float = _f(0.0, 0.0, 1.0, "probability that a reading is lost")

    def _check(self, where: str) -> None:
        lo, hi = self.uniform
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
            raise ScenarioError(
                f"{where}.uniform must be finite (lo, hi) with lo <= hi, got {lo, hi}"
            )


@dataclass(frozen=True)
class Rock:
    """A static convex polygon on the face (m). The rappeller collides; tethers wrap its corners."""

    vertices: tuple[Point, ...] = ()


@dataclass(frozen=True)
class Bump(_Checked):
    """A low trapezoidal ridge that resists the wheels while crossed (paper section 7, Fig. 14).

    ``center`` is the middle of the ridge, ``angle_deg`` the ridge's direction (0: along x, so it
    is crossed by motion across the cliff; 90: along y, crossed by vertical motion).
    """

    center: Point = (0.5, 0.5)
    angle_deg: float = _f(90.0, -180.0, 180.0, "direction of the ridge line")
    length: float = _f(1.0, 0.0, 100.0, "ridge length (m)")
    height: float = _f(0.08, 0.0, 1.0, "height (m); the paper's is 40% of the wheel diameter")
    face_deg: float = _f(60.0, 1.0, 89.0, "angle of the faces to the base")
    top: float = _f(0.04, 0.0, 1.0, "width of the flat top (m)")


@dataclass(frozen=True)
class Region:
    """An unsafe region (convex polygon, m) the rappeller must not enter (a priori map)."""

    vertices: tuple[Point, ...] = ()


@dataclass(frozen=True)
class Rappeller(_Checked):
    """The rappeller: a non-rotating point mass on steerable, speed-controlled wheels."""

    mass: float = _f(10.0, 0.1, 1000.0, "kg")
    radius: float = _f(0.1, 0.01, 2.0, "collision radius (m)")
    wheel_diameter: float = _f(0.2, 0.01, 2.0, "m")
    traction_mu: float = _f(0.5, 0.0, 2.0, "traction coefficient along the wheel heading")
    lateral_mu: float = _f(0.6, 0.0, 2.0, "transverse coefficient across the wheel heading")
    rolling_mu: float = _f(0.02, 0.0, 1.0, "Coulomb rolling resistance coefficient")
    max_speed: float = _f(0.1, 0.001, 2.0, "drive speed limit (m/s)")
    motor_force: float = _f(20.0, 0.0, 1e5, "drive force limit of the motors (N)")
    brake_force: float = _f(
        200.0, 0.0, 1e5, "holding/braking force of the wheels (N), when braked or overspeeding"
    )
    steer_rate: float = _f(3.0, 0.01, 100.0, "steering rate limit (rad/s)")


@dataclass(frozen=True)
class Tether(_Checked):
    """Both tethers and their winches (the same for left and right)."""

    ea: float = _f(2.0e4, 1.0, 1e9, "axial stiffness EA (N); k = EA / L")
    min_length: float = _f(0.3, 0.01, 100.0, "below this length k stays at EA/min_length (m)")
    damping_ratio: float = _f(0.5, 0.0, 5.0, "damping ratio of the line with the rappeller's mass")
    f_max: float = _f(200.0, 1.0, 1e6, "safe working tension, the singularity limit (N)")
    breaking_force: float = _f(500.0, 1.0, 1e7, "the line parts above this tension (N)")
    winch_speed: float = _f(0.2, 0.001, 10.0, "winch speed limit (m/s)")
    winch_accel: float = _f(1.0, 0.001, 100.0, "winch acceleration limit (m/s^2)")
    max_length: float = _f(60.0, 0.1, 1000.0, "tether on the drum (m): payout stops there")
    winch_force: float = _f(
        250.0, 0.0, 1e7, "rated pull (N): a winch cannot reel in against more tension"
    )


@dataclass(frozen=True)
class Anchor(_Checked):
    """Both anchor robots: mobile, with finite ground traction on the flat plateau."""

    mass: float = _f(60.0, 0.1, 1e5, "kg")
    traction_mu: float = _f(0.5, 0.0, 5.0, "ground traction coefficient (traction = mu M g)")
    max_speed: float = _f(0.1, 0.0, 5.0, "m/s; 0 for fixed winches (the lab)")
    accel: float = _f(0.5, 0.001, 100.0, "acceleration limit (m/s^2)")


@dataclass(frozen=True)
class RadioLink(_Checked):
    """The team radio of the PettingZoo env (paper section 4.1, *Communicate*).

    The defaults are the paper's clean 10 Hz link. ``CliffDescent-v0`` is the team with a
    perfect radio and ignores these; :class:`~cliffbot_env.envs.team.CliffDescentTeamEnv` runs
    them through :class:`cliffbot_env.radio.RadioConfig` (the model: broadcasts every
    ``round(10 / rate_hz)`` cycles, delivered ``ceil(latency_s / 0.1)`` cycles after sending,
    each sender-receiver link lost with probability ``dropout``).
    """

    rate_hz: float = _f(10.0, 0.01, 10.0, "broadcast rate (Hz), one reading per 0.1 s cycle")
    latency_s: float = _f(0.0, 0.0, 60.0, "delay of every message (s)")
    dropout: float = _f(0.0, 0.0, 1.0, "probability that a message is lost, per link")

    def __post_init__(self) -> None:
        _validate(self, "radio")


#: The bounds (low, high) every range of :class:`Randomization` must keep inside.
RANGE_LIMITS: dict[str, tuple[float, float]] = {
    "slope_deg": (1.0, 90.0), "width": (0.1, 100.0), "start_x": (0.0, 1000.0),
    "start_y_frac": (0.0, 1.0), "waypoint_x": (0.0, 1000.0),
    "waypoint_y_frac": (0.0, 1.0), "traction_mu": (0.0, 2.0), "phi_bias_deg": (-90.0, 90.0),
    "slope_break_x": (0.01, 1000.0), "slope_break_deg": (-89.0, 89.0),
    "slope_limits_deg": (1.0, 90.0), "rock_size": (0.01, 10.0), "rock_x": (0.0, 1000.0),
    "rock_y_frac": (0.0, 1.0), "bump_height": (0.0, 1.0), "bump_length": (0.0, 100.0),
    "rappeller_mass": (0.1, 1000.0), "motor_force": (0.0, 1e5),
    "anchor_mass": (0.1, 1e5), "anchor_mu": (0.0, 5.0), "anchor_setback": (0.0, 50.0),
    "angle_noise_std_deg": (0.0, 90.0), "angle_dropout": (0.0, 1.0),
    "tension_noise_std": (0.0, 1e4), "rock_corners": (3, 16),
    "radio_latency_s": (0.0, 60.0), "radio_dropout": (0.0, 1.0),
}  # fmt: skip
MAX_SLOPE_SEGMENTS = 31  # segments of a slope profile (the kernel's parameter row holds them)
#: The largest count of each counted field (the smallest is 1 for waypoints, else 0).
COUNT_LIMITS = {"waypoints": 20, "slope_breaks": 10, "rocks": 30, "bumps": 10}


@dataclass(frozen=True)
class Randomization:
    """Ranges sampled on every reset (``None``: keep the scenario's value).

    Ranges are ``(low, high)``, drawn uniformly; counts are ``n`` or ``(low, high)``, drawn
    uniformly among the integers. What each field draws (see :mod:`cliffbot_env.randomize` for
    how: :func:`~cliffbot_env.randomize.sample`):

    * ``slope_deg`` shifts every segment of the profile; ``slope_breaks`` adds that many breaks
      at ``slope_break_x`` (m), each changing the angle by ``slope_break_deg`` (+ steeper: a
      convex break, - flatter: a concave one), every angle kept in ``slope_limits_deg``.
    * ``rocks`` irregular convex rocks (``rock_corners`` corners on a random ellipse whose
      larger half axis is ``rock_size`` m) centred in ``rock_x`` x ``rock_y_frac`` (of the
      width); ``bumps`` ridges of ``bump_height`` and ``bump_length`` in the same region at
      any angle. Both keep clear of the start and the waypoints, rocks also of each other and
      of the straight lines from the winches to the start (every episode starts unwrapped).
    * ``rappeller_mass`` (kg), ``motor_force`` (N), ``traction_mu``; ``anchor_mass`` (kg),
      ``anchor_mu`` and ``anchor_setback`` (m behind the edge: ``anchor_x = -setback``);
      ``gravity`` one of a list (names ``earth``, ``mars``, ``moon`` or m/s^2).
    * the four tether-angle sensors (``phi_*``): ``phi_bias_deg`` a constant bias,
      ``angle_noise_std_deg`` a gaussian std, ``angle_dropout`` a dropout probability, each drawn
      per channel; ``tension_noise_std`` (N) per load cell.
    * the team radio (:class:`RadioLink`, the PettingZoo env's): ``radio_latency_s`` (s) and
      ``radio_dropout`` (probability per link), drawn last.
    """

    slope_deg: Range | None = None
    width: Range | None = None
    start_x: Range | None = None
    start_y_frac: Range | None = None
    waypoints: int | tuple[int, int] | None = None
    waypoint_x: Range = (0.5, 4.0)
    waypoint_y_frac: Range = (0.2, 0.8)
    traction_mu: Range | None = None
    phi_bias_deg: Range | None = None
    slope_breaks: int | tuple[int, int] | None = None
    slope_break_x: Range = (1.0, 4.0)
    slope_break_deg: Range = (-15.0, 15.0)
    slope_limits_deg: Range = (10.0, 85.0)
    rocks: int | tuple[int, int] | None = None
    rock_size: Range = (0.1, 0.3)
    rock_corners: tuple[int, int] = (4, 7)
    rock_x: Range = (1.0, 4.0)
    rock_y_frac: Range = (0.1, 0.9)
    bumps: int | tuple[int, int] | None = None
    bump_height: Range = (0.03, 0.08)
    bump_length: Range = (0.5, 1.5)
    rappeller_mass: Range | None = None
    motor_force: Range | None = None
    anchor_mass: Range | None = None
    anchor_mu: Range | None = None
    anchor_setback: Range | None = None
    gravity: tuple[str | float, ...] | None = None
    angle_noise_std_deg: Range | None = None
    angle_dropout: Range | None = None
    tension_noise_std: Range | None = None
    radio_latency_s: Range | None = None
    radio_dropout: Range | None = None

    def __post_init__(self) -> None:
        for name, (lo, hi) in RANGE_LIMITS.items():
            r = getattr(self, name)
            ok = (
                isinstance(r, tuple)
                and len(r) == 2
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in r)
                and lo <= r[0] <= r[1] <= hi
            )
            if r is not None and not ok:
                raise ScenarioError(
                    f"randomize.{name}={r} must be (low, high) with {lo} <= low <= high <= {hi}"
                )
        if not all(isinstance(v, int) for v in self.rock_corners):
            raise ScenarioError(f"randomize.rock_corners={self.rock_corners} must be integers")
        for name, top in COUNT_LIMITS.items():
            w = getattr(self, name)
            if w is None:
                continue
            n_lo, n_hi = (w, w) if isinstance(w, int) else w
            least = 1 if name == "waypoints" else 0
            if not least <= n_lo <= n_hi <= top:
                raise ScenarioError(
                    f"randomize.{name}={w} must be n or (low, high), {least} <= n <= {top}"
                )
        if self.gravity is not None:
            if not self.gravity:
                raise ScenarioError("randomize.gravity must list at least one gravity")
            for g in self.gravity:
                if isinstance(g, str) and g.lower() not in GRAVITY:
                    raise ScenarioError(
                        f"randomize.gravity: unknown preset {g!r}{_suggest(g.lower(), GRAVITY)}"
                    )
                if not isinstance(g, str) and not 0.01 <= g <= 100.0:
                    raise ScenarioError(f"randomize.gravity={g} is out of range [0.01, 100] m/s^2")


@dataclass(frozen=True)
class Scenario:
    """One cliff, one team, one task. See the module docstring for the frame."""

    name: str = "custom"
    description: str = ""
    figure: str = ""
    gravity: float = _f(GRAVITY["earth"], 0.01, 100.0, "m/s^2 (presets: earth, mars, moon)")
    slope: tuple[tuple[float, float], ...] = _f(
        ((0.0, 60.0),), None, None, "profile ((x_start m, alpha deg), ...) from the edge x = 0"
    )
    width: float = _f(1.0, 0.1, 100.0, "anchor spacing w (m)")
    anchor_x: float = _f(0.0, -50.0, 0.0, "x0 of the anchors' winches at the start (m)")
    length: float = _f(2.5, 0.1, 1000.0, "workspace extent down the slope (m)")
    margin: float = _f(1.0, 0.0, 100.0, "room beside the anchors before 'left_workspace' (m)")
    start: Point = (0.3, 0.5)
    waypoints: tuple[Point, ...] = ((1.0, 0.5),)
    waypoint_tolerance: float = _f(0.05, 0.001, 10.0, "radius that counts as reached (m)")
    time_limit_s: float = _f(60.0, 0.1, 1e5, "episode budget (s) when no max_episode_steps")
    tethered: bool = True
    rappeller: Rappeller = Rappeller()
    tether: Tether = Tether()
    anchor: Anchor = Anchor()
    rocks: tuple[Rock, ...] = ()
    bumps: tuple[Bump, ...] = ()
    unsafe: tuple[Region, ...] = ()
    noise: tuple[tuple[str, Noise], ...] = ()
    radio: RadioLink = RadioLink()
    randomize: Randomization | None = None
    substeps: int = _f(
        5, 1, 1000, "least physics substeps per 0.1 s step (more where the lines are stiff)"
    )
    snatch_substeps: int = _f(
        250, 0, 10000, "substeps of a control step in which a slack line can go taut (0: off)"
    )

    def __post_init__(self) -> None:
        _validate(self, self.name if self.name != "custom" else "scenario")

    def _check(self, where: str) -> None:
        _validate_scenario(self, where)

    @property
    def max_steps(self) -> int:
        """The episode budget in control steps: ``time_limit_s`` at 10 Hz (600 for 60 s)."""
        from cliffbot_env.sim import CONTROL_DT  # the sim imports this module

        return round(self.time_limit_s / CONTROL_DT)

    def slope_at(self, x: float) -> float:
        """Slope alpha (rad) at down-slope coordinate ``x`` (0 on the plateau, ``x < 0``)."""
        alpha = 0.0
        for x0, deg in self.slope:
            if x >= x0:
                alpha = deg
        return math.radians(alpha) if x >= 0.0 else 0.0

    def noise_for(self, sensor: str) -> Noise:
        """The noise model of a sensor channel (no noise when not listed)."""
        return self.noise_models((sensor,))[0]

    def noise_models(self, sensors: tuple[str, ...]) -> list[Noise]:
        """The noise models of several sensor channels (:meth:`noise_for` of each)."""
        noise = dict(self.noise)
        return [noise.get(name, _NO_NOISE) for name in sensors]


_NO_NOISE = Noise()


def _validate_scenario(s: Scenario, where: str) -> None:
    if not s.slope or s.slope[0][0] != 0.0:
        raise ScenarioError(f"{where}.slope must start at x = 0, got {s.slope}")
    if len(s.slope) > MAX_SLOPE_SEGMENTS:
        raise ScenarioError(
            f"{where}.slope has {len(s.slope)} segments, at most {MAX_SLOPE_SEGMENTS} allowed"
        )
    xs = [x for x, _ in s.slope]
    if xs != sorted(xs) or len(set(xs)) != len(xs):
        raise ScenarioError(f"{where}.slope x_start values must increase, got {xs}")
    for _, deg in s.slope:
        if not 0.0 < deg <= 90.0:
            raise ScenarioError(f"{where}.slope angles must be in (0, 90] deg, got {deg}")
    if not s.waypoints:
        raise ScenarioError(f"{where}.waypoints must hold at least one point")
    for label, (x, y) in [("start", s.start)] + [("waypoints", p) for p in s.waypoints]:
        if not (0.0 <= x <= s.length and 0.0 <= y <= s.width):
            raise ScenarioError(
                f"{where}.{label} point ({x}, {y}) is outside the workspace "
                f"0 <= x <= length={s.length}, 0 <= y <= width={s.width}"
            )
    if s.start[0] < s.rappeller.radius:
        raise ScenarioError(f"{where}.start x={s.start[0]} must be below the edge by the radius")
    for side, y in (("left", 0.0), ("right", s.width)):
        reach = math.dist((s.anchor_x, y), s.start)
        if s.tethered and reach > s.tether.max_length:
            raise ScenarioError(
                f"{where}.start is {reach:.2f} m from the {side} winch, beyond the "
                f"{s.tether.max_length} m on its drum (tether.max_length)"
            )
    if s.tether.breaking_force <= s.tether.f_max:
        raise ScenarioError(f"{where}.tether.breaking_force must exceed tether.f_max")
    r = s.randomize
    if r is not None and r.anchor_setback is not None and r.anchor_setback[1] > -s.anchor_x:
        raise ScenarioError(
            f"{where}.randomize.anchor_setback={r.anchor_setback} reaches beyond anchor_x="
            f"{s.anchor_x}: set anchor_x to -{r.anchor_setback[1]} (the observation bounds)"
        )
    for i, poly in enumerate(s.rocks + s.unsafe):
        if len(poly.vertices) < 3:
            raise ScenarioError(f"{where}: rock/unsafe polygon {i} needs at least 3 vertices")
        if not all(math.isfinite(c) for v in poly.vertices for c in v):
            raise ScenarioError(f"{where}: rock/unsafe polygon {i} has a vertex that is not finite")
    for i, region in enumerate(s.unsafe):
        if _inside_hull(s.start, region.vertices):
            raise ScenarioError(f"{where}.unsafe[{i}] covers the start {s.start}")
    for name, _ in s.noise:
        if name not in SENSOR_NAMES:
            raise ScenarioError(
                f"{where}.noise: unknown sensor {name!r}{_suggest(name, SENSOR_NAMES)}"
            )


def _inside_hull(p: Point, vertices: tuple[Point, ...]) -> bool:
    """Whether ``p`` is inside the region as the simulation tests it (its convex hull)."""
    from cliffbot_env.sim.terrain import convex_hull, point_in_polygon  # the sim imports us

    return point_in_polygon(p[0], p[1], convex_hull(vertices))


# Sensor channel names, in observation order (see cliffbot_env.sensors for units).
SENSOR_NAMES = (
    "phi_anchor_l", "beta_anchor_l", "phi_rappeller_l", "beta_rappeller_l",
    "length_l", "winch_speed_l", "tension_l",
    "phi_anchor_r", "beta_anchor_r", "phi_rappeller_r", "beta_rappeller_r",
    "length_r", "winch_speed_r", "tension_r",
    "wheel_speed", "steer_cos", "steer_sin", "inclinometer",
    "anchor_l_x", "anchor_l_y", "anchor_r_x", "anchor_r_y",
)  # fmt: skip


def _suggest(name: str, valid: typing.Iterable[str]) -> str:
    close = difflib.get_close_matches(name, list(valid), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _build(cls: type, data: Any, where: str) -> Any:
    """Build dataclass ``cls`` from nested plain data, rejecting unknown keys."""
    if dataclasses.is_dataclass(data) and isinstance(data, cls):
        return data
    if not isinstance(data, Mapping):
        raise ScenarioError(f"{where} must be a mapping of {cls.__name__} fields, got {data!r}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for key, value in data.items():
        if key not in fields:
            raise ScenarioError(f"{where}: unknown key {key!r}{_suggest(str(key), fields)}")
        kwargs[key] = _convert(hints[key], value, f"{where}.{key}")
    try:
        return cls(**kwargs)
    except TypeError as e:
        raise ScenarioError(f"{where}: {e}") from None


_NESTED = {Rappeller, Tether, Anchor, Randomization, Noise, Rock, Bump, Region, RadioLink}


def _convert(hint: Any, value: Any, where: str) -> Any:
    """Convert YAML-ish data (lists, dicts) to the typed, hashable form of a field."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint in _NESTED:
        return _build(hint, value, where)
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        if value is None and type(None) in args:
            return None
        inner = [a for a in args if a is not type(None)]
        last: Exception | None = None
        for a in inner:
            try:
                return _convert(a, value, where)
            except ScenarioError as e:
                last = e
        raise last or ScenarioError(f"{where}: invalid value {value!r}")
    if hint is bool:
        if not isinstance(value, bool):
            raise ScenarioError(f"{where} must be true or false, got {value!r}")
        return value
    if hint in (int, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ScenarioError(f"{where} must be a number, got {value!r}")
        if hint is int and int(value) != value:
            raise ScenarioError(f"{where} must be an integer, got {value!r}")
        return hint(value)
    if hint is str:
        if not isinstance(value, str):
            raise ScenarioError(f"{where} must be a string, got {value!r}")
        return value
    if origin is tuple:
        if isinstance(value, Mapping) and args and typing.get_origin(args[0]) is tuple:
            value = list(value.items())  # {"sensor": Noise} -> (("sensor", Noise), ...)
        if not isinstance(value, (list, tuple)):
            raise ScenarioError(f"{where} must be a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, f"{where}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ScenarioError(f"{where} must have {len(args)} items, got {value!r}")
        return tuple(_convert(a, v, f"{where}[{i}]") for i, (a, v) in enumerate(zip(args, value)))
    return value


def scenario_from_dict(data: Mapping[str, Any], base: Scenario | None = None) -> Scenario:
    """Build a scenario from plain data; ``base`` (a preset) supplies the missing fields.

    Nested sections (``rappeller``, ``tether``, ``anchor``, ``radio``, ``randomize``) given as
    dicts override only the keys they name.
    """
    data = dict(data)
    if "preset" in data:
        base = get_preset(str(data.pop("preset")))
    if base is not None:
        merged: dict[str, Any] = {}
        for key, value in data.items():
            current = getattr(base, key, None)
            if dataclasses.is_dataclass(current) and isinstance(value, Mapping):
                sub = {f.name: getattr(current, f.name) for f in dataclasses.fields(current)}
                for k in value:
                    if k not in sub:
                        raise ScenarioError(f"{key}: unknown key {k!r}{_suggest(str(k), sub)}")
                value = {**sub, **value}
            merged[key] = value
        data = {f.name: getattr(base, f.name) for f in dataclasses.fields(Scenario)} | merged
    if isinstance(data.get("gravity"), str):
        g = data["gravity"].lower()
        if g not in GRAVITY:
            raise ScenarioError(f"gravity: unknown preset {g!r}{_suggest(g, GRAVITY)}")
        data["gravity"] = GRAVITY[g]
    return _build(Scenario, data, "scenario")


def make_scenario(spec: str | Mapping[str, Any] | Scenario | os.PathLike | None = None) -> Scenario:
    """Resolve a scenario from a preset name, a family name (:mod:`cliffbot_env.families`), a
    dict, a :class:`Scenario` or a YAML file path.

    >>> make_scenario("lab_triangle_60").slope
    ((0.0, 60.0),)
    """
    if spec is None:
        return get_preset("default")
    if isinstance(spec, Scenario):
        return spec
    if isinstance(spec, Mapping):
        return scenario_from_dict(spec)
    if not isinstance(spec, (str, os.PathLike)):
        raise ScenarioError(
            f"a scenario is a preset name, a YAML path, a dict or a Scenario, not "
            f"{type(spec).__name__}"
        )
    path = os.fspath(spec)
    if not isinstance(path, str):
        raise ScenarioError(f"a scenario path must be text, not {type(path).__name__}")
    if path.endswith((".yaml", ".yml")) or os.sep in path:
        return _load_yaml(path)
    from cliffbot_env import families  # imports this module
    from cliffbot_env.presets import PRESETS

    if path not in PRESETS and path in families.names():
        return families.family(path)
    if path not in PRESETS:
        known = [*PRESETS, *families.names()]
        raise ScenarioError(f"unknown scenario {path!r}{_suggest(path, known)}")
    return get_preset(path)


def _load_yaml(path: str) -> Scenario:
    from cliffbot_env.safe_yaml import YamlError, read_file

    try:
        data = read_file(path, "scenario file")
    except YamlError as e:
        raise ScenarioError(str(e)) from None
    if not isinstance(data, Mapping):
        raise ScenarioError(f"scenario file {path!r} must hold a mapping of scenario fields")
    try:
        return scenario_from_dict(data)
    except ScenarioError as e:
        raise ScenarioError(f"{path}: {e}") from None


def get_preset(name: str) -> Scenario:
    """A named preset (see :mod:`cliffbot_env.presets`)."""
    from cliffbot_env.presets import PRESETS

    if name not in PRESETS:
        raise ScenarioError(f"unknown scenario {name!r}{_suggest(name, PRESETS)}")
    return PRESETS[name]()
