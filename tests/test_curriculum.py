"""The curriculum that widens the training ranges (cliffbot_env/randomize.py ``widen``,
train/curriculum.py).

Expectations are worked by hand from the train family's YAML (its ranges, doubled or tripled
about their midpoints), from outcome sequences built so the stage they reach is known, and from
drawn episodes checked against the ranges they must (or must not) leave.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from cliffbot_env.envs.cliff_descent import resolve_scenario
from cliffbot_env.randomize import widen
from train.config import ConfigError, check_hyperparams
from train.curriculum import Curriculum, CurriculumRun
from train.envs import EnvSpec, base_scenario, make_vec_env

TRAIN = resolve_scenario("train", {})


def test_widen_doubles_each_range_about_its_midpoint() -> None:
    r = widen(TRAIN, 2.0).randomize
    assert r.slope_deg == pytest.approx((35.0, 75.0))  # train: 45-65
    assert r.anchor_mass == pytest.approx((40.0, 80.0))  # 50-70
    assert r.anchor_mu == pytest.approx((0.35, 0.95))  # 0.5-0.8
    assert r.phi_bias_deg == pytest.approx((-4.0, 4.0))  # -2-2
    assert r.angle_noise_std_deg == pytest.approx((0.0, 1.1))  # 0.2-0.8, clamped at 0
    # the setback stops at the largest the family declares (anchor_x -1.0): 0.4-1.0 -> 0.1-1.0
    assert r.anchor_setback == pytest.approx((0.1, 1.0))
    assert (r.rocks, r.bumps, r.slope_breaks) == ((0, 4), (0, 2), (0, 2))  # 0-2, 0-1, 0-1
    # where things go, the waypoint count and gravity stay
    base = TRAIN.randomize
    for name in ("start_x", "waypoint_x", "waypoint_y_frac", "rock_x", "waypoints", "gravity"):
        assert getattr(r, name) == getattr(base, name), name


def test_widen_by_three_and_by_one() -> None:
    r = widen(TRAIN, 3.0).randomize
    assert r.rappeller_mass == pytest.approx((4.0, 16.0))  # 8-12: mid 10, half 6
    assert r.rocks == (0, 6)
    assert widen(TRAIN, 1.0) is TRAIN
    with pytest.raises(ValueError, match="scale"):
        widen(TRAIN, 0.5)


def _ends(n: int, teams: list[int], success: bool) -> tuple[np.ndarray, list[dict]]:
    dones = np.zeros(n, bool)
    dones[teams] = True
    return dones, [{"is_success": success} for _ in range(n)]


def test_stage_advances_on_a_mastered_window_of_fresh_episodes() -> None:
    c = Curriculum(max_scale=3.0, stages=4, success=0.75, window=4, n_teams=2)
    for ok in (True, False, True):
        c.record(*_ends(2, [0], ok))
    assert c.advance() is None  # 3 of a window of 4
    c.record(*_ends(2, [1], True))
    assert c.advance() == 0.75 and c.stage == 1 and c.scale == 1.5
    # both copies were mid-episode at the change: their next ends are skipped
    c.record(*_ends(2, [0, 1], True))
    assert c.outcomes == []
    for _ in range(2):
        c.record(*_ends(2, [0, 1], False))
    assert c.outcomes == [False] * 4 and c.advance() is None  # 0% < 75%


def test_rows_of_a_team_count_once() -> None:
    c = Curriculum(max_scale=2.0, stages=1, success=0.5, window=2, n_teams=2)
    dones = np.repeat([True, False], 3)  # team 0's three agent rows end
    infos = [{"is_success": True}] * 3 + [{"is_success": False}] * 3
    c.record(dones, infos, rows=3)
    assert c.outcomes == [True]


def test_replayed_episodes_do_not_count() -> None:
    """Failure replay's episodes are the failed levels, no sample of the stage."""
    c = Curriculum(max_scale=2.0, stages=1, success=0.5, window=2, n_teams=2)
    c.record(*_ends(2, [0, 1], False), replayed=[True, False])
    assert c.outcomes == [False]  # copy 1's only
    c.record(*_ends(2, [0, 1], True), replayed=[False, True])
    assert c.outcomes == [False, True] and c.advance() == 0.5


