"""``evolve``: a copy of a frozen record with some fields changed, at an eighth of the cost.

The controller keeps its memory and the team snapshot in frozen dataclasses and makes a new
one whenever a field changes, about ten times a control cycle. ``dataclasses.replace`` builds
each through the class's ``__init__`` (about 17 us for the catch memory's 17 fields, measured
with ``timeit``); :func:`evolve` copies the instance's ``__dict__`` (about 2 us). It is for
the controller's own records, which have no ``__post_init__``, ``InitVar`` or ``init=False``
field (``replace`` would run or refuse those); the result is equal to ``replace``'s.
"""

from __future__ import annotations

from typing import Any, TypeVar

T = TypeVar("T")


def evolve(record: T, **changes: Any) -> T:
    """``dataclasses.replace(record, **changes)`` for a record without ``__post_init__``;
    ``TypeError`` for a name that is not one of its fields."""
    fields = record.__dict__
    if not changes.keys() <= fields.keys():
        unknown = sorted(changes.keys() - fields.keys())
        raise TypeError(f"{type(record).__name__} has no field {', '.join(unknown)}")
    new = object.__new__(type(record))
    new.__dict__.update(fields)
    new.__dict__.update(changes)
    return new
