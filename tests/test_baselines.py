"""The paper's behavior controller (baselines/): each behavior alone, then the whole team.

Behaviors are tested on constructed states against the paper's numbers and the Appendix's
closed forms; the controller is then run through SB3's ``evaluate_policy`` and on every preset
family with success rates asserted over fixed seeds (thresholds from measured rates, see
``scripts/controller_report.py`` and the comments at each threshold).
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import cliffbot_env
from baselines.avoid_singularities import avoid_singularities, static_tensions, symmetric_force
from baselines.avoid_tether_catch import CatchMemory, detect_catch
from baselines.communicate import Radio, TeamState, snapshot, split_observation
from baselines.controller import BehaviorController, rollout
from baselines.fusion import centre_of_gravity, fuse
from baselines.haul import HaulMemory, filter_gain, haul
from baselines.headings import GRID
from baselines.maintain_safe_heading import (
    safe_heading_membership,
    static_regions,
    workspace_map,
)
from baselines.motion_to_goal import Estimate, estimate_position, goal_membership
from baselines.params import Params, TeamConfig
from baselines.tether_geometry import Corner, crosses_beyond, encloses, estimate_corner
from baselines.velocity_sync import tether_rates, winch_speeds
from baselines.waypoint_navigation import Memory, navigate
from cliffbot_env.geometry import position_from_angles, position_from_lengths, tether_angle

DEG = math.pi / 180.0
CONFIG = TeamConfig()  # 10 kg, Earth, F_max 200 N, EA 2e4 N, mobile anchors


def make_obs(
    p: tuple[float, float],
    goal: tuple[float, float] = (2.0, 0.5),
    anchors: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 1.0)),
    tension: tuple[float, float] = (50.0, 50.0),
    wheel_speed: float = 0.0,
    steer: float = 0.0,
    slope: float = 60.0 * DEG,
    corners: tuple[tuple[float, float] | None, tuple[float, float] | None] = (None, None),
    config: TeamConfig = CONFIG,
    time_left: float = 1.0,
) -> np.ndarray:
    """A noise-free observation of a rappeller at ``p`` (tethers bent at ``corners`` if given)."""
    obs = np.zeros(25)
    for i, (a, c, t) in enumerate(zip(anchors, corners, tension)):
        first = c if c is not None else p
        support = c if c is not None else a
        d = math.dist(a, first) + (math.dist(c, p) if c is not None else 0.0)
        length = d / (1.0 + t / config.ea)  # paid out, so that stretched it spans d
        k = 7 * i
        obs[k] = tether_angle(first[0], first[1], a[0], a[1], i)
        obs[k + 2] = tether_angle(p[0], p[1], support[0], support[1], i)
        obs[k + 4], obs[k + 6] = length, t
    obs[14], obs[15], obs[16], obs[17] = wheel_speed, math.cos(steer), math.sin(steer), slope
    obs[18:22] = [anchors[0][0], anchors[0][1], anchors[1][0], anchors[1][1]]
    obs[22:25] = [goal[0], goal[1], time_left]
    return obs


def state_at(p, **kw) -> TeamState:
    return snapshot(make_obs(p, **kw))


def make_env(preset: str) -> gym.Env:
    """``CliffDescent-v0`` on a preset, with the preset's own time budget."""
    return cliffbot_env.make_env(preset)


def success_rate(preset: str, seeds: range, **params) -> tuple[float, list[dict]]:
    env = make_env(preset)
    policy = BehaviorController(env.unwrapped.base_scenario, **params)
    infos = [rollout(policy, env, s) for s in seeds]
    env.close()
    return sum(i["is_success"] for i in infos) / len(infos), infos


