"""The controller's two presets: ``behavior`` (ours) and ``behavior-paper`` (the paper's).

``behavior-paper`` is held to the choices the paper publishes (section 4.1, 4.2, Appendix eq.
16): position from the tether angles alone by a plain fit, no calibration, no filters, an abort
as soon as no heading is acceptable, no slow-down, Avoid Singularities at ``F_max``. Each choice
is checked on constructed states whose answer is known (closed forms, scipy's least squares),
then through the benchmark's policy specs, the paper command's configuration and the report.
"""

from __future__ import annotations

import importlib.util
import math
from dataclasses import fields

import numpy as np
import pytest
import scipy.optimize
from conftest import REPO

from baselines.avoid_singularities import avoid_singularities, symmetric_force
from baselines.communicate import snapshot
from baselines.controller import BehaviorController, ControllerPolicy
from baselines.maintain_safe_heading import static_regions
from baselines.motion_to_goal import goal_speed
from baselines.params import DEPARTURES, PAPER, PRESETS, Params, TeamConfig, preset_overrides
from baselines.waypoint_navigation import Memory, navigate
from cliffbot_env.geometry import tether_angle
from cliffbot_env.layout import N_OBS, OBS
from eval.benchmark import default_policies
from eval.episodes import ROW_KEYS
from eval.paper.common import CONFIGS
from eval.policies import PolicyGroup, make_policy, parse_policies
from eval.report import aggregate_table, controller_notes
from eval.summary import summarize

DEG = math.pi / 180.0
CONFIG = TeamConfig()  # 10 kg, Earth, F_max 200 N, EA 2e4 N, mobile anchors
ANCHORS = ((0.0, 0.0), (0.0, 1.0))


def observe(
    p: tuple[float, float],
    anchors: tuple[tuple[float, float], tuple[float, float]] = ANCHORS,
    length_error: float = 0.0,
    angle_error: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0),
    goal: tuple[float, float] = (2.0, 0.5),
    tension: float = 50.0,
) -> np.ndarray:
    """A straight-tether observation of a rappeller at ``p``; lengths and angles off by the
    given errors (m; rad: anchor left, rappeller left, anchor right, rappeller right)."""
    obs = np.zeros(N_OBS)
    for i, side in enumerate("lr"):
        a = anchors[i]
        phi = tether_angle(p[0], p[1], a[0], a[1], i)
        obs[OBS[f"phi_anchor_{side}"]] = phi + angle_error[2 * i]
        obs[OBS[f"phi_rappeller_{side}"]] = phi + angle_error[2 * i + 1]
        # paid out so that, stretched by the tension, the line spans the distance (+ the error)
        obs[OBS[f"length_{side}"]] = math.dist(a, p) / (1.0 + tension / CONFIG.ea) + length_error
        obs[OBS[f"tension_{side}"]] = tension
        obs[OBS[f"anchor_{side}_x"]], obs[OBS[f"anchor_{side}_y"]] = a
    obs[OBS["steer_cos"]], obs[OBS["inclinometer"]] = 1.0, 60.0 * DEG
    obs[OBS["waypoint_x"]], obs[OBS["waypoint_y"]], obs[OBS["time_left"]] = *goal, 1.0
    return obs


def differs(params: Params) -> set[str]:
    """The fields where ``params`` differs from ours."""
    return {f.name for f in fields(Params) if getattr(params, f.name) != getattr(Params(), f.name)}


def estimate(params: Params, obs: np.ndarray, memory: Memory | None = None) -> tuple:
    command, memory = navigate(snapshot(obs), memory or Memory(), CONFIG, params)
    return (command.estimate.x, command.estimate.y), memory


# ------------------------------------------------------------------ the published choices
def test_paper_preset_makes_the_published_choices() -> None:
    assert PRESETS["behavior-paper"] is PAPER and PRESETS["behavior"] == Params()
    assert PAPER.position_from == "angles"  # 4.1: "using tether angles (see Appendix)"
    assert PAPER.robust_k is None  # a plain fit: every reading at full weight
    assert PAPER.calibrate_angles is False  # no calibration is described
    assert PAPER.position_tau == 0.0 and PAPER.anchor_tau == 0.0  # no filters
    assert PAPER.goal_widening_deg == ()  # 4.2: no acceptable heading: abort
    assert PAPER.slow_radius == 0.0  # no slow-down near the goal
    assert PAPER.singular_enter == 1.0  # 4.1: static force <= F_max
    # every other field is ours, and each difference is a listed departure, listed once
    listed = [f for _, fs in DEPARTURES for f in fs]
    assert len(listed) == len(set(listed))
    assert set(listed) == differs(PAPER) == set(preset_overrides("behavior-paper"))


