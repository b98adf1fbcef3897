"""The task on top of the simulation: waypoints, reward terms, episode end and metrics.

Reward terms (each step, all reported in ``info["reward_terms"]``; weights in :class:`Weights`):

===========  ==================================================================================
term         value
===========  ==================================================================================
progress     ``w * (d_prev - d) / leg``: distance gained toward the current waypoint, per leg
reach        ``w`` when the rappeller comes within ``waypoint_tolerance`` of the waypoint
tension      ``-w * max(0, peak / F_max - 0.8) / 0.2``: peak tension near or past the limit
slack        ``-w`` per slack tether (tension < 0.5 N) on a slope steeper than 30 deg
anchor_slip  ``-w * metres`` the anchors slid against their commands this step
time         ``-w`` every step
failure      ``-w`` once, when the episode ends in failure
===========  ==================================================================================

``final_error_pct`` is the final error over the planned path length, the paper's "% of
distance travelled" (section 7: 3.6 cm over the 50 cm leg is 7.2%).

Success (``info["is_success"]``) is every waypoint reached with no failure: a tether that parts
in the step that reaches the last waypoint makes the episode a failure.
Failures (``info["failure_reason"]``): ``tether_broken``, ``anchor_fell``, ``left_workspace``,
``unsafe_region``, ``unstable`` (non-finite state; never seen, guarded anyway).
All metrics come from ground truth, never from the sensors.

Two info formats (the envs' ``info_format``): ``"dict"`` (the default) is :meth:`Task.metrics`
with ``reward_terms`` (a dict, empty at reset), ``is_success`` and ``failure_reason`` (``None``
or a name); ``"tensor"`` (:func:`tensor_info`) has only numpy scalars (``float64``, ``int64``,
``bool_``) and fixed-shape ``float64`` arrays, the same keys at reset and at every step, for
libraries that stack infos into tensors (TorchRL, Gymnasium vector envs): tuples become arrays,
each reward term its own ``reward/<term>`` (0 at reset), and the failure is ``failure_code``, 0
for none or ``1 + FAILURE_REASONS.index(reason)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from cliffbot_env.geometry import distance, norm
from cliffbot_env.scenario import Scenario
from cliffbot_env.sim import SLACK_TENSION, Sim

SIN_STEEP = math.sin(math.radians(30.0))

FAILURE_REASONS = ("tether_broken", "anchor_fell", "left_workspace", "unsafe_region", "unstable")
"""The failure names; ``failure_code`` is 0 for none, else 1 + the index here."""
INFO_FORMATS = ("dict", "tensor")


@dataclass(frozen=True)
class Weights:
    """Weights of the reward terms (see the module docstring)."""

    progress: float = 5.0
    reach: float = 5.0
    tension: float = 1.0
    slack: float = 0.05
    anchor_slip: float = 20.0
    time: float = 0.01
    failure: float = 20.0


def _seg_distance(px, py, ax, ay, dx, dy, L2) -> float:
    """Distance of ``(px, py)`` from the segment from ``(ax, ay)`` along ``(dx, dy)``
    (``L2 = dx * dx + dy * dy``)."""
    t = 0.0 if L2 == 0.0 else max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / L2))
    return norm(px - ax - t * dx, py - ay - t * dy)


TERM_NAMES = tuple(f.name for f in fields(Weights))
"""The reward terms, in the order of :class:`Weights` and of ``Task.update``'s dict."""


def failure_code(reason: str | None) -> int:
    """0 for no failure, else ``1 + FAILURE_REASONS.index(reason)``."""
    return 0 if reason is None else 1 + FAILURE_REASONS.index(reason)


def tensor_info(
    metrics: dict[str, Any], terms: dict[str, float], success: bool, failure: str | None
) -> dict[str, Any]:
    """The ``"tensor"`` info: numpy scalars and fixed-shape float64 arrays, the same keys always.

    ``metrics`` is :meth:`Task.metrics`; ``terms`` the step's reward terms (empty at reset:
    each ``reward/<term>`` is then 0.0).
    """
    info: dict[str, Any] = {k: _numpy(v) for k, v in metrics.items()}
    for name in TERM_NAMES:
        info[f"reward/{name}"] = np.float64(terms.get(name, 0.0))
    info["is_success"] = np.bool_(success)
    info["failure_code"] = np.int64(failure_code(failure))
    return info


def _numpy(value: Any) -> Any:
    if isinstance(value, tuple):
        return np.asarray(value, np.float64)
    if isinstance(value, bool):
        return np.bool_(value)
    return np.int64(value) if isinstance(value, int) else np.float64(value)


def check_info_format(info_format: str) -> str:
    """``info_format`` itself, or ``ValueError`` naming the accepted ones."""
    if info_format not in INFO_FORMATS:
        raise ValueError(f"info_format={info_format!r} is not one of {INFO_FORMATS}")
    return info_format