# ------------------------------------------------------------------ Communicate
def test_snapshot_splits_the_observation_into_the_robots_reports() -> None:
    obs = make_obs((1.0, 0.4), wheel_speed=0.05, steer=0.3, goal=(1.5, 0.6), time_left=0.7)
    left, right, rap = split_observation(obs)
    assert (left.x, left.y, right.x, right.y) == (0.0, 0.0, 0.0, 1.0)
    assert left.phi_anchor == pytest.approx(math.atan2(0.4, 1.0))
    assert right.phi_anchor == pytest.approx(math.atan2(0.6, 1.0))
    assert rap.steer == pytest.approx(0.3) and rap.velocity[1] == pytest.approx(
        0.05 * math.sin(0.3)
    )
    assert (rap.goal_x, rap.goal_y, rap.time_left) == (1.5, 0.6, 0.7)
    assert snapshot(obs).width == 1.0
    with pytest.raises(ValueError, match="25"):
        split_observation(obs[:24])


def test_named_channels_give_the_same_snapshot() -> None:
    from baselines.communicate import channel_names, snapshot_from_channels

    obs = make_obs((1.0, 0.4), wheel_speed=0.05, steer=0.3)
    assert snapshot_from_channels(dict(zip(channel_names(), obs))) == snapshot(obs)
    with pytest.raises(KeyError, match="tension_l"):
        snapshot_from_channels({n: 0.0 for n in channel_names() if n != "tension_l"})


def test_radio_holds_the_last_snapshot_between_broadcasts() -> None:
    a, b = state_at((1.0, 0.4)), state_at((1.2, 0.4))
    radio = Radio(rate_hz=5.0, dt=0.1)  # every other control step
    assert radio.relay(a) is a
    assert radio.relay(b) is a  # held
    assert radio.relay(b) is b
    assert Radio().relay(a) is a and Radio().period == pytest.approx(0.1)


# ------------------------------------------------------------------ Fig. 6 fusion
def test_fig6_fusion_below_the_right_anchor_gives_minus_2_5_deg() -> None:
    """Maintain Safe Heading forbids 0 < theta < 180 deg; Motion to Goal is a 7.5 deg triangle.

    The 7.5 deg half-width is calibrated on Fig. 6 itself (the paper gives no width): this checks
    the calibration and the safe-heading map, not an independent prediction. 0.03 deg tells 7.5
    from 7.4 or 7.6; tests/test_fusion.py tells product fusion from minimum fusion.
    """
    params = Params(side_margin=0.0)
    state = state_at((1.0, 1.0), goal=(2.0, 1.0))  # directly below the right anchor at y = w
    wmap = workspace_map(state, CONFIG, params)
    msh = safe_heading_membership(1.0, 1.0, wmap, params.look_ahead)
    forbidden = np.degrees(GRID[msh == 0.0])
    assert forbidden.min() > 0.0 and forbidden.max() < 180.0 and len(forbidden) == 360
    mtg = goal_membership(0.0, 7.5)
    heading, fused = fuse(msh, mtg)
    assert math.degrees(heading) == pytest.approx(-2.5, abs=0.03)
    assert fused.max() > 0.9


def test_fig6_through_the_whole_hierarchy() -> None:
    command, _ = navigate(
        state_at((1.0, 1.0), goal=(2.0, 1.0)), Memory(), CONFIG, Params(side_margin=0.0)
    )
    assert command.mode == "fusion"
    assert math.degrees(command.heading) == pytest.approx(-2.5, abs=0.03)
    assert command.drive[0] > 0.0 and command.drive[1] < 0.0


def test_no_acceptable_heading_aborts_and_holds() -> None:
    assert centre_of_gravity(np.zeros_like(GRID)) is None
    # a frame of unsafe walls 5 cm beyond the grown clearance on every side: nothing is safe
    x, y, g = 1.0, 0.5, CONFIG.radius + Params().body_clearance + 0.05
    walls = (
        ((x - g - 0.1, y - 0.3), (x - g, y - 0.3), (x - g, y + 0.3), (x - g - 0.1, y + 0.3)),
        ((x + g, y - 0.3), (x + g + 0.1, y - 0.3), (x + g + 0.1, y + 0.3), (x + g, y + 0.3)),
        ((x - 0.3, y - g - 0.1), (x + 0.3, y - g - 0.1), (x + 0.3, y - g), (x - 0.3, y - g)),
        ((x - 0.3, y + g), (x + 0.3, y + g), (x + 0.3, y + g + 0.1), (x - 0.3, y + g + 0.1)),
    )
    config = TeamConfig(unsafe=walls)
    params = Params()
    command, _ = navigate(
        state_at((x, y), goal=(2.0, 0.5)), Memory(), config, params, static_regions(config, params)
    )
    assert command.mode == "abort" and command.heading is None
    action = command.to_action(config)
    assert action[:2].tolist() == [0.0, 0.0]  # rappeller halts
    assert np.allclose(action[2:], 0.0)  # winches and anchors hold


