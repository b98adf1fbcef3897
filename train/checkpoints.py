"""Checkpoints of a training run: the global RNG states, atomic folders, the latest checkpoint.

A checkpoint is ``RUN/checkpoints/step_<team steps>/`` with ``model.zip``, ``vecnormalize.pkl``
and ``state.json`` (step counter, timers, bookkeeping, the RNG states of python, numpy and
torch, and each env's generator). Folders are written under a temporary name and renamed
when complete, so an interrupted save never leaves a half checkpoint behind.
"""

from __future__ import annotations

import base64
import json
import os
import random
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import torch as th

from train.load import MODEL, STATS, LoadError

STATE = "state.json"


def rng_state() -> dict[str, Any]:
    """The global RNG states SB3 uses (python, numpy, torch) as JSON-able data."""
    py = random.getstate()
    name, keys, pos, has_gauss, cached = np.random.get_state()
    return {
        "python": [py[0], list(py[1]), py[2]],
        "numpy": [name, keys.tolist(), int(pos), int(has_gauss), float(cached)],
        "torch": base64.b64encode(th.get_rng_state().numpy().tobytes()).decode("ascii"),
    }


def set_rng_state(state: dict[str, Any]) -> None:
    """Restore :func:`rng_state`'s states."""
    py = state["python"]
    random.setstate((py[0], tuple(py[1]), py[2]))
    name, keys, pos, has_gauss, cached = state["numpy"]
    np.random.set_state((name, np.array(keys, dtype=np.uint32), pos, has_gauss, cached))
    raw = np.frombuffer(base64.b64decode(state["torch"]), dtype=np.uint8).copy()
    th.set_rng_state(th.from_numpy(raw))


def latest_checkpoint(run_dir: Path) -> Path | None:
    """The checkpoint with the most team steps that holds a model, stats and state."""
    best: tuple[int, Path] | None = None
    for d in (run_dir / "checkpoints").glob("step_*"):
        if not (d / MODEL).exists() or not (d / STATE).exists():
            continue
        try:
            steps = int(d.name[5:])
        except ValueError:
            continue
        if best is None or steps > best[0]:
            best = (steps, d)
    return None if best is None else best[1]


def atomic_dir(final: Path) -> Path:
    """An empty temporary folder beside ``final``; :func:`commit_dir` renames it into place."""
    tmp = final.parent / f".tmp-{final.name}-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    return tmp


def commit_dir(tmp: Path, final: Path) -> None:
    """Replace ``final`` by the complete folder ``tmp``."""
    if final.exists():
        shutil.rmtree(final)
    tmp.rename(final)


def save_folder(folder: Path, model: Any, venv: Any, files: dict[str, str] | None = None) -> None:
    """``model.zip``, ``vecnormalize.pkl`` and the text ``files`` (name -> content), atomically."""
    tmp = atomic_dir(folder)
    model.save(tmp / MODEL)
    venv.save(str(tmp / STATS))
    for name, text in (files or {}).items():
        (tmp / name).write_text(text)
    commit_dir(tmp, folder)


def read_state(ckpt: Path) -> dict[str, Any]:
    """A checkpoint's ``state.json`` (one-line :class:`~train.load.LoadError` when broken)."""
    try:
        return json.loads((ckpt / STATE).read_text())
    except (OSError, ValueError) as e:
        raise LoadError(f"checkpoint state {str(ckpt / STATE)!r} is broken: {e}") from None
