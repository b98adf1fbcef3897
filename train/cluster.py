"""A Ray session for the commands that fan out (``cliffbot eval --backend ray``, ``cliffbot
sweep``): a local Ray instance with a given number of CPUs, or a running cluster by address.

Ray is optional (the ``cluster`` extra): :func:`require_ray` says how to install it in one line.
Ray's own processes started here share this process's fate: killed, it takes them with it
(``tests/test_cluster.py`` checks).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

INSTALL = "pip install -c constraints.txt 'cliffbot[cluster]'"


def require_ray() -> Any:
    """The ``ray`` module, or a one-line ``ValueError`` saying how to install it."""
    try:
        import ray
    except ImportError:
        raise ValueError(f"--backend ray needs Ray: {INSTALL}") from None
    return ray


@contextlib.contextmanager
def ray_session(cpus: int, address: str | None = None) -> Iterator[Any]:
    """``ray`` connected to ``address`` (a running cluster) or to a new local instance with
    ``cpus`` CPUs; an instance this call started is shut down on the way out.

    An already initialised Ray (a test's cluster, a notebook) is used as it is and left running.
    """
    ray = require_ray()
    started = not ray.is_initialized()
    if started:
        kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
        if address:
            ray.init(address=address, **kwargs)
        else:
            ray.init(num_cpus=cpus, **kwargs)
    try:
        yield ray
    finally:
        if started:
            ray.shutdown()
