"""The compiled functions' caches follow the files they compile in (cliffbot_env.compiled_cache)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import cliffbot_env

# the readings of a state row whose columns all differ: a moved column changes them
READ = """
import numpy as np
from cliffbot_env.sensors import true_rows
from cliffbot_env.sim import kernel as kn
state = np.arange(kn.N_STATE, dtype=float)[None] * 0.01
params = np.zeros((1, kn.N_PARAMS))
print(repr(true_rows(state, params)[0].tolist()))
"""


def _read(root: Path) -> str:
    """The readings, in a fresh process importing the package copied under ``root``."""
    run = subprocess.run(
        [sys.executable, "-c", READ], cwd=root, env={"PYTHONPATH": str(root)},
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    return run.stdout


def _copy(root: Path) -> Path:
    source = Path(cliffbot_env.__file__).parent
    shutil.copytree(source, root / "cliffbot_env", ignore=shutil.ignore_patterns("__pycache__"))
    return root / "cliffbot_env" / "sim" / "kernel.py"


@pytest.mark.slow  # about 40 s: three fresh processes compile the sensors
def test_a_cached_dependent_follows_an_edit_of_the_kernels_columns(tmp_path: Path) -> None:
    """sensors.py compiles in kernel.py's column numbers; numba's cache checks only
    sensors.py: after an edit of kernel.py alone, the readings must follow the edit."""
    kernel = _copy(tmp_path / "edited")
    before = _read(tmp_path / "edited")  # compiles and caches
    old = "S_PX, S_PY, S_VX, S_VY = 0, 1, 2, 3"
    text = kernel.read_text()
    assert text.count(old) == 1
    kernel.write_text(text.replace(old, "S_PX, S_PY, S_VX, S_VY = 1, 0, 2, 3"))
    after = _read(tmp_path / "edited")  # the cache of sensors.py is still there
    fresh = _copy(tmp_path / "fresh")  # the same edit, never cached
    fresh.write_text(kernel.read_text())
    assert _read(tmp_path / "fresh") == after != before
