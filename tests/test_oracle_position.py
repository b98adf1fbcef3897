"""``scripts/oracle_position.py``: the controller told the truth, and the page's counts."""

from __future__ import annotations

import importlib.util
import sys

import gymnasium as gym
import numpy as np
from conftest import REPO

import cliffbot_env  # noqa: F401  (registers the envs)
from baselines import waypoint_navigation
from baselines.controller import BehaviorController

_spec = importlib.util.spec_from_file_location(
    "oracle_position_page", REPO / "scripts" / "oracle_position.py"
)
assert _spec is not None and _spec.loader is not None
oracle = importlib.util.module_from_spec(_spec)
sys.modules["oracle_position_page"] = oracle
_spec.loader.exec_module(oracle)


def _estimates(told: bool, steps: int = 40) -> tuple[list, list]:
    """The controller's estimates and the sim's true positions over ``steps`` steps."""
    env = gym.make("CliffDescent-v0", scenario="train")
    ctrl = BehaviorController(env.unwrapped.base_scenario)
    obs, _ = env.reset(seed=4)
    truth = list(env.unwrapped.sim.pos)
    est, true, memory, start = [], [], None, np.array([True])
    with oracle.told_the_truth(truth) if told else oracle.contextlib.nullcontext():
        for _ in range(steps):
            truth[:] = env.unwrapped.sim.pos
            action, memory = ctrl.predict(obs[None], memory, start)
            start = np.array([False])
            e = ctrl.last_commands[0].estimate
            est.append((e.x, e.y))
            true.append(tuple(truth))
            obs, *_ = env.step(action[0])
    return est, true


def test_told_the_truth_the_estimate_is_the_sims_position() -> None:
    kept = waypoint_navigation.estimate_position, waypoint_navigation.track_position
    est, true = _estimates(told=True)
    assert est == true  # the true position, exactly, every step
    assert (waypoint_navigation.estimate_position, waypoint_navigation.track_position) == kept
    est, true = _estimates(told=False)  # its own estimate: noisy sensors, never exact
    assert all(e != t for e, t in zip(est, true, strict=True))
    assert max(np.hypot(e[0] - t[0], e[1] - t[1]) for e, t in zip(est, true, strict=True)) < 0.5


def _eps(wins: list[bool], held: int = 0) -> list[dict]:
    """Episodes; the failures of odd seeds end with ``held`` catches held."""
    return [
        {"seed": i, "success": w, "error": 0.1, "failure": None,
         "catches_held": 0 if w or i % 2 == 0 else held}
        for i, w in enumerate(wins)
    ]  # fmt: skip


def test_rows_count_the_paired_episodes() -> None:
    """30 episodes: the controller solves 12, told the truth 28 (16 fixed, none lost); Wilson
    [0.246, 0.577] and [0.787, 0.982] are disjoint. Another: 12 and 16 (5 fixed, 1 lost), whose
    [0.361, 0.699] starts above the controller's low end and within its interval: a tie."""
    ctrl = [i < 12 for i in range(30)]
    told = [i < 28 for i in range(30)]
    b2, o2 = ctrl, [0 < i < 17 for i in range(30)]
    result = {"seed": 10000, "episodes": 30, "scenarios": {
        "runs/x/train_x2.yaml": {"behavior": _eps(ctrl), "oracle": _eps(told, held=2)},
        "nominal": {"behavior": _eps(b2), "oracle": _eps(o2)},
    }}  # fmt: skip
    wide, nominal = oracle.rows(result)
    # told the truth, train_x2 fails seeds 28 and 29: one (29) ends with a catch held
    assert wide == ["`train_x2`", "40% [25, 58]", "93% [79, 98]", "16 of 18", "0", "1 of 2",
                    "the truth wins (disjoint intervals)"]  # fmt: skip
    assert nominal[1:] == ["40% [25, 58]", "53% [36, 70]", "5 of 18", "1", "0 of 14",
                           "tie (the intervals overlap)"]  # fmt: skip
    text = oracle.page([result], "cmd")
    assert "## Seeds 10,000 + i, 30 episodes a scenario" in text and "| `nominal` |" in text
