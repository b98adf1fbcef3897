"""One robot's policy exported alone (train/roles.py) acts as the team policy does for it."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from subprocess import CompletedProcess

import numpy as np
import pytest
from conftest import REPO

from train.load import load_policy
from train.modelfiles import LoadError
from train.roles import export_roles, load_role


def _check_against_team(policy_dir: Path, out: Path, team: object = None) -> None:
    from cliffbot_env import cliff_descent_v0

    export_roles(policy_dir, out)
    team = team or load_policy(policy_dir)
    roles = {t: load_role(out / t) for t in ("anchor", "rappeller")}
    env = cliff_descent_v0.parallel_env(radio={"latency_s": 0.2, "dropout": 0.3})
    observations, _ = env.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(30):  # along an episode: the observations move away from the reset's
        expected = team.act(observations)
        for agent, obs in observations.items():
            got = roles[agent.split("_")[0]].act(obs)
            np.testing.assert_allclose(got, np.clip(expected[agent], -1, 1), atol=1e-6)
        actions = {a: rng.uniform(-1, 1, env.action_space(a).shape) for a in env.agents}
        observations, *_ = env.step(actions)


@pytest.mark.slow  # the fast loop leaves it to `make test`
def test_a_shared_actor_exports_per_type(tmp_path: Path) -> None:
    _check_against_team(REPO / "train" / "pretrained" / "mappo_train", tmp_path / "roles")


@pytest.mark.slow
def test_separate_role_actors_export_apart(
    tmp_path: Path, train_here: Callable[..., CompletedProcess]
) -> None:
    run = tmp_path / "run"
    args = ["--algo", "ppo-roles", "-n", "256", "--n-envs", "1", "--eval-episodes", "0"]
    args += ["--hparams", "n_steps=128", "batch_size=384", "n_epochs=1", "--out", str(run)]
    r = train_here(*args)
    assert r.returncode == 0, r.stderr
    _check_against_team(run, tmp_path / "roles")


def test_a_policy_trained_on_raw_observations_exports_without_normalising(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import train.load

    team = load_policy(REPO / "train" / "pretrained" / "mappo_train")
    team.stats.norm_obs = False  # as a run with normalize: {norm_obs: false} stores it
    monkeypatch.setattr(train.load, "load_policy", lambda path: team)
    _check_against_team(REPO / "train" / "pretrained" / "mappo_train", tmp_path / "roles", team)


def test_bad_inputs_are_one_line(tmp_path: Path) -> None:
    with pytest.raises(LoadError, match="one team, no roles"):
        export_roles(REPO / "train" / "pretrained" / "ppo_train", tmp_path / "x")
    out = tmp_path / "roles"
    export_roles(REPO / "train" / "pretrained" / "mappo_train", out)
    with (out / "anchor" / "actor.pt").open("ab") as fh:
        fh.write(b"tampered")
    with pytest.raises(LoadError, match="actor.pt"):
        load_role(out / "anchor")
    with pytest.raises(LoadError, match="not a role folder"):
        load_role(tmp_path)
    with pytest.raises(ValueError, match="shape"):
        load_role(out / "rappeller").act(np.zeros(3))
