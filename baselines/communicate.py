"""Communicate (paper section 4.1): the state the three robots share by radio at 10 Hz.

"Communicate shares sensor information at a predetermined (10 Hz field and laboratory
experiments) rate between robots so each robot has complete knowledge of the system's state."

Each robot publishes what its own sensors read: an anchor its gimbal angles, winch encoder, load
cell and position (:class:`AnchorReport`); the rappeller its gimbal angles, wheel encoders,
steering angle and inclinometer, plus the mission's current waypoint (:class:`RappellerReport`).
:class:`TeamState` is one radio snapshot of all three. Every behavior is a pure function of a
``TeamState`` (plus its own small memory), so in a decentralised team each robot builds the same
snapshot from the radio, runs the same functions and applies its own part of the command; in the
team form (``CliffDescent-v0``) the snapshot is read straight from the observation vector
(:func:`snapshot`). The control step is the radio period (0.1 s), so the snapshot is fresh on
every step; :class:`Radio` models a slower link by holding the last snapshot between broadcasts.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from cliffbot_env.layout import N_OBS, OBS, OBS_NAMES

RATE_HZ = 10.0  # the paper's radio rate (section 4.1)
# observation indices of each report's fields, in field order
_LEFT = tuple(
    OBS[n]
    for n in (
        "phi_anchor_l",
        "beta_anchor_l",
        "length_l",
        "winch_speed_l",
        "tension_l",
        "anchor_l_x",
        "anchor_l_y",
    )
)
_RIGHT = tuple(
    OBS[n]
    for n in (
        "phi_anchor_r",
        "beta_anchor_r",
        "length_r",
        "winch_speed_r",
        "tension_r",
        "anchor_r_x",
        "anchor_r_y",
    )
)
_RAP = tuple(
    OBS[n]
    for n in (
        "phi_rappeller_l",
        "beta_rappeller_l",
        "phi_rappeller_r",
        "beta_rappeller_r",
        "wheel_speed",
    )
)
_STEER_COS, _STEER_SIN, _SLOPE = OBS["steer_cos"], OBS["steer_sin"], OBS["inclinometer"]
_TASK = (OBS["waypoint_x"], OBS["waypoint_y"], OBS["time_left"])


@dataclass(frozen=True)
class AnchorReport:
    """What one anchor robot measures (observation indices 0-6 / 7-13 and 18-21).

    Attributes:
        phi_anchor: in-plane tether angle at the anchor gimbal (rad), Appendix eq. 16 sense.
        beta_anchor: off-plane tether angle at the anchor gimbal (rad); < 0 means sag (slack).
        length: paid-out tether (m), winch encoder.
        winch_speed: winch payout speed (m/s, + pays out).
        tension: load-cell tension (N).
        x: anchor winch position down the slope (m).
        y: anchor winch position across the slope (m).
    """

    phi_anchor: float
    beta_anchor: float
    length: float
    winch_speed: float
    tension: float
    x: float
    y: float


@dataclass(frozen=True)
class RappellerReport:
    """What the rappeller measures, and the mission's waypoint (indices 2-3, 9-10, 14-17, 22-24).

    Attributes:
        phi_l: left tether's in-plane angle at the rappeller gimbal (rad).
        beta_l: left tether's off-plane angle at the rappeller gimbal (rad).
        phi_r: right tether's in-plane angle at the rappeller gimbal (rad).
        beta_r: right tether's off-plane angle at the rappeller gimbal (rad).
        wheel_speed: wheel-encoder rim speed along the wheel heading (m/s).
        steer: steering angle theta (rad), from its cos and sin channels.
        slope: inclinometer slope alpha (rad).
        goal_x: current waypoint, down the slope (m).
        goal_y: current waypoint, across (m).
        time_left: fraction of the episode budget left (1 at reset).
    """

    phi_l: float
    beta_l: float
    phi_r: float
    beta_r: float
    wheel_speed: float
    steer: float
    slope: float
    goal_x: float
    goal_y: float
    time_left: float

    @property
    def velocity(self) -> tuple[float, float]:
        """Measured rappeller velocity (m/s): encoder speed along the steering angle."""
        return (self.wheel_speed * math.cos(self.steer), self.wheel_speed * math.sin(self.steer))


@dataclass(frozen=True)
class TeamState:
    """One radio snapshot of the whole team.

    Attributes:
        left: the left anchor's report (winch nominally at ``y = 0``).
        right: the right anchor's report (winch nominally at ``y = w``).
        rappeller: the rappeller's report.
    """

    left: AnchorReport
    right: AnchorReport
    rappeller: RappellerReport

    def anchor(self, i: int) -> AnchorReport:
        """Anchor ``i`` (0 left, 1 right)."""
        return self.right if i else self.left

    def phi_rappeller(self, i: int) -> float:
        """Tether ``i``'s angle at the rappeller gimbal (rad)."""
        return self.rappeller.phi_r if i else self.rappeller.phi_l

    @property
    def width(self) -> float:
        """Observed anchor spacing across the slope (m), from the anchors' own positions."""
        return self.right.y - self.left.y


