"""One writer per output folder: a lock file that a second writer finds taken.

``with folder_lock(path, "--out"):`` (or ``lock = hold(path, "--out")``) holds
``path/.cliffbot.lock``, an OS file lock through ``filelock`` that the OS drops when the
process exits, however it exits; a second ``cliffbot eval``, ``train`` or sweep on the same
folder stops at once with one line. The lock file stays behind, empty and harmless;
:func:`holds_files` ignores it when a folder is checked for being empty.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path

from filelock import FileLock, Timeout

from train.config import ConfigError

LOCK_NAME = ".cliffbot.lock"


class FolderBusy(ConfigError):
    """Another process writes to the folder (one line)."""


def hold(folder: str | Path, flag: str = "output folder") -> FileLock:
    """Take ``folder``'s lock (creating the folder) or raise :class:`FolderBusy` at once.

    The lock is held until ``release()`` is called or the returned object is dropped (when
    the function holding it returns) or the process ends.
    """
    d = Path(folder)
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"{flag}: cannot create {str(d)!r}: {e.strerror or e}") from None
    lock = FileLock(str(d / LOCK_NAME), timeout=0)
    try:
        lock.acquire()
    except Timeout:
        raise FolderBusy(
            f"{flag}: {str(d)!r} is in use by another cliffbot process (lock {LOCK_NAME}); wait "
            "for it or choose another folder"
        ) from None
    except OSError as e:
        raise ConfigError(f"{flag}: cannot lock {str(d)!r}: {e.strerror or e}") from None
    return lock


@contextlib.contextmanager
def folder_lock(folder: str | Path, flag: str = "output folder") -> Iterator[Path]:
    """Hold ``folder``'s lock for the block (:func:`hold`)."""
    lock = hold(folder, flag)
    try:
        yield Path(folder)
    finally:
        lock.release()


def holds_files(folder: Path) -> bool:
    """Whether ``folder`` holds anything besides its lock file."""
    return folder.is_dir() and any(p.name != LOCK_NAME for p in folder.iterdir())
