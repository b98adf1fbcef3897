"""Shared test helpers: the repository root and the environment for subprocesses.

Every test runs headless (``SDL_VIDEODRIVER=dummy``). Tests marked ``slow`` are left out of
``make test-fast`` (``pytest -m "not slow"``); ``make test`` runs them all. A run with xdist
workers fills numba's cache first (:func:`pytest_configure`).
"""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

REPO = Path(__file__).resolve().parents[1]


def pytest_configure(config) -> None:
    """Before xdist starts its workers, fill numba's cache once
    (:mod:`cliffbot_env.precompile`): from an empty cache (a clean clone, or after an edit)
    the workers and the processes that tests start would each compile the kernels, about two
    minutes of a run on two cores; then they load them. About a second when the cache is full."""
    if hasattr(config, "workerinput") or not config.getoption("numprocesses", default=None):
        return  # an xdist worker, or a run without workers
    from cliffbot_env.precompile import precompile

    precompile()


def subprocess_env(**extra: str) -> dict[str, str]:
    """``os.environ`` with the repository first on ``PYTHONPATH``, headless, plus ``extra``."""
    env = dict(os.environ, SDL_VIDEODRIVER="dummy", SDL_AUDIODRIVER="dummy")
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    env.update(extra)
    return env


def process_alive(pid: int) -> bool:
    """Whether ``pid`` runs (not a zombie), from ``/proc``."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in "ZX"
