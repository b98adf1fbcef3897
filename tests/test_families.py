"""Procedural cliffs: the randomisation ranges, the shipped families, the static solvability
check, and the benchmark's count of distinct episodes.

Expectations come from outside the code under test: geometry checked with matplotlib's
polygon test and dense boundary samples, the static tension from the closed form of section
3.3, distinct-episode counts from scenarios built so that the count is known.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, subprocess_env
from gymnasium.utils import seeding
from matplotlib.path import Path as MplPath

from cliffbot_env import families
from cliffbot_env.envs import CliffDescentEnv
from cliffbot_env.randomize import sample, static_check
from cliffbot_env.scenario import ScenarioError, make_scenario, scenario_from_dict
from eval import report
from eval.benchmark import SUITES, distinct_episodes
from eval.summary import repeated_warnings, summarize

SEEDS = range(100_000, 100_050)  # the benchmark's first 50 seeds


def _draw(s, seed: int):
    """The concrete scenario ``env.reset(seed=seed)`` draws (the same generator)."""
    return sample(s, seeding.np_random(seed)[0])


# ---------------------------------------------------------------- bad ranges: one line each
BAD = [
    ({"rocks": [3, 1]}, "randomize.rocks"),
    ({"rocks": 31}, "randomize.rocks"),
    ({"rock_size": [0.3, 0.1]}, "randomize.rock_size"),
    ({"rock_size": [0.0, 0.1]}, "randomize.rock_size"),
    ({"rock_corners": [2, 5]}, "randomize.rock_corners"),
    ({"rock_corners": [4.5, 6]}, "rock_corners"),
    ({"rock_x": [-1.0, 2.0]}, "randomize.rock_x"),
    ({"rock_y_frac": [0.5, 1.5]}, "randomize.rock_y_frac"),
    ({"bumps": -1}, "randomize.bumps"),
    ({"bump_height": [0.1, 0.05]}, "randomize.bump_height"),
    ({"bump_length": [1.0, 200.0]}, "randomize.bump_length"),
    ({"slope_breaks": [0, 11]}, "randomize.slope_breaks"),
    ({"slope_break_x": [0.0, 2.0]}, "randomize.slope_break_x"),
    ({"slope_break_deg": [-95.0, 10.0]}, "randomize.slope_break_deg"),
    ({"slope_limits_deg": [80.0, 20.0]}, "randomize.slope_limits_deg"),
    ({"rappeller_mass": [0.0, 10.0]}, "randomize.rappeller_mass"),
    ({"motor_force": [30.0, 20.0]}, "randomize.motor_force"),
    ({"anchor_mass": [50.0, 2e5]}, "randomize.anchor_mass"),
    ({"anchor_mu": [-0.1, 0.5]}, "randomize.anchor_mu"),
    ({"anchor_setback": [0.6, 0.2]}, "randomize.anchor_setback"),
    ({"anchor_setback": [0.2, 0.9]}, "anchor_setback"),  # beyond the default's anchor_x -0.5
    ({"gravity": ["earth", "jupiter"]}, "randomize.gravity"),
    ({"gravity": [200.0]}, "randomize.gravity"),
    ({"gravity": []}, "randomize.gravity"),
    ({"gravity": "mars"}, "randomize.gravity"),
    ({"angle_noise_std_deg": [-1.0, 1.0]}, "randomize.angle_noise_std_deg"),
    ({"angle_dropout": [0.5, 1.2]}, "randomize.angle_dropout"),
    ({"tension_noise_std": [2.0, 1.0]}, "randomize.tension_noise_std"),
    ({"rock_size": "big"}, "randomize.rock_size"),
    ({"rocks": [1, 2, 3]}, "randomize.rocks"),
]


@pytest.mark.parametrize(("randomize", "field"), BAD, ids=[str(b[0]) for b in BAD])
def test_a_bad_range_is_refused_in_one_line(randomize: dict, field: str) -> None:
    with pytest.raises(ScenarioError) as err:
        make_scenario({"preset": "default", "randomize": randomize})
    message = str(err.value)
    assert field in message and "\n" not in message, message


def test_the_edges_of_each_range_are_accepted() -> None:
    s = make_scenario(
        {
            "preset": "default",
            "randomize": {
                "rocks": [0, 30], "rock_corners": [3, 16], "slope_breaks": 10, "bumps": 0,
                "anchor_setback": [0.0, 0.5], "angle_dropout": [0.0, 1.0],
                "gravity": ["Moon", 3.71], "slope_limits_deg": [1.0, 90.0],
            },
        }
    )  # fmt: skip
    assert s.randomize.rocks == (0, 30) and s.randomize.gravity == ("Moon", 3.71)


# ---------------------------------------------------------------- what is drawn
def _inside(poly: tuple, point: tuple[float, float]) -> bool:
    return bool(MplPath(np.array(poly)).contains_point(point))


def _boundary_distance(poly: tuple, point: tuple[float, float], samples: int = 400) -> float:
    """Distance from ``point`` to a polygon's boundary, from dense samples along its edges."""
    v = np.array(poly)
    a, b = v, np.roll(v, -1, axis=0)
    t = np.linspace(0.0, 1.0, samples)[:, None, None]
    pts = (a + t * (b - a)).reshape(-1, 2)
    return float(np.min(np.hypot(pts[:, 0] - point[0], pts[:, 1] - point[1])))