def split_observation(obs: np.ndarray) -> tuple[AnchorReport, AnchorReport, RappellerReport]:
    """Split a ``CliffDescent-v0`` observation (25,) into the three robots' reports.

    Args:
        obs: one observation vector, in the order of the env's observation table.
    """
    o = [float(v) for v in obs]
    if len(o) != N_OBS:
        raise ValueError(f"observation has {len(o)} values, expected {N_OBS}")
    left = AnchorReport(*[o[i] for i in _LEFT])
    right = AnchorReport(*[o[i] for i in _RIGHT])
    phi_l, beta_l, phi_r, beta_r, wheel = (o[i] for i in _RAP)
    goal_x, goal_y, left_t = (o[i] for i in _TASK)
    steer = math.atan2(o[_STEER_SIN], o[_STEER_COS])
    rap = RappellerReport(
        phi_l, beta_l, phi_r, beta_r, wheel, steer, o[_SLOPE], goal_x, goal_y, left_t
    )
    return left, right, rap


def snapshot(obs: np.ndarray) -> TeamState:
    """The team state in one ``CliffDescent-v0`` observation (the team form of Communicate).

    Args:
        obs: one observation vector (25,).
    """
    return TeamState(*split_observation(obs))


def channel_names() -> tuple[str, ...]:
    """The observation's channel names, in order: the sensors, then the task values."""
    return OBS_NAMES


def snapshot_from_channels(values: Mapping[str, float]) -> TeamState:
    """The team state from named channels (e.g. a robot's own sensors plus the radio's).

    The decentralised form's hook: each robot gathers every channel of
    :func:`channel_names` (its own readings and what the radio brought) and builds the same
    snapshot the team form reads from the joint observation.

    Args:
        values: a value for every name of :func:`channel_names`.
    """
    names = channel_names()
    missing = [n for n in names if n not in values]
    if missing:
        raise KeyError(f"missing channels: {', '.join(missing)}")
    return snapshot(np.array([values[n] for n in names], dtype=float))


class Radio:
    """A broadcast link that delivers a fresh snapshot every ``1 / rate_hz`` seconds.

    Between broadcasts the receivers keep the last snapshot. With the env's 0.1 s control step
    and the paper's 10 Hz rate every step is a broadcast.

    Args:
        rate_hz: broadcast rate (Hz); the paper's robots used 10 Hz.
        dt: control step (s).
    """

    def __init__(self, rate_hz: float = RATE_HZ, dt: float = 0.1) -> None:
        self.period = 1.0 / rate_hz
        self.dt = dt
        self._clock = math.inf
        self._last: TeamState | None = None

    def reset(self) -> None:
        """Forget the last snapshot (a new episode)."""
        self._clock, self._last = math.inf, None

    def relay(self, state: TeamState) -> TeamState:
        """The snapshot the team acts on this step, given the robots' current reports.

        Args:
            state: the reports the robots would broadcast now.
        """
        self._clock += self.dt
        if self._last is None or self._clock >= self.period - 1e-9:
            self._last, self._clock = state, 0.0
        return self._last
