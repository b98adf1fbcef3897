"""Convert policy folders from SB3's pickle formats to :mod:`train.modelfiles`' (no pickles).

    python -m train.convert train/pretrained/ppo_train train/pretrained/mappo_train
    python -m train.convert runs/ppo/CliffDescent-v0_s0_1     # final/, best/, checkpoints

Each policy folder holding ``model.zip`` (and ``vecnormalize.pkl``) gets ``model.pt``,
``model.json``, ``vecnormalize.npz`` and ``checksums.json``; the new files are loaded back and
their actions compared with the old model's on a batch of observations before the pickles are
deleted (``--keep-pickles`` keeps them). Converting unpickles the old files: run it only on
files you trust (the ones you trained or were shipped with this repository).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch as th

from train.config import MULTI_AGENT
from train.modelfiles import (
    PICKLED_MODEL,
    PICKLED_STATS,
    LoadError,
    build_policy,
    build_stats,
    is_pickled,
    read_folder,
    read_pickled,
    write_bundle,
    write_checksums,
)

PROG = "python -m train.convert"


def policy_folders(root: Path) -> list[Path]:
    """The folders under ``root`` (itself, best/, final/, checkpoints/*) in pickle formats."""
    candidates = [root, root / "best", root / "final", *sorted(root.glob("checkpoints/step_*"))]
    return [d for d in candidates if d.is_dir() and is_pickled(d)]


def _layout(folder: Path) -> object | None:
    from train.load import _layout_args, find_config, load_config

    cfg = load_config(find_config(folder))
    if cfg["algo"] not in MULTI_AGENT:
        return None
    from train.adapter import RowLayout

    return RowLayout(**_layout_args(cfg["layout"]))


def convert(folder: Path, keep_pickles: bool = False) -> float:
    """Convert one folder; returns the largest action difference old vs new (checked to be 0)."""
    from train.load import load_pickled_model, load_pickled_stats

    old = read_pickled(folder)
    write_bundle(folder, old)
    write_checksums(folder)
    new = read_folder(folder, trust_pickle=False)
    model = load_pickled_model(folder / PICKLED_MODEL)
    policy = build_policy(new)
    space = policy.observation_space
    raw = np.random.default_rng(0).uniform(-3, 3, (64, *space.shape)).astype(np.float32)
    obs_old = obs_new = raw
    if new.stats is not None:
        obs_new = build_stats(new.stats, _layout(folder)).normalize_obs(raw)
        old_stats = load_pickled_stats(folder / PICKLED_STATS)
        old_stats.training = False
        obs_old = old_stats.normalize_obs(raw)
    with th.no_grad():
        a_old, _ = model.predict(obs_old, deterministic=True)
        a_new, _ = policy.predict(obs_new, deterministic=True)
    diff = float(np.max(np.abs(a_old - a_new)))
    if diff != 0.0:
        raise LoadError(f"{str(folder)!r}: converted policy differs from the old one by {diff}")
    if not keep_pickles:
        for name in (PICKLED_MODEL, PICKLED_STATS):
            (folder / name).unlink(missing_ok=True)
        write_checksums(folder)
    return diff


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n")[0])
    p.add_argument("folders", nargs="+", type=Path, help="policy or run folders")
    p.add_argument("--keep-pickles", action="store_true", help="keep model.zip/vecnormalize.pkl")
    args = p.parse_args(argv)
    try:
        for root in args.folders:
            found = policy_folders(root)
            if not found:
                print(f"{root}: nothing in pickle formats")
            for folder in found:
                convert(folder, args.keep_pickles)
                print(f"converted {folder}: actions identical on 64 observations")
    except LoadError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