def _convex(poly: tuple) -> bool:
    v = np.array(poly)
    d = np.roll(v, -1, axis=0) - v
    cross = d[:, 0] * np.roll(d, -1, axis=0)[:, 1] - d[:, 1] * np.roll(d, -1, axis=0)[:, 0]
    return bool(np.all(cross > 0) or np.all(cross < 0))


CROWDED_START = {  # rocks drawn all around the lines from the winches to a fixed start
    "preset": "default", "start": [1.6, 2.0], "width": 4.0,
    "randomize": {"waypoint_x": [2.5, 4.0], "rocks": [4, 6], "rock_x": [0.2, 1.4],
                  "rock_y_frac": [0.05, 0.95], "rock_size": [0.15, 0.3]},
}  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("base", [families.family("rock_corners"), make_scenario(CROWDED_START)])
def test_drawn_rocks_keep_clear_of_the_start_the_waypoints_and_the_start_lines(base) -> None:
    r = base.randomize
    drawn = 0
    for seed in SEEDS:
        s = _draw(base, seed)
        room = s.rappeller.radius + s.waypoint_tolerance
        winches = ((s.anchor_x, 0.0), (s.anchor_x, s.width))
        for rock in s.rocks:
            poly = rock.vertices
            assert _convex(poly) and r.rock_corners[0] <= len(poly) <= r.rock_corners[1]
            for p in (s.start, *s.waypoints):
                assert not _inside(poly, p) and _boundary_distance(poly, p) > room, (seed, p)
            for w in winches:  # the straight line from the winch to the start never crosses it
                line = np.linspace(w, s.start, 2000)
                assert not MplPath(np.array(poly)).contains_points(line).any(), (seed, w)
        drawn += len(s.rocks)
    lo, hi = r.rocks
    assert lo * 0.5 * len(SEEDS) <= drawn <= hi * len(SEEDS)  # some left out for want of room


def test_rocks_fit_their_size_and_region() -> None:
    base = families.family("rock_corners")
    r = base.randomize
    for seed in SEEDS[:20]:
        s = _draw(base, seed)
        for rock in s.rocks:
            v = np.array(rock.vertices)
            center = v.mean(axis=0)  # inside the ellipse, so within size of its centre
            assert r.rock_x[0] - r.rock_size[1] <= center[0] <= r.rock_x[1] + r.rock_size[1]
            span = np.max(np.hypot(*(v[:, None, :] - v[None, :, :]).transpose(2, 0, 1)))
            assert span <= 2 * r.rock_size[1] + 1e-9


def test_slope_breaks_counts_positions_and_limits() -> None:
    base = make_scenario(
        {
            "preset": "default",
            "randomize": {
                "slope_breaks": [2, 3], "slope_break_x": [1.0, 5.0],
                "slope_break_deg": [-20.0, 20.0], "slope_limits_deg": [40.0, 65.0],
            },
        }
    )  # fmt: skip
    counts = set()
    for seed in SEEDS:
        s = _draw(base, seed)
        xs = [x for x, _ in s.slope]
        assert xs[0] == 0.0 and all(b - a >= 0.3 for a, b in zip(xs, xs[1:]))
        assert all(1.0 <= x <= 5.0 for x in xs[1:])
        assert all(40.0 <= d <= 65.0 for _, d in s.slope[1:])
        counts.add(len(xs) - 1)
    assert counts <= {0, 1, 2, 3} and 3 in counts and 2 in counts


