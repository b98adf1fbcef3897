"""Shared test helpers: the repository root, the environment for subprocesses, and
``cliffbot train`` in the test's own process.

Every test runs headless (``SDL_VIDEODRIVER=dummy``). Tests marked ``slow`` are left out of
``make test-fast`` (``pytest -m "not slow"``); ``make test`` runs them all. A run with xdist
workers fills numba's cache first (:func:`pytest_configure`).
"""

from __future__ import annotations

import os
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest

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


@pytest.fixture
def train_here(capsys: pytest.CaptureFixture) -> Callable[..., subprocess.CompletedProcess]:
    """``cliffbot train ARGS`` in this process (``train.cli.main``): its exit status and what
    it printed. A fresh interpreter pays about ten seconds before it trains (torch, the
    compiler front end torch's optimizer imports, numba's cache, matplotlib's first figure),
    so tests start one only where the process itself is under test."""

    def run(*args: str) -> subprocess.CompletedProcess:
        from train.cli import main

        capsys.readouterr()
        code = main(list(args))
        out, err = capsys.readouterr()
        return subprocess.CompletedProcess(["cliffbot", "train", *args], code, out, err)

    return run
