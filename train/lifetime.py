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

Processes we do not write ourselves are watched from outside: :func:`reap_with_this_process`
starts a small watcher (``python -m train.lifetime``) that notes every descendant of the given
processes (a local Ray instance's GCS and raylet) as they appear, and kills exactly those when
the process that started it ends (its stdin pipe closes). Ray's raylet already dies with its
driver, but its agents (dashboard and runtime-env agent) outlive it by a minute or more.
Standard library only, so that every layer above the env may use it; the watcher reads
``/proc`` (Linux; elsewhere it is not started).
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import multiprocessing.connection
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterable, Iterator
from typing import Any

PARENT_ENV = "CLIFFBOT_PARENT_PID"
POLL_S = 0.2  # how often a plain subprocess looks at its parent id
REAP_GRACE_S = 5.0  # how long the watcher waits after SIGTERM before SIGKILL
_armed = False


def child_env(env: dict[str, str] | None = None) -> dict[str, str]:
    """``env`` (default ``os.environ``) with this process named as the parent to watch."""
    out = dict(os.environ if env is None else env)
    out[PARENT_ENV] = str(os.getpid())
    return out


@contextlib.contextmanager
def interrupt_once() -> Iterator[None]:
    """Within the block, the first SIGINT or SIGTERM raises ``KeyboardInterrupt`` (the clean
    stop: a checkpoint, then exit) and later ones are ignored, so that a Ctrl-C followed by a
    parent's SIGTERM does not break the checkpoint being saved.

    Only in the main thread (signal handlers can be set nowhere else); elsewhere a no-op.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []

    def handler(signum: int, _frame: Any) -> None:
        if not caught:
            caught.append(signum)
            raise KeyboardInterrupt

    old = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)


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


# ----------------------------------------------------------------------------- the watcher
def _start_time(pid: int) -> str | None:
    """The start time of a live (not zombie) process in clock ticks, or ``None``."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return None if fields[0] in "ZX" else fields[19]


def _children() -> dict[int, list[int]]:
    kids: dict[int, list[int]] = {}
    for name in os.listdir("/proc"):
        if name.isdigit():
            try:
                with open(f"/proc/{name}/stat") as fh:
                    ppid = int(fh.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            kids.setdefault(ppid, []).append(int(name))
    return kids


def descendants(roots: Iterable[int]) -> list[int]:
    """The live processes below ``roots`` (children, grandchildren, ...), from ``/proc``."""
    kids, out, todo = _children(), [], list(roots)
    while todo:
        below = kids.get(todo.pop(), [])
        out += below
        todo += below
    return out


def reap_with_this_process(roots: Iterable[int]) -> subprocess.Popen | None:
    """Start the watcher over ``roots`` and their descendants; it kills them once this process
    ends (any way it ends). ``None`` where there is no ``/proc``."""
    if not os.path.isdir("/proc/self"):
        return None
    return subprocess.Popen(
        [sys.executable, "-m", "train.lifetime", *map(str, roots)],
        stdin=subprocess.PIPE,
        start_new_session=False,
    )


def _watch(roots: list[int]) -> None:
    import select

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches us too: outlive the parent
    seen: dict[int, str] = {}
    while True:
        for pid in [*roots, *descendants(roots)]:
            start = _start_time(pid)
            if start is not None:
                seen.setdefault(pid, start)
        ready, _, _ = select.select([sys.stdin], [], [], POLL_S)
        if ready and not os.read(sys.stdin.fileno(), 1024):
            break  # the parent is gone
    # SIGTERM first (a sweep's training run saves a checkpoint), SIGKILL what is left
    for sig, wait_s in ((signal.SIGTERM, REAP_GRACE_S), (signal.SIGKILL, 0.0)):
        same = [p for p, start in seen.items() if _start_time(p) == start]  # not a reused id
        for pid in same:
            try:
                os.kill(pid, sig)
            except OSError:
                pass
        deadline = time.monotonic() + wait_s
        while time.monotonic() < deadline and any(_start_time(p) == seen[p] for p in same):
            time.sleep(POLL_S)


if __name__ == "__main__":
    _watch([int(a) for a in sys.argv[1:]])