def test_team_gravity_and_sensor_ranges_are_drawn_inside_their_ranges() -> None:
    base = families.family("train")
    r = base.randomize
    gravities = set()
    for seed in SEEDS[:30]:
        s = _draw(base, seed)
        assert r.rappeller_mass[0] <= s.rappeller.mass <= r.rappeller_mass[1]
        assert r.motor_force[0] <= s.rappeller.motor_force <= r.motor_force[1]
        assert r.anchor_mass[0] <= s.anchor.mass <= r.anchor_mass[1]
        assert r.anchor_mu[0] <= s.anchor.traction_mu <= r.anchor_mu[1]
        assert r.anchor_setback[0] <= -s.anchor_x <= r.anchor_setback[1]
        gravities.add(s.gravity)
        noise = dict(s.noise)
        for name in ("phi_anchor_l", "phi_anchor_r", "phi_rappeller_l", "phi_rappeller_r"):
            lo, hi = (math.radians(v) for v in r.angle_noise_std_deg)
            assert lo <= noise[name].std <= hi
            assert r.angle_dropout[0] <= noise[name].dropout <= r.angle_dropout[1]
        assert r.tension_noise_std[0] <= noise["tension_l"].std <= r.tension_noise_std[1]
    assert gravities == {9.81, 3.71}  # earth and mars (cliffbot_env.scenario.GRAVITY)


def test_every_drawn_value_is_in_scenario_dict_and_rebuilds_the_episode_scenario() -> None:
    env = CliffDescentEnv(families.family("unseen_combo"))
    env.reset(seed=7)
    d = env.unwrapped.scenario_dict()
    assert d["randomize"] is None and d["gravity"] == pytest.approx(1.62)
    assert len(d["rocks"]) >= 1 and len(d["slope"]) >= 2
    assert scenario_from_dict(json.loads(json.dumps(d))) == env.scenario


DRAW_SCRIPT = """
import dataclasses, json, sys
from gymnasium.utils import seeding
from cliffbot_env import families
from cliffbot_env.randomize import sample
out = {}
for name in families.names():
    base = families.family(name)
    out[name] = [dataclasses.asdict(sample(base, seeding.np_random(s)[0])) for s in (3, 4)]
print(json.dumps(out))
"""


@pytest.mark.slow
def test_the_same_seed_draws_the_same_scenario_in_another_process() -> None:
    here = {
        name: [
            json.loads(
                json.dumps(__import__("dataclasses").asdict(_draw(families.family(name), s)))
            )
            for s in (3, 4)
        ]
        for name in families.names()
    }
    proc = subprocess.run(
        [sys.executable, "-c", DRAW_SCRIPT],
        capture_output=True,
        text=True,
        env=subprocess_env(PYTHONHASHSEED="123"),
        check=True,
    )
    there = json.loads(proc.stdout)
    assert there == here
    assert here["rock_corners"][0] != here["rock_corners"][1]  # the seed matters


# ---------------------------------------------------------------- solvability
def test_static_check_matches_the_closed_form_at_the_midpoint() -> None:
    # rappeller below the anchors' midpoint: T = m g sin(a) / (2 cos(phi)), tan(phi) = (w/2)/dx
    m, g, alpha, w, dx = 20.0, 9.81, math.radians(60.0), 4.0, 1.5
    tension = m * g * math.sin(alpha) / (2.0 * math.cos(math.atan2(w / 2, dx)))
    mu = tension / (50.0 * g)  # the anchors' traction mu M g equals the needed tension
    spec = {
        "preset": "default", "randomize": None, "width": w, "anchor_x": -0.5,
        "slope": [[0.0, 60.0]], "start": [dx - 0.5, w / 2], "waypoints": [[dx - 0.5, w / 2]],
        "rappeller": {"mass": m}, "anchor": {"mass": 50.0},
    }  # fmt: skip
    assert (
        static_check(make_scenario({**spec, "anchor": {"mass": 50.0, "traction_mu": mu * 1.01}}))
        is None
    )
    why = static_check(make_scenario({**spec, "anchor": {"mass": 50.0, "traction_mu": mu * 0.99}}))
    assert why is not None and f"{tension:.0f} N" in why and "\n" not in why
    f_max = {"tether": {"f_max": tension * 0.99, "breaking_force": 500.0}}
    assert static_check(make_scenario({**spec, **f_max, "anchor": {"traction_mu": 5.0}}))