def test_paper_position_is_the_plain_fit_of_the_angles_alone() -> None:
    """Lengths 10 cm long and one sticking follower (rappeller-end left angle +4 deg).

    The paper's estimate is the unweighted least-squares point of the four angle readings
    (scipy's ``least_squares``, linear loss); the lengths play no part. Ours differs.
    """
    p = (1.6, 0.35)
    error = (0.0, 4.0 * DEG, 0.0, 0.0)
    obs = observe(p, length_error=0.10, angle_error=error)

    def residuals(q: np.ndarray) -> list[float]:
        out = []
        for i, a in enumerate(ANCHORS):
            phi = tether_angle(q[0], q[1], a[0], a[1], i)
            out += [math.remainder(obs[k] - phi, math.tau) for k in _angle_channels(i)]
        return out

    want = scipy.optimize.least_squares(residuals, x0=np.array(p), xtol=1e-14, ftol=1e-14).x
    got, _ = estimate(PAPER, obs)
    assert math.dist(got, want) < 1e-6
    assert math.dist(got, p) > 0.005  # the sticking follower is not down-weighted
    # the same readings with true lengths: the paper's estimate does not move
    same, _ = estimate(PAPER, observe(p, angle_error=error))
    assert math.dist(same, got) < 1e-9
    ours, _ = estimate(Params(), obs)
    assert math.dist(ours, got) > 0.01


def _angle_channels(i: int) -> tuple[int, int]:
    side = "lr"[i]
    return OBS[f"phi_anchor_{side}"], OBS[f"phi_rappeller_{side}"]


def test_paper_preset_neither_calibrates_nor_filters() -> None:
    """A rappeller that jumps 5 cm between two steps while the reports of the anchors move 2 cm:
    with no filters the paper's estimate is the new position at once (noise-free angles); ours
    lags. Over 30 steps ours sums the calibration residuals, the paper's never does."""
    p0, p1 = (1.5, 0.5), (1.55, 0.5)
    moved = ((0.02, 0.0), (0.02, 1.0))
    for params, exact in ((PAPER, True), (Params(), False)):
        _, memory = estimate(params, observe(p0))
        got, memory = estimate(params, observe(p1, anchors=moved), memory)
        assert (math.dist(got, p1) < 1e-6) is exact, params.position_from
    memory = {"paper": Memory(), "ours": Memory()}
    for _ in range(35):
        _, memory["paper"] = estimate(PAPER, observe(p0), memory["paper"])
        _, memory["ours"] = estimate(Params(), observe(p0), memory["ours"])
    assert memory["paper"].angle_count == 0
    assert memory["ours"].angle_count == Params().calibration_steps


def test_paper_preset_aborts_where_ours_widens_the_goal_membership() -> None:
    """A wall straight ahead: its near face 17 cm below the rappeller, 30 cm either side.

    Grown by the body's 13 cm (radius 10 cm + clearance 3 cm), it forbids every heading whose
    10 cm look-ahead point comes within 4 cm: ``0.1 cos(theta) > 0.04``, |theta| < 66.4 deg. The
    goal (straight down) then has no acceptable heading: the paper's controller aborts, ours
    widens Motion to Goal's triangle to 100 deg and goes round it, at |theta| >= 66.4 deg.
    """
    x, y = 1.0, 0.5
    wall = ((x + 0.17, y - 0.3), (x + 0.27, y - 0.3), (x + 0.27, y + 0.3), (x + 0.17, y + 0.3))
    config = TeamConfig(unsafe=(wall,))
    obs = snapshot(observe((x, y), goal=(2.0, y)))
    for params, mode in ((PAPER, "abort"), (Params(), "fusion")):
        command, _ = navigate(obs, Memory(), config, params, static_regions(config, params))
        assert command.mode == mode
    assert command.heading is not None and abs(command.heading) >= 66.4 * DEG - 0.01


def test_a_goal_on_the_maps_boundary_is_reached_without_widening() -> None:
    """Goal 5 cm away, straight across (+90 deg), on the side boundary ``y = 1 - 0.1``.

    Moving toward it stops at it and enters nothing: no heading of the goal's triangle is
    forbidden, so both presets head straight for it (the triangle is symmetric: 90 deg). With
    the full 10 cm look-ahead every heading within 60 deg of +90 would be forbidden, and the
    paper's controller would abort.
    """
    obs = snapshot(observe((1.0, 0.85), goal=(1.0, 0.9)))
    for params in (PAPER, Params()):
        command, _ = navigate(obs, Memory(), CONFIG, params)
        assert command.mode == "fusion"
        assert math.degrees(command.heading) == pytest.approx(90.0, abs=0.05)


def test_paper_preset_drives_at_cruise_speed_to_the_goal() -> None:
    top = CONFIG.max_speed * PAPER.speed_frac
    for distance in (0.001, 0.05, 1.0):
        assert goal_speed(distance, CONFIG, PAPER) == top
    # ours: the linear ramp within 15 cm, floored at 20% of the top speed
    assert goal_speed(0.06, CONFIG, Params()) == pytest.approx(top * 0.06 / 0.15)
    assert goal_speed(0.01, CONFIG, Params()) == pytest.approx(top * 0.2)


