"""The shipped policies (``train/pretrained/``) still solve ``CliffDescent-v0`` as recorded.

Each folder records its final evaluation: the per-episode seeds in the last line of
``evaluations.jsonl`` and the success rate with its Wilson 95% interval in ``summary.json``.
The policy is run again on those seeds with deterministic actions (the default of
``predict``) and must succeed at least as often as the lower end of that interval: a policy
that lost a few percent of its actions, or whose actions became noisy, falls below (halved
actions: 43/50 for PPO and 21/50 for MAPPO against 47 and 45 needed, measured when these tests
were written). Retrain the policies when the simulator changes (``train/pretrained/README.md``);
these tests then read the new thresholds from the new files.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from train import PRETRAINED, load_policy
from train.evaluate import run_episodes

SHIPPED = sorted(d.name for d in PRETRAINED.iterdir() if (d / "summary.json").exists())


def recorded(folder: Path) -> tuple[list[int], float]:
    """The final evaluation's seeds and the lower end of its recorded success interval."""
    last = json.loads((folder / "evaluations.jsonl").read_text().splitlines()[-1])
    final = json.loads((folder / "summary.json").read_text())["final_eval"]
    seeds = [e["seed"] for e in last["per_episode"]]
    assert len(seeds) == final["episodes"] >= 20  # enough to tell working from broken
    assert sum(e["success"] for e in last["per_episode"]) == round(
        final["success_rate"] * final["episodes"]
    )  # the two files describe the same evaluation
    return seeds, final["success_ci95"][0]


def test_both_routes_are_shipped() -> None:
    assert {"ppo_default", "mappo_default"} <= set(SHIPPED)


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_policy_succeeds_within_its_recorded_interval(name: str) -> None:
    folder = PRETRAINED / name
    seeds, low = recorded(folder)
    policy = load_policy(folder)
    assert policy.config["env"] == "CliffDescent-v0"
    episodes = run_episodes(
        lambda: gym.make("cliffbot_env:CliffDescent-v0"),
        lambda obs: policy.predict(obs)[0],
        seeds=seeds,
    )
    wins = sum(e["success"] for e in episodes)
    need = math.ceil(low * len(seeds) - 1e-9)
    assert wins >= need, (
        f"{name}: {wins}/{len(seeds)} successes, the recorded interval needs {need}"
    )


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_policy_actions_are_deterministic(name: str) -> None:
    """The same observation gives the same action (the benchmark relies on it)."""
    policy = load_policy(PRETRAINED / name)
    env = gym.make("cliffbot_env:CliffDescent-v0")
    try:
        obs, _ = env.reset(seed=10_000)
        batch = np.stack([obs] * 16)
        actions = policy.predict(batch)[0]
        assert np.array_equal(actions, np.stack([actions[0]] * 16))
        one = policy.predict(obs)[0]
        assert np.array_equal(policy.predict(obs)[0], one)
        # a batch of one and of 16 may round differently (BLAS), not by a sampled action
        assert np.allclose(one, actions[0], atol=1e-5)
    finally:
        env.close()
