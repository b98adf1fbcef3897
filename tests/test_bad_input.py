"""Bad actions and bad scenarios fail clearly; extreme but legal input never breaks the physics."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from conftest import REPO, subprocess_env

import cliffbot_env  # noqa: F401  (registers the ids)
from cliffbot_env import ScenarioError, make_scenario
from cliffbot_env.envs.cliff_descent import CliffDescentEnv
from cliffbot_env.presets import PRESETS

pytestmark = pytest.mark.filterwarnings("error")

FUZZ = [sys.executable, str(REPO / "scripts" / "fuzz.py")]


def _run_script(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*FUZZ, *args], capture_output=True, text=True, timeout=120, cwd=REPO, env=subprocess_env()
    )


# Presets that cannot be built (name -> reason): strict xfails, so that a fix shows up.
BROKEN_PRESETS: dict[str, str] = {}


def presets() -> list:
    params = []
    for name in PRESETS:
        marks = []
        if name in BROKEN_PRESETS:
            marks = [pytest.mark.xfail(reason=BROKEN_PRESETS[name], raises=TypeError, strict=True)]
        params.append(pytest.param(name, marks=marks, id=name))
    return params


@pytest.fixture
def env() -> gym.Env:
    e = gym.make("CliffDescent-v0")
    e.reset(seed=0)
    yield e
    e.close()


# ---------------------------------------------------------------- actions
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("index", [0, 3, 7])
@pytest.mark.parametrize("kind", ["float32", "float64", "list"])
def test_non_finite_action_names_the_index(env: gym.Env, bad: float, index: int, kind: str) -> None:
    action = [0.1] * 8
    action[index] = bad
    given = action if kind == "list" else np.array(action, dtype=kind)
    with pytest.raises(ValueError, match=rf"action\[{index}\]"):
        env.step(given)


@pytest.mark.parametrize(
    "make",
    [
        lambda a: a.astype(">f4"),  # big-endian: checked in Python
        lambda a: a.astype(">f8"),
        lambda a: a.astype(np.float16),
        lambda a: np.repeat(a, 2)[::2],  # a strided view
        lambda a: a.tolist(),
        lambda a: tuple(a.tolist()),
    ],
    ids=["big-endian-f4", "big-endian-f8", "float16", "strided", "list", "tuple"],
)
def test_every_form_of_an_action_steps_as_its_float64_values(make) -> None:
    """Whatever the array type or layout, the step is the one of the same values as float64
    (data built so: the values are exact in every form's type)."""
    given, reference = CliffDescentEnv(), CliffDescentEnv()
    given.reset(seed=4)
    reference.reset(seed=4)
    rng = np.random.default_rng(4)
    for _ in range(30):
        a = (rng.integers(-8, 9, 8) / 8.0).astype(np.float64)  # exact in float16 too
        a[0] = 1.5  # clipped
        got, want = given.step(make(a)), reference.step(a)
        assert np.array_equal(got[0], want[0]) and got[1:4] == want[1:4]


def test_rejected_action_does_not_advance_the_env() -> None:
    """The check comes before the physics: a rejected step leaves no trace."""
    probed, clean = CliffDescentEnv(), CliffDescentEnv()
    probed.reset(seed=1)
    clean.reset(seed=1)
    actions = np.random.default_rng(1).uniform(-1, 1, (40, 8)).astype(np.float32)
    for t, action in enumerate(actions):
        if t % 5 == 0:
            bad = action.copy()
            bad[t % 8] = np.nan
            with pytest.raises(ValueError):
                probed.step(bad)
        a, b = probed.step(action), clean.step(action)
        assert np.array_equal(a[0], b[0]) and a[1:4] == b[1:4] and a[4] == b[4]


@pytest.mark.parametrize("shape", [(7,), (9,), (1, 8), (8, 1), (), (2, 4)])
def test_wrong_action_shape_names_the_expected_shape(env: gym.Env, shape: tuple) -> None:
    with pytest.raises(ValueError, match=r"\(8,\)"):
        env.step(np.zeros(shape, dtype=np.float32))


def test_wrong_length_list_action(env: gym.Env) -> None:
    with pytest.raises(ValueError, match=r"expected \(8,\)"):
        env.step([0.0] * 5)


@pytest.mark.parametrize(
    "scale",
    [1.5, 10.0, 3.0e38, 1.0e300],
    ids=["1.5x", "10x", "float32-max", "1e300"],
)
def test_out_of_range_actions_are_clipped_bit_exact(scale: float) -> None:
    rng = np.random.default_rng(2)
    raw = rng.uniform(-1, 1, (120, 8)) * scale
    raw[:, 0] = scale  # always some component far outside
    dtype = np.float32 if scale < 3.4e38 else np.float64
    big, clipped = gym.make("CliffDescent-v0"), gym.make("CliffDescent-v0")
    assert np.array_equal(big.reset(seed=3)[0], clipped.reset(seed=3)[0])
    for t, action in enumerate(raw.astype(dtype)):
        a = big.step(action)
        b = clipped.step(np.clip(action, -1.0, 1.0).astype(np.float32))
        assert np.array_equal(a[0], b[0]), f"step {t}"
        assert a[1:] == b[1:], f"step {t}"
        if a[2] or a[3]:
            assert np.array_equal(big.reset()[0], clipped.reset()[0])


# ---------------------------------------------------------------- scenarios
def _one_line_error(spec, *needles: str) -> str:
    with pytest.raises(ScenarioError) as caught:
        make_scenario(spec)
    message = str(caught.value)
    assert "\n" not in message, message
    for needle in needles:
        assert needle in message, message
    return message


@pytest.mark.parametrize(
    ("spec", "needles"),
    [
        ({"widht": 2}, ["'widht'", "did you mean 'width'"]),
        ({"preset": "default", "widht": 2}, ["'widht'", "did you mean 'width'"]),
        ({"rappeller": {"mas": 3}}, ["rappeller", "'mas'", "did you mean 'mass'"]),
        ({"preset": "default", "rappeller": {"mas": 3}}, ["rappeller", "did you mean 'mass'"]),
        ({"tether": {"eaa": 1.0}}, ["tether", "'eaa'", "'ea'"]),
        ({"gravity": -1}, ["gravity", "-1"]),
        ({"width": 0.0}, ["width", "out of range"]),
        ({"preset": "rock_field", "length": 1e6}, ["length"]),
        ({"substeps": 0}, ["substeps"]),
        ({"width": float("nan")}, ["width", "finite"]),
        ({"width": "wide"}, ["width", "number"]),
        ({"width": True}, ["width", "number"]),
        ({"substeps": 2.5}, ["substeps", "integer"]),
        ({"tethered": "yes"}, ["tethered"]),
        ({"rappeller": "heavy"}, ["rappeller", "mapping"]),
        ({"start": [0.3]}, ["start", "2 items"]),
        ({"waypoints": 5}, ["waypoints", "list"]),
        ({"waypoints": [[9.0, 0.5]]}, ["waypoints", "outside the workspace"]),
        ({"gravity": "marz"}, ["gravity", "did you mean 'mars'"]),
        ({"noise": {"tensionl": {"std": 1.0}}}, ["noise", "did you mean 'tension_l'"]),
        ({"noise": {"tension_l": {"sdt": 1.0}}}, ["noise", "'sdt'", "'std'"]),
        ({"rocks": [{"vertices": [[0, 0], [1, 0]]}]}, ["rock", "3 vertices"]),
        ({"randomize": {"slope": [40, 50]}}, ["randomize", "did you mean 'slope_deg'"]),
        ("defualt", ["unknown scenario 'defualt'", "did you mean 'default'"]),
        ({"preset": "rock_feild"}, ["rock_feild", "did you mean 'rock_field'"]),
    ],
    ids=lambda v: None if isinstance(v, list) else repr(v)[:40],
)
def test_invalid_scenario_names_the_field(spec, needles: list[str]) -> None:
    _one_line_error(spec, *needles)


@pytest.mark.parametrize(
    ("spec", "field"),
    [
        ({"rappeller": {"mass": -3}}, "mass"),
        ({"preset": "default", "tether": {"ea": 0}}, "ea"),
        ({"anchor": {"max_speed": -1}}, "max_speed"),
        ({"rappeller": {"max_speed": 0}}, "max_speed"),
        ({"noise": {"tension_l": {"std": -1}}}, "std"),
        ({"noise": {"tension_l": {"dropout": 2}}}, "dropout"),
        ({"bumps": [{"height": -1}]}, "height"),
    ],
)
def test_nested_out_of_range_value_fails_at_construction(spec, field: str) -> None:
    # make_scenario only: never reset such a scenario here (a negative mass aborts the process)
    _one_line_error(spec, field)


@pytest.mark.parametrize(
    "randomize",
    [{"waypoints": [3, 1]}, {"width": [-5.0, -3.0]}, {"traction_mu": [-1.0, 0.5]}],
)
def test_invalid_randomization_fails_at_construction(randomize: dict) -> None:
    _one_line_error({"preset": "default", "randomize": randomize}, "randomize")


def test_yaml_with_typo(tmp_path: Path) -> None:
    path = tmp_path / "typo.yaml"
    path.write_text("preset: rock_field\nrappeller:\n  mass: 12\nwidht: 2.0\n")
    message = _one_line_error(path, "widht", "did you mean 'width'")
    assert str(path) in message


def test_yaml_with_nested_typo(tmp_path: Path) -> None:
    path = tmp_path / "nested.yml"
    path.write_text("width: 2.0\ntether:\n  winch_sped: 0.3\n")
    _one_line_error(str(path), str(path), "winch_sped", "winch_speed")


def test_malformed_yaml(tmp_path: Path) -> None:
    path = tmp_path / "broken.yaml"
    path.write_text("width: [1.0, 2.0\nrappeller: {mass: 3\n")
    _one_line_error(path, str(path), "YAML")


def test_yaml_that_is_not_a_mapping(tmp_path: Path) -> None:
    path = tmp_path / "list.yaml"
    path.write_text("- width\n- 2.0\n")
    _one_line_error(path, str(path), "mapping")


def test_missing_yaml(tmp_path: Path) -> None:
    path = tmp_path / "nowhere" / "missing.yaml"
    _one_line_error(path, str(path), "does not exist")


def test_make_with_unknown_override_fails_clearly() -> None:
    with pytest.raises(ScenarioError) as caught:
        gym.make("CliffDescent-v0", widht=3)
    message = str(caught.value)
    assert "'widht'" in message and "did you mean 'width'" in message
    assert "\n" not in message


def test_env_constructor_validates_before_reset() -> None:
    with pytest.raises(ScenarioError, match="did you mean 'mass'"):
        CliffDescentEnv("rock_field", rappeller={"mas": 3})
    with pytest.raises(ScenarioError, match="gravity"):
        CliffDescentEnv(gravity=-9.81)
    with pytest.raises(ValueError, match="render_mode"):
        CliffDescentEnv(render_mode="rgb")


# ---------------------------------------------------------------- bounded fuzz
FUZZ_STEPS = 150  # per action family and preset
TINY = [0.0, -0.0, 1.0, -1.0, 1e-12, -1e-12, 1e-7, -1e-7, float(np.finfo(np.float32).tiny)]


def _fuzz_actions(family: str, rng: np.random.Generator) -> np.ndarray:
    if family == "random":
        return rng.uniform(-1.0, 1.0, (FUZZ_STEPS, 8)).astype(np.float32)
    if family == "extreme":  # all +-1, flipping every few steps (bang-bang)
        return np.repeat(rng.choice([-1.0, 1.0], (FUZZ_STEPS // 5 + 1, 8)), 5, 0)[:FUZZ_STEPS]
    boundary = rng.choice(TINY, (FUZZ_STEPS, 8))  # zeros, limits and values near zero
    boundary[rng.random(FUZZ_STEPS) < 0.1] = np.nextafter(1.0, 2.0)  # a hair outside
    return boundary


def _assert_finite(obs, reward, info, where: str) -> None:
    assert np.isfinite(obs).all(), f"{where}: observation {obs}"
    assert math.isfinite(reward), f"{where}: reward {reward}"
    values = [*info["position"], *info["velocity"], *info["tension_n"]]
    values += [c for a in info["anchor_positions"] for c in a]
    assert all(map(math.isfinite, values)), f"{where}: {info}"
    assert info["failure_reason"] != "unstable", where


@pytest.mark.parametrize("preset", presets())
def test_fuzz_physics_stays_finite(preset: str) -> None:
    env = CliffDescentEnv(preset)
    rng = np.random.default_rng(sum(map(ord, preset)))
    for family in ("random", "extreme", "boundary"):
        obs, info = env.reset(seed=int(rng.integers(1 << 31)))
        assert np.isfinite(obs).all()
        for t, action in enumerate(_fuzz_actions(family, rng)):
            obs, reward, terminated, truncated, info = env.step(action)
            where = f"{preset} {family} step {t}"
            _assert_finite(obs, reward, info, where)
            assert env.observation_space.contains(obs), where
            if terminated or truncated:
                env.reset()
    env.close()


@pytest.mark.slow
def test_fuzz_script_runs() -> None:
    proc = _run_script("--steps", "60", "--seed", "3", "--presets", "default", "rock_field")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "default" in proc.stdout and "rock_field" in proc.stdout
    assert "non-finite: no" in proc.stdout


@pytest.mark.slow  # the fast loop leaves it to `make test`
def test_fuzz_script_rejects_unknown_preset() -> None:
    proc = _run_script("--presets", "rock_feild")
    assert proc.returncode == 2
    assert "did you mean 'rock_field'" in proc.stderr