def test_static_check_takes_the_larger_tension_off_the_midpoint() -> None:
    # rappeller nearer the right winch: solve F_L u_L + F_R u_R = (m g sin a, 0) with numpy,
    # u the unit vectors from the rappeller toward each winch (x down the slope)
    m, g, w, ax, p = 12.0, 9.81, 4.0, -0.5, (1.5, 3.2)
    load = m * g * math.sin(math.radians(60.0))
    u = [np.subtract(winch, p) / math.dist(winch, p) for winch in ((ax, 0.0), (ax, w))]
    f_l, f_r = np.linalg.solve(np.column_stack(u), [-load, 0.0])
    assert f_r > f_l > 0.0
    spec = {
        "preset": "default", "randomize": None, "width": w, "anchor_x": ax,
        "slope": [[0.0, 60.0]], "start": list(p), "waypoints": [list(p)],
        "rappeller": {"mass": m},
    }  # fmt: skip
    between = (f_l + f_r) / 2.0 / (60.0 * g)  # traction between the two tensions: refused
    why = static_check(make_scenario({**spec, "anchor": {"mass": 60.0, "traction_mu": between}}))
    assert why is not None and f"{f_r:.0f} N" in why
    above = f_r * 1.01 / (60.0 * g)
    assert (
        static_check(make_scenario({**spec, "anchor": {"mass": 60.0, "traction_mu": above}}))
        is None
    )


@pytest.mark.slow  # the fast loop leaves it to `make test`
@pytest.mark.parametrize("name", families.names())
def test_every_family_episode_of_the_full_suite_passes_the_static_check(name: str) -> None:
    base = families.family(name)
    failing = [seed for seed in SEEDS if static_check(_draw(base, seed)) is not None]
    assert failing == []


def test_the_suites_hold_only_randomised_test_families() -> None:
    assert set(SUITES["standard"]) <= set(SUITES["full"])
    for label in SUITES["full"]:
        assert label in families.test_families()
        assert families.family(label).randomize is not None


def test_an_unknown_family_is_refused_in_one_line() -> None:
    with pytest.raises(
        ScenarioError, match=r"unknown family 'nominl' \(did you mean 'nominal'\?\)"
    ):
        families.family("nominl")


# ---------------------------------------------------------------- distinct episodes
def _fixed(**randomize) -> object:
    """``rock_field`` (noiseless, nothing drawn) drawing only ``randomize``."""
    return make_scenario({"preset": "rock_field", "randomize": randomize or None})


def test_distinct_episodes_counts_what_the_seeds_can_differ_in() -> None:
    seeds = range(12)
    assert distinct_episodes(make_scenario("rock_field"), seeds) == 1  # nothing drawn, no noise
    assert distinct_episodes(_fixed(), seeds) == 1
    assert distinct_episodes(_fixed(gravity=["mars"]), seeds) == 1  # a list of one
    assert distinct_episodes(_fixed(gravity=["mars", "moon"]), seeds) == 2
    assert distinct_episodes(_fixed(rocks=[1, 3]), seeds) == 12  # continuous draws
    noisy = make_scenario({"preset": "default", "randomize": None})  # fixed, but noisy sensors
    assert distinct_episodes(noisy, seeds) == 12


def _rows(scenario: str, n: int) -> list[dict]:
    out = []
    for policy, wins in (("behavior", [True] * n), ("other", [i % 2 == 0 for i in range(n)])):
        for i, win in enumerate(wins):
            out.append(
                {
                    "policy": policy, "scenario": scenario, "seed": i, "success": win,
                    "failure_reason": None if win else "timeout", "final_error_m": 0.1 + i,
                    "final_error_pct": 1.0, "return": float(i), "max_deviation_m": 0.0,
                    "time_s": 1.0, "peak_tension_ratio": 0.5, "slack_time_s": 0.0,
                    "anchor_slip_m": 0.0, "tether_catches": 0, "catches_freed": 0,
                    "winch_energy_j": 0.0,
                }
            )  # fmt: skip
    return out


class _Group:
    def __init__(self, label: str, kind: str) -> None:
        self.label, self.kind, self.members = label, kind, (label,)


GROUPS = [_Group("behavior", "behavior"), _Group("other", "ppo")]


