"""Checkpoints of a training run: the global RNG states, atomic folders, the latest checkpoint.

A checkpoint is ``RUN/checkpoints/step_<team steps>/`` with ``model.pt``, ``model.json`` and
``vecnormalize.npz`` (:mod:`train.modelfiles`), ``state.json`` (step counter, timers,
bookkeeping, the RNG states of python, numpy and torch, and each env's generator) and
``checksums.json`` (the SHA-256 of each, written last). Folders are written under a temporary
name and renamed when complete, so an interrupted save never leaves a half checkpoint behind;
:func:`load_latest` skips a checkpoint that does not load (or fails its checksums) for the
newest one that does.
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

from train.modelfiles import (
    CHECKSUMS,
    PICKLED_MODEL,
    Bundle,
    LoadError,
    is_pickled,
    read_folder,
    trust_pickle_default,
    verify_checksums,
    write_bundle,
    write_checksums,
)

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


def checkpoints(run_dir: Path) -> list[Path]:
    """The run's checkpoint folders, the most team steps first."""
    found = []
    for d in (run_dir / "checkpoints").glob("step_*"):
        try:
            found.append((int(d.name[5:]), d))
        except ValueError:
            continue
    return [d for _, d in sorted(found, reverse=True)]


def load_checkpoint(ckpt: Path, trust_pickle: bool | None = None) -> tuple[Bundle, dict]:
    """A checkpoint's policy files and ``state.json``, checksums verified (one-line LoadError)."""
    if (ckpt / CHECKSUMS).exists():
        verify_checksums(ckpt, [STATE])
    elif not (ckpt / PICKLED_MODEL).exists():
        raise LoadError(f"checkpoint {str(ckpt)!r} has no {CHECKSUMS}")
    return read_folder(ckpt, trust_pickle), read_state(ckpt)


def load_latest(
    run_dir: Path, trust_pickle: bool | None = None, warn: Any = print
) -> tuple[Path, Bundle, dict]:
    """The newest checkpoint of ``run_dir`` that loads; each one skipped is ``warn``-ed in one
    line naming it and why. None loads: a LoadError naming the run and the newest problem."""
    if trust_pickle is None:
        trust_pickle = trust_pickle_default()
    problems, pickled = [], []
    for ckpt in checkpoints(run_dir):
        try:
            bundle, state = load_checkpoint(ckpt, trust_pickle)
        except LoadError as e:
            problems.append(str(e))
            if is_pickled(ckpt) and not trust_pickle:
                pickled.append(ckpt.name)  # said once, below
            else:
                warn(f"warning: skipping checkpoint {ckpt.name}: {e}")
            continue
        if pickled:
            warn(f"warning: skipping pickle-based checkpoint(s) {', '.join(pickled)}")
        return ckpt, bundle, state
    why = f" ({problems[0]})" if problems else ""
    raise LoadError(f"run folder {str(run_dir)!r} has no loadable checkpoint{why}")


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


def save_folder(folder: Path, bundle: Bundle, files: dict[str, str] | None = None) -> None:
    """The policy files of ``bundle``, the text ``files`` (name -> content) and the checksums
    of all of them, atomically."""
    tmp = atomic_dir(folder)
    write_bundle(tmp, bundle)
    for name, text in (files or {}).items():
        (tmp / name).write_text(text)
    write_checksums(tmp)
    commit_dir(tmp, folder)


def read_state(ckpt: Path) -> dict[str, Any]:
    """A checkpoint's ``state.json`` (one-line :class:`~train.load.LoadError` when broken)."""
    try:
        return json.loads((ckpt / STATE).read_text())
    except (OSError, ValueError) as e:
        raise LoadError(f"checkpoint state {str(ckpt / STATE)!r} is broken: {e}") from None
