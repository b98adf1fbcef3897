"""``scripts/failures.py``: its mechanisms on episodes built so the answer is known, and the
fields it reads from real episodes whose outcome is known by construction."""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import sys

import pytest
from conftest import REPO

from cliffbot_env.scenario import make_scenario

_spec = importlib.util.spec_from_file_location("failures_page", REPO / "scripts" / "failures.py")
assert _spec is not None and _spec.loader is not None
failures = importlib.util.module_from_spec(_spec)
sys.modules["failures_page"] = failures
_spec.loader.exec_module(failures)


def _ep(**fields):
    """A timed-out episode, far from its waypoint and moving, both lines taut; ``fields`` on top."""
    ep = {"family": "f", "policy": "behavior", "member": "behavior", "seed": 0,
          "is_success": False, "failure_reason": None,
          "estimate_to_waypoint": 1.0, "true_to_waypoint": 1.0, "moved": 1.0,
          "tensions": (50.0, 50.0), "wheel_slip": False}  # fmt: skip
    return {**ep, **fields}


@pytest.mark.parametrize(
    ("fields", "mechanism"),
    [
        ({"is_success": True}, "success"),
        ({"failure_reason": "tether_broken"}, "tether_broken"),
        (
            {"estimate_to_waypoint": 0.05, "true_to_waypoint": 0.7, "tensions": (0.0, 90.0)},
            "believes_arrived_slack",
        ),  # fmt: skip
        (
            {"estimate_to_waypoint": 0.05, "true_to_waypoint": 0.7, "tensions": (1.9, 90.0)},
            "believes_arrived_slack",
        ),  # fmt: skip
        ({"estimate_to_waypoint": 0.05, "true_to_waypoint": 0.7}, "believes_arrived"),
        # the estimate at the waypoint and so is the rappeller: not a false belief
        ({"estimate_to_waypoint": 0.05, "true_to_waypoint": 0.1, "moved": 0.0}, "pinned"),
        ({"estimate_to_waypoint": 0.2, "true_to_waypoint": 0.7, "moved": 0.04}, "pinned"),
        ({"moved": 0.06}, "still_moving"),
    ],
)
def test_classify(fields, mechanism):
    assert failures.classify(_ep(**fields)) == mechanism


def test_page_counts_per_scenario_and_policy():
    rows = [_ep(family="a", is_success=True), _ep(family="a"), _ep(family="b", moved=0.0),
            _ep(family="b", moved=0.0), _ep(family="b", failure_reason="anchor_fell"),
            _ep(family="a", policy="mine", member="mine:1", is_success=True),
            _ep(family="b", policy="mine", member="mine:2", is_success=True)]  # fmt: skip
    text = failures.page(rows, "cmd")
    head = "| scenario | policy | episodes | `success` | `believes_arrived_slack` | "
    assert head + "`believes_arrived` | `pinned` | `still_moving` | `anchor_fell` |" in text
    assert "| a | `behavior` | 2 | 1 | 0 | 0 | 0 | 1 | 0 |" in text
    assert "| b | `behavior` | 3 | 0 | 0 | 0 | 2 | 0 | 1 |" in text
    assert "| all | `behavior` | 5 | 1 | 0 | 0 | 2 | 1 | 1 |" in text
    assert "| all | `mine` | 2 | 2 | 0 | 0 | 0 | 0 | 0 |" in text
    assert "* `behavior`: the most common mechanism is `pinned`, 2 of 4 failures (50%)" in text
    assert "* `mine`: no episode failed." in text
    slack = {"estimate_to_waypoint": 0.0, "tensions": (0.0, 9.0)}
    rows = [_ep(**slack, wheel_slip=True), _ep(**slack), _ep(wheel_slip=True)]
    text = failures.page(rows, "cmd")
    assert "of its 2 `believes_arrived_slack` failures, 1 end with the wheels slipping" in text


def test_episode_reads_the_outcome():
    """The controller solves the default scenario; cut to 5 s it is still on its way, its
    estimate and the truth both about as far from the waypoint as the start."""
    done = failures.episode("default", 0)  # the controller's episode
    assert done["is_success"] and failures.classify(done) == "success"
    s = make_scenario("default")
    short = failures.episode(dataclasses.replace(s, time_limit_s=5.0), 0)
    assert failures.classify(short) == "still_moving"
    assert short["true_to_waypoint"] > 0.5
    assert short["estimate_to_waypoint"] == pytest.approx(short["true_to_waypoint"], abs=0.1)
    assert short["moved"] > failures.PINNED_M and min(short["tensions"]) > failures.SLACK_N
    # a policy that runs no controller has no estimate: never "believes it arrived"
    blind = failures.episode(dataclasses.replace(s, time_limit_s=5.0), 0, "velocity-sync")
    assert math.isnan(blind["estimate_to_waypoint"])
    assert failures.classify(blind) in ("pinned", "still_moving")