def test_safe_heading_inside_the_box_allows_everything_and_leaves_any_region() -> None:
    wmap = workspace_map(state_at((1.0, 0.5)), CONFIG, Params())
    assert safe_heading_membership(1.0, 0.5, wmap, 0.1).min() == 1.0
    outside = safe_heading_membership(1.0, 0.95, wmap, 0.1)  # in the side margin: may not go on
    assert outside[np.abs(GRID - math.pi / 2) < 0.1].max() == 0.0
    assert outside[np.abs(GRID + math.pi / 2) < 0.1].min() == 1.0


# ------------------------------------------------------------------ Motion to Goal
@pytest.mark.parametrize("position_from", ["fused", "angles", "lengths"])
def test_position_estimate_is_exact_for_noise_free_readings(position_from: str) -> None:
    rng = np.random.default_rng(1)
    params = Params(position_from=position_from)
    for _ in range(50):
        w = rng.uniform(0.8, 5.0)
        ax = rng.uniform(-1.0, 0.0)
        anchors = ((ax, rng.uniform(-0.2, 0.2)), (ax + rng.uniform(-0.3, 0.3), w))
        p = (rng.uniform(0.2, 20.0), rng.uniform(0.1, 0.9) * w)
        state = state_at(p, anchors=anchors, tension=tuple(rng.uniform(5, 150, 2)))
        est = estimate_position(state, (False, False), None, CONFIG, params)
        assert math.dist((est.x, est.y), p) < 1e-6


def test_closed_form_positions_and_a_caught_tether_with_its_corner() -> None:
    al, ar, p = (0.0, 0.0), (-0.2, 3.0), (2.3, 1.1)
    phi_l, phi_r = tether_angle(*p, *al, 0), tether_angle(*p, *ar, 1)
    assert math.dist(position_from_angles(al, phi_l, ar, phi_r), p) < 1e-9
    assert math.dist(position_from_lengths(al, math.dist(al, p), ar, math.dist(ar, p)), p) < 1e-9
    corner = (1.2, 2.0)  # the right tether bent round it
    state = state_at(p, anchors=(al, ar), corners=(None, corner))
    est = estimate_position(state, (False, True), None, CONFIG, Params(), (None, corner))
    assert math.dist((est.x, est.y), p) < 1e-6
    est = estimate_position(state, (False, True), None, CONFIG, Params())  # left tether alone
    assert math.dist((est.x, est.y), p) < 1e-6
    # no usable reading: dead reckoning from the wheel encoders
    moving = state_at(p, wheel_speed=0.1, steer=0.0, corners=(corner, corner))
    est = estimate_position(moving, (True, True), Estimate(*p), CONFIG, Params())
    assert est.source == "dead_reckoning" and est.x == pytest.approx(p[0] + 0.01)


