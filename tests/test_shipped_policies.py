"""The shipped policies (``train/pretrained/``) still solve their training distribution as
recorded.

Each folder records the evaluation that selected it: ``eval.json`` (the validation evaluation
of an exported ``best/``) or, for a final policy, the last line of ``evaluations.jsonl`` with
the success rate and its Wilson 95% interval in ``summary.json``. The policy is run again on
those seeds, in the env its route trained on (:func:`train.envs.make_learner`: the residual
route's view, the multi-agent routes' agent rows) with deterministic actions, and must succeed
at least as often as the lower end of that interval: a policy that lost a few percent of its
actions, or whose actions became noisy, falls below (halved actions: 43/50 for PPO and 21/50
for MAPPO against 47 and 45 needed, measured when these tests were written). Retrain the
policies when the simulator changes (``train/pretrained/README.md``); these tests then read
the new thresholds from the new files.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from train import PRETRAINED, load_policy
from train.config import ROUTES
from train.envs import EnvSpec, make_learner
from train.evaluate import run_episodes
from train.hyperparams import spec_of

SHIPPED = sorted(d.name for d in PRETRAINED.iterdir() if (d / "summary.json").exists())


def recorded(folder: Path) -> tuple[list[int], float]:
    """The selecting evaluation's seeds and the lower end of its recorded success interval."""
    if (folder / "eval.json").exists():
        record = json.loads((folder / "eval.json").read_text())
        per_episode = record["per_episode"]
    else:
        per_episode = json.loads((folder / "evaluations.jsonl").read_text().splitlines()[-1])[
            "per_episode"
        ]
        record = json.loads((folder / "summary.json").read_text())["final_eval"]
    seeds = [e["seed"] for e in per_episode]
    assert len(seeds) == record["episodes"] >= 20  # enough to tell working from broken
    assert sum(e["success"] for e in per_episode) == round(
        record["success_rate"] * record["episodes"]
    )  # the two records describe the same evaluation
    return seeds, record["success_ci95"][0]


def test_every_route_is_shipped() -> None:
    routes = {json.loads((PRETRAINED / n / "summary.json").read_text())["algo"] for n in SHIPPED}
    assert routes == set(ROUTES) - {"ppo-shared"}


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_policy_succeeds_within_its_recorded_interval(name: str) -> None:
    folder = PRETRAINED / name
    seeds, low = recorded(folder)
    policy = load_policy(folder)
    spec = spec_of(policy.config)  # the env view it trained on (radio, frame stack, ...)
    if policy.multi_agent:
        act = policy.predict_rows
    else:
        act = lambda obs: policy.predict(obs)[0]  # noqa: E731
    episodes = run_episodes(lambda: make_learner(spec), act, seeds=seeds)
    wins = sum(e["success"] for e in episodes)
    need = math.ceil(low * len(seeds) - 1e-9)
    assert wins >= need, (
        f"{name}: {wins}/{len(seeds)} successes, the recorded interval needs {need}"
    )


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_policy_actions_are_deterministic(name: str) -> None:
    """The same observation gives the same action (the benchmark relies on it)."""
    policy = load_policy(PRETRAINED / name)
    cfg = policy.config
    env = make_learner(EnvSpec(cfg["algo"], cfg["env"], cfg.get("scenario")))
    act = policy.predict_rows if policy.multi_agent else (lambda o: policy.predict(o)[0])
    try:
        obs, _ = env.reset(seed=10_000)
        batch = np.stack([obs] * 16)
        actions = act(batch)
        assert np.array_equal(actions, np.stack([actions[0]] * 16))
        one = act(obs)
        assert np.array_equal(act(obs), one)
        # a batch of one and of 16 may round differently (BLAS), not by a sampled action
        assert np.allclose(one, actions[0], atol=1e-5)
    finally:
        env.close()
