"""The residual route: controller + learned correction (train/residual.py).

Expectations come from the controller's own episodes (an untrained residual policy must be the
controller, step for step) and from hand-computed compositions, never from the route's output.
"""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym
import numpy as np
import pytest

import cliffbot_env  # noqa: F401  (registers the envs)
from baselines import ControllerPolicy
from cliffbot_env.layout import N_ACTIONS, N_OBS
from cliffbot_env.runner import run_episodes
from train.residual import ResidualEnv, ResidualPolicy, compose, zero_output

SEEDS = [3, 11]


def _env() -> gym.Env:
    return gym.make("CliffDescent-v0", scenario="train", max_episode_steps=200)


def test_compose_adds_and_clips() -> None:
    ctrl = np.array([0.9, -0.9, 0.0, 0.5, -1.0, 1.0, 0.2, -0.2], np.float32)
    corr = np.array([0.5, -0.5, 0.3, -1.5, 2.0, -0.25, 0.0, 0.1], np.float32)
    expected = [1.0, -1.0, 0.3, -1.0, 1.0, 0.75, 0.2, -0.1]
    np.testing.assert_allclose(compose(ctrl, corr), expected, atol=1e-7)


def test_augmented_observation_is_the_obs_then_the_controllers_action() -> None:
    env = ResidualEnv(_env())
    obs, _ = env.reset(seed=5)
    assert obs.shape == (N_OBS + N_ACTIONS,) and env.observation_space.contains(obs)
    plain = _env()
    raw, _ = plain.reset(seed=5)
    ctrl = ControllerPolicy(plain.unwrapped.base_scenario, preset="behavior")
    ctrl.begin(0, 5)
    np.testing.assert_array_equal(obs[:N_OBS], raw)
    np.testing.assert_array_equal(obs[N_OBS:], ctrl.act(raw[None], [0])[0])


def _controller_episodes() -> list:
    policy = ControllerPolicy(_env().unwrapped.base_scenario, preset="behavior")
    return run_episodes(_env, policy, SEEDS, batch=2, keep_rewards=True)


@pytest.mark.slow  # the fast loop leaves it to `make test`
def test_untrained_residual_policy_is_the_controller() -> None:
    from stable_baselines3 import PPO

    model = PPO("MlpPolicy", ResidualEnv(_env()), seed=0, device="cpu")
    zero_output(model)
    base = _env().unwrapped.base_scenario
    policy = ResidualPolicy(lambda x: model.predict(x, deterministic=True)[0], base)
    ours = run_episodes(_env, policy, SEEDS, batch=2, keep_rewards=True)
    for a, b in zip(ours, _controller_episodes(), strict=True):
        assert a.steps == b.steps and a.info["is_success"] == b.info["is_success"]
        np.testing.assert_array_equal(a.rewards, b.rewards)


def _correction(x: np.ndarray) -> np.ndarray:
    """A fixed correction that depends on both parts of the augmented observation."""
    x = np.atleast_2d(x)
    return (0.3 * np.sin(x[:, :N_ACTIONS] + 2.0 * x[:, N_OBS:])).astype(np.float32)


def training_rewards(env: ResidualEnv, correction: Callable, seed: int) -> list[float]:
    """The rewards of one episode of the training view ``env`` acting ``correction``."""
    obs, _ = env.reset(seed=seed)
    rewards, done = [], False
    while not done:
        obs, r, term, trunc, _ = env.step(correction(obs)[0])
        rewards.append(r)
        done = term or trunc
    return rewards


def tiny_run_benchmarked(run, *hparams: str) -> tuple:
    """Train a residual run of 1,024 team steps with ``hparams`` into ``run`` and load it as
    ``cliffbot eval`` does: ``(policy, one 200-step train-family episode of it)``."""
    from cliffbot_env.scenario import make_scenario
    from eval.policies import make_policy
    from train.cli import main as train_main

    args = ["--algo", "residual", "--scenario", "train", "-n", "1024", "--n-envs", "2"]
    args += ["--hparams", "n_steps=512", "batch_size=256", "n_epochs=1", *hparams]
    args += ["--eval-freq", "0", "--eval-episodes", "1", "--out", str(run)]
    assert train_main(args) == 0
    policy = make_policy(f"residual:{run}", make_scenario("train"))
    (ep,) = run_episodes(
        lambda: gym.make("CliffDescent-v0", scenario="train", max_episode_steps=200), policy, [3]
    )
    return policy, ep


