"""``residual_context``: the residual also observes the controller's view (train/residual.py).

Expectations are hand-computed from a command built here, or read from the controller's own
command on the same observation, never from the route's output.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from test_residual import tiny_run_benchmarked, training_rewards

import cliffbot_env  # noqa: F401  (registers the envs)
from baselines import ControllerPolicy
from baselines.motion_to_goal import Estimate
from baselines.waypoint_navigation import TeamCommand
from cliffbot_env.layout import N_ACTIONS, N_OBS, OBS
from cliffbot_env.runner import run_episodes
from train.residual import CONTEXT_NAMES, N_CONTEXT, ResidualEnv, ResidualPolicy, context_rows

SEEDS = [3, 11]
STILL = ((0.0, 0.0), (0.0, 0.0))


def _env() -> gym.Env:
    return gym.make("CliffDescent-v0", scenario="train", max_episode_steps=200)


def test_context_of_a_known_command() -> None:
    obs = np.zeros(N_OBS, np.float32)
    obs[[OBS["waypoint_x"], OBS["waypoint_y"]]] = 2.0, 0.75
    obs[[OBS["anchor_l_x"], OBS["anchor_l_y"], OBS["length_l"]]] = 0.0, -1.0, 2.0
    obs[[OBS["anchor_r_x"], OBS["anchor_r_y"], OBS["length_r"]]] = -0.5, 2.0, 1.5
    command = TeamCommand(
        mode="haul", drive=(0.0, 0.0), winch=(0.0, 0.0), anchors=STILL,
        estimate=Estimate(1.0, 0.5, "dead_reckoning"), target=(1.5, 0.25), caught=(True, False),
    )  # fmt: skip
    (row,) = context_rows(obs[None], [command])
    expected = {
        "belief_to_waypoint_x": -1.0, "belief_to_waypoint_y": -0.25,
        "target_x": 0.5, "target_y": -0.25,
        "excess_l": 2.0 - math.sqrt(1.0**2 + 1.5**2), "excess_r": 1.5 - math.sqrt(1.5**2 + 1.5**2),
        "caught_l": 1.0, "caught_r": 0.0, "dead_reckoning": 1.0,
        "mode_fusion": 0.0, "mode_haul": 1.0, "mode_singularity": 0.0, "mode_abort": 0.0,
    }  # fmt: skip
    assert set(expected) == set(CONTEXT_NAMES)
    np.testing.assert_allclose(row, [expected[n] for n in CONTEXT_NAMES], atol=1e-6)


def test_the_view_is_the_controllers_own_command() -> None:
    env = ResidualEnv(_env(), context=True)
    obs, _ = env.reset(seed=5)
    assert obs.shape == (N_OBS + N_ACTIONS + N_CONTEXT,) and env.observation_space.contains(obs)
    plain = _env()
    raw, _ = plain.reset(seed=5)
    ctrl = ControllerPolicy(plain.unwrapped.base_scenario, preset="behavior")
    ctrl.begin(0, 5)
    np.testing.assert_array_equal(obs[:N_OBS], raw)
    np.testing.assert_array_equal(obs[N_OBS : N_OBS + N_ACTIONS], ctrl.act(raw[None], [0])[0])
    command = ctrl.slots[0].last_commands[0]
    view = dict(zip(CONTEXT_NAMES, obs[N_OBS + N_ACTIONS :]))
    assert view["belief_to_waypoint_x"] == pytest.approx(
        command.estimate.x - raw[OBS["waypoint_x"]], abs=1e-6
    )
    modes = [v for n, v in view.items() if n.startswith("mode_")]
    assert view[f"mode_{command.mode}"] == 1.0 and sum(modes) == 1.0
    # at the start both lines are straight: payout and straight distance agree to a few cm
    assert abs(view["excess_l"]) < 0.05 and abs(view["excess_r"]) < 0.05


def _correction(x: np.ndarray) -> np.ndarray:
    """A fixed correction that depends on the controller's view (the last columns)."""
    x = np.atleast_2d(x)
    view = x[:, N_OBS + N_ACTIONS :]
    return (0.4 * np.tanh(view[:, :N_ACTIONS] + view[:, 5:6])).astype(np.float32)


@pytest.mark.slow  # the fast loop leaves it to `make test`
def test_training_view_and_benchmark_policy_run_the_same_episodes() -> None:
    base = _env().unwrapped.base_scenario
    policy = ResidualPolicy(_correction, base, context=True)
    bench = run_episodes(_env, policy, SEEDS, batch=2, keep_rewards=True)
    for seed, b in zip(SEEDS, bench, strict=True):
        rewards = training_rewards(ResidualEnv(_env(), context=True), _correction, seed)
        np.testing.assert_array_equal(rewards, b.rewards)
    blind = ResidualPolicy(lambda x: np.zeros((len(x), N_ACTIONS), np.float32), base)
    plain = run_episodes(_env, blind, SEEDS, batch=2, keep_rewards=True)
    assert any(b.ret != p.ret for b, p in zip(bench, plain, strict=True))


def test_residual_context_is_checked() -> None:
    from train.config import ConfigError, check_hyperparams

    assert check_hyperparams({"residual_context": True}, "residual", "cfg") == {
        "residual_context": True
    }
    with pytest.raises(ConfigError, match="applies only to residual"):
        check_hyperparams({"residual_context": True}, "ppo", "cfg")
    with pytest.raises(ConfigError, match="true or false"):
        check_hyperparams({"residual_context": "yes"}, "residual", "cfg")


@pytest.mark.slow
def test_a_run_with_residual_context_is_benchmarked_with_it(tmp_path) -> None:
    policy, ep = tiny_run_benchmarked(tmp_path / "run", "residual_context=true")
    assert policy.context is True
    assert ep.steps > 0
