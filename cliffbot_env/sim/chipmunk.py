"""Direct access to the chipmunk body and space under pymunk, for the compiled contact substeps.

pymunk's ``Body.position``, ``Body.velocity``, ``Body.force`` and ``Space.step`` are Python
wrappers around chipmunk's C functions; per substep their overhead was several times
chipmunk's own step. The kernel instead reads and writes the body's position, velocity and
force (``cpVect`` fields of chipmunk's ``cpBody``, doubles) in place and calls
``cpSpaceStep`` itself: the same memory and the same C function, so the same results.

The ``cpBody`` struct is opaque to pymunk's cffi module, so the fields' offsets are found once
here, by writing distinct values through pymunk's API and finding them in the struct, then
checked (velocity and force written through the view and read through the API, the position
read in place: chipmunk integrates ``p`` and derives the transform pymunk reads from it); an
import error says so if pymunk's layout ever differs.
"""

from __future__ import annotations

import numpy as np
import pymunk
from pymunk._chipmunk_cffi import ffi, lib

BODY_DOUBLES = 32  # doubles of the cpBody struct searched and viewed (its vectors come first)

SPACE_STEP = int(ffi.cast("uintptr_t", ffi.addressof(lib, "cpSpaceStep")))
"""The address of chipmunk's ``cpSpaceStep(space, dt)``, for compiled code
(:func:`cliffbot_env.sim.native.call_step`)."""


def body_address(body: pymunk.Body) -> int:
    """The address of the chipmunk body's memory (float64s; index with :data:`OFFSETS`);
    valid while ``body`` lives: read it for each use, never store it (a copied env would keep
    a stale one)."""
    return int(ffi.cast("uintptr_t", body._body))


def space_address(space: pymunk.Space) -> int:
    """The chipmunk space's address, for :data:`SPACE_STEP`."""
    return int(ffi.cast("uintptr_t", space._space))


def _view(body: pymunk.Body) -> np.ndarray:
    raw = ffi.buffer(ffi.cast("char *", body._body), 8 * BODY_DOUBLES)
    return np.frombuffer(raw, dtype=np.float64)


def _find_offsets() -> tuple[int, int, int]:
    body = pymunk.Body(1.0, float("inf"))
    view = _view(body)
    found = []
    for k, name in enumerate(("position", "velocity", "force")):
        value = (0.123456789 + k, -9.87654321 - k)
        setattr(body, name, value)
        hits = [i for i in range(BODY_DOUBLES - 1) if (view[i], view[i + 1]) == value]
        if not hits:
            raise ImportError(f"cliffbot: chipmunk's cpBody {name} not found (pymunk layout)")
        found.append(hits[0])
    position, velocity, force = found
    body.position = (3.5, -4.5)  # read in place: a second value lands there too
    for offset, name in ((velocity, "velocity"), (force, "force")):  # written in place
        view[offset], view[offset + 1] = 1.5, -2.5
        if tuple(getattr(body, name)) != (1.5, -2.5):
            raise ImportError(f"cliffbot: chipmunk's cpBody {name} is not where it was found")
    if (view[position], view[position + 1]) != (3.5, -4.5):
        raise ImportError("cliffbot: chipmunk's cpBody position is not where it was found")
    return position, velocity, force


OFFSETS = np.array(_find_offsets(), np.int64)
"""Indices in the body's memory (float64s at :func:`body_address`) of its position, velocity
and force (x; y follows)."""
