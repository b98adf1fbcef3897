"""``baselines.evolve.evolve`` against ``dataclasses.replace`` on the controller's records."""

from __future__ import annotations

import dataclasses

import pytest

from baselines.avoid_tether_catch import CatchMemory
from baselines.communicate import AnchorReport
from baselines.evolve import evolve


def test_evolve_equals_replace_and_leaves_the_original() -> None:
    memory = CatchMemory()
    new = evolve(memory, steps=3, phase=2)
    assert new == dataclasses.replace(memory, steps=3, phase=2)
    assert type(new) is CatchMemory and hash(new) == hash(dataclasses.replace(new))
    assert (memory.steps, memory.phase) == (0, 0)  # the original is untouched
    with pytest.raises(dataclasses.FrozenInstanceError):
        new.steps = 4  # type: ignore[misc]


def test_evolve_refuses_a_name_that_is_no_field() -> None:
    report = AnchorReport(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    with pytest.raises(TypeError, match="AnchorReport has no field stepz"):
        evolve(report, stepz=1)
