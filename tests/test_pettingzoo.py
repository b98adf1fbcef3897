"""The PettingZoo team env ``cliffbot_env.cliff_descent_v0``: peer suites, equivalence with
``CliffDescent-v0``, the radio model, state, pickling and bad input.

The per-agent layouts below are written out from the documented tables (not taken from the
implementation), so the tests check the documentation as well as the code.
"""

from __future__ import annotations

import importlib
import importlib.util
import math
import pickle
import warnings
from collections.abc import Callable

import gymnasium as gym
import numpy as np
import pytest

pettingzoo = pytest.importorskip("pettingzoo")

with warnings.catch_warnings():  # pettingzoo.test imports connect_four_v3, which warns
    warnings.simplefilter("ignore", DeprecationWarning)
    from pettingzoo.test import (
        api_test,
        max_cycles_test,
        parallel_api_test,
        parallel_seed_test,
        render_test,
        seed_test,
        state_test,
    )

from cliffbot_env import cliff_descent_v0  # noqa: E402
from cliffbot_env.envs.cliff_descent import CliffDescentEnv  # noqa: E402
from cliffbot_env.envs.team import CliffDescentTeamEnv, observation_names  # noqa: E402
from cliffbot_env.radio import RadioConfig  # noqa: E402
from cliffbot_env.sensors import true_readings  # noqa: E402

AGENTS = ("anchor_0", "anchor_1", "rappeller_0")
# joint-action indices (CliffDescent-v0's ACTION_NAMES order) of each agent's action entries
ACTION_COLS = {"anchor_0": [2, 4, 5], "anchor_1": [3, 6, 7], "rappeller_0": [0, 1]}
# single-env observation indices (SENSOR_NAMES order) of each robot's own sensors
OWN_COLS = {
    "anchor_0": [0, 1, 4, 5, 6, 18, 19],
    "anchor_1": [7, 8, 11, 12, 13, 20, 21],
    "rappeller_0": [2, 3, 9, 10, 14, 15, 16, 17],
}
# where, in receiver's observation, sender's received sensors and their age sit
TEAM = {
    ("anchor_0", "anchor_1"): (slice(10, 17), 25),
    ("anchor_0", "rappeller_0"): (slice(17, 25), 26),
    ("anchor_1", "anchor_0"): (slice(10, 17), 25),
    ("anchor_1", "rappeller_0"): (slice(17, 25), 26),
    ("rappeller_0", "anchor_0"): (slice(11, 18), 25),
    ("rappeller_0", "anchor_1"): (slice(18, 25), 26),
}
LINKS = list(TEAM)
GYM_IDS = {
    "default": "CliffDescent-v0",
    "hard": "CliffDescentHard-v0",
    "lab_triangle_60": "CliffDescentLab-v0",
}


def own(obs: np.ndarray, agent: str) -> np.ndarray:
    return obs[: len(OWN_COLS[agent])]


def task(obs: np.ndarray, agent: str) -> np.ndarray:
    n = len(OWN_COLS[agent])
    return obs[n : n + 3]


def merge(observations: dict[str, np.ndarray]) -> np.ndarray:
    """The single env's 25-vector from the per-agent observations (documented layout)."""
    out = np.full(25, np.nan, np.float32)
    for agent in AGENTS:
        out[OWN_COLS[agent]] = own(observations[agent], agent)
        out[22:] = task(observations[agent], agent)
    assert all((task(observations[a], a) == out[22:]).all() for a in AGENTS)
    return out


def split(joint: np.ndarray) -> dict[str, np.ndarray]:
    return {a: joint[cols].copy() for a, cols in ACTION_COLS.items()}


