"""Scenario loading (preset, dict, dataclass, YAML), sampling, presets and immutability."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from cliffbot_env import Scenario, make_scenario
from cliffbot_env.envs.cliff_descent import CliffDescentEnv
from cliffbot_env.presets import PRESETS
from cliffbot_env.randomize import sample
from cliffbot_env.scenario import GRAVITY, Noise, Rappeller, get_preset, scenario_from_dict

pytestmark = pytest.mark.filterwarnings("error")


# ---------------------------------------------------------------- loading
def test_from_preset_name() -> None:
    s = make_scenario("rock_field")
    assert isinstance(s, Scenario)
    assert s.name == "rock_field" and len(s.rocks) >= 1
    assert s == get_preset("rock_field") == PRESETS["rock_field"]()
    assert make_scenario(None) == make_scenario("default")


def test_from_dict_with_preset_overrides_nested_fields() -> None:
    base = make_scenario("default")
    s = make_scenario({"preset": "default", "rappeller": {"mass": 20}, "gravity": "mars"})
    assert s.rappeller.mass == 20.0 and type(s.rappeller.mass) is float
    assert s.gravity == GRAVITY["mars"]
    # only the named keys change; the rest of the preset stays
    assert dataclasses.replace(s.rappeller, mass=base.rappeller.mass) == base.rappeller
    assert dataclasses.replace(s, rappeller=base.rappeller, gravity=base.gravity) == base


def test_from_dict_overrides_nested_randomization() -> None:
    base = make_scenario("default")
    s = make_scenario({"preset": "default", "randomize": {"slope_deg": [50, 55]}})
    assert s.randomize.slope_deg == (50.0, 55.0)
    assert s.randomize.width == base.randomize.width
    assert s.randomize.waypoints == base.randomize.waypoints


def test_from_plain_dict_converts_lists_to_tuples() -> None:
    s = make_scenario(
        {
            "width": 2.0,
            "length": 3.0,
            "start": [0.5, 1.0],
            "waypoints": [[1.5, 1.0], [2.5, 0.5]],
            "slope": [[0.0, 45.0], [1.2, 60.0]],
            "rocks": [{"vertices": [[1.0, 0.2], [1.2, 0.2], [1.1, 0.4]]}],
            "noise": {"tension_l": {"std": 1.5}},
            "tether": {"f_max": 150},
        }
    )
    assert s.start == (0.5, 1.0)
    assert s.waypoints == ((1.5, 1.0), (2.5, 0.5))
    assert s.slope == ((0.0, 45.0), (1.2, 60.0))
    assert s.rocks[0].vertices == ((1.0, 0.2), (1.2, 0.2), (1.1, 0.4))
    assert s.noise_for("tension_l") == Noise(std=1.5)
    assert s.noise_for("tension_r") == Noise()
    assert s.tether.f_max == 150.0
    assert s.slope_at(-0.1) == 0.0
    assert s.slope_at(1.0) == pytest.approx(math.radians(45.0))
    assert s.slope_at(2.0) == pytest.approx(math.radians(60.0))
    hash(s)  # hashable all the way down


def test_the_sim_reads_the_longest_slope_profile_allowed_and_refuses_a_longer_one() -> None:
    """The kernel's parameter row holds a profile of MAX_SLOPE_SEGMENTS segments: the sim's
    slope at points inside each segment is that segment's sin and cos (angles 20, 21, ...
    degrees, breaks every 0.1 m: built so the answer is known); one more segment is refused."""
    from cliffbot_env.scenario import MAX_SLOPE_SEGMENTS, ScenarioError
    from cliffbot_env.sim import Sim

    n = MAX_SLOPE_SEGMENTS
    profile = tuple((0.1 * k, 20.0 + k) for k in range(n))
    sim = Sim(Scenario(slope=profile, length=0.1 * n + 0.5))
    assert sim.slope_at(-0.05) == (0.0, 1.0)  # the plateau
    for k in range(n):
        a = math.radians(20.0 + k)
        assert sim.slope_at(0.1 * k + 0.05) == pytest.approx((math.sin(a), math.cos(a)), abs=1e-15)
    with pytest.raises(ScenarioError, match=f"{n + 1} segments, at most {n}"):
        Scenario(slope=(*profile, (0.1 * n, 50.0)), length=0.1 * n + 0.5)


def test_replacing_the_sims_scenario_replaces_its_slope() -> None:
    """A sim on a 60 deg face given a 30 deg scenario reads 30 deg from then on, at once."""
    from cliffbot_env.sim import Sim
    from cliffbot_env.sim import kernel as kn

    sim = Sim(Scenario(slope=((0.0, 60.0),)))
    sim.scenario = Scenario(slope=((0.0, 30.0),))
    a = math.radians(30.0)
    assert sim.slope_at(1.0) == (math.sin(a), math.cos(a))
    assert (sim.rows[0][0, kn.S_SIN], sim.rows[0][0, kn.S_COS]) == (math.sin(a), math.cos(a))


def test_from_dataclass_is_returned_as_is() -> None:
    s = Scenario(width=2.0, start=(0.5, 1.0), waypoints=((1.5, 1.0),))
    assert make_scenario(s) is s
    assert CliffDescentEnv(s).base_scenario is s


@pytest.mark.parametrize("as_str", [False, True], ids=["Path", "str"])
def test_from_yaml_path(tmp_path: Path, as_str: bool) -> None:
    path = tmp_path / "ramp.yaml"
    path.write_text(
        "preset: lab_triangle_45\n"
        "rappeller:\n"
        "  mass: 12.5\n"
        "gravity: moon\n"
        "waypoints:\n"
        "  - [1.0, 0.5]\n"
        "noise:\n"
        "  phi_anchor_l: {uniform: [0.0, 0.1745]}\n"
    )
    s = make_scenario(str(path) if as_str else path)
    base = make_scenario("lab_triangle_45")
    assert s.rappeller.mass == 12.5 and s.rappeller.radius == base.rappeller.radius
    assert s.gravity == GRAVITY["moon"]
    assert s.waypoints == ((1.0, 0.5),)
    assert s.noise_for("phi_anchor_l").uniform == (0.0, 0.1745)
    assert s.slope == base.slope and s.anchor == base.anchor


def test_yaml_without_preset(tmp_path: Path) -> None:
    path = tmp_path / "custom.yml"
    path.write_text("name: mine\nwidth: 2.0\nstart: [0.4, 1.0]\nwaypoints: [[1.0, 1.0]]\n")
    s = make_scenario(path)
    assert (s.name, s.width, s.start) == ("mine", 2.0, (0.4, 1.0))
    assert s.rappeller == Rappeller()


def test_env_takes_every_form(tmp_path: Path) -> None:
    path = tmp_path / "field.yaml"
    path.write_text("preset: field_cliff\n")
    forms = ["field_cliff", {"preset": "field_cliff"}, make_scenario("field_cliff"), path]
    scenarios = [CliffDescentEnv(form).base_scenario for form in forms]
    assert all(s == scenarios[0] for s in scenarios)
    env = CliffDescentEnv("field_cliff", rappeller={"mass": 30}, width=6.0)
    assert env.base_scenario.rappeller.mass == 30.0 and env.base_scenario.width == 6.0
    env.reset(seed=0)
    assert env.scenario_dict()["rappeller"]["mass"] == 30.0


# ---------------------------------------------------------------- presets
@pytest.mark.parametrize("name", list(PRESETS))
def test_every_preset_builds_and_validates(name: str) -> None:
    s = PRESETS[name]()
    assert isinstance(s, Scenario) and s.name == name
    assert s.description and s.figure
    # validation passes on the preset and on a round trip through plain (JSON) data
    again = scenario_from_dict(json.loads(json.dumps(dataclasses.asdict(s))))
    assert again == s
    # and a sampled episode of it is itself a valid, concrete scenario
    concrete = sample(s, np.random.default_rng(0))
    assert concrete.randomize is None
    assert dataclasses.replace(concrete) == concrete


def test_presets_are_fresh_and_equal() -> None:
    for name, make in PRESETS.items():
        assert make() == make(), name


# ---------------------------------------------------------------- sample()
def _legs(s: Scenario) -> list[float]:
    path = (s.start, *s.waypoints)
    return [math.dist(a, b) for a, b in zip(path, path[1:])]


@pytest.mark.parametrize("name", ["default", "hard", "mars"])
def test_sample_within_ranges(name: str) -> None:
    base = make_scenario(name)
    r = base.randomize
    rng = np.random.default_rng(123)
    counts = set()
    for _ in range(300):
        s = sample(base, rng)
        assert s.randomize is None
        shift = s.slope[0][1] - base.slope[0][1]
        assert r.slope_deg[0] <= s.slope[0][1] <= r.slope_deg[1]
        assert all(d == pytest.approx(min(90, max(1, d0 + shift))) for (_, d), (_, d0) in zip(
            s.slope, base.slope
        ))  # fmt: skip
        assert [x for x, _ in s.slope] == [x for x, _ in base.slope]
        assert r.width[0] <= s.width <= r.width[1]
        assert r.start_x[0] <= s.start[0] <= r.start_x[1]
        assert r.start_y_frac[0] * s.width <= s.start[1] <= r.start_y_frac[1] * s.width
        lo, hi = r.waypoints
        assert lo <= len(s.waypoints) <= hi
        counts.add(len(s.waypoints))
        for x, y in s.waypoints:
            assert r.waypoint_x[0] <= x <= r.waypoint_x[1]
            assert r.waypoint_y_frac[0] * s.width <= y <= r.waypoint_y_frac[1] * s.width
        assert min(_legs(s)) >= 0.5
        assert r.traction_mu[0] <= s.rappeller.traction_mu <= r.traction_mu[1]
        if r.phi_bias_deg is not None:
            for sensor in ("phi_anchor_l", "phi_anchor_r", "phi_rappeller_l", "phi_rappeller_r"):
                bias = math.degrees(s.noise_for(sensor).bias)
                assert r.phi_bias_deg[0] <= bias <= r.phi_bias_deg[1]
                assert s.noise_for(sensor).std == base.noise_for(sensor).std
        # what is not randomised stays
        assert (s.gravity, s.rocks, s.tether, s.anchor) == (
            base.gravity, base.rocks, base.tether, base.anchor
        )  # fmt: skip
    assert counts == set(range(lo, hi + 1))


def test_sampled_waypoints_sorted_by_x() -> None:
    base, rng = make_scenario("default"), np.random.default_rng(0)
    for _ in range(100):
        xs = [x for x, _ in sample(base, rng).waypoints]
        assert xs == sorted(xs)


def test_sample_is_deterministic_given_the_generator() -> None:
    base = make_scenario("hard")
    a = [sample(base, np.random.default_rng(7)) for _ in range(2)]
    assert a[0] == a[1]
    rng_a, rng_b = np.random.default_rng(8), np.random.default_rng(8)
    seq_a = [sample(base, rng_a) for _ in range(20)]
    seq_b = [sample(base, rng_b) for _ in range(20)]
    assert seq_a == seq_b
    assert len({repr(s) for s in seq_a}) == 20  # the generator moves on


def test_sample_without_randomization_returns_the_scenario() -> None:
    s = make_scenario("rock_field")
    rng = np.random.default_rng(0)
    state = rng.bit_generator.state
    assert sample(s, rng) is s
    assert rng.bit_generator.state == state  # draws nothing


# ---------------------------------------------------------------- frozen
def test_scenarios_are_frozen() -> None:
    s = make_scenario("hard")
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.width = 3.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.rappeller.mass = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.randomize.width = (1.0, 2.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.noise[0][1].std = 9.0
    with pytest.raises(TypeError):
        s.waypoints[0] = (1.0, 1.0)
    assert s == make_scenario("hard")


def test_env_does_not_share_mutable_state_with_the_preset() -> None:
    env = CliffDescentEnv("default")
    env.reset(seed=0)
    d = env.scenario_dict()
    d["rappeller"]["mass"] = 1e6
    assert env.scenario.rappeller.mass != 1e6
    assert env.base_scenario == make_scenario("default")