class Task:
    """Waypoint-following task, reward and metrics for one episode."""

    def __init__(self, s: Scenario, sim: Sim, weights: Weights = Weights()) -> None:
        self.s, self.sim, self.w = s, sim, weights
        self.index = 0  # current waypoint
        self.path = (tuple(s.start), *s.waypoints)  # the planned path
        self.planned = sum(distance(a, b) for a, b in zip(self.path, self.path[1:]))
        self._set_leg()
        self._d = self._distance()
        self.max_deviation = 0.0
        self.peak_ratio = 0.0
        self.slack_time = 0.0
        self.failure: str | None = None
        self._slip = 0.0

    @property
    def done(self) -> bool:
        """Every waypoint reached (the episode ends; a success only without a failure)."""
        return self.index >= len(self.s.waypoints)

    @property
    def success(self) -> bool:
        """Every waypoint reached and no failure: a failure in the same step wins."""
        return self.done and self.failure is None

    def _set_leg(self) -> None:
        i = min(self.index, len(self.s.waypoints) - 1)
        self.waypoint = self.s.waypoints[i]
        self._segment = (self.path[i], self.path[i + 1])
        self._leg = max(distance(*self._segment), 0.1)
        (ax, ay), (bx, by) = self._segment
        dx, dy = bx - ax, by - ay
        self._line = (ax, ay, dx, dy, dx * dx + dy * dy)  # for _seg_distance

    def _distance(self) -> float:
        return distance(self.sim.pos, self.waypoint)

    def update(self) -> tuple[float, dict[str, float]]:
        """Score the step just simulated; returns the reward and its terms."""
        sim, s, w = self.sim, self.s, self.w
        pos = sim.pos
        d = distance(pos, self.waypoint)
        progress = w.progress * (self._d - d) / self._leg
        deviation = _seg_distance(*pos, *self._line)
        if deviation > self.max_deviation:
            self.max_deviation = deviation
        reach = 0.0
        if d <= s.waypoint_tolerance:
            reach = w.reach
            self.index += 1
            if not self.done:
                self._set_leg()
                d = self._distance()
        self._d = d
        p0, p1 = sim.peak_tension
        ratio = (p0 if p0 > p1 else p1) / s.tether.f_max
        if ratio > self.peak_ratio:
            self.peak_ratio = ratio
        slack = 0
        if sim.slope_at(pos[0])[0] > SIN_STEEP:
            (t0, t1), (b0, b1) = sim.tension, sim.broken
            slack = (t0 < SLACK_TENSION and not b0) + (t1 < SLACK_TENSION and not b1)
            if slack:
                self.slack_time += 0.1
        s0, s1 = sim.anchor_slip
        slip = s0 + s1
        self.failure = self._failure()
        terms = {
            "progress": progress,
            "reach": reach,
            "tension": -w.tension * max(0.0, ratio - 0.8) / 0.2,
            "slack": -w.slack * slack,
            "anchor_slip": -w.anchor_slip * (slip - self._slip),
            "time": -w.time,
            "failure": -w.failure if self.failure else 0.0,
        }
        self._slip = slip
        return float(sum(terms.values())), terms

    def _failure(self) -> str | None:
        sim = self.sim
        if not sim.is_finite():
            return "unstable"
        if self.s.tethered and (sim.broken[0] or sim.broken[1]):
            return "tether_broken"
        if sim.anchor_fell:
            return "anchor_fell"
        if sim.left_workspace():
            return "left_workspace"
        if sim.in_unsafe_region():
            return "unsafe_region"
        return None

    def metrics(self) -> dict:
        """Ground-truth metrics of the episode so far (plain Python values)."""
        sim = self.sim
        px, py = sim.pos
        vx, vy = sim.vel
        (a0x, a0y), (a1x, a1y) = sim.anchor_pos
        s0, s1 = sim.anchor_slip
        p0, p1 = sim.paths
        final = distance((px, py), self.s.waypoints[-1])
        return {
            "position": (px, py),
            "velocity": (vx, vy),
            "tension_n": tuple(sim.tension),
            "peak_tension_ratio": self.peak_ratio,
            "anchor_positions": ((a0x, a0y), (a1x, a1y)),
            "anchor_slip_m": s0 + s1,
            "waypoint_index": self.index,
            "distance_to_waypoint_m": self._d,
            "final_error_m": final,
            "final_error_pct": 100.0 * final / max(self.planned, 1e-9),
            "max_deviation_m": self.max_deviation,
            "slack_time_s": self.slack_time,
            "tether_catches": p0.catches + p1.catches,
            "catches_freed": p0.frees + p1.frees,
            "winch_energy_j": sim.winch_energy,
            "winch_braking_energy_j": sim.winch_braking_energy,
            "wheel_slip": sim.slipping,
            "time_s": sim.time,
        }