# ------------------------------------------------------------------ Velocity Sync
def test_velocity_sync_signs_match_eq_17_18_and_the_length_derivative() -> None:
    rng = np.random.default_rng(2)
    w = 2.0
    for _ in range(100):
        x, y = rng.uniform(0.2, 5.0), rng.uniform(0.05, 0.95) * w
        vx, vy = rng.uniform(-0.1, 0.1, 2)
        phi = (math.atan2(y, x), math.atan2(w - y, x))  # eq. 16
        s_l, s_r = tether_rates(phi, phi, (vx, vy))
        # eq. 17: closed forms in x, y
        assert s_l == pytest.approx((x * vx + y * vy) / math.hypot(x, y), abs=1e-12)
        assert s_r == pytest.approx((x * vx - (w - y) * vy) / math.hypot(x, w - y), abs=1e-12)
        # the time derivative of eq. 15's lengths, numerically
        h = 1e-6
        d_l = (math.hypot(x + vx * h, y + vy * h) - math.hypot(x - vx * h, y - vy * h)) / (2 * h)
        d_r = (math.hypot(x + vx * h, w - y - vy * h) - math.hypot(x - vx * h, w - y + vy * h)) / (
            2 * h
        )
        assert s_l == pytest.approx(d_l, abs=1e-8) and s_r == pytest.approx(d_r, abs=1e-8)
    # moving toward +y (the right anchor) pays out the left tether and reels in the right one
    s_l, s_r = tether_rates((0.5, 0.5), (0.5, 0.5), (0.0, 0.1))
    assert s_l > 0.0 > s_r


def test_velocity_sync_uses_the_measured_wheel_velocity_and_the_anchor_motion() -> None:
    p, v = (1.0, 0.3), 0.05
    state = state_at(p, wheel_speed=v, steer=0.4)
    s_l, s_r = winch_speeds(state, state.rappeller.velocity, ((0, 0), (0, 0)), (0, 0), (0, 0),
                            Params())  # fmt: skip
    vx, vy = v * math.cos(0.4), v * math.sin(0.4)
    assert s_l == pytest.approx((p[0] * vx + p[1] * vy) / math.hypot(*p))
    assert s_r == pytest.approx((p[0] * vx - (1 - p[1]) * vy) / math.hypot(p[0], 1 - p[1]))
    # an anchor retreating at u along -x with the rappeller still: pays out u cos(phi)
    u = 0.1
    s_l, s_r = winch_speeds(state, (0.0, 0.0), ((-u, 0.0), (-u, 0.0)), (0, 0), (0, 0), Params())
    assert s_l == pytest.approx(u * p[0] / math.hypot(*p))
    assert s_r == pytest.approx(u * p[0] / math.hypot(p[0], 1 - p[1]))
    # a slack tether that should carry load is taken up
    slack = state_at(p, tension=(0.0, 50.0))
    s_l, _ = winch_speeds(slack, (0.0, 0.0), ((0, 0), (0, 0)), (0, 0), (1, 1), Params())
    assert s_l == pytest.approx(-Params().take_up_speed)


# ------------------------------------------------------------------ Avoid Singularities
def test_static_force_matches_the_paper_and_triggers_at_the_threshold() -> None:
    alpha = 60.0 * DEG
    w_force = CONFIG.mass * CONFIG.gravity * math.sin(alpha)
    for phi in (5.0, 30.0, 60.0, 80.0):
        f_l, f_r = static_tensions(phi * DEG, phi * DEG, alpha, CONFIG.mass, CONFIG.gravity)
        expected = symmetric_force(phi * DEG, alpha, CONFIG.mass, CONFIG.gravity)
        assert f_l == pytest.approx(expected) and f_r == pytest.approx(expected)
        assert expected == pytest.approx(w_force / (2 * math.cos(phi * DEG)))
    # phi at which the static force equals singular_enter * F_max, for anchors 2 m apart
    params = Params()
    crit = math.acos(w_force / (2 * params.singular_enter * CONFIG.f_max))
    for dphi, active in ((-0.2 * DEG, False), (0.2 * DEG, True)):
        x = 1.0 / math.tan(crit + dphi)  # rappeller at mid-span, x below the anchors' line
        s = state_at((x, 1.0), anchors=((0.0, 0.0), (0.0, 2.0)), tension=(1.0, 1.0))
        out = avoid_singularities(s, False, CONFIG, params)
        assert out.active is active
        if active:
            assert out.anchor_velocity == (-CONFIG.anchor_speed, 0.0) and not out.hold
    # hysteresis: once active it stays until the force drops below singular_exit * F_max
    between = math.acos(w_force / ((params.singular_enter + params.singular_exit) * CONFIG.f_max))
    s = state_at((1.0 / math.tan(between), 1.0), anchors=((0.0, 0.0), (0.0, 2.0)), tension=(1, 1))
    assert avoid_singularities(s, True, CONFIG, params).active
    assert not avoid_singularities(s, False, CONFIG, params).active
    # fixed winches cannot retreat: hold
    near = state_at((0.05, 1.0), anchors=((0.0, 0.0), (0.0, 2.0)), tension=(1.0, 1.0))
    fixed = avoid_singularities(near, False, TeamConfig(anchor_speed=0.0), params)
    assert fixed.active and fixed.hold


