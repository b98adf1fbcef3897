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

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from cliffbot_env import task_rows as tr
from cliffbot_env.geometry import distance
from cliffbot_env.scenario import Scenario
from cliffbot_env.sim import Sim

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
    """Waypoint-following task, reward and metrics for one episode.

    Its state is a row of floats (:mod:`cliffbot_env.task_rows`: the current leg, the running
    maxima and sums, the step's outcome, the constants and weights), scored by the compiled
    :func:`cliffbot_env.task_rows.score`; a batched env keeps every team's row in its own
    array (:meth:`bind`) and scores them all in one call, between :meth:`before_score` and
    :meth:`after_score` of each team; :meth:`update` is the three for this task alone.
    """

    def __init__(self, s: Scenario, sim: Sim, weights: Weights = Weights()) -> None:
        self.s, self.sim, self.w = s, sim, weights
        self._rows = np.zeros((1, tr.N_TASK))
        self._row = k = self._rows[0]
        self.index = 0  # current waypoint
        self.path = (tuple(s.start), *s.waypoints)  # the planned path
        self.planned = sum(distance(a, b) for a, b in zip(self.path, self.path[1:]))
        self._set_leg()
        k[tr.K_D] = self._distance()
        x_max, y_max = s.length + s.margin, s.width + s.margin  # the workspace
        k[tr.K_TOLERANCE : tr.K_Y_MAX + 1] = (
            s.waypoint_tolerance,
            s.tether.f_max,
            s.tethered,
            x_max,
            s.margin,
            y_max,
        )
        k[tr.W_PROGRESS : tr.W_FAILURE + 1] = [getattr(weights, name) for name in TERM_NAMES]
        k[tr.K_BUDGET], k[tr.K_LEFT] = s.max_steps, 1.0  # the time budget, all of it left

    @property
    def done(self) -> bool:
        """Every waypoint reached (the episode ends; a success only without a failure): the
        task row's flag, which the score sets when the last leg's waypoint is reached."""
        return bool(self._row[tr.K_DONE])

    def ends(self) -> tuple[bool, bool]:
        """The end flags of the step just scored: terminated (every waypoint reached, or a
        failure) and truncated (the scenario's time budget spent, and not terminated)."""
        k = self._row
        return bool(k[tr.K_TERMINATED]), bool(k[tr.K_TRUNCATED])

    @property
    def rows(self) -> np.ndarray:
        """The task's row, ``(1, N_TASK)`` (:mod:`cliffbot_env.task_rows`); the observation's
        task values, the current waypoint and the time left (1 at the start, 0 once the budget
        is spent), are its columns ``task_rows.OBSERVED``."""
        return self._rows

    @property
    def success(self) -> bool:
        """Every waypoint reached and no failure: a failure in the same step wins."""
        return self.done and not self._row[tr.K_FAILURE]

    @property
    def failure(self) -> str | None:
        """The failure of the last step scored (``FAILURE_REASONS``), or ``None``."""
        code = int(self._row[tr.K_FAILURE])
        return FAILURE_REASONS[code - 1] if code else None

    @property
    def max_deviation(self) -> float:
        """m, the largest distance from the planned leg so far."""
        return float(self._row[tr.K_MAX_DEVIATION])

    @property
    def peak_ratio(self) -> float:
        """The largest peak tension over F_max so far."""
        return float(self._row[tr.K_PEAK_RATIO])

    @property
    def slack_time(self) -> float:
        """s spent with a slack tether on a steep slope."""
        return float(self._row[tr.K_SLACK_TIME])

    def bind(self, rows: np.ndarray) -> None:
        """Keep the row in ``rows`` from now on (a one-row view of a batch's array; the row is
        copied there first)."""
        rows[:] = self._rows
        self._rows, self._row = rows, rows[0]

    def __getstate__(self) -> dict:
        d = dict(self.__dict__)
        d["_rows"] = np.array(self._rows)  # its own copy, not a batch's view
        del d["_row"]
        return d

    def __setstate__(self, d: dict) -> None:
        self.__dict__.update(d)
        self._row = self._rows[0]

    def _set_leg(self) -> None:
        i = min(self.index, len(self.s.waypoints) - 1)
        self.waypoint = self.s.waypoints[i]
        a, b = self.path[i], self.path[i + 1]
        (ax, ay), (bx, by) = a, b
        dx, dy = bx - ax, by - ay
        k = self._row
        k[tr.K_LEG] = max(distance(a, b), 0.1)
        k[tr.K_AX : tr.K_WY + 1] = (ax, ay, dx, dy, dx * dx + dy * dy, *self.waypoint)
        k[tr.K_LAST] = i == len(self.s.waypoints) - 1

    def _distance(self) -> float:
        return distance(self.sim.pos, self.waypoint)

    def update(self) -> tuple[float, dict[str, float]]:
        """Score the step just simulated; returns the reward and its terms."""
        self.before_score()
        state, _, counts = self.sim.rows
        tr.score(state, self._rows, counts)
        return self.after_score(), self.terms()

    @property
    def has_unsafe(self) -> bool:
        """Whether the scenario has unsafe regions (only then has :meth:`before_score` work:
        the batched env calls it only for those)."""
        return bool(self.s.unsafe)

    def before_score(self) -> None:
        """The input of the score that stays Python: whether the rappeller is in an unsafe
        region (polygons; for scenarios that have them)."""
        if self.s.unsafe:
            self._row[tr.K_UNSAFE] = self.sim.in_unsafe_region()

    def after_score(self) -> float:
        """After :func:`cliffbot_env.task_rows.score`: the next leg after a reach; the reward."""
        k = self._row
        if k[tr.K_REACHED]:
            self.index += 1
            if not self.done:
                self._set_leg()
                d = self._distance()
                k[tr.K_D] = d
        return float(k[tr.K_REWARD])

    def terms(self) -> dict[str, float]:
        """The reward terms of the last step scored."""
        return dict(zip(TERM_NAMES, self._row[tr.K_TERMS : tr.K_TERMS + 7].tolist()))

    def metrics(self) -> dict:
        """Ground-truth metrics of the episode so far (plain Python values)."""
        sim = self.sim
        pos, vel, anchors, slip, tension, motoring, braking, slipping, time = sim.readout()
        k = self._row.tolist()
        p0, p1 = sim.paths
        final = distance(pos, self.s.waypoints[-1])
        return {
            "position": pos,
            "velocity": vel,
            "tension_n": tension,
            "peak_tension_ratio": k[tr.K_PEAK_RATIO],
            "anchor_positions": anchors,
            "anchor_slip_m": slip,
            "waypoint_index": self.index,
            "distance_to_waypoint_m": k[tr.K_D],
            "final_error_m": final,
            "final_error_pct": 100.0 * final / max(self.planned, 1e-9),
            "max_deviation_m": k[tr.K_MAX_DEVIATION],
            "slack_time_s": k[tr.K_SLACK_TIME],
            "tether_catches": p0.catches + p1.catches,
            "catches_freed": p0.frees + p1.frees,
            "winch_energy_j": motoring,
            "winch_braking_energy_j": braking,
            "wheel_slip": slipping,
            "time_s": time,
        }