def uniform(rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(-1.0, 1.0, 8).astype(np.float32)


def drift(rng: np.random.Generator) -> np.ndarray:
    """Drive across the face while paying out: ends in a failure (left_workspace)."""
    a = uniform(rng)
    a[:4] = (0.3, 1.0, 1.0, 1.0)
    return a


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def rollout(
    env: CliffDescentTeamEnv, seed: int | None, actions_seed: int, cycles: int = 10**6
) -> list[dict[str, np.ndarray]]:
    """Per-cycle observations of an episode under uniform random joint actions."""
    rng = np.random.default_rng(actions_seed)
    obs, _ = env.reset(seed=seed)
    history = [obs]
    while env.agents and len(history) <= cycles:
        obs, *_ = env.step(split(uniform(rng)))
        history.append(obs)
    return history


# ---------------------------------------------------------------------- PettingZoo's suites
def test_api_test() -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        api_test(cliff_descent_v0.env(), num_cycles=300)
    messages = {str(w.message) for w in caught}
    # heterogeneous robots: the bounds differ (the sizes are all 27); expected, see CONVENTIONS
    assert messages <= {"Agents have different observation space sizes"}, messages


@pytest.mark.parametrize("radio", [None, {"rate_hz": 5.0, "latency_s": 0.3, "dropout": 0.5}])
def test_parallel_api_test(radio: dict | None) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(cliff_descent_v0.parallel_env(radio=radio), num_cycles=700)


def test_seed_tests() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        seed_test(cliff_descent_v0.env, num_cycles=200)
        parallel_seed_test(cliff_descent_v0.parallel_env, num_cycles=200)


def test_max_cycles_test() -> None:
    max_cycles_test(cliff_descent_v0)


def test_state_test() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        state_test(cliff_descent_v0.env(), cliff_descent_v0.parallel_env(), num_cycles=50)


@pytest.mark.skipif(
    importlib.util.find_spec("cliffbot_env.render") is None, reason="no renderer yet"
)
def test_render_test(monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("pygame")
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    monkeypatch.setenv("SDL_AUDIODRIVER", "dummy")
    render_test(cliff_descent_v0.env)


@pytest.mark.skipif(
    importlib.util.find_spec("cliffbot_env.render") is None, reason="no renderer yet"
)
def test_rendering_changes_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("pygame")
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    plain = cliff_descent_v0.parallel_env()
    drawn = cliff_descent_v0.parallel_env(render_mode="rgb_array")
    rng = np.random.default_rng(0)
    a, _ = plain.reset(seed=5)
    b, _ = drawn.reset(seed=5)
    for _ in range(30):
        frame = drawn.render()
        assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
        assert all(same_bits(a[k], b[k]) for k in AGENTS)
        actions = split(uniform(rng))
        a, *_ = plain.step(actions)
        b, *_ = drawn.step(actions)
    drawn.close()
    drawn.close()  # twice is safe
    with pytest.warns(UserWarning, match="render_mode"):
        assert plain.render() is None


# ---------------------------------------------------------------------- spaces and layout
def test_spaces_and_agents() -> None:
    env = cliff_descent_v0.parallel_env()
    assert env.possible_agents == list(AGENTS)
    assert env.agents == []
    obs, infos = env.reset(seed=0)
    assert env.agents == list(AGENTS) and set(obs) == set(infos) == set(AGENTS)
    for agent in AGENTS:
        assert env.observation_space(agent) is env.observation_space(agent)
        assert env.action_space(agent) is env.action_space(agent)
        act = env.action_space(agent)
        assert act.shape == (len(ACTION_COLS[agent]),) and act.dtype == np.float32
        assert (act.low == -1).all() and (act.high == 1).all()
        space = env.observation_space(agent)
        assert space.shape == (27,) and space.dtype == np.float32
        assert np.isfinite(space.low).all() and np.isfinite(space.high).all()
        assert len(observation_names(agent)) == 27
        assert space.contains(obs[agent])
    with pytest.raises(ValueError, match="unknown agent 'anchor_9'"):
        env.observation_space("anchor_9")
    # the bounds of each block are those of CliffDescent-v0's channels
    single = CliffDescentEnv()
    for (receiver, sender), (block, age) in TEAM.items():
        space = env.observation_space(receiver)
        assert (space.low[block] == single.observation_space.low[OWN_COLS[sender]]).all()
        assert (space.high[block] == single.observation_space.high[OWN_COLS[sender]]).all()
        assert space.low[age] == 0 and space.high[age] == pytest.approx(60.0)


def test_observations_and_infos_are_fresh() -> None:
    env = cliff_descent_v0.parallel_env()
    obs, infos = env.reset(seed=0)
    before = {a: o.copy() for a, o in obs.items()}
    nxt, rewards, terms, truncs, infos = env.step(
        {a: np.zeros(len(c)) for a, c in ACTION_COLS.items()}
    )
    for a in AGENTS:
        nxt[a][:] = 0.0
        assert same_bits(obs[a], before[a])
        assert type(rewards[a]) is float and type(terms[a]) is bool and type(truncs[a]) is bool
    assert infos["anchor_0"] is not infos["anchor_1"]
    assert infos["anchor_0"] == infos["rappeller_0"]
    assert len({rewards[a] for a in AGENTS}) == 1


# ---------------------------------------------------------------------- equivalence
def run_pair(
    single: gym.Env, par: CliffDescentTeamEnv, seed: int, policy: Callable, timelimit: bool
) -> tuple[int, bool, bool, str | None]:
    """Run both envs over a whole episode and compare every step bit for bit."""
    obs_s, info_s = single.reset(seed=seed)
    obs_p, infos_p = par.reset(seed=seed)
    rng = np.random.default_rng(seed + 100)
    steps = 0
    while True:
        assert same_bits(merge(obs_p), obs_s), f"observation differs at step {steps}"
        for receiver, sender in LINKS:  # clean radio: this cycle's readings, age 0
            block, age = TEAM[receiver, sender]
            assert same_bits(obs_p[receiver][block], own(obs_p[sender], sender))
            assert obs_p[receiver][age] == 0.0
        for a in AGENTS:
            assert infos_p[a] == info_s
            assert infos_p[a]["position"] == info_s["position"]
            assert infos_p[a]["tension_n"] == info_s["tension_n"]
        joint = policy(rng)
        obs_s, r_s, te_s, tr_s, info_s = single.step(joint)
        obs_p, r_p, te_p, tr_p, infos_p = par.step(split(joint))
        steps += 1
        if timelimit:  # TimeLimit flags truncation on the last step even when it terminates
            tr_s = tr_s and not te_s
        assert r_p == dict.fromkeys(AGENTS, r_s)
        assert te_p == dict.fromkeys(AGENTS, te_s) and tr_p == dict.fromkeys(AGENTS, tr_s)
        if te_s or tr_s:
            assert par.agents == []
            assert same_bits(merge(obs_p), obs_s) and all(infos_p[a] == info_s for a in AGENTS)
            return steps, te_s, tr_s, info_s["failure_reason"]
        assert par.agents == list(AGENTS)


def _check_equivalence(
    make_single: Callable[[], gym.Env], max_cycles: int | None, scenario: str, timelimit: bool
) -> None:
    single = make_single()
    par = cliff_descent_v0.parallel_env(scenario=scenario, max_cycles=max_cycles)
    ends = set()
    for seed, policy in ((0, uniform), (2, uniform), (3, uniform), (1, drift), (4, drift)):
        _, te, _, _ = run_pair(single, par, seed, policy, timelimit)
        ends.add("terminated" if te else "truncated")
    assert ends == {"terminated", "truncated"}, ends  # both ends are exercised


@pytest.mark.parametrize(
    "scenario", ["default", "hard", pytest.param("lab_triangle_60", marks=pytest.mark.slow)]
)
def test_equivalent_to_gym_make(scenario: str) -> None:
    gym_id = GYM_IDS[scenario]
    steps = gym.spec(gym_id).max_episode_steps
    _check_equivalence(lambda: gym.make(gym_id), steps, scenario, timelimit=True)


@pytest.mark.parametrize(
    "scenario", ["default", "hard", pytest.param("lab_triangle_60", marks=pytest.mark.slow)]
)
def test_equivalent_to_unwrapped(scenario: str) -> None:
    _check_equivalence(lambda: CliffDescentEnv(scenario=scenario), None, scenario, False)


def test_termination_on_the_last_cycle_is_not_a_truncation() -> None:
    single = CliffDescentEnv()
    single.reset(seed=1)
    rng, n, te = np.random.default_rng(0), 0, False
    joints = []
    while not te:
        joints.append(drift(rng))
        _, _, te, tr, info = single.step(joints[-1])
        n += 1
        assert not tr
    par = cliff_descent_v0.parallel_env(max_cycles=n)
    par.reset(seed=1)
    for joint in joints:
        _, _, terms, truncs, infos = par.step(split(joint))
    assert terms == dict.fromkeys(AGENTS, True) and truncs == dict.fromkeys(AGENTS, False)
    assert infos["anchor_0"]["failure_reason"] == info["failure_reason"] is not None


@pytest.mark.parametrize(("max_cycles", "end"), [(10, 10), (50, 30), (None, 30)])
def test_max_cycles_and_time_budget(max_cycles: int | None, end: int) -> None:
    """max_cycles shortens an episode; the scenario's time_limit_s (3 s here) bounds it."""
    env = cliff_descent_v0.parallel_env(max_cycles=max_cycles, time_limit_s=3.0)
    history = rollout(env, 0, 0)
    assert len(history) == end + 1
    assert task(history[-1]["rappeller_0"], "rappeller_0")[2] == np.float32(1 - end / 30)
    assert env.observation_space("anchor_0").high[25] == np.float32(end / 10)


def test_split_and_merge_helpers() -> None:
    env = cliff_descent_v0.parallel_env()
    joint = np.arange(8, dtype=np.float32) / 10
    parts = env.split_action(joint)
    assert all(same_bits(parts[a], split(joint)[a]) for a in AGENTS)
    with pytest.raises(RuntimeError, match="reset"):
        env.joint_action(parts)
    obs, _ = env.reset(seed=0)
    assert env.joint_action(parts) == joint.tolist()
    assert same_bits(env.merge_observations(obs), merge(obs))


# ---------------------------------------------------------------------- determinism, pickling
@pytest.mark.parametrize("radio", [None, {"dropout": 0.3, "latency_s": 0.2, "rate_hz": 5.0}])
def test_multi_episode_bit_exact(radio: dict | None) -> None:
    envs = [cliff_descent_v0.parallel_env(radio=radio, max_cycles=250) for _ in range(2)]
    results = []
    for env in envs:
        rng = np.random.default_rng(7)
        trace = []
        for episode, seed in enumerate((3, None, None, 11)):
            obs, infos = env.reset(seed=seed)
            trace.append((obs, infos, env.state()))
            while env.agents:
                out = env.step(split(uniform(rng)))
                trace.append((*out, env.state()))
            trace.append(("end", episode))
        results.append(trace)
    a, b = results
    assert len(a) == len(b) > 4 * 20
    for x, y in zip(a, b):
        assert len(x) == len(y)
        for u, v in zip(x, y):
            if isinstance(u, np.ndarray):
                assert same_bits(u, v)
            elif isinstance(u, dict) and u and isinstance(next(iter(u.values())), np.ndarray):
                assert u.keys() == v.keys() and all(same_bits(u[k], v[k]) for k in u)
            else:
                assert u == v


def test_pickle_round_trip() -> None:
    env = cliff_descent_v0.parallel_env(
        scenario="hard", max_cycles=120, radio={"dropout": 0.2}, gravity="mars"
    )
    env.reset(seed=4)
    clone = pickle.loads(pickle.dumps(env))
    assert isinstance(clone, CliffDescentTeamEnv)
    assert clone.max_cycles == 120 and clone.radio_config == RadioConfig(dropout=0.2)
    assert clone.base_scenario == env.base_scenario
    a, b = rollout(env, 9, 1), rollout(clone, 9, 1)
    assert len(a) == len(b) == 121
    assert all(same_bits(x[k], y[k]) for x, y in zip(a, b) for k in AGENTS)
    aec = pickle.loads(pickle.dumps(cliff_descent_v0.env()))
    aec.reset(seed=0)
    assert aec.agent_selection == "anchor_0"


def test_registry() -> None:
    if not hasattr(pettingzoo, "make"):
        pytest.skip("this PettingZoo has no registry")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        importlib.reload(cliff_descent_v0)  # registering twice is silent
        par = pettingzoo.make("parallel", "cliffbot/cliff_descent_v0")
        aec = pettingzoo.make("aec", "cliffbot/cliff_descent_v0", radio={"latency_s": 0.1})
        hard = pettingzoo.make("parallel", "cliffbot/cliff_descent_hard_v0")
    assert isinstance(par, pettingzoo.ParallelEnv) and par.max_cycles == 600
    assert isinstance(aec, pettingzoo.AECEnv)
    assert aec.unwrapped.radio_config.latency_s == 0.1
    assert hard.max_cycles == 900 and hard.base_scenario.name == "hard"


# ---------------------------------------------------------------------- the radio
@pytest.mark.parametrize(
    ("radio", "period", "delay"),
    [
        ({"latency_s": 0.3}, 1, 3),
        ({"latency_s": 0.25}, 1, 3),
        ({"rate_hz": 5.0}, 2, 0),
        ({"rate_hz": 5.0, "latency_s": 0.25}, 2, 3),
        ({"rate_hz": 2.5, "latency_s": 0.1}, 4, 1),
    ],
)
def test_radio_rate_and_latency(radio: dict, period: int, delay: int) -> None:
    env = cliff_descent_v0.parallel_env(radio=radio, max_cycles=40)
    history = rollout(env, 3, 0)
    clean = rollout(cliff_descent_v0.parallel_env(max_cycles=40), 3, 0)
    assert len(history) == 41
    for t, obs in enumerate(history):
        # the last message delivered by cycle t was sent at cycle s (0: the initial exchange)
        s = max(0, (t - delay) // period * period) if t >= delay else 0
        for receiver, sender in LINKS:
            block, age = TEAM[receiver, sender]
            assert same_bits(obs[receiver][block], own(history[s][sender], sender)), (t, s)
            assert obs[receiver][age] == np.float32((t - s) * 0.1), (t, s)
        for a in AGENTS:  # the radio never changes what a robot measures
            assert same_bits(own(obs[a], a), own(clean[t][a], a))


def test_dropout_one_never_updates_the_team_state() -> None:
    env = cliff_descent_v0.parallel_env(radio={"dropout": 1.0}, max_cycles=200)
    history = rollout(env, 5, 0)
    first = history[0]
    for t, obs in enumerate(history):
        for receiver, sender in LINKS:
            block, age = TEAM[receiver, sender]
            assert same_bits(obs[receiver][block], own(first[sender], sender))
            assert obs[receiver][age] == np.float32(t * 0.1)
        assert all(env.observation_space(a).contains(obs[a]) for a in AGENTS)
    moved = [own(obs["rappeller_0"], "rappeller_0") for obs in history]
    assert not all(same_bits(moved[0], m) for m in moved)  # the robots' own readings change


def test_dropout_is_seeded_and_leaves_sensor_noise_alone() -> None:
    def run(seed: int) -> list[dict[str, np.ndarray]]:
        return rollout(
            cliff_descent_v0.parallel_env(radio={"dropout": 0.5}, max_cycles=100), seed, 0
        )

    a, b, c = run(1), run(1), run(2)
    clean = rollout(cliff_descent_v0.parallel_env(max_cycles=100), 1, 0)
    ages_a = np.array([[o[r][TEAM[r, s][1]] for r, s in LINKS] for o in a])
    ages_c = np.array([[o[r][TEAM[r, s][1]] for r, s in LINKS] for o in c])
    assert all(same_bits(x[k], y[k]) for x, y in zip(a, b) for k in AGENTS)
    assert not np.array_equal(ages_a, ages_c)
    assert 0.3 < (ages_a[1:] == 0).mean() < 0.7  # about half the messages arrive
    for t, obs in enumerate(a):
        for k in AGENTS:
            assert same_bits(own(obs[k], k), own(clean[t][k], k))
        for receiver, sender in LINKS:  # the content is the reading of the cycle it was sent
            block, age = TEAM[receiver, sender]
            sent = t - round(float(obs[receiver][age]) / 0.1)
            assert same_bits(obs[receiver][block], own(a[sent][sender], sender))


def test_unseeded_reset_after_seeded_reset_is_reproducible_with_dropout() -> None:
    def run() -> list[dict[str, np.ndarray]]:
        env = cliff_descent_v0.parallel_env(radio={"dropout": 0.5}, max_cycles=30)
        rollout(env, 8, 0)
        return rollout(env, None, 1)

    a, b = run(), run()
    assert all(same_bits(x[k], y[k]) for x, y in zip(a, b) for k in AGENTS)


@pytest.mark.parametrize(
    ("radio", "match"),
    [
        ({"rate_hz": 0.0}, "rate_hz"),
        ({"rate_hz": 20.0}, "rate_hz"),
        ({"latency_s": -0.1}, "latency_s"),
        ({"dropout": 1.5}, "dropout"),
        ({"dropout": math.nan}, "dropout"),
        ({"drop": 0.1}, "unknown radio option"),
        ("noisy", "radio must be"),
    ],
)
def test_radio_config_errors(radio: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        cliff_descent_v0.parallel_env(radio=radio)


# ---------------------------------------------------------------------- state
def test_state_holds_ground_truth() -> None:
    env = cliff_descent_v0.parallel_env()
    with pytest.raises(RuntimeError, match="reset"):
        env.state()
    obs, infos = env.reset(seed=2)
    rng = np.random.default_rng(0)
    for _ in range(20):
        obs, _, _, _, infos = env.step(split(uniform(rng)))
    state = env.state()
    assert env.state_space.shape == (29,) and env.state_space.contains(state)
    truth = np.clip(
        np.array(true_readings(env.sim), np.float32),
        env.state_space.low[:22],
        env.state_space.high[:22],
    )
    assert same_bits(state[:22], truth)
    assert same_bits(state[22:25], task(obs["anchor_0"], "anchor_0"))
    assert same_bits(state[25:27], np.array(infos["anchor_0"]["position"], np.float32))
    assert same_bits(state[27:29], np.array(infos["anchor_0"]["velocity"], np.float32))
    assert not np.array_equal(state[:22], merge(obs)[:22])  # noisy sensors differ from truth


# ---------------------------------------------------------------------- bad input
def good() -> dict[str, np.ndarray]:
    return {a: np.zeros(len(c), np.float32) for a, c in ACTION_COLS.items()}


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda a: a.pop("anchor_1"), r"missing action for agent\(s\) anchor_1"),
        (lambda a: a.update(anchor_2=np.zeros(3)), r"unknown agent 'anchor_2'"),
        (
            lambda a: a.update(anchor_0=np.array([0.0, math.nan, 0.0])),
            r"anchor_0 action\[1\] is nan",
        ),
        (
            lambda a: a.update(rappeller_0=np.array([math.inf, 0.0])),
            r"rappeller_0 action\[0\] is inf",
        ),
        (lambda a: a.update(anchor_1=np.array([-math.inf, 0, 0])), r"anchor_1 action\[0\] is -inf"),
        (
            lambda a: a.update(anchor_0=np.zeros(2)),
            r"anchor_0 action has shape \(2,\), expected \(3,\)",
        ),
        (lambda a: a.update(rappeller_0=[[0.0, 0.0]]), r"rappeller_0 action has shape \(1, 2\)"),
        (lambda a: a.update(rappeller_0=None), r"rappeller_0 action has shape \(\)"),
        (lambda a: a.update(anchor_1="fast"), r"anchor_1 action 'fast' is not numeric"),
    ],
)
def test_bad_actions_raise_and_change_nothing(change: Callable, match: str) -> None:
    env, ref = cliff_descent_v0.parallel_env(), cliff_descent_v0.parallel_env()
    env.reset(seed=1)
    ref.reset(seed=1)
    actions = good()
    change(actions)
    with pytest.raises(ValueError, match=match):
        env.step(actions)
    a, b = env.step(good())[0], ref.step(good())[0]  # the rejected cycle left no trace
    assert all(same_bits(a[k], b[k]) for k in AGENTS)


def test_bad_calls() -> None:
    env = cliff_descent_v0.parallel_env(max_cycles=2)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(good())
    env.reset(seed=0)
    with pytest.raises(ValueError, match="must be a dict"):
        env.step([np.zeros(3), np.zeros(3), np.zeros(2)])
    env.step(good())
    env.step(good())
    assert env.agents == []
    with pytest.raises(ValueError, match="finished agent 'anchor_0'"):
        env.step(good())
    with pytest.raises(RuntimeError, match="episode has ended"):
        env.step({})
    with pytest.raises(ValueError, match="max_cycles"):
        cliff_descent_v0.parallel_env(max_cycles=0)


def test_out_of_range_actions_are_clipped() -> None:
    env, ref = cliff_descent_v0.parallel_env(), cliff_descent_v0.parallel_env()
    env.reset(seed=1)
    ref.reset(seed=1)
    big = {"anchor_0": [5.0, -3.0, 1.0], "anchor_1": [-2.0, 0.5, 9.0], "rappeller_0": [1.5, -1.5]}
    clipped = {a: np.clip(np.array(v), -1, 1) for a, v in big.items()}
    a, b = env.step(big)[0], ref.step(clipped)[0]
    assert all(same_bits(a[k], b[k]) for k in AGENTS)


def test_aec_checks_each_action_when_given() -> None:
    env = cliff_descent_v0.env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"anchor_0 action\[0\] is nan"):
        env.step(np.array([math.nan, 0.0, 0.0], np.float32))
    env.step(np.zeros(3, np.float32))
    with pytest.raises(ValueError, match=r"anchor_1 action has shape \(2,\), expected \(3,\)"):
        env.step(np.zeros(2, np.float32))
    env = cliff_descent_v0.env(max_cycles=1)
    env.reset(seed=0)
    for agent in env.agent_iter(3):
        env.step(env.action_space(agent).sample())
    assert env.truncations[env.agent_selection]
    with pytest.raises(ValueError, match="finished agent"):
        env.step(np.zeros(3, np.float32))
    env.step(None)
