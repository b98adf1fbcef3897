"""``--vec-env batched``: SB3's VecEnv over the native batched env steps what DummyVecEnv steps,
and ``cliffbot train --algo ppo`` trains through it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from tests.test_train import TINY  # noqa: E402
from train.config import ConfigError  # noqa: E402
from train.envs import EnvSpec, make_vec_env  # noqa: E402


def test_batched_vec_env_matches_the_dummy_vec_env() -> None:
    """Same seeds, same actions: observations, rewards, dones and terminal observations."""
    spec = EnvSpec("ppo", "CliffDescent-v0", env_kwargs={"max_episode_steps": 40})
    n = 3
    dummy, batched = make_vec_env(spec, n, "dummy"), make_vec_env(spec, n, "batched")
    for venv in (dummy, batched):
        venv.seed(11)
    assert np.array_equal(dummy.reset(), batched.reset())
    acts = np.random.default_rng(11).uniform(-1, 1, (100, n, 8)).astype(np.float32)
    episodes = 0
    for t, a in enumerate(acts):
        want, got = dummy.step(a), batched.step(a)
        for k in range(3):  # observations, rewards, dones
            assert np.array_equal(want[k], got[k]), f"step {t}: part {k}"
        for wi, gi in zip(want[3], got[3]):
            assert wi["TimeLimit.truncated"] == gi["TimeLimit.truncated"]
            assert ("terminal_observation" in wi) == ("terminal_observation" in gi)
            if "terminal_observation" in wi:
                assert np.array_equal(wi["terminal_observation"], gi["terminal_observation"])
            if "episode" in wi:  # Monitor's statistics, VecMonitor's here
                episodes += 1
                assert gi["episode"]["l"] == wi["episode"]["l"]
                assert gi["episode"]["r"] == pytest.approx(wi["episode"]["r"], abs=1e-5)
    assert episodes >= 2 * n  # every copy finished episodes and was reset
    state = batched.env_method("get_rng_state", indices=[1])[0]
    assert state == dummy.env_method("get_rng_state", indices=[1])[0]
    dummy.close()
    batched.close()


def test_batched_is_not_for_the_central_residual_route() -> None:
    # residual needs the controller's view of each team (the multi-agent routes:
    # tests/test_team_batch.py)
    with pytest.raises(ConfigError, match="not residual"):
        make_vec_env(EnvSpec("residual", "CliffDescent-v0"), 2, "batched")


@pytest.mark.slow
@pytest.mark.parametrize(("algo", "n"), [("ppo", 2048), ("mappo", 1024)])
def test_trains_through_the_batched_env(
    algo: str,
    n: int,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture,
) -> None:
    """``cliffbot train --algo ALGO --vec-env batched`` (the central team's batch for ppo, the
    PettingZoo teams' for mappo): every team step through the batch, a checkpoint saved and
    the run finished."""
    from train import batched, cli, teambatch

    cls = {"ppo": batched.BatchedVecEnv, "mappo": teambatch.BatchedTeamVecEnv}[algo]
    steps = []
    step_wait = cls.step_wait
    monkeypatch.setattr(cls, "step_wait", lambda self: steps.append(1) or step_wait(self))
    run = tmp_path / "run"
    args = [a if a != "1" else "4" for a in TINY[:2]] + TINY[2:]  # four team copies
    code = cli.main(
        ["--algo", algo, "-n", str(n), *args, "--vec-env", "batched", "--out", str(run)]
    )
    assert code == 0, capsys.readouterr().err
    summary = json.loads((run / "summary.json").read_text())
    assert summary["team_steps"] == n and len(steps) == n // 4  # all through the batch
    assert 0.0 < summary["env_time_fraction"] < 1.0
    assert (run / "final" / "model.pt").is_file()
