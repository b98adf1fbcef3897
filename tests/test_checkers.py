"""Peer checkers and registration, run on every registered variant with warnings as errors.

Gymnasium's ``check_env`` (with and without the render check) and ``check_environments_match``
(two fresh envs, ``render_mode=None`` vs ``"rgb_array"``, an env vs its pickled copy), SB3's
``check_env``, ``gym.make_vec`` in ``"sync"`` and ``"async"`` (spawn) mode, ``gym.make`` in a fresh
interpreter, and idempotent registration (CONTRIBUTING.md, "Peer checks").
"""

from __future__ import annotations

import importlib.util
import pickle
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from conftest import REPO, subprocess_env
from gymnasium.utils.env_checker import check_env as gym_check_env
from gymnasium.utils.env_match import check_environments_match
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import cliffbot_env
from cliffbot_env.envs.cliff_descent import CliffDescentEnv

pytestmark = pytest.mark.filterwarnings("error")

HAS_RENDER = importlib.util.find_spec("cliffbot_env.render") is not None
needs_render = pytest.mark.skipif(not HAS_RENDER, reason="cliffbot_env.render is not written yet")

# Variants whose preset cannot be built today (see the reason); strict, so a fix shows up.
BROKEN_VARIANTS: dict[str, str] = {}
MATCH_STEPS = 400  # several hundred steps per peer comparison
# the variants every loop checks (the default and the one with rocks); the others are marked
# slow: `make test` checks them all, `make test-fast` these
FAST_VARIANTS = ("CliffDescent-v0", "CliffDescentHard-v0")


def variants(known_bugs: dict[str, tuple[str, type]] | None = None) -> list:
    """Every registered id (slow unless in ``FAST_VARIANTS``); ``known_bugs`` maps ids to a
    strict xfail (reason, exception)."""
    bugs = {k: (v, TypeError) for k, v in BROKEN_VARIANTS.items()} | (known_bugs or {})
    params = []
    for env_id in cliffbot_env.VARIANTS:
        marks = [] if env_id in FAST_VARIANTS else [pytest.mark.slow]
        if env_id in bugs:
            reason, raises = bugs[env_id]
            marks.append(pytest.mark.xfail(reason=reason, raises=raises, strict=True))
        params.append(pytest.param(env_id, marks=marks, id=env_id))
    return params


