"""``scripts/via_oracle.py``: the waypoint-plan search, the study's interval and the verdicts."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO
from scipy.stats import binom

import cliffbot_env
from train.stats import wilson_interval

sys.path.insert(0, str(REPO / "scripts"))
_spec = importlib.util.spec_from_file_location(
    "via_oracle_page", REPO / "scripts" / "via_oracle.py"
)
assert _spec is not None and _spec.loader is not None
via = importlib.util.module_from_spec(_spec)
sys.modules["via_oracle_page"] = via
_spec.loader.exec_module(via)


def test_plans_are_in_the_disc_and_the_first_moves_nothing() -> None:
    plans = via.offsets(7, 400, 3, 2.0)
    assert plans.shape == (400, 3, 2)
    assert not plans[0].any()
    r = np.hypot(plans[1:, :, 0], plans[1:, :, 1])
    assert r.max() <= 2.0
    # uniform in the disc: the share within radius 1 is (1/2)^2 (binomial 99.9% band)
    inner = float((r < 1.0).mean())
    assert abs(inner - 0.25) < 3.3 * np.sqrt(0.25 * 0.75 / r.size)
    assert np.array_equal(plans, via.offsets(7, 400, 3, 2.0))


def test_a_held_via_point_is_where_the_controller_stops() -> None:
    """Told the truth and sent to a via-point it never counts as reached (reach 0) for the
    whole episode, the controller parks there: the final error (from the last waypoint) is
    that point's distance from it. A plan whose hold ends at once is the truth alone. (Seed
    100,000 of ``nominal`` starts at (1.00, 2.47) with its first waypoint at (1.77, 2.19): the moved
    point (1.47, 2.59) lies back from it, so the way there never passes the waypoint.)"""
    offset = np.array([[-0.3, 0.4]])
    held = via.episode(("nominal", 100_000, offset, True, {"reach": 0.0, "hold": 1e6}))
    assert not held["success"]
    env = cliffbot_env.make_env("nominal")
    env.reset(seed=100_000)
    first, *_, last = env.unwrapped.scenario.waypoints
    assert abs(held["error"] - np.hypot(*(np.add(first, offset[0]) - last))) < 0.1
    at_once = via.episode(("nominal", 100_000, offset, True, {"reach": 0.3, "hold": 0.0}))
    alone = via.episode(("nominal", 100_000, np.zeros((1, 2)), True, {"reach": 0.3, "hold": 40}))
    assert at_once == alone and alone["success"]


def test_pushes_are_in_the_box_and_the_first_pushes_nothing() -> None:
    plans = via.pushes(3, 50, 4, 0.5)
    assert plans.shape == (50, 4, 8) and not plans[0].any()
    assert np.abs(plans).max() <= 0.5 and np.abs(plans[1:]).min() > 0.0


def test_a_push_plan_drives_the_team_segment_by_segment(tmp_path: Path) -> None:
    """Pushes of -2 then +2 (clipped to -1 and +1 whatever the controller asks) for one second
    each: over a two-second episode the team acts -1 for 10 steps, then +1 for 10, and ends
    where the env driven by those actions directly ends."""
    text = (REPO / "cliffbot_env" / "families" / "nominal.yaml").read_text()
    short = tmp_path / "short.yaml"
    short.write_text(text.replace("time_limit_s: 90.0", "time_limit_s: 2.0"))
    plan = np.stack([np.full(8, -2.0), np.full(8, 2.0)])
    pushed = via.episode((str(short), 100_000, plan, True, {"segment": 1.0}))
    env = cliffbot_env.make_env(str(short))
    env.reset(seed=100_000)
    for step in range(20):
        *_, info = env.step(np.full(8, -1.0 if step < 10 else 1.0, np.float32))
    assert pushed["error"] == info["final_error_m"]


def test_as_runs_is_the_binomial_percentile_band() -> None:
    """Runs that agree leave one level to the bootstrap: episodes drawn with replacement, so
    the share is Binomial(n, k/n) / n and the band its 2.5% and 97.5% quantiles."""
    n = 30
    for k in (13, 20, 22, 24):
        lo, hi = via.as_runs(k, n)
        assert round(lo * n) == binom.ppf(0.025, n, k / n)
        assert round(hi * n) == binom.ppf(0.975, n, k / n)


def test_needed_is_the_fewest_successes_above_the_controller() -> None:
    n = 30
    for wins in (13, 20):
        high = wilson_interval(wins, n)[1]
        want = next(k for k in range(n + 1) if binom.ppf(0.025, n, k / n) / n > high)
        assert via.needed(high, n) == want
    assert via.needed(0.999, n) is None


def _result(wins: int, plans: dict[str, list[bool]]) -> dict:
    base = [{"seed": i, "success": i < wins, "error": 0.0} for i in range(30)]
    args = {"plans": 3, "radius": 2.0, "reach": 0.3, "hold": 40.0, "seed": 0, "episodes": 30}
    return {"args": args, "scenarios": {"rock_corners": {"controller": base, "plans": plans}}}


def test_rows_count_plans_and_judge_the_bound() -> None:
    """The controller wins 20 of 30 (Wilson high 0.808, so 28 are needed). Failures: one the
    truth alone solves, one only a later plan, eight none: best 22, out of reach. With every
    failure solved by some plan: best 30, in reach."""
    plans = {"20": [True, False, False], "21": [False, False, True]}
    plans |= {str(i): [False] * 3 for i in range(22, 30)}
    (row,) = via.rows(_result(20, plans))
    assert row[1:7] == ["67% [49, 81]", "70% [52, 83]", "73% [56, 86]", row[4], "28 of 30",
                        "2 of 10"]  # fmt: skip
    assert row[7] == "0%"  # eight of ten failures: no plan solves them
    assert row[8].startswith("out of reach")
    (row,) = via.rows(_result(20, {str(i): [False, True, True] for i in range(20, 30)}))
    assert row[3].startswith("100%") and row[6] == "10 of 10" and row[7] == "67%"
    assert row[8].startswith("in reach")
    assert "| `rock_corners` |" in via.page([_result(20, plans)], "cmd")


def test_merged_searches_solve_a_failure_when_any_plan_does() -> None:
    first = _result(20, {"20": [False, True], "21": [False, False]})
    second = _result(20, {"20": [False], "21": [False, True]})
    (row,) = via.rows(via.merged([first, second]))
    assert row[6] == "2 of 2" and row[1] == "67% [49, 81]"
    second["scenarios"]["rock_corners"]["controller"][0]["success"] = False
    with pytest.raises(ValueError, match="different episodes"):
        via.merged([first, second])


def test_the_page_merges_each_kind_and_then_every_search() -> None:
    via_a, via_b = _result(20, {"20": [False, True]}), _result(20, {"21": [False, True]})
    push = _result(20, {"22": [False, True]})
    push["args"] |= {"push": 0.5, "segment": 10.0}
    text = via.page([via_a, via_b, push], "cmd")
    assert "## Every via-point search together" in text
    assert "## Every push search together" not in text  # one push search: nothing to merge
    assert "pushes uniform in [-0.5, 0.5] on each action, a new one every 10.0 s" in text
    last = text.split("## Every search together")[1]
    assert "| 3 of 3 |" in last  # each failure solved by a plan of one search
