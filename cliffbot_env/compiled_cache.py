"""numba's ``cache=True`` made safe across the package's files.

numba reuses a cached compiled function while the function's own file is unchanged (its time
stamp and size), but our compiled functions also compile in values from other files: the
kernel's column numbers (:mod:`cliffbot_env.sim.kernel`) in :mod:`cliffbot_env.sensors`,
:mod:`cliffbot_env.sim.begin` and :mod:`cliffbot_env.task_rows`, ``norm``
(:mod:`cliffbot_env.geometry`) in the kernel, ``SLACK_TENSION`` (the sim) in the task, the
sensor count (:mod:`cliffbot_env.scenario`) in the sensors. An edit of one of those files
alone would leave the others' caches stale, and their results silently wrong. So each module
with cached functions ends with :func:`keep_fresh`, which empties their caches when the digest
of the package's source files differs from the one recorded beside them (then numba compiles
them again, once, and caches them).
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path
from typing import Any

from numba.core.caching import Cache
from numba.core.dispatcher import Dispatcher

PACKAGE = Path(__file__).resolve().parent


@functools.cache
def source_digest() -> str:
    """The SHA-256 of the package's Python files (their paths and contents)."""
    h = hashlib.sha256()
    for path in sorted(PACKAGE.rglob("*.py")):
        h.update(path.relative_to(PACKAGE).as_posix().encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


def keep_fresh(namespace: dict[str, Any]) -> None:
    """Empty the caches of the module's cached compiled functions (those of ``namespace``,
    the module's globals, defined in it) when the package's source files changed since the
    last check (the digest in ``<cache folder>/<module>.digest``); record the digest."""
    name = namespace["__name__"]
    own = [
        f for f in namespace.values() if isinstance(f, Dispatcher) and f.py_func.__module__ == name
    ]
    caches = [c for c in (getattr(f, "_cache", None) for f in own) if isinstance(c, Cache)]
    if not caches:
        return
    digest = source_digest()
    stamp = Path(caches[0].cache_path) / f"{name}.digest"
    try:
        stamp.parent.mkdir(parents=True, exist_ok=True)
        if stamp.exists() and stamp.read_text() == digest:
            return
        for cache in caches:
            cache.flush()
        stamp.write_text(digest)
    except OSError:  # a read-only cache folder: numba does not write there either
        return
