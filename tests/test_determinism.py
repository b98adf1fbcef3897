"""Bit-exact, multi-episode determinism and the types and freshness of what the env returns.

Gymnasium's own checks compare one reset and a step or two, with tolerances; these run two envs
side by side over several episodes (seeded once, then ``reset()`` without a seed, so the
generator must be kept rather than reseeded) and compare everything exactly.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import cliffbot_env  # noqa: F401  (registers the ids)
from cliffbot_env.envs.cliff_descent import CliffDescentEnv

pytestmark = pytest.mark.filterwarnings("error")

SCENARIOS = ["default", "hard", "rock_field"]
EPISODE_STEPS = 300  # a TimeLimit shorter than the scenarios' own, for several episodes
TOTAL_STEPS = 1100


def _make(scenario: str) -> gym.Env:
    return gym.make("CliffDescent-v0", scenario=scenario, max_episode_steps=EPISODE_STEPS)


def _actions(n: int, seed: int) -> np.ndarray:
    """Pre-generated actions: random, then full commands, then a descent toward the rocks.

    The pattern repeats every 300 steps, so episodes end by the time limit, by failure and by
    success, and the rappeller reaches the rocks (pymunk contact path, tether wraps).
    """
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1.0, 1.0, (n, 8))
    for start in range(0, n, 300):
        extreme = actions[start + 100 : start + 160]
        extreme[:] = rng.choice([-1.0, 1.0], extreme.shape)
        descent = actions[start + 160 : start + 300]
        descent[:, 0] = 1.0  # drive down the slope
        descent[:, 1] = rng.choice([-1.0, 1.0])  # and to one side
        descent[:, 2:4] = 0.6  # paying out both tethers
        descent[:, 4:] *= 0.2
    return actions.astype(np.float32)


def _assert_same(a, b, where: str) -> None:
    """Exact equality of nested env outputs (types included; NaN equals NaN)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        assert type(a) is type(b), where
        assert a.dtype == b.dtype and a.shape == b.shape, where
        assert np.array_equal(a, b, equal_nan=True), where
        return
    assert type(a) is type(b), f"{where}: {type(a).__name__} vs {type(b).__name__}"
    if isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for key in a:
            _assert_same(a[key], b[key], f"{where}[{key!r}]")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            _assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, float) and math.isnan(a):
        assert math.isnan(b), where
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


def _assert_valid_obs(env: gym.Env, obs: np.ndarray, where: str) -> None:
    assert type(obs) is np.ndarray and obs.dtype == np.float32, where
    assert obs.shape == env.observation_space.shape, where
    assert np.isfinite(obs).all(), f"{where}: non-finite observation {obs}"
    assert env.observation_space.contains(obs), where


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_multi_episode_bit_exact(scenario: str) -> None:
    env_a, env_b = _make(scenario), _make(scenario)
    actions = _actions(TOTAL_STEPS, seed=1)
    obs_a, info_a = env_a.reset(seed=77)
    obs_b, info_b = env_b.reset(seed=77)
    _assert_same((obs_a, info_a), (obs_b, info_b), "reset 0")
    episodes, scenarios = 1, [env_a.unwrapped.scenario]
    for t, action in enumerate(actions):
        out_a = env_a.step(action)
        out_b = env_b.step(action.copy())
        _assert_same(out_a, out_b, f"step {t}")
        _assert_valid_obs(env_a, out_a[0], f"step {t}")
        if out_a[2] or out_a[3]:
            obs_a, info_a = env_a.reset()
            obs_b, info_b = env_b.reset()
            _assert_same((obs_a, info_a), (obs_b, info_b), f"reset {episodes}")
            _assert_valid_obs(env_a, obs_a, f"reset {episodes}")
            assert env_a.unwrapped.scenario == env_b.unwrapped.scenario
            scenarios.append(env_a.unwrapped.scenario)
            episodes += 1
    assert episodes >= 4, f"only {episodes} episodes in {TOTAL_STEPS} steps"
    if env_a.unwrapped.base_scenario.randomize is not None:
        # reset() without a seed moves the kept generator on: a new scenario each episode
        assert len({repr(s) for s in scenarios}) == len(scenarios)
    env_a.close()
    env_b.close()


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_reset_with_same_seed_repeats(scenario: str) -> None:
    env = _make(scenario)
    first = env.reset(seed=5)
    for action in _actions(50, seed=1):
        env.step(action)
    again = env.reset(seed=5)
    _assert_same(first, again, "reset(seed=5) twice")
    assert env.unwrapped.scenario is not None
    env.close()