def test_singularity_halts_the_rappeller_and_the_anchors_retreat_paying_out() -> None:
    # phi = 78.7 deg: the static force is 217 N, over F_max
    state = state_at((0.1, 1.0), goal=(0.2, 1.2), anchors=((-0.1, 0.0), (-0.1, 2.0)))
    command, memory = navigate(state, Memory(), CONFIG, Params())
    assert command.mode == "singularity" and memory.singular
    assert command.drive == (0.0, 0.0)
    assert command.anchors == ((-0.1, 0.0), (-0.1, 0.0))
    assert command.winch[0] > 0.0 and command.winch[1] > 0.0  # pays out to hold it in place


# ------------------------------------------------------------------ Haul
def test_haul_activates_on_a_stalled_rappeller_with_a_first_order_filter() -> None:
    params, dt = Params(), 0.1
    desired, stalled = (0.1, 0.0), (0.0, 0.0)
    memory, outs = HaulMemory(), []
    for _ in range(40):
        out, memory = haul(desired, stalled, 0.0, memory, params, dt)
        outs.append(out)
    n0 = params.haul_confirm
    assert not any(o.active for o in outs[: n0 - 1]) and all(o.active for o in outs[n0 - 1 :])
    # step response of tau v' = v_d - v from 0: v(n) = v_d (1 - exp(-n dt / tau))
    a = filter_gain(dt, params.haul_tau)
    assert a == pytest.approx(1.0 - math.exp(-dt / params.haul_tau))
    for n, out in enumerate(outs[n0 - 1 :], start=1):
        assert out.velocity[0] == pytest.approx(0.1 * (1.0 - math.exp(-n * dt / params.haul_tau)))
    # no haul while the wheels turn (a turn in place), nor when they keep up
    memory = HaulMemory()
    for _ in range(10):
        out, memory = haul(desired, stalled, 1.2, memory, params, dt)
        assert not out.active
        out, _ = haul(desired, (0.095, 0.0), 0.0, HaulMemory(count=5), params, dt)
        assert not out.active


def test_haul_hauls_a_weak_rappeller_over_the_bump() -> None:
    """With motors weaker than traction the wheels stall on the bump face and the encoders show
    it: without Haul the winches follow the stalled wheels and the climb stops; with it they
    pull the rappeller over (measured: 15.7 s with Haul, stuck for 60 s without)."""
    weak = {"motor_force": 12.0, "max_speed": 0.05, "radius": 0.08}
    for haul_on in (True, False):
        env = gym.make("CliffDescent-v0", scenario="bump_vertical_30", rappeller=weak)
        policy = BehaviorController(
            env.unwrapped.base_scenario, **({} if haul_on else {"haul_rel": 1e9})
        )
        info = rollout(policy, env, 0)
        assert info["is_success"] is haul_on
        assert ("haul" in info["modes"]) is haul_on


def test_haul_wins_over_fusion_in_arbitration() -> None:
    memory = Memory(haul=HaulMemory(count=10))
    command, _ = navigate(state_at((1.0, 0.5), goal=(2.0, 0.5)), memory, CONFIG, Params())
    assert command.mode == "haul"
    assert command.winch[0] > 0.0 and command.winch[1] > 0.0  # pays out toward the goal


