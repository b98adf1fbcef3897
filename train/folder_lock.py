"""One writer per output folder: a lock file that a second writer finds taken.

``with folder_lock(path, "--out"):`` holds ``path/.cliffbot.lock`` (an OS file lock through
``filelock``, released when the process exits, however it exits) for the life of the block;
a second ``cliffbot eval``, ``train`` or sweep on the same folder stops at once with one line.
The lock file stays behind, empty and harmless; :data:`LOCK_NAME` is ignored when a folder is
checked for being empty.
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


@contextlib.contextmanager
def folder_lock(folder: str | Path, flag: str = "output folder") -> Iterator[Path]:
    """Hold ``folder``'s lock (creating the folder) or raise :class:`FolderBusy` at once."""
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
    try:
        yield d
    finally:
        lock.release()


def holds_files(folder: Path) -> bool:
    """Whether ``folder`` holds anything besides its lock file."""
    return folder.is_dir() and any(p.name != LOCK_NAME for p in folder.iterdir())
