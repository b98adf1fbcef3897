"""Shared machinery of ``cliffbot paper``: the figure result, the controller runs, verdicts.

No matplotlib here (drawing lives in :mod:`eval.paper.plot`), so measurements run without it.

Controller runs (:func:`run_episode`) drive ``CliffDescent-v0`` with
:class:`baselines.BehaviorController`, but let the *controller* decide when it has reached a
waypoint, as the paper's robots did: a waypoint counts as reached when the controller's own
position estimate is within the preset's ``waypoint_tolerance`` of it; the team then heads for
the next one, and after the last it stops. The errors reported are ground truth (the sim's
position) at those moments. The env's own waypoint logic, which advances on ground truth and
would hide every estimation error, is switched off (its tolerance set to 1 mm, and the
waypoint in the observation replaced by the controller's current one).

Two controller configurations run every experiment, each one of the controller's presets
(:data:`baselines.params.PRESETS`, the same that ``cliffbot eval`` runs):

* ``paper``: the ``behavior-paper`` preset, the paper's controller as published
  (:data:`baselines.params.PAPER`): position from the tether angles alone by a plain fit
  (section 4.1, Appendix eq. 16), no angle calibration, no filtering of the position or of the
  anchors' reports, an abort as soon as no heading is acceptable, no slow-down near the goal,
  and Avoid Singularities at ``F_max`` itself.
* ``default``: the ``behavior`` preset, :class:`baselines.BehaviorController` as shipped,
  whose position estimate fuses both tether ends' angles with the winch lengths (robust least
  squares), calibrates the gimbals at deployment and filters between steps (see
  :class:`baselines.params.Params`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from baselines import BehaviorController
from baselines.params import preset_overrides
from cliffbot_env.envs.cliff_descent import CliffDescentEnv
from cliffbot_env.scenario import Scenario, make_scenario, scenario_from_dict

#: each configuration's controller preset (``baselines.params.PRESETS``)
PRESET = {"paper": "behavior-paper", "default": "behavior"}
#: each configuration's parameters, as overrides of ``baselines.params.Params``' defaults
CONFIGS: dict[str, dict[str, Any]] = {k: preset_overrides(v) for k, v in PRESET.items()}
CONFIG_LABEL = {
    "paper": "paper's controller (behavior-paper: as published, angles only)",
    "default": "default controller (behavior: fused angles + lengths)",
}
ABORT_STEPS = 50  # 5 s of consecutive aborts end an episode (the team waits for instructions)
WHEELS_OFF = {"traction_mu": 0.0, "lateral_mu": 0.0, "rolling_mu": 0.0}


@dataclass
class Context:
    """What every figure module gets.

    Attributes:
        out: the output folder (PNGs go here).
        fast: the quick subset (fewer seeds, coarser grids) used by the tests.
        tick: called with a short label after each unit of work (drives the progress bar).
    """

    out: Path
    fast: bool = False
    tick: Callable[[str], None] = lambda label: None

    def seeds(self, full: int, fast: int = 1) -> range:
        """The seeds to run: ``full`` of them, or ``fast`` in the quick subset."""
        return range(fast if self.fast else full)


@dataclass
class FigureResult:
    """One figure of the paper, reproduced.

    Attributes:
        key: the ``paper.json`` key (``fig4``, ``static_tension``, ...).
        title: a one-line title.
        paper: what the paper reports (quoted or paraphrased, with its numbers).
        side_by_side: rows ``{"quantity", "paper", "ours", "difference"}`` for ``paper.md``.
        rows: the detailed numbers, one dict per case; keys carry their units.
        notes: definitions used, and why ours differs where it does.
        png: the PNG file name (in the output folder).
        checks: named pass/fail findings (e.g. ``ordering_matches``).
        summary: headline numbers (unit-carrying keys) the tests and the report read.
    """

    key: str
    title: str
    paper: str
    side_by_side: list[dict[str, str]]
    rows: list[dict[str, Any]]
    notes: list[str]
    png: str
    checks: dict[str, bool] = field(default_factory=dict)
    summary: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """The figure's entry of ``paper.json``."""
        return {
            "title": self.title,
            "paper": self.paper,
            "summary": self.summary,
            "side_by_side": self.side_by_side,
            "rows": self.rows,
            "checks": self.checks,
            "notes": self.notes,
            "png": self.png,
        }


def compare(quantity: str, paper: str, ours: str, difference: str = "") -> dict[str, str]:
    """One side-by-side row."""
    return {"quantity": quantity, "paper": paper, "ours": ours, "difference": difference}