# ------------------------------------------------------------------ Avoid Tether Catch
def test_tether_catch_is_detected_from_the_angles_and_the_corner_estimated() -> None:
    params, p, corner = Params(), (2.0, 0.9), (1.2, 0.8)
    straight = state_at((1.5, 0.5))
    memory = CatchMemory()
    for _ in range(params.calibration_steps):
        caught, memory = detect_catch(straight, memory, params, 0.1)
        assert caught == (False, False)
    bent = state_at(p, corners=(None, corner))  # the right tether bent round (1.2, 0.8)
    steps = []
    for _ in range(30):
        caught, memory = detect_catch(bent, memory, params, 0.1)
        steps.append(caught)
    first = next(k for k, c in enumerate(steps) if c[1])
    assert all(c == (False, True) for c in steps[first:]) and first < 15
    a = bent.right
    estimate = estimate_corner((a.x, a.y), a.phi_anchor, p, bent.rappeller.phi_r, 1)
    assert math.dist(estimate, corner) < 1e-9
    # the anchor-end ray of a straight tether points at the rappeller: no corner
    s = straight.right
    assert (
        estimate_corner((s.x, s.y), s.phi_anchor, (1.5, 0.5), straight.rappeller.phi_r, 1) is None
    )


def test_noisy_straight_tethers_are_not_caught() -> None:
    """The +-10 deg gimbal errors of Fig. 13 on both ends of one tether: no false catch."""
    rng, params = np.random.default_rng(3), Params()
    base = make_obs((1.5, 0.5))
    memory = CatchMemory()
    for _ in range(900):
        obs = base.copy()
        obs[[0, 2]] += rng.uniform(-10 * DEG, 10 * DEG, 2)
        caught, memory = detect_catch(snapshot(obs), memory, params, 0.1)
        assert caught == (False, False)


def test_catch_geometry_sweeps_and_enclosure() -> None:
    anchor, corner = (0.0, 3.0), Corner(2.0, 2.0, 1, 1.0)
    # crossing the anchor-corner ray beyond the corner sweeps it, short of it does not
    assert crosses_beyond((2.6, 1.4), (2.4, 2.5), anchor, corner, 0.0)
    assert not crosses_beyond((0.8, 1.9), (1.2, 2.6), anchor, corner, 0.0)
    # a corner inside the triangle of the anchors and the goal cannot be avoided
    assert encloses((0.0, 0.0), (0.0, 3.0), (3.0, 2.0), Corner(2.0, 1.8, 1, 1.0))
    assert not encloses((0.0, 0.0), (0.0, 3.0), (3.0, 2.0), Corner(2.0, 0.5, 1, 1.0))


def test_catch_makes_the_team_head_for_a_sub_goal_and_keep_the_obstacle() -> None:
    p, corner = (2.0, 0.6), (1.2, 0.8)
    state = state_at(p, goal=(2.5, 0.6), corners=(None, corner))
    memory = Memory()
    for _ in range(Params().calibration_steps):  # calibrate on straight tethers first
        _, memory = navigate(state_at(p, goal=(2.5, 0.6)), memory, CONFIG, Params())
    for _ in range(15):
        command, memory = navigate(state, memory, CONFIG, Params())
    assert command.caught == (False, True)
    assert memory.catch.freeing is not None and memory.catch.corners
    assert math.dist((memory.catch.corners[0].x, memory.catch.corners[0].y), corner) < 1e-6
    assert command.target != (2.5, 0.6)  # the sub-goal, not the goal
    # the filtered estimate still remembers the bent tether's readings from before the catch
    # was confirmed; the caught tether's corner then gives exact fixes again
    assert math.dist((command.estimate.x, command.estimate.y), p) < 0.01


