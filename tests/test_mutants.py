"""``scripts/mutants.py``: its list still applies to the code; its verdicts mean what they say."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("mutants", REPO / "scripts" / "mutants.py")
mutants = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("mutants", mutants)  # dataclasses look their module up there
_spec.loader.exec_module(mutants)


@pytest.mark.parametrize("m", mutants.MUTATIONS, ids=lambda m: m.name)
def test_every_mutation_applies_once_and_names_existing_tests(m) -> None:
    """A mutation whose old text moved would be STALE in ``make mutants``: update it."""
    assert (REPO / m.path).read_text().count(m.old) == 1, f"{m.name}: STALE"
    assert m.old != m.new
    for test in m.tests:
        path, _, name = test.partition("::")
        assert f"def {name.split('[')[0]}(" in (REPO / path).read_text(), test


def test_verdicts() -> None:
    tests = ("a.py::x", "a.py::y")
    assert mutants.verdict(1, {"a.py::x", "a.py::y"}, tests) == "caught"
    assert mutants.verdict(1, {"a.py::x"}, tests).startswith("PARTLY")
    assert mutants.verdict(0, set(), tests) == "SURVIVED"
    assert mutants.verdict(2, set(), tests).startswith("ERROR")  # interrupted, not caught
    assert mutants.verdict(5, set(), tests).startswith("ERROR")  # no tests collected


def test_names_are_unique() -> None:
    names = [m.name for m in mutants.MUTATIONS]
    assert len(set(names)) == len(names)
