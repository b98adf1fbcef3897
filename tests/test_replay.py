"""Failure replay (train/replay.py): which seeds are held, picked and dropped, and that each
team copy's next episode really is the seed the run sent it.

Expectations come from outcome sequences built so the held seeds are known, and from a second
env reset with the seed the run says an episode used (the same first observation).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from train.config import ConfigError, check_hyperparams
from train.envs import EnvSpec, make_vec_env
from train.replay import FRESH, Replay, ReplayRun


def _end(replay: Replay, copy: int, success: bool) -> int:
    """Copy ``copy``'s episode ends with ``success``; returns the seed its next one uses."""
    dones = np.zeros(replay.n_teams, bool)
    dones[copy] = True
    infos = [{"is_success": success} for _ in range(replay.n_teams)]
    replay.record(dones, infos)
    return replay.current[copy]  # type: ignore[return-value]


def test_failed_seeds_are_replayed_until_they_succeed() -> None:
    r = Replay(p=1.0, size=8, tries=10, n_teams=1)
    first = _end(r, 0, success=False)  # the run's own first episode: unscored
    assert r.held == {} and first >= FRESH
    second = _end(r, 0, success=False)  # `first` failed: held, and with p = 1 picked next
    assert r.held == {first: 0} and second >= FRESH  # `second` was picked before it failed
    assert r.pending == [first]
    assert r.replaying == [False]
    again = _end(r, 0, success=False)  # `second` failed too; `first` replays (its first)
    assert again == first and r.held == {first: 1, second: 0} and r.replayed == 1
    assert r.replaying == [True]
    _end(r, 0, success=True)  # the replay of `first` succeeded: it leaves
    assert set(r.held) == {second} and r.episodes == 3


def test_fresh_seeds_only_when_p_is_zero_and_the_held_stay_bounded() -> None:
    r = Replay(p=0.0, size=3, tries=1, n_teams=2)
    seeds = [_end(r, k % 2, success=False) for k in range(40)]
    assert r.replayed == 0 and len(set(seeds)) == len(seeds)  # all fresh, all distinct
    assert all(FRESH <= s < 2**31 for s in seeds)
    assert len(r.held) == 3  # the last three failures, the older ones dropped
    assert list(r.held) == seeds[-5:-2]  # each copy's current episode has not ended


def test_a_seed_that_keeps_failing_leaves_after_its_tries() -> None:
    r = Replay(p=1.0, size=8, tries=2, n_teams=1)
    _end(r, 0, success=False)
    seed = _end(r, 0, success=False)  # the first scored failure; `seed` is the one running
    for _ in range(6):
        _end(r, 0, success=False)
    assert r.held.get(seed, 0) <= 2 and all(n <= 2 for n in r.held.values())


def test_state_round_trips_through_json() -> None:
    r = Replay(p=0.5, size=8, tries=3, n_teams=2, seed=4)
    for k in range(10):
        _end(r, k % 2, success=k % 3 == 0)
    copy = Replay(p=0.5, size=8, tries=3, n_teams=2, seed=99)
    copy.restore(json.loads(json.dumps(r.state())))
    assert copy.state() == r.state()
    assert [_end(copy, 0, False) for _ in range(5)] == [_end(r, 0, False) for _ in range(5)]


def test_config_checks_the_replay() -> None:
    ok = check_hyperparams({"replay": {"p": 0.25, "size": 64}}, "residual", "x")
    assert ok["replay"] == {"p": 0.25, "size": 64}
    with pytest.raises(ConfigError, match="unknown key 'prob'"):
        check_hyperparams({"replay": {"prob": 0.5}}, "ppo", "x")
    with pytest.raises(ConfigError, match="p must be in"):
        check_hyperparams({"replay": {"p": 1.5}}, "ppo", "x")
    with pytest.raises(ConfigError, match="replay"):
        check_hyperparams({"replay": {"p": 0.5}}, "mappo", "x")


@pytest.mark.parametrize("route", ["ppo", "residual"])
def test_each_copy_resets_onto_the_seed_it_was_sent(route: str) -> None:
    """Short episodes (every one fails: the time limit); after each end the copy's reset
    observation is that of a fresh env reset with the seed the run recorded for it."""
    spec = EnvSpec(
        route=route, env_id="CliffDescent-v0", scenario="train",
        env_kwargs={"max_episode_steps": 6},
    )  # fmt: skip
    venv, ref = make_vec_env(spec, 2), make_vec_env(spec, 1)
    run = ReplayRun(Replay(p=0.5, size=16, tries=4, n_teams=2, seed=1), venv)
    run.send()
    venv.seed(3)
    venv.reset()
    actions = np.zeros((2, *venv.action_space.shape), np.float32)
    checked = 0
    for _ in range(60):
        venv.step_async(actions)
        obs, _, dones, infos = venv.step_wait()
        run.on_step(dones, infos)
        for i in np.flatnonzero(dones).tolist():
            ref.seed(run.replay.current[i])
            assert np.array_equal(obs[i], ref.reset()[0]), f"copy {i}"
            checked += 1
    assert checked >= 15 and run.replay.replayed >= 3
    venv.close()
    ref.close()


@pytest.mark.slow
def test_a_run_keeps_the_replay_in_its_checkpoints_and_out_of_its_curriculum(
    tmp_path: Path,
) -> None:
    """Every episode fails (its time limit) and, once a failure is held, every episode replays
    (p 1, never dropped). Each copy's first three episodes are fresh, 6 in all, the window, so
    the first rollout widens the curriculum once; the second rollout's episodes are all
    replays and widen nothing (counted, they would widen it again: success 0 suffices)."""
    from train.cli import main as train_main

    out = tmp_path / "run"
    args = ["--algo", "ppo", "--scenario", "train", "--n-envs", "2", "--seed", "0"]
    args += ["--eval-freq", "0", "--eval-episodes", "0", "--save-freq", "512"]
    args += ["--hparams", "n_steps=256", "replay={p: 1.0, tries: 100}"]
    args += ["curriculum={stages: 4, success: 0.0, window: 6}"]
    args += ["--env-kwargs", "max_episode_steps=40"]  # ~25 episodes, each failing at its limit
    assert train_main([*args, "-n", "1024", "--out", str(out)]) == 0
    rows = [json.loads(x) for x in (out / "curriculum.jsonl").read_text().splitlines()]
    assert [r["stage"] for r in rows] == [1]
    summary = json.loads((out / "summary.json").read_text())["replay"]
    assert summary["episodes"] >= 20 and summary["replayed"] >= summary["episodes"] // 2
    last = sorted((out / "checkpoints").glob("step_*"))[-1]
    state = json.loads((last / "state.json").read_text())["replay"]
    assert len(state["held"]) == summary["held"] > 0
    batched = tmp_path / "batched"
    assert train_main([*args, "-n", "512", "--vec-env", "batched", "--out", str(batched)]) == 2
    assert not batched.exists()  # refused before anything is written