# ------------------------------------------------------------------ anchor placement
def test_anchor_placement_narrows_for_vertical_legs_and_widens_for_sideways_ones() -> None:
    from baselines.anchor_placement import placement_targets

    params = Params()
    state = state_at((1.0, 2.0), anchors=((0.0, 0.0), (0.0, 4.0)))
    y_l, y_r = placement_targets(state, Estimate(1.0, 2.0), (3.0, 2.0), (0.0, 4.0), params)
    assert y_r - y_l == pytest.approx(2 * max(3.0 * math.tan(15 * DEG), 0.5))
    y_l, y_r = placement_targets(state, Estimate(1.0, 1.5), (1.0, 2.5), (0.0, 4.0), params)
    assert (y_r - y_l) / 2 == pytest.approx(1.0)  # 45 deg at the leg's middle, 1 m down
    success, _ = success_rate("default", range(3), anchor_placement=True)
    assert success == 1.0


# ------------------------------------------------------------------ SB3 interface
def test_predict_single_and_batched_and_episode_start_resets_memory() -> None:
    policy = BehaviorController("default")
    obs = np.stack([make_obs((1.0, 0.5)), make_obs((1.5, 0.3), goal=(1.0, 0.8))]).astype(np.float32)
    actions, state = policy.predict(obs)
    assert actions.shape == (2, 8) and actions.dtype == np.float32
    assert np.all(np.abs(actions) <= 1.0) and len(state) == 2
    single, _ = policy.predict(obs[0])
    assert single.shape == (8,)
    policy.reset()
    _, state = policy.predict(obs, episode_start=np.array([True, True]))
    _, state = policy.predict(obs, state=state, episode_start=np.array([False, False]))
    assert state[0].angle_count == 2
    _, state = policy.predict(obs, state=state, episode_start=np.array([True, False]))
    assert (state[0].angle_count, state[1].angle_count) == (1, 3)
    later = obs.copy()
    later[:, 24] = 0.5
    policy.predict(later, state=state)
    _, state = policy.predict(obs)  # time left jumped up: an unannounced reset
    assert state[0].angle_count == 1
    with pytest.raises(ValueError, match="25"):
        policy.predict(np.zeros((2, 24)))


@pytest.mark.slow  # the fast loop leaves it to `make test`
def test_evaluate_policy_on_the_vec_env() -> None:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.evaluation import evaluate_policy

    venv = make_vec_env("CliffDescent-v0", n_envs=2, seed=0)
    policy = BehaviorController("default")
    rewards, lengths = evaluate_policy(policy, venv, n_eval_episodes=4, return_episode_rewards=True)
    venv.close()
    assert len(rewards) == 4 and all(n < 600 for n in lengths)  # all reached before the limit
    assert min(rewards) > 0.0


# ------------------------------------------------------------------ success over seeds
@pytest.mark.slow
def test_default_success_rate() -> None:
    # measured: 49/50 seeds (scripts/controller_report.py --seeds 50 --presets default hard,
    # 2026-12-15); asserted >= 18/20
    success, infos = success_rate("default", range(20))
    assert success >= 0.9, [(i["failure_reason"], i["final_error_m"]) for i in infos]
    assert all(i["peak_tension_ratio"] < 1.0 for i in infos)


@pytest.mark.slow
def test_hard_success_rate() -> None:
    # measured: 49/50 (the same command); asserted >= 17/20 on CliffDescentHard-v0
    env = gym.make("CliffDescentHard-v0")
    policy = BehaviorController(env.unwrapped.base_scenario)
    infos = [rollout(policy, env, s) for s in range(20)]
    assert sum(i["is_success"] for i in infos) >= 17