def test_paper_preset_avoids_singularities_at_f_max_itself() -> None:
    """Rappeller at mid-span 2 m anchors, at the angle where the paper's static force (section
    3.3) is 95% of F_max: over our 90% threshold, under the paper's 100%."""
    alpha, force = 60.0 * DEG, 0.95 * CONFIG.f_max
    phi = math.acos(CONFIG.mass * CONFIG.gravity * math.sin(alpha) / (2 * force))
    assert symmetric_force(phi, alpha, CONFIG.mass, CONFIG.gravity) == pytest.approx(force)
    anchors = ((0.0, 0.0), (0.0, 2.0))
    state = snapshot(observe((1.0 / math.tan(phi), 1.0), anchors=anchors, tension=1.0))
    assert avoid_singularities(state, False, CONFIG, Params()).active
    assert not avoid_singularities(state, False, CONFIG, PAPER).active


# ------------------------------------------------------------------ one definition, everywhere
def test_both_presets_are_benchmark_policies_and_the_paper_command_uses_the_same() -> None:
    assert {"behavior", "behavior-paper"} <= set(default_policies())
    (group,) = parse_policies(["behavior-paper:slow_radius=0.1"])
    assert group.kind == "behavior-paper"
    policy = make_policy(group.members[0], None)
    assert isinstance(policy, ControllerPolicy)
    policy.begin(0, 0)
    got = policy.slots[0].params
    assert got.slow_radius == 0.1 and got.position_from == "angles" and not got.calibrate_angles
    with pytest.raises(ValueError, match="preset"):
        parse_policies(["behavior:preset=behavior-paper"])
    # cliffbot paper's "paper" configuration is the same preset
    assert BehaviorController(None, **CONFIGS["paper"]).params == PAPER
    assert BehaviorController(None, **CONFIGS["default"]).params == Params()


def _ablation():
    spec = importlib.util.spec_from_file_location("ablation", REPO / "scripts" / "ablation.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_ablation_turns_off_one_departure_per_row() -> None:
    rows = _ablation().configurations()
    assert rows[0][1] == "behavior" and rows[-1][1] == "behavior-paper"
    assert len(rows) == len(DEPARTURES) + 2
    groups = parse_policies([spec for _, spec in rows])  # every spec is a valid policy
    for (_, fs), group in zip(DEPARTURES, groups[1:-1]):
        policy = make_policy(group.members[0], None)
        policy.begin(0, 0)
        got = policy.slots[0].params
        assert differs(got) == set(fs)
        assert all(getattr(got, f) == getattr(PAPER, f) for f in fs)


# ------------------------------------------------------------------ the report
def _row(policy: str, scenario: str, seed: int, ret: float, err: float, ok: bool) -> dict:
    r = dict.fromkeys(ROW_KEYS, 0.0)
    r.update(policy=policy, scenario=scenario, seed=seed, success=ok, failure_reason=None)
    r.update({"return": ret, "final_error_m": err, "final_error_pct": 10 * err})
    r.update(tether_catches=0, catches_freed=0)
    return r


def test_report_compares_with_both_controllers_and_normalises_by_ours() -> None:
    """Per seed: random 0, behavior-paper 5, mine 7, behavior 10 (+ the seed in every one)."""
    rows = []
    for s in ("a", "b"):
        for seed in range(8):
            rows.append(_row("random", s, seed, seed, 2.0, False))
            rows.append(_row("behavior-paper", s, seed, 5.0 + seed, 0.4, seed < 2))
            rows.append(_row("mine", s, seed, 7.0 + seed, 0.2, True))
            rows.append(_row("behavior", s, seed, 10.0 + seed, 0.1, True))
    labels = ("behavior", "behavior-paper", "random", "mine")
    groups = [PolicyGroup(p, p, (p,)) for p in labels]
    summary = summarize(rows, groups, ["a", "b"], seed=0)
    agg = summary["aggregate"]
    assert summary["references"]["behavior"] == "behavior"  # behavior = 1, not behavior-paper
    assert agg["behavior"]["normalized_score"]["iqm"] == pytest.approx(1.0)
    assert agg["behavior-paper"]["normalized_score"]["iqm"] == pytest.approx(0.5)
    assert agg["mine"]["normalized_score"]["iqm"] == pytest.approx(0.7)
    mine = agg["mine"]
    assert mine["improvement_over_behavior"]["return"]["p"] == 0.0
    assert mine["improvement_over_behavior_paper"]["return"]["p"] == 1.0
    assert mine["improvement_over_behavior_paper"]["final_error_m"]["p"] == 1.0
    assert agg["behavior"]["improvement_over_behavior_paper"]["final_error_m"]["p"] == 1.0
    assert agg["behavior-paper"]["improvement_over_behavior_paper"] is None
    assert agg["random"]["improvement_over_behavior_paper"]["return"]["p"] == 0.0
    assert "P(return > behavior-paper)" in aggregate_table(summary)
    notes = controller_notes(summary)
    assert all(name in notes[0] for name, _ in DEPARTURES)
    # 16 of 16 against 4 of 16 successes
    assert "`behavior` succeeded in 100%" in notes[1] and "`behavior-paper` in 25%" in notes[1]
    assert "more successes" in notes[1]
