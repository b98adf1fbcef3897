"""Rendering: frames, headless windows, no influence on the simulation, and ``eval.play``."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("pygame")

from baselines.reference import VelocitySyncPolicy  # noqa: E402
from cliffbot_env import ScenarioError  # noqa: E402
from cliffbot_env.envs import CliffDescentEnv  # noqa: E402
from cliffbot_env.render import Renderer, tension_color  # noqa: E402
from eval.play import OutputError, play  # noqa: E402


def _actions(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, (n, 8)).astype(np.float32)


def test_rgb_array_frames_have_shape_dtype_and_follow_the_robot() -> None:
    env = CliffDescentEnv("lab_triangle_60", render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    first = env.render()
    assert isinstance(first, np.ndarray) and first.dtype == np.uint8
    assert first.ndim == 3 and first.shape[2] == 3
    w, h = env._renderer.size
    assert first.shape == (h, w, 3) and w <= 800 and h <= 800
    keep = first.copy()
    policy = VelocitySyncPolicy(env.scenario)
    for _ in range(20):
        obs, *_ = env.step(policy(obs))
    later = env.render()
    assert later.shape == first.shape
    assert np.array_equal(first, keep), "a returned frame must not change afterwards"
    assert np.count_nonzero(np.any(later != first, axis=2)) > 200  # the robot moved
    env.close()


@pytest.mark.parametrize(
    "scenario", [pytest.param("lab_triangle_60", marks=pytest.mark.slow), "default"]
)
def test_rendering_does_not_change_observations(scenario: str) -> None:
    """Same seed and actions, one env rendering every step: bit-identical observations."""
    plain = CliffDescentEnv(scenario)
    drawn = CliffDescentEnv(scenario, render_mode="rgb_array")
    for seed in (3, 4):  # two episodes: a new (randomised) scenario on the second reset
        o1, _ = plain.reset(seed=seed)
        o2, _ = drawn.reset(seed=seed)
        drawn.render()
        assert np.array_equal(o1, o2)
        for a in _actions(60, seed):
            o1, r1, t1, u1, i1 = plain.step(a)
            o2, r2, t2, u2, i2 = drawn.step(a)
            drawn.render()
            assert o1.tobytes() == o2.tobytes()
            assert (r1, t1, u1, i1["position"]) == (r2, t2, u2, i2["position"])
            if t1 or u1:
                break
    plain.close()
    drawn.close()


def test_background_follows_the_episode_scenario() -> None:
    env = CliffDescentEnv("default", render_mode="rgb_array")
    env.reset(seed=1)
    a = env.render()
    assert env._renderer._background_for is env.sim.scenario
    env.reset(seed=2)  # another width, other waypoints
    b = env.render()
    assert env._renderer._background_for is env.sim.scenario
    assert a.shape == b.shape and not np.array_equal(a, b)
    env.close()


def test_close_twice_and_render_before_reset() -> None:
    env = CliffDescentEnv("lab_triangle_60", render_mode="rgb_array")
    with pytest.raises(RuntimeError):
        env.render()
    env.reset(seed=0)
    env.render()
    env.close()
    env.close()
    r = Renderer(env.base_scenario, "rgb_array", env.metadata)
    r.close()
    r.close()


def test_human_mode_headless(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    env = CliffDescentEnv("lab_triangle_60", render_mode="human")
    env.metadata = {**env.metadata, "render_fps": 200}  # keep the test fast
    env.reset(seed=0)  # renders in human mode
    for a in _actions(3):
        env.step(a)
    assert env.render() is None
    assert env._renderer._window is not None
    env.close()
    env.close()


def test_text_is_optional(monkeypatch: pytest.MonkeyPatch) -> None:
    import pygame

    def no_font(*args, **kwargs):
        raise pygame.error("font module not available")

    monkeypatch.setattr(pygame.font, "Font", no_font)
    env = CliffDescentEnv("rock_field", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3
    env.close()


def test_tension_colours() -> None:
    assert tension_color(0.0, 200.0) == (40, 170, 70)
    assert tension_color(100.0, 200.0) == (235, 200, 30)
    assert tension_color(200.0, 200.0) == tension_color(900.0, 200.0) == (215, 35, 30)


@pytest.mark.slow
def test_pygame_is_imported_lazily() -> None:
    code = (
        "import sys, cliffbot_env.render, cliffbot_env.envs as e; "
        "env = e.CliffDescentEnv('lab_triangle_60'); env.reset(seed=0); "
        "env.step(env.action_space.sample()); "
        "assert 'pygame' not in sys.modules, 'pygame imported without rendering'"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)


def test_scripted_policy_reaches_the_triangle() -> None:
    env = CliffDescentEnv("lab_triangle_60")
    obs, info = env.reset(seed=0)
    policy = VelocitySyncPolicy(env.scenario)
    done = False
    while not done:
        obs, _, term, trunc, info = env.step(policy(obs))
        done = term or trunc
    assert info["is_success"] and info["failure_reason"] is None
    assert info["peak_tension_ratio"] < 1.0


@pytest.mark.slow
def test_play_writes_a_gif(tmp_path) -> None:
    import imageio.v3 as iio

    out = tmp_path / "clip.gif"
    m = play("lab_triangle_60", str(out), max_steps=30)
    assert out.stat().st_size > 1000
    assert m["steps"] == 30 and m["frames"] == 31 and "reward_terms" not in m
    assert {"return", "success", "failure_reason", "final_error_m"} <= m.keys()
    frames = iio.imread(out, index=None)
    assert frames.shape[0] == 31


def test_play_errors(tmp_path) -> None:
    with pytest.raises(ScenarioError, match="unknown scenario"):
        play("lab_triangel_60", str(tmp_path / "x.gif"), max_steps=2)
    with pytest.raises(OutputError, match=r"\.gif"):
        play("lab_triangle_60", str(tmp_path / "x.avi"), max_steps=2)
    with pytest.raises(ValueError, match="policy"):
        play("lab_triangle_60", str(tmp_path / "x.gif"), policy="greedy")


@pytest.mark.slow  # the fast loop leaves it to `make test`
def test_play_random_policy_is_seeded(tmp_path) -> None:
    a = play("lab_triangle_60", str(tmp_path / "a.gif"), policy="random", seed=5, max_steps=8)
    b = play("lab_triangle_60", str(tmp_path / "b.gif"), policy="random", seed=5, max_steps=8)
    assert a["position"] == b["position"] and a["return"] == b["return"]
