"""The episode runner (``cliffbot_env.runner``) on a toy env whose episodes are known in advance.

``Countdown`` ends its episode after exactly ``seed`` steps, rewards ``step * 0.5`` at each step
and observes ``[seed, steps so far]``, so every return, length and call order follows from the
seeds alone.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest

from baselines.controller import rollout
from cliffbot_env.runner import EpisodeResult, FunctionPolicy, run_episodes


class Countdown:
    """Terminates after ``seed`` steps; reward ``0.5 * k`` at step ``k``."""

    def __init__(self, log: list) -> None:
        self.log = log
        self.closed = 0

    def reset(self, seed: int) -> tuple[np.ndarray, dict]:
        self.seed, self.k = seed, 0
        return np.array([seed, 0.0]), {"reset": seed}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        self.k += 1
        self.log.append((self.seed, self.k, float(action)))
        return np.array([self.seed, self.k]), 0.5 * self.k, self.k >= self.seed, False, {}

    def close(self) -> None:
        self.closed += 1


class Recorder:
    """Acts with ``seed * 10 + step``; records ``begin`` and the slots of each ``act``."""

    def __init__(self) -> None:
        self.begins: list[tuple[int, int]] = []
        self.calls: list[list[int]] = []

    def begin(self, slot: int, seed: int) -> None:
        self.begins.append((slot, seed))

    def act(self, obs: np.ndarray, slots: Sequence[int]) -> np.ndarray:
        self.calls.append(list(slots))
        return obs[:, 0] * 10 + obs[:, 1]


def test_returns_lengths_and_order_follow_from_the_seeds() -> None:
    log: list = []
    envs: list[Countdown] = []

    def make() -> Countdown:
        envs.append(Countdown(log))
        return envs[-1]

    policy = Recorder()
    out = run_episodes(make, policy, [3, 1, 2], batch=2, keep_rewards=True)
    assert [e.seed for e in out] == [3, 1, 2] and [e.index for e in out] == [0, 1, 2]
    assert [e.steps for e in out] == [3, 1, 2]
    assert [e.ret for e in out] == [0.5 * (1 + 2 + 3), 0.5, 0.5 * (1 + 2)]
    assert out[0].rewards == [0.5, 1.0, 1.5]
    assert all(e.terminated and not e.truncated for e in out)
    # two envs: seed 1 ends after one step and its slot takes seed 2
    assert len(envs) == 2 and [e.slot for e in out] == [0, 1, 1]
    assert policy.begins == [(0, 3), (1, 1), (1, 2)]
    assert policy.calls == [[0, 1], [0, 1], [0, 1]]
    # each env saw the policy's action for its own observation
    assert all(a == seed * 10 + k - 1 for seed, k, a in log)
    assert all(env.closed >= 1 for env in envs)


def test_max_steps_stops_without_flags_and_hooks_see_every_step() -> None:
    seen: list[tuple[int, int, bool]] = []
    ended: list[EpisodeResult] = []
    resets: list[tuple[int, dict]] = []
    out = run_episodes(
        lambda: Countdown([]),
        FunctionPolicy(lambda obs: np.zeros(len(obs))),
        [5, 2],
        max_steps=3,
        on_reset=lambda slot, index, env, info: resets.append((index, info)),
        on_step=lambda slot, env, info, steps, end: seen.append((slot, steps, end)),
        on_end=lambda result, env: ended.append(result),
    )
    assert [(e.steps, e.terminated, e.truncated) for e in out] == [
        (3, False, False),
        (2, True, False),
    ]
    assert resets == [(0, {"reset": 5}), (1, {"reset": 2})]
    assert [s for s in seen if s[0] == 0] == [(0, 1, False), (0, 2, False), (0, 3, True)]
    assert [s for s in seen if s[0] == 1] == [(1, 1, False), (1, 2, True)]
    assert [e.seed for e in ended] == [2, 5]  # in the order they finished


def test_close_false_leaves_the_callers_env_open() -> None:
    env = Countdown([])
    run_episodes(lambda: env, FunctionPolicy(lambda obs: np.zeros(len(obs))), [2], close=False)
    assert env.closed == 0


def test_rollout_counts_one_mode_per_step() -> None:
    import cliffbot_env
    from baselines import BehaviorController

    env = cliffbot_env.make_env("lab_triangle_60")
    info = rollout(BehaviorController("lab_triangle_60"), env, seed=0)
    steps = round(info["time_s"] / 0.1)
    assert sum(info["modes"].values()) == steps
    env.close()


def test_training_evaluation_on_known_episodes() -> None:
    """train.evaluate: episodes in seed order, the team return, and a closed-form Wilson CI."""
    import math

    from scipy.stats import norm

    from train.evaluate import run_episodes as evaluate
    from train.evaluate import summarize

    class Scored(Countdown):
        def step(self, action):  # succeeds on even seeds
            obs, r, term, trunc, info = super().step(action)
            return obs, r, term, trunc, {"is_success": self.seed % 2 == 0, "final_error_m": 0.1}

    seeds = [4, 1, 2, 3, 6, 5, 8]
    episodes = evaluate(lambda: Scored([]), lambda obs: np.zeros(len(obs)), seeds, batch=3)
    assert [e["seed"] for e in episodes] == seeds
    assert [e["steps"] for e in episodes] == seeds
    assert [e["return"] for e in episodes] == [0.25 * s * (s + 1) for s in seeds]
    summary = summarize(episodes)
    wins, n = 4, 7
    z = norm.ppf(0.975)
    p = wins / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    assert summary["success_rate"] == wins / n
    assert summary["success_ci95"] == pytest.approx([centre - half, centre + half], abs=1e-12)
    assert summary["return_mean"] == pytest.approx(np.mean([0.25 * s * (s + 1) for s in seeds]))
