"""Child processes that end when their parent ends, however it ends (``kill -9`` included).

A worker blocked on a queue never notices that the process feeding it is gone: a
``ProcessPoolExecutor`` worker whose parent was killed waits on its call queue for good (the
worker itself holds the queue's write end, so it never reads end-of-file). Every child process
we start calls :func:`exit_with_parent` once, early:

* a ``multiprocessing`` child (forkserver or spawn: the benchmark's pool, ``SubprocVecEnv``
  workers, the sweep's local pool) watches its parent's sentinel, a pipe the parent's death
  closes;
* a plain subprocess (a sweep's ``cliffbot train`` run) is told its parent's id in
  :data:`PARENT_ENV` by :func:`child_env`, and polls ``os.getppid()`` for a change.

When the parent is gone the child first gets ``SIGTERM`` (training turns it into the same clean
stop as Ctrl-C: a checkpoint, then exit); if it is still alive ``grace_s`` later it exits hard.
Standard library only, so that every layer above the env may use it.
"""

from __future__ import annotations

import multiprocessing as mp
import multiprocessing.connection
import os
import signal
import threading
import time

PARENT_ENV = "CLIFFBOT_PARENT_PID"
POLL_S = 0.2  # how often a plain subprocess looks at its parent id
_armed = False


def child_env(env: dict[str, str] | None = None) -> dict[str, str]:
    """``env`` (default ``os.environ``) with this process named as the parent to watch."""
    out = dict(os.environ if env is None else env)
    out[PARENT_ENV] = str(os.getpid())
    return out


def _parent_gone(grace_s: float) -> None:
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(grace_s)
    os._exit(1)


def _watch_sentinel(sentinel: int, grace_s: float) -> None:
    multiprocessing.connection.wait([sentinel])
    _parent_gone(grace_s)


def _watch_pid(parent: int, grace_s: float) -> None:
    while os.getppid() == parent:
        time.sleep(POLL_S)
    _parent_gone(grace_s)


def exit_with_parent(grace_s: float = 5.0) -> bool:
    """End this process when its parent ends; whether there is a parent to watch.

    Idempotent (one watcher per process). In the main process of a command run from a shell
    (no ``multiprocessing`` parent, no :data:`PARENT_ENV`) it does nothing.
    """
    global _armed
    if _armed:
        return True
    parent = mp.parent_process()
    if parent is not None and parent.sentinel is not None:
        target, args = _watch_sentinel, (parent.sentinel, grace_s)
    elif os.environ.get(PARENT_ENV, "").isdigit():
        target, args = _watch_pid, (int(os.environ[PARENT_ENV]), grace_s)
    else:
        return False
    threading.Thread(target=target, args=args, name="exit-with-parent", daemon=True).start()
    _armed = True
    return True