@pytest.mark.parametrize(
    "family, presets, seeds, threshold",
    [
        # deterministic lab presets (no noise, no randomisation): measured 100%
        ("lab_triangle", ["lab_triangle_30", "lab_triangle_45", "lab_triangle_60"], 1, 1.0),
        pytest.param("bump", [f"bump_{d}_{a}" for d in ("vertical", "horizontal")
                              for a in (30, 45, 60)], 1, 1.0, marks=pytest.mark.slow),
        pytest.param("slope_change", [f"slope_change{d}_{a}" for d in ("", "_diag")
                                      for a in (15, 30, 45)], 1, 1.0, marks=pytest.mark.slow),
        # the Fig. 13 angle errors: measured 10/10 seeds on each; asserted >= 4/5
        pytest.param("sensor", ["sensor_0deg_high", "sensor_0deg_low", "sensor_90deg_high",
                                "sensor_90deg_low"], 5, 0.8, marks=pytest.mark.slow),
    ],
)  # fmt: skip
def test_paper_preset_families(family: str, presets: list[str], seeds: int, threshold) -> None:
    for preset in presets:
        success, infos = success_rate(preset, range(seeds))
        assert success >= threshold, (preset, [(i["final_error_m"], i["modes"]) for i in infos])


def test_rock_field_frees_or_accepts_the_catches_and_arrives() -> None:
    success, infos = success_rate("rock_field", range(1))  # deterministic: measured 100%
    info = infos[0]
    assert success == 1.0 and info["tether_catches"] >= 1


def test_singularity_retreat_retreats_the_anchors_and_stays_under_f_max() -> None:
    success, infos = success_rate("singularity_retreat", range(1))  # deterministic
    info = infos[0]
    assert success == 1.0
    assert info["modes"].get("singularity", 0) > 0  # Fig. 4: the anchors retreated
    assert max(a[0] for a in info["anchor_positions"]) < -0.2 - 0.05
    assert info["peak_tension_ratio"] < 1.0


@pytest.mark.slow
def test_field_cliff_descent() -> None:
    # measured: 2/2, final error about 0.2 m (the tolerance), 25 m down at 70 deg; an episode
    # of 2,500 steps takes under a second, so it needs no slow mark
    success, infos = success_rate("field_cliff", range(2))
    assert success == 1.0, [i["final_error_m"] for i in infos]


# ------------------------------------------------------------------ decentralised form
@pytest.mark.parametrize(
    "scenario", ["default", pytest.param("rock_field", marks=pytest.mark.slow)]
)
def test_decentralised_form_commands_the_team_forms_actions(scenario: str) -> None:
    """Each robot on its own PettingZoo view (clean radio) = the team policy, whole episodes."""
    from baselines.decentralised import DecentralisedController
    from cliffbot_env import cliff_descent_v0

    env = cliffbot_env.make_env(scenario)
    cycles = env.spec.max_episode_steps
    team_env = cliff_descent_v0.parallel_env(scenario=scenario, max_cycles=cycles)
    team = BehaviorController(env.unwrapped.base_scenario)
    robots = DecentralisedController(env.unwrapped.base_scenario)
    obs, _ = env.reset(seed=3)
    observations, _ = team_env.reset(seed=3)
    start = True
    while True:
        joint, _ = team.predict(obs, episode_start=np.array([start]))
        start = False
        actions = robots.act(observations)
        expected = team_env.split_action(joint)
        for agent, action in actions.items():
            assert np.array_equal(action, expected[agent]), agent
        obs, _, terminated, truncated, info = env.step(joint)
        observations, _, _, _, infos = team_env.step(actions)
        assert infos["rappeller_0"]["position"] == info["position"]
        if terminated or truncated:
            break
    assert info["is_success"] and not team_env.agents


def test_decentralised_form_runs_on_a_faulty_radio() -> None:
    """With latency and dropout each robot acts on stale team state; the team still works."""
    from baselines.decentralised import DecentralisedController
    from cliffbot_env import cliff_descent_v0

    team_env = cliff_descent_v0.parallel_env(
        scenario="default", radio={"latency_s": 0.2, "dropout": 0.2}
    )
    robots = DecentralisedController(cliffbot_env.make_scenario("default"))
    observations, _ = team_env.reset(seed=1)
    while team_env.agents:
        observations, _, _, _, infos = team_env.step(robots.act(observations))
    assert np.isfinite(infos["rappeller_0"]["final_error_m"])