@pytest.fixture
def headless(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    monkeypatch.setenv("SDL_AUDIODRIVER", "dummy")


def _actions(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (n, 8)).astype(np.float32)


def _rollout(env: gym.Env, seed: int, actions: np.ndarray) -> list:
    """Everything the env returns over ``actions``, resetting (without seed) at episode ends."""
    obs, info = env.reset(seed=seed)
    out = [(obs, info)]
    for a in actions:
        step = env.step(a)
        out.append(step)
        if step[2] or step[3]:
            out.append(env.reset())
    return out


def _exactly_equal(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return type(a) is type(b) and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_exactly_equal(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(map(_exactly_equal, a, b))
    if isinstance(a, float):
        return a == b or (a != a and b != b)
    return a == b


# ---------------------------------------------------------------- Gymnasium check_env
@pytest.mark.parametrize("env_id", variants())
def test_gymnasium_check_env(env_id: str) -> None:
    env = gym.make(env_id)
    gym_check_env(env.unwrapped, skip_render_check=True)
    env.close()


@needs_render
@pytest.mark.parametrize("env_id", variants())
def test_gymnasium_check_env_with_render(env_id: str, headless: None) -> None:
    env = gym.make(env_id, render_mode="rgb_array")
    gym_check_env(env.unwrapped, skip_render_check=False)
    env.reset(seed=0)
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8
    assert frame.ndim == 3 and frame.shape[2] == 3
    env.close()
    env.close()  # safe twice


# ---------------------------------------------------------------- SB3 check_env
@pytest.mark.parametrize("env_id", variants())
def test_sb3_check_env(env_id: str) -> None:
    env = gym.make(env_id)
    sb3_check_env(env.unwrapped, warn=True)  # any warning fails (module filterwarnings)
    env.close()


# ---------------------------------------------------------------- env_match
@pytest.mark.parametrize("env_id", variants())
def test_match_two_fresh_envs(env_id: str) -> None:
    env_a, env_b = gym.make(env_id), gym.make(env_id)
    check_environments_match(env_a, env_b, num_steps=MATCH_STEPS, seed=11, skip_render=True)
    env_a.close()
    env_b.close()


@pytest.mark.parametrize("env_id", variants())
def test_match_render_none_vs_rgb_array(env_id: str, headless: None) -> None:
    env_a, env_b = gym.make(env_id), gym.make(env_id, render_mode="rgb_array")
    check_environments_match(env_a, env_b, num_steps=MATCH_STEPS, seed=12, skip_render=True)
    env_a.close()
    env_b.close()


@pytest.mark.slow  # the fast loop leaves it to `make test`
@needs_render
@pytest.mark.parametrize("env_id", variants())
def test_rendering_never_changes_physics(env_id: str, headless: None) -> None:
    """Rendering every step gives bit-identical observations, rewards and infos."""
    plain, drawn = gym.make(env_id), gym.make(env_id, render_mode="rgb_array")
    actions = _actions(120, seed=3)
    expected = _rollout(plain, 5, actions)
    obs, info = drawn.reset(seed=5)
    got = [(obs, info)]
    drawn.render()
    for a in actions:
        step = drawn.step(a)
        drawn.render()
        got.append(step)
        if step[2] or step[3]:
            got.append(drawn.reset())
            drawn.render()
    assert _exactly_equal(got, expected)
    plain.close()
    drawn.close()


@pytest.mark.slow  # the fast loop leaves it to `make test`
@needs_render
@pytest.mark.parametrize("env_id", variants())
def test_match_rgb_array_frames(env_id: str, headless: None) -> None:
    env_a = gym.make(env_id, render_mode="rgb_array")
    env_b = gym.make(env_id, render_mode="rgb_array")
    check_environments_match(env_a, env_b, num_steps=60, seed=13, skip_render=False)
    env_a.close()
    env_b.close()


@pytest.mark.parametrize("env_id", variants())
def test_match_pickled_copy(env_id: str) -> None:
    env = gym.make(env_id)
    _rollout(env, 1, _actions(30))  # pickle mid-episode: the copy is rebuilt from the kwargs
    clone = pickle.loads(pickle.dumps(env))
    assert clone.unwrapped.base_scenario == env.unwrapped.base_scenario
    check_environments_match(env, clone, num_steps=MATCH_STEPS, seed=14, skip_render=True)
    actions = _actions(MATCH_STEPS, seed=4)
    assert _exactly_equal(_rollout(env, 9, actions), _rollout(clone, 9, actions))
    env.close()
    clone.close()


def test_pickled_copy_keeps_overrides() -> None:
    env = CliffDescentEnv("rock_field", rappeller={"mass": 20.0}, gravity="mars")
    clone = pickle.loads(pickle.dumps(env))
    assert clone.base_scenario == env.base_scenario
    assert clone.base_scenario.rappeller.mass == 20.0
    assert clone.base_scenario.gravity == pytest.approx(3.71)
    check_environments_match(env, clone, num_steps=MATCH_STEPS, seed=15, skip_render=True)


# ---------------------------------------------------------------- vector envs
@pytest.mark.parametrize("env_id", variants())
def test_make_vec_sync(env_id: str) -> None:
    venv = gym.make_vec(env_id, num_envs=2, vectorization_mode="sync")
    obs, _ = venv.reset(seed=21)
    assert obs.shape == (2, 25) and obs.dtype == np.float32
    for a in _actions(40).reshape(20, 2, 8):
        obs, reward, terminated, truncated, _ = venv.step(a)
        assert venv.observation_space.contains(obs)
        assert reward.shape == terminated.shape == truncated.shape == (2,)
    venv.close()


@pytest.mark.slow
@pytest.mark.parametrize("env_id", variants())
def test_make_vec_async_spawn_matches_sync(env_id: str) -> None:
    """Spawned workers register the env by the ``module:`` id and step like the sync version."""
    actions = _actions(60, seed=6).reshape(30, 2, 8)
    results = []
    for mode, vector_kwargs in (("sync", {}), ("async", {"context": "spawn"})):
        venv = gym.make_vec(
            f"cliffbot_env:{env_id}",
            num_envs=2,
            vectorization_mode=mode,
            vector_kwargs=vector_kwargs,
        )
        trace = [venv.reset(seed=22)[0]]
        for a in actions:
            obs, reward, terminated, truncated, _ = venv.step(a)
            trace += [obs, reward, terminated, truncated]
        venv.close()
        results.append(trace)
    sync, spawned = results
    assert all(np.array_equal(x, y) for x, y in zip(sync, spawned, strict=True))


# ---------------------------------------------------------------- registration
def _run_fresh(code: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-W", "error", "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        env=subprocess_env(),
        cwd=REPO.parent,
    )


@pytest.mark.slow
def test_make_with_module_prefix_in_fresh_interpreter() -> None:
    code = (
        "import sys\n"
        "import gymnasium as gym\n"
        "assert 'cliffbot_env' not in sys.modules\n"
        "env = gym.make('cliffbot_env:CliffDescent-v0')\n"
        "assert 'cliffbot_env' in sys.modules\n"
        "obs, info = env.reset(seed=0)\n"
        "obs, r, term, trunc, info = env.step(env.action_space.sample())\n"
        "assert obs.shape == (25,) and type(r) is float\n"
        "env.close()\n"
        "print('ok')\n"
    )
    proc = _run_fresh(code)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "ok"


@pytest.mark.slow  # the fast loop leaves it to `make test`
def test_import_registers_every_variant_in_fresh_interpreter() -> None:
    code = (
        "import importlib\n"
        "import gymnasium as gym\n"
        "import cliffbot_env\n"
        "importlib.reload(cliffbot_env)\n"  # registering on import twice must not warn
        "cliffbot_env.register_envs()\n"
        "missing = [i for i in cliffbot_env.VARIANTS if i not in gym.registry]\n"
        "assert not missing, missing\n"
        "gym.make('CliffDescent-v0').close()\n"
        "print('ok')\n"
    )
    proc = _run_fresh(code)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "ok"


def test_register_envs_is_idempotent() -> None:
    before = {env_id: gym.registry[env_id] for env_id in cliffbot_env.VARIANTS}
    cliffbot_env.register_envs()
    cliffbot_env.register_envs()
    for env_id, spec in before.items():
        assert gym.registry[env_id] is spec


@pytest.mark.parametrize("env_id", list(cliffbot_env.VARIANTS))
def test_variant_spec(env_id: str) -> None:
    scenario, steps = cliffbot_env.VARIANTS[env_id]
    spec = gym.spec(env_id)
    assert spec.entry_point == cliffbot_env.ENTRY
    assert spec.max_episode_steps == steps
    assert spec.kwargs == {"scenario": scenario}


@pytest.mark.parametrize("env_id", variants())
def test_time_left_follows_registered_limit(env_id: str) -> None:
    """Observation 24 counts down the variant's ``max_episode_steps``."""
    steps = cliffbot_env.VARIANTS[env_id][1]
    env = gym.make(env_id)
    env.reset(seed=0)
    obs = env.step(np.zeros(8, np.float32))[0]
    assert obs[24] == np.float32(1.0 - 1.0 / steps)


def test_max_episode_steps_and_time_limit() -> None:
    """The budget is the scenario's ``time_limit_s``; a smaller ``max_episode_steps`` cuts it."""
    zero = np.zeros(8, np.float32)
    for kwargs, expected in [({"time_limit_s": 70.0, "max_episode_steps": 700}, 700),
                             ({"max_episode_steps": 300}, 300)]:  # fmt: skip
        env = gym.make("CliffDescent-v0", **kwargs)
        env.reset(seed=0)
        for step in range(1, expected + 1):
            _, _, terminated, truncated, _ = env.step(zero)
            assert not terminated
            assert truncated == (step == expected), f"step {step} under {kwargs}"
        env.close()
