"""Frame stacking (``frame_stack: k``, train/memory.py): the stacks are built by hand here, and
the benchmark's policy must meet the episodes the training env's view gives the same policy."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import cliffbot_env  # noqa: F401  (registers the envs)
from train.memory import FrameStack, FrameStacker


def test_a_stack_holds_the_last_k_observations_oldest_first() -> None:
    s = FrameStacker(3)
    a, b, c, d = (np.full(2, v, np.float32) for v in (1, 2, 3, 4))
    assert s.push(0, a).tolist() == [1, 1, 1, 1, 1, 1]  # the first fills the stack
    assert s.push(0, b).tolist() == [1, 1, 1, 1, 2, 2]
    assert s.push(1, d).tolist() == [4, 4, 4, 4, 4, 4]  # slots are apart
    assert s.push(0, c).tolist() == [1, 1, 2, 2, 3, 3]
    assert s.push(0, d).tolist() == [2, 2, 3, 3, 4, 4]
    s.begin(0)
    assert s.push(0, a).tolist() == [1, 1, 1, 1, 1, 1]


def test_the_wrapper_stacks_the_envs_observations() -> None:
    import gymnasium as gym

    env = FrameStack(gym.make("CliffDescent-v0", scenario="train"), 2)
    plain = gym.make("CliffDescent-v0", scenario="train")
    obs, _ = env.reset(seed=4)
    raw, _ = plain.reset(seed=4)
    assert env.observation_space.contains(obs)
    np.testing.assert_array_equal(obs, np.concatenate([raw, raw]))
    action = np.full(8, 0.3, np.float32)
    previous = raw
    for _ in range(5):
        obs, *_ = env.step(action)
        raw, *_ = plain.step(action)
        np.testing.assert_array_equal(obs, np.concatenate([previous, raw]))
        previous = raw


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from train.cli import main as train_main

    out = tmp_path_factory.mktemp("fs") / "run"
    args = ["--algo", "ppo", "--scenario", "train", "-n", "1024", "--n-envs", "2"]
    args += ["--hparams", "frame_stack=3", "n_steps=512", "batch_size=256", "n_epochs=1"]
    args += ["--eval-freq", "0", "--eval-episodes", "0", "--out", str(out)]
    assert train_main(args) == 0
    return out


@pytest.mark.slow
def test_the_benchmark_meets_the_training_views_episodes(run: Path) -> None:
    """Expected: the policy on the training env's stacked view (what the in-training
    evaluation runs), stepped one team at a time."""
    from cliffbot_env import runner
    from eval.policies import LearnedBatchPolicy
    from train.envs import make_learner, make_single
    from train.hyperparams import spec_of
    from train.load import load_policy

    learned = load_policy(run)
    seeds = [7, 8]
    expected = []
    for seed in seeds:
        env = make_learner(spec_of(learned.config))
        obs, _ = env.reset(seed=seed)
        rewards, done = [], False
        while not done:
            obs, r, term, trunc, _ = env.step(learned.predict(obs[None])[0][0])
            rewards.append(r)
            done = term or trunc
        expected.append(rewards)
    make = lambda: make_single(spec_of(learned.config))  # noqa: E731  (the plain env)
    got = runner.run_episodes(make, LearnedBatchPolicy(learned), seeds, batch=1, keep_rewards=True)
    for ep, rewards in zip(got, expected, strict=True):
        np.testing.assert_array_equal(ep.rewards, rewards)


def test_frame_stack_is_refused_where_it_does_not_apply(tmp_path: Path) -> None:
    from train.config import ConfigError
    from train.envs import EnvSpec, make_vec_env

    with pytest.raises(ConfigError, match="no frame_stack"):
        make_vec_env(EnvSpec("ppo", "CliffDescent-v0", frame_stack=2), 2, "batched")
    from train.cli import main as train_main

    args = ["--algo", "mappo", "--hparams", "frame_stack=2", "--out", str(tmp_path / "r")]
    assert train_main([*args, "-n", "64"]) == 2
