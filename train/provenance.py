"""Provenance of a training run: what produced it, and the files that say so.

``config.yaml`` (every value used), ``command.txt`` (the command lines, first and resumes),
``versions.json`` (python, packages, git commit); and ``--export``, which copies a finished
run's policy and records into a folder small enough to commit.
"""

from __future__ import annotations

import json
import os
import platform
import shlex
import shutil
import subprocess
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

import torch as th
import yaml

from train.config import ConfigError
from train.load import CONFIG
from train.modelfiles import CHECKSUMS, INFO, MODEL, STATS

PACKAGES = (
    "cliffbot", "stable-baselines3", "torch", "gymnasium", "pettingzoo", "numpy", "pymunk",
    "pyyaml", "tensorboard",
)  # fmt: skip
REPO = Path(__file__).resolve().parents[1]


def versions(threads: int | None = None) -> dict[str, Any]:
    """Python, platform, package versions, torch threads and the repository's git commit."""
    out: dict[str, Any] = {"python": sys.version.split()[0], "platform": platform.platform()}
    pkgs = {}
    for name in PACKAGES:
        try:
            pkgs[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pkgs[name] = None
    out["packages"] = pkgs
    out["torch_threads"] = threads or th.get_num_threads()
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True, text=True, timeout=10
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=REPO, capture_output=True, text=True, timeout=10,
        ).stdout.strip()  # fmt: skip
        out["git_commit"] = commit or None
        out["git_dirty"] = bool(dirty)
    except (OSError, subprocess.SubprocessError):
        out["git_commit"], out["git_dirty"] = None, None
    return out


def write_run_files(run_dir: Path, cfg: dict[str, Any], command: str, resume: bool) -> None:
    """config.yaml, command.txt (appended on resume) and versions.json."""
    run_dir.mkdir(parents=True, exist_ok=True)
    with (run_dir / CONFIG).open("w") as fh:
        fh.write("# Resolved config of this run (cliffbot train); every value used is here.\n")
        yaml.safe_dump(cfg, fh, sort_keys=False)
    mode = "a" if resume else "w"
    with (run_dir / "command.txt").open(mode) as fh:
        fh.write(("# resume\n" if resume else "") + command + "\n")
    (run_dir / "versions.json").write_text(json.dumps(versions(cfg.get("threads")), indent=1))


def command_line(argv: list[str]) -> str:
    """The command as typed: ``cd <cwd> && cliffbot train <args>``."""
    return f"cd {shlex.quote(os.getcwd())} && cliffbot train {shlex.join(argv)}"


#: what ``--export`` copies from a run folder: the policy's files (from ``final/`` or ``best/``;
#: ``eval.json``, only in ``best/``, is the validation evaluation that selected it), then the run's
POLICY_FILES = (MODEL, INFO, STATS, CHECKSUMS, "eval.json")
EXPORT_FILES = (
    *POLICY_FILES, CONFIG, "learning_curve.png", "summary.json", "evaluations.jsonl",
    "controller.json", "versions.json", "command.txt",
)  # fmt: skip


def check_export_dir(folder: Path) -> None:
    """``folder`` must be absent, empty or a previous export (nothing else is overwritten)."""
    if not folder.exists():
        return
    if not folder.is_dir():
        raise ConfigError(f"--export: {str(folder)!r} is a file, not a folder")
    ours = {Path(f).name for f in EXPORT_FILES} | {"README.md"}
    other = sorted(p.name for p in folder.iterdir() if p.name not in ours)
    if other:
        raise ConfigError(
            f"--export: {str(folder)!r} holds files that are not an exported policy "
            f"({', '.join(other[:3])}); choose an empty folder"
        )


def export_policy(run_dir: Path, folder: Path, policy: str = "final") -> Path:
    """Copy a finished run's ``final`` (or ``best``: selected on the validation evaluations)
    policy with its stats, and the run's config, curve and logs, into ``folder``.

    The result is a policy folder (:func:`train.load.load_policy` loads it) small enough to
    commit: no checkpoints, no TensorBoard events, per-episode results kept.
    """
    if policy not in ("final", "best"):
        raise ValueError(f"policy must be 'final' or 'best', got {policy!r}")
    check_export_dir(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for name in EXPORT_FILES:
        src = run_dir / (f"{policy}/{name}" if name in POLICY_FILES else name)
        if src.exists():
            shutil.copyfile(src, folder / Path(name).name)
    return folder
