"""Team-level evaluation over fixed seeds (not SB3's ``evaluate_policy``).

``evaluate_policy`` on a per-agent VecEnv counts every robot's row as an episode; here an
episode is one team episode: success (``info["is_success"]``), the team return, the final
error to the last waypoint (``info["final_error_m"]``, ground truth) and the failure reason.
Evaluation episode ``i`` resets with seed ``eval_seed + i``: every evaluation of every run
meets the same cliffs, and so does the behavior controller's reference level.

Episodes run in a small batch of envs stepped together, so the policy is called once per step
for the whole batch.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

EVAL_BATCH = 10


def run_episodes(
    make_env: Callable[[], Any],
    act: Callable[[np.ndarray], np.ndarray],
    seeds: Sequence[int],
    batch: int = EVAL_BATCH,
) -> list[dict[str, Any]]:
    """Run one episode per seed; ``act`` maps a batch of observations to a batch of actions."""
    seeds = list(seeds)
    envs = [make_env() for _ in range(min(batch, len(seeds)))]
    queue = list(enumerate(seeds))
    results: dict[int, dict[str, Any]] = {}
    active: dict[int, list[Any]] = {}  # env index -> [episode index, seed, obs, return, steps]

    def start(i: int) -> None:
        k, seed = queue.pop(0)
        obs, _ = envs[i].reset(seed=seed)
        active[i] = [k, seed, obs, 0.0, 0]

    try:
        for i in range(len(envs)):
            start(i)
        while active:
            idx = list(active)
            actions = act(np.stack([active[i][2] for i in idx]))
            for i, action in zip(idx, actions):
                obs, reward, terminated, truncated, info = envs[i].step(action)
                ep = active[i]
                ep[2], ep[3], ep[4] = obs, ep[3] + float(reward), ep[4] + 1
                if terminated or truncated:
                    results[ep[0]] = {
                        "seed": ep[1],
                        "success": bool(info.get("is_success", False)),
                        "return": ep[3],
                        "final_error_m": float(info.get("final_error_m", math.nan)),
                        "failure_reason": info.get("failure_reason"),
                        "steps": ep[4],
                    }
                    del active[i]
                    if queue:
                        start(i)
    finally:
        for env in envs:
            env.close()
    return [results[k] for k in range(len(seeds))]


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score 95% interval of a success rate."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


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
    lo, hi = wilson(wins, n)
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
    the env's scenario (what the team knows before the mission). A controller that fails to
    build or run raises: a training run is not left without its reference level.
    """
    from baselines import BehaviorController

    episodes = []
    for seed in seeds:
        env = make_single_env()
        try:
            controller = BehaviorController(env.unwrapped.base_scenario)
            obs, _ = env.reset(seed=seed)
            ret, steps, start = 0.0, 0, True
            while True:
                action, _ = controller.predict(obs, episode_start=np.array([start]))
                start = False
                obs, reward, terminated, truncated, info = env.step(action)
                ret += float(reward)
                steps += 1
                if terminated or truncated:
                    break
            episodes.append(
                {
                    "seed": seed,
                    "success": bool(info.get("is_success", False)),
                    "return": ret,
                    "final_error_m": float(info.get("final_error_m", math.nan)),
                    "failure_reason": info.get("failure_reason"),
                    "steps": steps,
                }
            )
        finally:
            env.close()
    out = summarize(episodes)
    out["per_episode"] = episodes
    return out
