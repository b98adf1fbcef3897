"""The reset seed drives the sensor noise, in both the Gymnasium and the PettingZoo env.

``field_cliff`` (``CliffDescentField-v0``) has no randomised layout, only sensor noise: with a
fixed action the physics of every seed is the same, so two seeds may differ only through the
noise. Its paid-out length channels have gaussian noise of std 0.01 m; the difference of two
independent draws has std ``0.01 sqrt(2)``: that is what seeds 1 and 2 must show.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import cliffbot_env
from cliffbot_env import cliff_descent_v0
from cliffbot_env.envs.team import observation_names
from cliffbot_env.scenario import SENSOR_NAMES, get_preset

STEPS = 60
LENGTHS = [SENSOR_NAMES.index("length_l"), SENSOR_NAMES.index("length_r")]
PZ_LENGTHS = (("anchor_0", "length_l"), ("anchor_1", "length_r"))  # each anchor's own winch


def test_the_field_scenario_has_noise_and_no_randomised_layout() -> None:
    s = get_preset("field_cliff")
    assert s.randomize is None
    assert dict(s.noise)["length_l"].std == 0.01 and dict(s.noise)["length_r"].std == 0.01


def gym_run(seed: int) -> np.ndarray:
    env = gym.make("CliffDescentField-v0")
    try:
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for _ in range(STEPS):
            obs, *_ = env.step(np.zeros(8, np.float32))
            out.append(obs)
    finally:
        env.close()
    return np.array(out, np.float64)


def check_noise(a: np.ndarray, b: np.ndarray, again: np.ndarray) -> None:
    """``a``, ``again``: one seed twice; ``b``: another seed. Columns: the two length channels."""
    assert np.array_equal(a, again)  # the same seed repeats bit for bit
    diff = (a - b).ravel()
    assert np.all(diff != 0.0)  # every reading differs between the seeds
    # independent draws, not one noise vector shifted: std of a difference 0.01 * sqrt(2)
    assert np.std(diff) == pytest.approx(0.01 * math.sqrt(2), rel=0.25)
    # and fresh noise every step: consecutive readings of one episode differ as much
    steps = np.diff(a, axis=0).ravel()
    assert np.std(steps) == pytest.approx(0.01 * math.sqrt(2), rel=0.25)


def test_gym_seeds_give_different_sensor_noise() -> None:
    assert cliffbot_env.VARIANTS["CliffDescentField-v0"][0] == "field_cliff"
    a, b, again = gym_run(1), gym_run(2), gym_run(1)
    check_noise(a[:, LENGTHS], b[:, LENGTHS], again[:, LENGTHS])


def pz_run(seed: int) -> np.ndarray:
    """Each anchor's own paid-out length reading over an episode (columns: anchor_0, anchor_1)."""
    env = cliff_descent_v0.parallel_env(scenario="field_cliff", max_cycles=STEPS + 5)
    cols = {a: observation_names(a).index(n) for a, n in PZ_LENGTHS}
    try:
        obs, _ = env.reset(seed=seed)
        zero = {a: np.zeros(env.action_space(a).shape, np.float32) for a in env.agents}
        out = [[obs[a][cols[a]] for a, _ in PZ_LENGTHS]]
        for _ in range(STEPS):
            obs, *_ = env.step(zero)
            out.append([obs[a][cols[a]] for a, _ in PZ_LENGTHS])
    finally:
        env.close()
    return np.array(out, np.float64)


def test_pettingzoo_seeds_give_different_sensor_noise() -> None:
    check_noise(pz_run(1), pz_run(2), pz_run(1))
