"""A Ray session for the commands that fan out (``cliffbot eval --backend ray``, ``cliffbot
sweep``): a local Ray instance with a given number of CPUs, or a running cluster by address.

Ray is optional (the ``cluster`` extra): :func:`require_ray` says how to install it in one line.
The processes of a local instance started here end with this process, however it ends
(:func:`train.lifetime.reap_with_this_process`; ``tests/test_cluster.py`` checks).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

from train.lifetime import reap_with_this_process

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
    ``cpus`` CPUs (new even when another Ray cluster runs on this machine: without an address
    ``ray.init`` would join the latest one started there); an instance this call started is
    shut down on the way out.

    An already initialised Ray (a test's cluster, a notebook) is used as it is and left running.
    """
    ray = require_ray()
    started = not ray.is_initialized()
    if started:
        kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
        if address:
            ray.init(address=address, **kwargs)
        else:  # "local": a new instance even when a cluster runs on this machine (ray.init
            ray.init(address="local", num_cpus=cpus, **kwargs)  # would join it, refusing cpus)
    watcher = _watch_local_instance() if started and not address else None
    try:
        yield ray
    finally:
        if started:
            ray.shutdown()
        if watcher is not None:
            watcher.stdin.close()  # the watcher ends what shutdown left behind, then exits
            watcher.wait(timeout=30)


def _watch_local_instance() -> Any:
    """The watcher over the processes of the local Ray instance this process started.

    Their ids come from ``ray._private.worker._global_node.all_processes`` (the pinned Ray's
    record of the processes ``ray.init`` started); without it there is no watcher.
    """
    from ray._private import worker

    node = getattr(worker, "_global_node", None)
    roots = [
        info.process.pid
        for infos in getattr(node, "all_processes", {}).values()
        for info in infos
        if getattr(info, "process", None) is not None
    ]
    return reap_with_this_process(roots) if roots else None