def test_training_view_and_benchmark_policy_run_the_same_episodes() -> None:
    base = _env().unwrapped.base_scenario
    bench = run_episodes(_env, ResidualPolicy(_correction, base), SEEDS, batch=2, keep_rewards=True)
    for seed, b in zip(SEEDS, bench, strict=True):
        rewards = training_rewards(ResidualEnv(_env()), _correction, seed)
        np.testing.assert_array_equal(rewards, b.rewards)
    controller = _controller_episodes()
    assert any(b.ret != c.ret for b, c in zip(bench, controller, strict=True))


@pytest.mark.slow
def test_cli_trains_and_evaluates_a_residual_run(tmp_path) -> None:
    from train.cli import main as train_main

    run = tmp_path / "run"
    args = ["--algo", "residual", "--scenario", "train", "-n", "2048", "--n-envs", "2"]
    args += ["--hparams", "n_steps=512", "batch_size=256", "n_epochs=1"]
    args += ["--eval-freq", "0", "--eval-episodes", "2", "--out", str(run)]
    assert train_main(args) == 0
    from eval.policies import check_learned, parse_policies

    (group,) = parse_policies([f"residual:{run}"])
    assert group.kind == "residual"
    with pytest.raises(ValueError, match="use residual:"):
        check_learned(f"ppo:{run}")


DRIVE = ("drive_x", "drive_y", "winch_l", "winch_r")  # the rappeller and the winches


def test_a_correction_of_some_entries_changes_only_those() -> None:
    """With ``residual_actions``, the learner outputs 4 numbers and the team acts on the
    controller's action with those 4 entries corrected (hand-placed: columns 0-3 of the 8)."""
    env = ResidualEnv(_env(), actions=DRIVE)
    assert env.action_space.shape == (4,)
    obs, _ = env.reset(seed=5)
    plain = _env()
    raw, _ = plain.reset(seed=5)
    ctrl = ControllerPolicy(plain.unwrapped.base_scenario, preset="behavior")
    ctrl.begin(0, 5)
    a = ctrl.act(raw[None], [0])[0]
    corr = np.array([0.25, -0.5, 0.125, 0.75], np.float32)
    expected = np.clip(a + np.array([0.25, -0.5, 0.125, 0.75, 0, 0, 0, 0], np.float32), -1, 1)
    after, *_ = env.step(corr)
    raw, *_ = plain.step(expected)
    np.testing.assert_array_equal(after[:N_OBS], raw)
    # the benchmark's policy places the same 4 numbers in the same columns
    policy = ResidualPolicy(lambda x: np.tile(corr, (len(x), 1)), plain.unwrapped.base_scenario,
                            actions=DRIVE)  # fmt: skip
    policy.begin(0, 5)
    first, _ = _env().reset(seed=5)
    np.testing.assert_array_equal(policy.act(first[None], [0])[0], expected)


def test_residual_actions_are_checked() -> None:
    from train.config import ConfigError, check_hyperparams

    hp = check_hyperparams({"residual_actions": ["winch_r", "drive_x"]}, "residual", "cfg")
    assert hp["residual_actions"] == ["drive_x", "winch_r"]  # in the action's order
    with pytest.raises(ConfigError, match="unknown action 'winch'"):
        check_hyperparams({"residual_actions": ["winch"]}, "residual", "cfg")
    with pytest.raises(ConfigError, match="applies only to residual"):
        check_hyperparams({"residual_actions": ["drive_x"]}, "ppo", "cfg")
    with pytest.raises(ConfigError, match="twice"):
        check_hyperparams({"residual_actions": ["drive_x", "drive_x"]}, "residual", "cfg")


@pytest.mark.slow
def test_a_run_with_residual_actions_is_benchmarked_with_them(tmp_path) -> None:
    from cliffbot_env.scenario import make_scenario
    from eval.policies import make_policy
    from train.cli import main as train_main

    run = tmp_path / "run"
    args = ["--algo", "residual", "--scenario", "train", "-n", "1024", "--n-envs", "2"]
    args += [
        "--hparams",
        "n_steps=512",
        "batch_size=256",
        "n_epochs=1",
        "residual_actions=[winch_r]",
    ]
    args += ["--eval-freq", "0", "--eval-episodes", "1", "--out", str(run)]
    assert train_main(args) == 0
    policy = make_policy(f"residual:{run}", make_scenario("train"))
    assert policy.actions == ("winch_r",)
    env = _env()
    obs, _ = env.reset(seed=3)
    ctrl = ControllerPolicy(env.unwrapped.base_scenario, preset="behavior")
    ctrl.begin(0, 3)
    policy.begin(0, 3)
    a, c = policy.act(obs[None], [0])[0], ctrl.act(obs[None], [0])[0]
    np.testing.assert_array_equal(np.delete(a, 3), np.delete(c, 3))  # winch_r is column 3
