"""No orphaned processes: SIGKILL of a command that started workers leaves none of them alive.

Each test starts the command, waits until it has children doing work, notes every descendant
(from ``/proc``, independently of the code under test's own watcher), kills the command with
SIGKILL and checks that within a few seconds none of them is left. The SIGKILLed sweep is in
``tests/test_sweep.py`` (with its resume). Linux only (``/proc``).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import REPO, process_alive, subprocess_env

from train.lifetime import descendants

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs /proc"),
]
# How long the children may take to end after the command is killed. They stop cleanly (a
# training run saves a checkpoint): about 4 s of CPU for the eval pool on a quiet machine,
# 11-14 s with three busy processes beside it on two cores (measured 2026-12-23). The bug
# guarded against is children that never end; the wait stops as soon as all are gone.
GRACE_S = 30.0


def kill_and_check(argv: list[str], ready, at_least: int) -> None:
    """Start ``python ARGV``; once ``ready()`` and it has ``at_least`` descendants, SIGKILL it;
    assert that every descendant it had is gone within :data:`GRACE_S`."""
    proc = subprocess.Popen(
        [sys.executable, *argv],
        cwd=REPO,
        env=subprocess_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 180
        children: list[int] = []
        while time.monotonic() < deadline and proc.poll() is None:
            children = descendants([proc.pid])
            if len(children) >= at_least and ready():
                break
            time.sleep(0.1)
        assert proc.poll() is None, "the command ended before the check"
        time.sleep(0.5)
        children = sorted(set(children) | set(descendants([proc.pid])))
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    deadline = time.monotonic() + GRACE_S
    while time.monotonic() < deadline and any(process_alive(p) for p in children):
        time.sleep(0.1)
    left = [p for p in children if process_alive(p)]
    for p in left:
        os.kill(p, signal.SIGKILL)
    assert not left, f"{len(left)} of {len(children)} child processes outlived the command"


def _titled(prefix: str, pids: list[int]) -> int:
    """How many of ``pids`` have a command line starting with ``prefix``."""
    n = 0
    for pid in pids:
        try:
            n += (
                Path(f"/proc/{pid}/cmdline")
                .read_bytes()
                .decode(errors="replace")
                .startswith(prefix)
            )
        except OSError:
            pass
    return n


EVAL = [
    "-m", "eval.benchmark", "--policies", "behavior", "--scenarios", "default", "--episodes",
    "40", "--workers", "2", "--video", "0", "--no-plots", "--no-progress",
]  # fmt: skip


def test_eval_local_pool(tmp_path: Path) -> None:
    """The forkserver, its two pool workers and the resource tracker."""
    out = tmp_path / "out"
    argv = [*EVAL, "--backend", "local", "--out", str(out)]
    kill_and_check(argv, lambda: (out / "episodes.partial.jsonl").exists(), at_least=4)


@pytest.mark.ray
def test_eval_ray_backend(tmp_path: Path) -> None:
    """The local Ray instance (GCS, raylet, agents) and the workers running units."""
    pytest.importorskip("ray")
    out = tmp_path / "out"
    argv = [*EVAL, "--backend", "ray", "--out", str(out)]

    def ready() -> bool:  # a Ray worker is running a unit
        return _titled("ray::_ray_unit", descendants([os.getpid()])) >= 1

    kill_and_check(argv, ready, at_least=5)


def test_train_subproc_vec_env(tmp_path: Path) -> None:
    out = tmp_path / "run"
    argv = [
        "-m", "train", "--vec-env", "subproc", "--n-envs", "2", "-n", "1000000",
        "--eval-episodes", "0", "--hparams", "n_steps=64", "--out", str(out),
    ]  # fmt: skip
    kill_and_check(argv, lambda: (out / "progress.csv").exists(), at_least=2)
