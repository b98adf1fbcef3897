"""Team-level evaluation over fixed seeds (not SB3's ``evaluate_policy``).

``evaluate_policy`` on a per-agent VecEnv counts every robot's row as an episode; here an
episode is one team episode: success (``info["is_success"]``), the team return, the final
error to the last waypoint (``info["final_error_m"]``, ground truth) and the failure reason.
Evaluation episode ``i`` resets with seed ``eval_seed + i``: every evaluation of every run
meets the same cliffs, and so does the behavior controller's reference level.

Episodes run through :func:`cliffbot_env.runner.run_episodes`, a small batch of envs stepped
together, so the policy is called once per step for the whole batch. Success intervals come
from :mod:`train.stats`, the statistics module the benchmark uses too.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from baselines import ControllerPolicy
from cliffbot_env import runner
from cliffbot_env.runner import EpisodeResult, FunctionPolicy
from train.stats import wilson_interval

EVAL_BATCH = 10


def _episode(ep: EpisodeResult) -> dict[str, Any]:
    info = ep.info
    return {
        "seed": ep.seed,
        "success": bool(info.get("is_success", False)),
        "return": ep.ret,
        "final_error_m": float(info.get("final_error_m", math.nan)),
        "failure_reason": info.get("failure_reason"),
        "steps": ep.steps,
    }


def run_episodes(
    make_env: Callable[[], Any],
    act: Callable[[np.ndarray], np.ndarray],
    seeds: Sequence[int],
    batch: int = EVAL_BATCH,
) -> list[dict[str, Any]]:
    """One episode per seed; ``act`` maps a batch of observations to a batch of actions."""
    done = runner.run_episodes(make_env, FunctionPolicy(act), seeds, batch=batch)
    return [_episode(ep) for ep in done]


def summarize(episodes: list[dict[str, Any]]) -> dict[str, Any]:
    """Success rate (with its Wilson interval), return and final error over ``episodes``."""
    n = len(episodes)
    wins = sum(e["success"] for e in episodes)
    returns = np.array([e["return"] for e in episodes], np.float64)
    errors = np.array([e["final_error_m"] for e in episodes], np.float64)
    failures: dict[str, int] = {}
    for e in episodes:
        if e["failure_reason"]:
            failures[e["failure_reason"]] = failures.get(e["failure_reason"], 0) + 1
    lo, hi = wilson_interval(wins, n)
    return {
        "episodes": n,
        "success_rate": wins / n if n else 0.0,
        "success_ci95": [lo, hi],
        "return_mean": float(returns.mean()) if n else 0.0,
        "return_std": float(returns.std()) if n else 0.0,
        "final_error_m_mean": float(errors.mean()) if n else 0.0,
        "final_error_m_median": float(np.median(errors)) if n else 0.0,
        "failures": failures,
    }


def controller_level(make_single_env: Callable[[], Any], seeds: Sequence[int]) -> dict[str, Any]:
    """The behavior controller's summary on ``seeds`` (single-agent env).

    One fresh controller per episode (it keeps per-episode state such as filters), built for
    the env's a priori scenario; the episodes run one at a time. A controller that fails to
    build or run raises: a training run is not left without its reference level.
    """
    env = make_single_env()
    scenario = env.unwrapped.base_scenario
    env.close()
    policy = ControllerPolicy(scenario)
    episodes = [_episode(ep) for ep in runner.run_episodes(make_single_env, policy, seeds, batch=1)]
    out = summarize(episodes)
    out["per_episode"] = episodes
    return out
