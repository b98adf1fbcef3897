"""``residual_goal``: the residual's output moves the controller's waypoint (train/residual.py).

Expectations come from the plain controller run on observations whose waypoint this file
moves by hand (output times the scale, from the next cycle on), never from the route's output.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from test_residual import training_rewards

import cliffbot_env  # noqa: F401  (registers the envs)
from baselines import ControllerPolicy
from cliffbot_env.layout import N_ACTIONS, N_OBS, OBS
from cliffbot_env.runner import run_episodes
from train.residual import ResidualEnv, ResidualPolicy

SCALE = 2.0
OUTPUT = np.array([0.5, -0.25], np.float32)  # the waypoint moves by (1.0, -0.5) m
WAYPOINT = [OBS["waypoint_x"], OBS["waypoint_y"]]


def _env() -> gym.Env:
    return gym.make("CliffDescent-v0", scenario="train", max_episode_steps=200)


def _by_hand(seed: int, move: tuple[float, float], steps: int) -> list[np.ndarray]:
    """The plain env's observations under the controller given the waypoint moved by
    ``move`` from the second cycle on (the first output is only known after the first cycle)."""
    env = _env()
    obs, _ = env.reset(seed=seed)
    ctrl = ControllerPolicy(env.unwrapped.base_scenario, preset="behavior")
    ctrl.begin(0, seed)
    seen = [obs]
    for t in range(steps):
        given = obs.copy()
        if t > 0:
            given[WAYPOINT[0]] += move[0]
            given[WAYPOINT[1]] += move[1]
        obs, *_ = env.step(ctrl.act(given[None], [0])[0])
        seen.append(obs)
    return seen


def test_the_learner_moves_the_waypoint_the_controller_is_given() -> None:
    env = ResidualEnv(_env(), goal=SCALE)
    assert env.action_space.shape == (2,)
    assert env.observation_space.shape == (N_OBS + N_ACTIONS,)
    obs, _ = env.reset(seed=5)
    ours = [obs[:N_OBS]]
    for _ in range(40):
        obs, *_ = env.step(OUTPUT)
        ours.append(obs[:N_OBS])
    expected = _by_hand(5, (1.0, -0.5), 40)
    np.testing.assert_array_equal(np.array(ours), np.array(expected))
    unmoved = _by_hand(5, (0.0, 0.0), 40)
    assert not np.array_equal(np.array(ours), np.array(unmoved))  # the move changed the run


def test_an_output_beyond_one_moves_the_waypoint_by_the_scale() -> None:
    env = ResidualEnv(_env(), goal=SCALE)
    env.reset(seed=5)
    outputs = [np.array([3.0, -7.0], np.float32)] * 20
    for out in outputs:
        obs, *_ = env.step(out)
    expected = _by_hand(5, (2.0, -2.0), 20)[-1]
    np.testing.assert_array_equal(obs[:N_OBS], expected)


def test_training_view_and_benchmark_policy_run_the_same_episodes() -> None:
    """The benchmark's policy keeps each slot's move for its next cycle, as the training view."""

    def output(x: np.ndarray) -> np.ndarray:  # depends on the observation and the action
        x = np.atleast_2d(x)
        return np.sin(x[:, :2] + 3.0 * x[:, N_OBS : N_OBS + 2]).astype(np.float32)

    base = _env().unwrapped.base_scenario
    policy = ResidualPolicy(output, base, goal=SCALE)
    bench = run_episodes(_env, policy, [3, 11], batch=2, keep_rewards=True)
    for seed, b in zip([3, 11], bench, strict=True):
        rewards = training_rewards(ResidualEnv(_env(), goal=SCALE), output, seed)
        np.testing.assert_array_equal(rewards, b.rewards)


def test_a_zero_output_is_the_controller() -> None:
    base = _env().unwrapped.base_scenario
    policy = ResidualPolicy(lambda x: np.zeros((len(x), 2), np.float32), base, goal=SCALE)
    ours = run_episodes(_env, policy, [3, 11], batch=2, keep_rewards=True)
    controller = ControllerPolicy(base, preset="behavior")
    theirs = run_episodes(_env, controller, [3, 11], batch=2, keep_rewards=True)
    for a, b in zip(ours, theirs, strict=True):
        assert a.steps == b.steps
        np.testing.assert_array_equal(a.rewards, b.rewards)


def test_residual_goal_is_checked() -> None:
    from train.config import ConfigError, check_hyperparams

    assert check_hyperparams({"residual_goal": 2}, "residual", "cfg") == {"residual_goal": 2.0}
    with pytest.raises(ConfigError, match="residual_goal must be in"):
        check_hyperparams({"residual_goal": -1.0}, "residual", "cfg")
    with pytest.raises(ConfigError, match="applies only to residual"):
        check_hyperparams({"residual_goal": 1.0}, "ppo", "cfg")
    with pytest.raises(ConfigError, match="give no residual_actions"):
        check_hyperparams({"residual_goal": 1.0, "residual_actions": ["drive_x"]}, "residual", "c")


@pytest.mark.slow
def test_a_run_with_residual_goal_is_benchmarked_with_it(tmp_path) -> None:
    from test_residual import tiny_run_benchmarked

    policy, ep = tiny_run_benchmarked(tmp_path / "run", "residual_goal=2.0")
    assert policy.goal == 2.0 and ep.steps > 0