def test_unseeded_reset_keeps_the_generator() -> None:
    """``reset()`` after ``reset(seed=s)`` continues the seeded stream, in a fresh env too."""
    env_a, env_b = _make("default"), _make("default")
    env_a.reset(seed=3)
    second_a = env_a.reset()
    env_b.reset(seed=3)
    second_b = env_b.reset()
    _assert_same(second_a, second_b, "second reset")
    assert env_a.unwrapped.scenario == env_b.unwrapped.scenario
    first = _make("default").reset(seed=3)
    assert not np.array_equal(first[0], second_a[0])


def test_different_seeds_give_different_scenarios() -> None:
    env = _make("default")
    scenarios, observations = [], []
    for seed in range(6):
        obs, _ = env.reset(seed=seed)
        scenarios.append(env.unwrapped.scenario)
        observations.append(obs)
    assert len({repr(s) for s in scenarios}) == len(scenarios)
    for i in range(len(observations)):
        for j in range(i):
            assert not np.array_equal(observations[i], observations[j])
    env.close()


@pytest.mark.parametrize("scenario", ["default", "rock_field"])
def test_observations_are_fresh_arrays(scenario: str) -> None:
    """Scribbling over returned arrays and infos changes nothing that comes after."""
    mutated, clean = _make(scenario), _make(scenario)
    obs_m, info_m = mutated.reset(seed=8)
    obs_c, _ = clean.reset(seed=8)
    previous = obs_m
    obs_m[:] = 1e6
    info_m["reward_terms"]["poison"] = 1.0
    for t, action in enumerate(_actions(200, seed=9)):
        obs_m, reward_m, term_m, trunc_m, info_m = mutated.step(action)
        obs_c, reward_c, term_c, trunc_c, _ = clean.step(action)
        assert obs_m is not previous and not np.shares_memory(obs_m, previous)
        assert np.array_equal(obs_m, obs_c), f"step {t}"
        assert (reward_m, term_m, trunc_m) == (reward_c, term_c, trunc_c)
        previous = obs_m
        obs_m[:] = -1e6
        info_m["position"] = (float("nan"), float("nan"))
        info_m["reward_terms"].clear()
        if term_m or trunc_m:
            obs_m, _ = mutated.reset()
            clean.reset()
    mutated.close()
    clean.close()


def _plain(value, where: str) -> None:
    """Infos hold plain Python values (no numpy scalars), as the task module promises."""
    if isinstance(value, dict):
        for key, item in value.items():
            assert type(key) is str, where
            _plain(item, f"{where}[{key!r}]")
    elif isinstance(value, (list, tuple)):
        for i, item in enumerate(value):
            _plain(item, f"{where}[{i}]")
    else:
        assert value is None or type(value) in (bool, int, float, str), (
            f"{where} is {type(value).__name__}"
        )


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_return_types(scenario: str) -> None:
    env = _make(scenario)
    obs, info = env.reset(seed=4)
    _assert_valid_obs(env, obs, "reset")
    _plain(info, "info")
    ended = 0
    for t, action in enumerate(_actions(400, seed=4)):
        obs, reward, terminated, truncated, info = env.step(action)
        assert type(reward) is float and math.isfinite(reward), f"step {t}: {reward!r}"
        assert type(terminated) is bool and type(truncated) is bool, f"step {t}"
        _assert_valid_obs(env, obs, f"step {t}")
        _plain(info, f"step {t} info")
        assert type(info["is_success"]) is bool
        assert info["failure_reason"] is None or type(info["failure_reason"]) is str
        if terminated or truncated:
            ended += 1
            obs, info = env.reset()
            _assert_valid_obs(env, obs, f"reset after step {t}")
    assert ended >= 1
    env.close()


def test_observation_space_covers_randomized_width() -> None:
    env = CliffDescentEnv("default", width=2.0, randomize={"width": [11.0, 12.0]})
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        _assert_valid_obs(env, obs, f"reset(seed={seed})")
