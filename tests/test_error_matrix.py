"""One line, never a traceback (issue 13, item 5): every bad input an outside tester found.

Each row is an input and the words its one-line error must hold. Command-line rows run the
command in process and check its exit status (2), that stderr is short and has no traceback,
and that nothing was written; library rows check the exception type and its single line.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from cliffbot_env import ScenarioError, make_scenario
from cliffbot_env.envs import CliffDescentEnv

SQUARE = [[-9.0, -9.0], [9.0, -9.0], [9.0, 9.0], [-9.0, 9.0]]

# ----------------------------------------------------------------------------- library
SCENARIOS: dict[str, tuple[object, str]] = {
    "integer key": ({5: 1}, "unknown key 5"),
    "not a scenario (list)": ([1, 2], "not list"),
    "dict with a list for a number": ({"width": [1, 2]}, "width must be a number"),
    "NaN rock vertex": ({"rocks": [{"vertices": [[1, 1], [float("nan"), 1], [1, 2]]}]}, "finite"),
    "uniform lo > hi": ({"noise": {"tension_l": {"uniform": [1, -1]}}}, "lo <= hi"),
    "unsafe region covering the start": ({"unsafe": [{"vertices": SQUARE}]}, "covers the start"),
}


@pytest.mark.parametrize("case", SCENARIOS)
def test_bad_scenario_is_one_line(case: str) -> None:
    spec, words = SCENARIOS[case]
    with pytest.raises(ScenarioError, match=words) as e:
        make_scenario(spec)  # type: ignore[arg-type]
    assert "\n" not in str(e.value)


def test_yaml_scenario_with_an_integer_key_names_the_file(tmp_path: Path) -> None:
    p = tmp_path / "int.yaml"
    p.write_text("5: 1\n")
    with pytest.raises(ScenarioError, match="unknown key 5") as e:
        make_scenario(str(p))
    assert str(p) in str(e.value) and "\n" not in str(e.value)


def test_an_unsafe_region_beside_the_start_is_accepted() -> None:
    beside = [[2.0, 2.0], [3.0, 2.0], [3.0, 3.0], [2.0, 3.0]]  # the start is (0.3, 0.5)
    assert make_scenario({"unsafe": [{"vertices": beside}]}).unsafe


ACTIONS = {
    "a string": "abc",
    "strings": ["a"] * 8,
    "objects": [object()] * 8,
    "a string array": np.array(["1"] * 8),
}


@pytest.mark.parametrize("case", ACTIONS)
def test_non_numeric_action_is_one_line(case: str) -> None:
    env = CliffDescentEnv("default")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="must be numeric") as e:
        env.step(ACTIONS[case])
    assert "\n" not in str(e.value)


def test_corrupt_trusted_stats_pickle_is_one_line(tmp_path: Path) -> None:
    from train.load import load_pickled_stats
    from train.modelfiles import LoadError

    p = tmp_path / "vecnormalize.pkl"
    for data in (b"\x80\x04h\x07.", pickle.dumps({"a": [1, 2, 3]})[:-4], b""):
        p.write_bytes(data)
        with pytest.raises(LoadError, match="normalisation file") as e:
            load_pickled_stats(p)
        assert "\n" not in str(e.value)


# ----------------------------------------------------------------------------- commands
def _play(*argv: str) -> int:
    from eval.play import main

    return main(list(argv))


def _bench(*argv: str) -> int:
    from eval.bench import main

    try:
        return main(list(argv))
    except SystemExit as e:  # argparse's error: usage and one error line
        return int(e.code or 0)


def _train(*argv: str) -> int:
    from train.cli import main

    try:
        return main(list(argv))
    except SystemExit as e:
        return int(e.code or 0)


def _eval(*argv: str) -> int:
    from eval.benchmark import cli

    return cli(list(argv))


def _file(tmp: Path) -> str:
    f = tmp / "file.txt"
    f.write_text("x")
    return str(f)


EVAL = ["--scenarios", "default", "--episodes", "1", "--no-progress", "--no-plots"]
#: name -> (command, argv builder (tmp folder -> argv), words of the error)
COMMANDS: dict[str, tuple[Callable[..., int], Callable[[Path], list[str]], str]] = {
    "play --seed -1": (_play, lambda t: ["--seed", "-1", "--out", f"{t}/o/p.gif"], "--seed"),
    "play --max-steps -1": (
        _play, lambda t: ["--max-steps", "-1", "--out", f"{t}/o/p.gif"], "--max-steps"
    ),
    "play --out under a file": (
        _play, lambda t: ["--out", f"{_file(t)}/p.gif", "--max-steps", "2"], "writable"
    ),
    "bench --seconds nan": (_bench, lambda t: ["--seconds", "nan"], "--seconds"),
    "bench --seconds 0": (_bench, lambda t: ["--seconds", "0"], "--seconds"),
    "bench --seconds -1": (_bench, lambda t: ["--seconds", "-1"], "--seconds"),
    "train -n -5": (_train, lambda t: ["-n", "-5", "--out", f"{t}/o"], ">= 1"),
    "train -n nan": (_train, lambda t: ["-n", "nan", "--out", f"{t}/o"], "whole number"),
    "train --resume FILE": (_train, lambda t: ["--resume", _file(t)], "is a file"),
    "train --tensorboard FILE": (
        _train, lambda t: ["-n", "64", "--tensorboard", _file(t), "--out", f"{t}/o"], "is a file"
    ),
    "eval behavior option of the wrong type": (
        _eval,
        lambda t: ["--policies", "behavior:goal_half_width_deg=abc", *EVAL, "--out", f"{t}/o"],
        "goal_half_width_deg must be a finite number",
    ),
    "eval behavior option not a bool": (
        _eval,
        lambda t: ["--policies", "behavior:anchor_placement=maybe", *EVAL, "--out", f"{t}/o"],
        "anchor_placement must be true or false",
    ),
}  # fmt: skip


@pytest.mark.parametrize("case", COMMANDS)
def test_bad_command_line_is_one_line_and_writes_nothing(
    case: str, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    command, argv, words = COMMANDS[case]
    args = argv(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert command(*args) == 2
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and words in err.splitlines()[-1]
    lines = err.splitlines()
    assert len(lines) == 1 or lines[0].startswith("usage:")  # argparse: its usage, the error
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written
