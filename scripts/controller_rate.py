"""The behavior controller's cost per control cycle beside the env's (docs/speed.md round 8).

    python scripts/controller_rate.py [STEPS] [SCENARIO]

Runs the controller on ``CliffDescent-v0`` (default: 4,000 steps of the train family, reset
with seed 0 then unseeded) and prints the mean wall time of ``BehaviorController.predict`` and
of ``env.step`` per step. Compare two trees by running it with ``PYTHONPATH=TREE``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import cliffbot_env  # noqa: E402, F401
from baselines import BehaviorController  # noqa: E402


def main(steps: int = 4000, scenario: str = "train") -> tuple[float, float]:
    """``(controller, env)`` mean seconds per step."""
    env = gym.make("CliffDescent-v0", scenario=scenario)
    policy = BehaviorController(env.unwrapped.base_scenario)
    obs, _ = env.reset(seed=0)
    start, t_ctrl, t_env = True, 0.0, 0.0
    for _ in range(steps):
        t = time.perf_counter()
        action, _ = policy.predict(obs[None], episode_start=np.array([start]))
        t_ctrl += time.perf_counter() - t
        t = time.perf_counter()
        obs, _, terminated, truncated, _ = env.step(action[0])
        t_env += time.perf_counter() - t
        start = terminated or truncated
        if start:
            obs, _ = env.reset()
    env.close()
    return t_ctrl / steps, t_env / steps


if __name__ == "__main__":
    args = sys.argv[1:]
    ctrl, step = main(int(args[0]) if args else 4000, args[1] if len(args) > 1 else "train")
    print(f"controller {ctrl * 1e6:.0f} us/step, env {step * 1e6:.0f} us/step")