def test_the_report_prints_no_interval_over_repeated_episodes() -> None:
    rows = _rows("same", 10) + _rows("fresh", 10)
    summary = summarize(rows, GROUPS, ["same", "fresh"], distinct={"same": 1, "fresh": 10})
    same, fresh = (summary["per_scenario"]["other"][s] for s in ("same", "fresh"))
    assert same["repeated"] and same["success_ci95"] == [None, None]
    assert same["final_error_m"]["ci95"] == [None, None]
    assert same["improvement_over_behavior"]["return"]["ci95"] == [None, None]
    assert not fresh["repeated"] and fresh["success_ci95"][0] is not None
    assert summary["aggregate"]["other"]["success_ci95"] == [None, None]  # holds "same"
    warnings = repeated_warnings(summary)
    assert warnings == [
        "`same` gives 1 distinct episode over 10 seeds: no interval is printed over its "
        "repeated episodes"
    ]
    meta = {"command": "x", "seed": 0, "episodes": 10, "timing": {"total_s": 0.0}}
    text = report.markdown(summary, meta, [], [])
    assert "**Warning:** " + warnings[0] in text
    line = next(x for x in text.splitlines() if x.startswith("| `same` | `other` | 10 |"))
    assert "[" not in line  # no interval on the repeated scenario's row
    assert "[" in next(x for x in text.splitlines() if x.startswith("| `fresh` | `other` | 10 |"))


def test_seeds_each_policy_alone_solves() -> None:
    rows = _rows("a", 6)
    rows = [
        dict(r, success=False) if r["policy"] == "behavior" and r["seed"] == 0 else r for r in rows
    ]
    summary = summarize(rows, GROUPS, ["a"], distinct={"a": 6})
    vs = summary["per_scenario"]["other"]["a"]["vs_behavior"]
    # other wins the even seeds; behavior all but seed 0
    assert vs == {"only_this": [0], "only_behavior": [1, 3, 5]}
    # with one scenario the aggregate is that scenario's own computation (the same result)
    assert summary["aggregate"]["other"]["vs_behavior"] == vs
    two = summarize(rows + _rows("b", 6), GROUPS, ["a", "b"], distinct={"a": 6, "b": 6})
    # summed over scenarios: a gives 1 and 3, b (behavior wins every seed) 0 and 3
    assert two["aggregate"]["other"]["vs_behavior"] == {"only_this": 1, "only_behavior": 6}


# ---------------------------------------------------------------- installed wheel
@pytest.mark.slow
def test_families_load_from_an_installed_wheel(tmp_path: Path) -> None:
    wheels, target, source = tmp_path / "wheels", tmp_path / "site", tmp_path / "source"
    # build from a copy: an in-tree build/ left by an earlier build would hide missing data
    shutil.copytree(
        REPO,
        source,
        ignore=shutil.ignore_patterns(
            ".git", ".venv", "build", "*.egg-info", "runs", "__pycache__", ".*_cache"
        ),
    )
    pip = [sys.executable, "-m", "pip"]
    subprocess.run(
        [*pip, "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(wheels), str(source)],
        check=True,
        capture_output=True,
        env=dict(os.environ, PIP_NO_INDEX="1"),
    )
    (wheel,) = wheels.glob("cliffbot-*.whl")
    shipped = [
        n for n in zipfile.ZipFile(wheel).namelist() if n.startswith("cliffbot_env/families/")
    ]
    assert {f"cliffbot_env/families/{n}.yaml" for n in families.names()} <= set(shipped)
    subprocess.run(
        [*pip, "install", "--no-deps", "--no-index", "-q", "--target", str(target), str(wheel)],
        check=True,
        capture_output=True,
    )
    script = (
        "import cliffbot_env, json\n"
        "from cliffbot_env import families\n"
        "print(json.dumps([cliffbot_env.__file__, families.names(),"
        " [families.family(n).name for n in families.names()]]))\n"
    )
    env = dict(os.environ, PYTHONPATH=str(target))
    proc = subprocess.run(
        [sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr
    where, names, loaded = json.loads(proc.stdout)
    assert Path(where).is_relative_to(target)
    assert names == families.names() and loaded == names


def test_a_family_name_is_a_scenario_name_everywhere() -> None:
    import gymnasium as gym

    from cliffbot_env.families import family
    from cliffbot_env.scenario import ScenarioError, make_scenario
    from train.cli import build_parser, resolve

    assert make_scenario("rock_corners") == family("rock_corners")
    env = gym.make("CliffDescent-v0", scenario="train")
    assert env.unwrapped.base_scenario == family("train")
    cfg = resolve(build_parser().parse_args(["--scenario", "train"]))
    assert cfg["scenario"] == "train"  # kept as a name, not turned into a path
    with pytest.raises(ScenarioError, match="did you mean 'train'"):
        make_scenario("trian")