def verdict(ok: bool, yes: str = "as described", no: str = "differs from the paper") -> str:
    """The text of a finding that a check decides: ``yes`` when it holds, else ``no``."""
    return yes if ok else no


def failed_checks(results: Sequence[FigureResult]) -> list[str]:
    """``figure.check`` for every check of ``results`` that does not hold."""
    return [f"{r.key}.{name}" for r in results for name, ok in r.checks.items() if not ok]


# ------------------------------------------------------------------ controller episodes
@dataclass
class Episode:
    """One controller episode, recorded step by step (index 0 is the start).

    Attributes:
        scenario: the scenario run.
        config: ``"paper"`` or ``"default"``.
        seed: the reset seed.
        t: time (s), shape (n,).
        pos: ground-truth rappeller position (m), (n, 2).
        est: the controller's position estimate of each recorded position (m), (n, 2); the
            last row repeats the one before when the episode ended without a new estimate.
        tension: true tensions, mean over each step (N), (n, 2).
        static: the sim's static tensions at the true position (N), (n, 2).
        anchors: anchor winch positions (m), (n, 2, 2).
        force: the controller's static-force model at each position, larger tether (N), (n,).
        modes: arbitration winner of each step (n - 1 entries).
        arrivals: per reached waypoint ``{"waypoint", "time_s", "error_m", "error_pct"}``
            (error over that leg's length, the paper's "% of distance travelled").
        max_deviation_m: largest distance from the planned path, the polyline through start
            and waypoints (m): the paper's "deviation from the desired path".
        max_leg_deviation_m: largest distance from the leg being driven (m), the env's
            ``max_deviation_m``; larger at a corner the controller declares reached early.
        success: every waypoint reached (by the controller's own judgement).
        failure_reason: the env's failure, ``"timeout"``, ``"abort"`` or ``None``.
    """

    scenario: Scenario
    config: str
    seed: int
    t: np.ndarray
    pos: np.ndarray
    est: np.ndarray
    tension: np.ndarray
    static: np.ndarray
    anchors: np.ndarray
    force: np.ndarray
    modes: list[str]
    arrivals: list[dict[str, float]]
    max_deviation_m: float
    max_leg_deviation_m: float
    success: bool
    failure_reason: str | None

    @property
    def path(self) -> np.ndarray:
        """The planned path: start, then each waypoint (m), (k + 1, 2)."""
        return np.array((self.scenario.start, *self.scenario.waypoints), dtype=float)

    @property
    def final_error_m(self) -> float:
        """Ground-truth distance from the last waypoint when the team stopped (m)."""
        return float(math.dist(self.pos[-1], self.scenario.waypoints[-1]))

    def mode_share(self, mode: str) -> float:
        """Fraction of steps won by ``mode``."""
        return self.modes.count(mode) / max(len(self.modes), 1)


def segment_distance(p: Any, a: Any, b: Any) -> float:
    """Distance (m) from point ``p`` to the segment ``a``-``b``."""
    (px, py), (ax, ay), (bx, by) = p, a, b
    dx, dy = bx - ax, by - ay
    den = dx * dx + dy * dy
    s = 0.0 if den == 0.0 else max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / den))
    return math.hypot(px - ax - s * dx, py - ay - s * dy)


def path_distance(p: Any, path: Any) -> float:
    """Distance (m) from point ``p`` to the polyline through the points of ``path``."""
    return min(segment_distance(p, a, b) for a, b in zip(path[:-1], path[1:]))


def resolve(scenario: str | Scenario, overrides: Mapping[str, Any] | None = None) -> Scenario:
    """A scenario from a preset name or a ``Scenario``, with field overrides."""
    base = make_scenario(scenario)
    return scenario_from_dict(dict(overrides), base=base) if overrides else base


