"""Training's logs: each evaluation at its own step in TensorBoard and progress.csv, the final
one included, ``team/steps`` on the x-axis it is logged at, one training clock, and the note
when the budget is rounded up to whole rollouts."""

from __future__ import annotations

import csv
import json
from collections.abc import Callable
from pathlib import Path
from subprocess import CompletedProcess

import pytest

pytest.importorskip("stable_baselines3")
event_accumulator = pytest.importorskip("tensorboard.backend.event_processing.event_accumulator")

from test_train import TINY, evals  # noqa: E402


@pytest.mark.slow
def test_evaluations_are_logged_at_their_own_step_and_the_clock_is_one(
    tmp_path: Path, train_here: Callable[..., CompletedProcess]
) -> None:
    run = tmp_path / "run"
    r = train_here("-n", "384", *TINY, "--out", str(run))  # one env, 64-step rollouts
    assert r.returncode == 0, r.stderr
    assert "rounded up" not in r.stdout  # 384 is six whole rollouts
    expected = [0, 128, 256, 384]  # --eval-freq 128 over a 384-step budget, the end included
    log = evals(run)
    assert [e["team_steps"] for e in log] == expected

    (events,) = (run / "tensorboard").rglob("events.out.tfevents.*")
    acc = event_accumulator.EventAccumulator(str(events))
    acc.Reload()
    tb = acc.Scalars("eval/return_mean")
    assert [e.step for e in tb] == expected
    assert [e.value for e in tb] == pytest.approx([e["return_mean"] for e in log], rel=1e-6)
    team = acc.Scalars("team/steps")
    assert team and all(e.value == e.step for e in team)  # ppo: one row per team step
    assert {e.step for e in team} >= set(range(64, 385, 64))  # every rollout's row

    with (run / "progress.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    eval_rows = [row for row in rows if row["eval/return_mean"]]
    assert [int(row["time/total_timesteps"]) for row in eval_rows] == expected
    assert all(row["team/steps"] == row["time/total_timesteps"] for row in rows)
    (first,) = [line for line in r.stdout.splitlines() if line.startswith("[         0 team")]
    assert "| env 0%] eval" in first  # no env share before any training (was env time / 1e-9)

    summary = json.loads((run / "summary.json").read_text())
    assert log[0]["train_time_s"] == 0.0  # nothing trained yet at the first evaluation
    times = [e["train_time_s"] for e in log]
    assert times == sorted(times) and times[-1] > 0.0
    assert summary["train_time_s"] == summary["final_eval"]["train_time_s"] == times[-1]


@pytest.mark.slow
def test_a_budget_below_one_rollout_says_it_was_rounded_up(
    tmp_path: Path, train_here: Callable[..., CompletedProcess]
) -> None:
    r = train_here("-n", "10", *TINY, "--eval-episodes", "0", "--out", str(tmp_path / "run"))
    assert r.returncode == 0, r.stderr
    assert "budget 10 team steps" in r.stdout
    assert "rounded up to 64 team steps" in r.stdout  # one env x 64-step rollouts
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["team_steps"] == 64