def test_config_checks_the_curriculum() -> None:
    ok = check_hyperparams({"curriculum": {"max_scale": 3, "window": 10}}, "ppo", "x")
    assert ok["curriculum"] == {"max_scale": 3.0, "window": 10}
    with pytest.raises(ConfigError, match="unknown key 'stage'.*stages"):
        check_hyperparams({"curriculum": {"stage": 2}}, "ppo", "x")
    with pytest.raises(ConfigError, match="max_scale must be in"):
        check_hyperparams({"curriculum": {"max_scale": 0.5}}, "ppo", "x")


@pytest.mark.parametrize("route", ["ppo", "residual-roles"])
def test_applied_stage_reaches_every_copy(route: str, tmp_path: Path) -> None:
    """Train-family anchors weigh 50-70 kg; widened x3, 30-90 kg: across 2 copies x 12 resets
    some anchor is lighter than 50 kg (each draw is with probability 1/3)."""
    pytest.importorskip("pettingzoo")
    spec = EnvSpec(route=route, env_id="CliffDescent-v0", scenario="train")
    venv = make_vec_env(spec, 2)
    team_venv = venv.venv if spec.multi_agent else venv
    run = CurriculumRun(
        Curriculum(3.0, 1, 0.0, 1, n_teams=2), team_venv, base_scenario(spec), 1, tmp_path
    )

    def masses() -> list[float]:
        out = []
        for seed in range(12):
            team_venv.seed(seed)
            team_venv.reset()
            for env in team_venv.get_attr("unwrapped"):
                core = env.par.core if spec.multi_agent else env  # the team env's core
                out.append(core.scenario.anchor.mass)
        return out

    assert min(masses()) >= 50.0
    run.curriculum.record(np.array([True, False]), [{"is_success": True}] * 2)
    assert run.on_rollout_end(team_steps=7) is not None
    assert min(masses()) < 50.0
    row = json.loads((tmp_path / "curriculum.jsonl").read_text())
    assert row == {"team_steps": 7, "stage": 1, "scale": 3.0, "success": 1.0}
    venv.close()


@pytest.mark.slow
def test_training_widens_and_resume_keeps_the_stage(tmp_path: Path) -> None:
    """A run whose every stage is mastered at once widens at each rollout end; a resumed run
    goes on from its checkpoint's stage, not from the start."""
    from train.cli import main as train_main

    out = tmp_path / "run"
    args = ["--algo", "ppo", "--scenario", "train", "--n-envs", "2", "--seed", "0"]
    args += ["--eval-freq", "0", "--eval-episodes", "0", "--save-freq", "0"]
    args += ["--hparams", "n_steps=512", "curriculum={stages: 4, success: 0.0, window: 1}"]
    args += ["--env-kwargs", "max_episode_steps=100"]  # several episodes end in every rollout
    assert train_main([*args, "-n", "2048", "--out", str(out)]) == 0
    stages = [json.loads(x)["stage"] for x in (out / "curriculum.jsonl").read_text().splitlines()]
    assert stages == [1, 2]  # two rollouts of 1,024 team steps, one stage each
    assert train_main(["--resume", str(out), "-n", "3072"]) == 0
    stages = [json.loads(x)["stage"] for x in (out / "curriculum.jsonl").read_text().splitlines()]
    assert stages == [1, 2, 3]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["curriculum_scale"] == pytest.approx(1.75)
    batched = tmp_path / "batched"
    assert train_main([*args, "-n", "1024", "--vec-env", "batched", "--out", str(batched)]) == 2
    assert not batched.exists()  # refused before anything is written