def run_episode(
    scenario: str | Scenario,
    config: str = "paper",
    seed: int = 0,
    overrides: Mapping[str, Any] | None = None,
    **params: Any,
) -> Episode:
    """Run the behavior controller on a scenario; the controller decides its arrivals.

    Args:
        scenario: preset name or scenario.
        config: ``"paper"`` or ``"default"`` (see the module docstring).
        seed: reset seed (noise draws).
        overrides: scenario field overrides (e.g. ``{"rappeller": WHEELS_OFF}``).
        **params: further controller parameters on top of the configuration's.
    """
    s = resolve(scenario, overrides)
    tol = s.waypoint_tolerance
    env = CliffDescentEnv(s, waypoint_tolerance=0.001)
    policy = BehaviorController(env.base_scenario, **{**CONFIGS[config], **params})
    obs, info = env.reset(seed=seed)
    sim = env.sim
    wps = s.waypoints
    path = (tuple(s.start), *wps)
    k, state, first = 0, None, True
    rec: dict[str, list] = {key: [] for key in ("t", "pos", "est", "ten", "sta", "anc", "f")}
    modes: list[str] = []
    arrivals: list[dict[str, float]] = []
    deviation, leg_deviation, failure, aborts = 0.0, 0.0, None, 0

    def record(est: tuple[float, float], force: float = 0.0) -> None:
        rec["t"].append(sim.time)
        rec["pos"].append(sim.pos)
        rec["est"].append(est)
        rec["ten"].append(tuple(sim.tension))
        rec["sta"].append(sim.static_tensions())
        rec["anc"].append([tuple(a) for a in sim.anchor_pos])
        rec["f"].append(force)

    record(tuple(s.start))
    while True:
        o = obs.copy()
        o[22:24] = wps[k]
        previous = state
        action, state = policy.predict(o, state=previous, episode_start=np.array([first]))
        first = False
        cmd = policy.last_commands[0]
        est = (cmd.estimate.x, cmd.estimate.y)
        rec["est"][-1] = est  # the estimate of the position just recorded
        rec["f"][-1] = cmd.force
        if math.isfinite(est[0]) and math.dist(est, wps[k]) <= tol:
            err = math.dist(sim.pos, wps[k])
            leg = max(math.dist(path[k], path[k + 1]), 1e-9)
            arrivals.append(
                {"waypoint": k, "time_s": sim.time, "error_m": err, "error_pct": 100 * err / leg}
            )
            k += 1
            if k == len(wps):
                break
            o[22:24] = wps[k]
            action, state = policy.predict(o, state=previous)
            cmd = policy.last_commands[0]
        aborts = aborts + 1 if cmd.mode == "abort" else 0
        if aborts >= ABORT_STEPS:
            failure = "abort"  # the paper's "abort and wait for outside instruction"
            break
        modes.append(cmd.mode)
        obs, _, terminated, truncated, info = env.step(action)
        record(est, cmd.force)  # placeholders until the next step's estimate
        leg_deviation = max(leg_deviation, segment_distance(sim.pos, path[k], path[k + 1]))
        deviation = max(deviation, path_distance(sim.pos, path))
        if terminated or truncated:
            failure = info["failure_reason"] or ("timeout" if truncated else None)
            if info["is_success"]:  # truth passed within 1 mm of the last waypoint
                failure = None
                arrivals.append(
                    {"waypoint": k, "time_s": sim.time, "error_m": 0.0, "error_pct": 0.0}
                )
                k = len(wps)
            break
    env.close()
    return Episode(
        s,
        config,
        seed,
        np.array(rec["t"]),
        np.array(rec["pos"]),
        np.array(rec["est"]),
        np.array(rec["ten"]),
        np.array(rec["sta"]),
        np.array(rec["anc"]),
        np.array(rec["f"]),
        modes,
        arrivals,
        deviation,
        leg_deviation,
        k == len(wps),
        failure,
    )


def episode_row(ep: Episode, **extra: Any) -> dict[str, Any]:
    """The standard numbers of one episode, keys with units."""
    errs = [a["error_m"] for a in ep.arrivals]
    pcts = [a["error_pct"] for a in ep.arrivals]
    return {
        **extra,
        "config": ep.config,
        "seed": ep.seed,
        "success": ep.success,
        "failure_reason": ep.failure_reason,
        "final_error_m": round(ep.final_error_m, 5),
        "final_error_pct": round(
            100 * ep.final_error_m / max(_leg(ep.path, len(ep.path) - 2), 1e-9), 3
        ),
        "max_waypoint_error_m": round(max(errs), 5) if errs else None,
        "max_waypoint_error_pct": round(max(pcts), 3) if pcts else None,
        "max_deviation_m": round(ep.max_deviation_m, 5),
        "max_leg_deviation_m": round(ep.max_leg_deviation_m, 5),
        "time_s": round(float(ep.t[-1]), 2),
        "peak_tension_n": round(float(ep.tension.max()), 2),
        "haul_share": round(ep.mode_share("haul"), 4),
    }


def _leg(path: np.ndarray, i: int) -> float:
    return float(np.hypot(*(path[i + 1] - path[i])))


def mean_sd(values: list[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (0 for one value)."""
    arr = np.asarray(values, dtype=float)
    return float(arr.mean()), float(arr.std(ddof=1)) if len(arr) > 1 else 0.0
