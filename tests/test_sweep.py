"""``cliffbot sweep``: the grid from a file, run folders, skip / resume / failure, both backends.

The expectations come from the file (names, budgets) and from ``cliffbot train``'s own folder
layout, never from the sweep's report alone: a run counts as trained when its folder holds what
``cliffbot train`` writes, with the budget's team steps in its ``summary.json``.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from conftest import REPO, process_alive, subprocess_env

from train.config import ConfigError
from train.lifetime import descendants
from train.modelfiles import MODEL
from train.sweep import load_sweep, main

TINY = {
    "routes": ["ppo"],
    "seeds": 2,
    "timesteps": 128,
    "hparams": {"n_steps": 64, "batch_size": 64, "n_epochs": 1, "n_envs": 1},
    "train": {"eval_freq": 0, "eval_episodes": 0, "save_freq": 64},  # no evaluation: 3 s a run
}


def write(tmp_path: Path, data: dict, name: str = "sweep.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def test_grid_names_and_overrides(tmp_path: Path) -> None:
    data = {
        "routes": ["ppo", "mappo"],
        "seeds": [3, 4],
        "scenarios": ["default", "rock_field"],
        "timesteps": 1000,
        "hparams": {"n_steps": 64},
        "grid": {"ent_coef": [0.0, 0.01]},
    }
    runs, evaluate = load_sweep(write(tmp_path, data))
    assert evaluate is None
    assert len(runs) == 2 * 2 * 2 * 2
    names = {r.name for r in runs}
    assert len(names) == 16
    assert "mappo_rock_field_ent_coef-0.01_s4" in names
    run = next(r for r in runs if r.name == "ppo_default_ent_coef-0.0_s3")
    assert (run.route, run.seed, run.scenario, run.timesteps) == ("ppo", 3, "default", 1000)
    assert run.hparams == {"n_steps": 64, "ent_coef": 0.0}
    assert run.group == "ppo_default_ent_coef-0.0"  # the seeds of one setting pool together


@pytest.mark.parametrize(
    "change, message",
    [
        ({"routes": ["ppoo"]}, "did you mean 'ppo'"),
        ({"seeds": [1, 1]}, "listed twice"),
        ({"timesteps": 0}, "timesteps must be a whole number >= 1"),
        ({"hparams": {"gama": 0.9}}, "did you mean 'gamma'"),
        ({"train": {"eval_frq": 5}}, "did you mean 'eval_freq'"),
        ({"evaluate": {"episode": 5}}, "did you mean 'episodes'"),
        ({"rutes": ["ppo"]}, "did you mean 'routes'"),
    ],
)
def test_bad_sweep_files(tmp_path: Path, change: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        load_sweep(write(tmp_path, {**TINY, **change}))


def trained(folder: Path, steps: int) -> bool:
    """The folder ``cliffbot train`` leaves after a complete run of ``steps`` team steps."""
    summary = json.loads((folder / "summary.json").read_text())
    files = ("config.yaml", "command.txt", "versions.json", f"final/{MODEL}")
    return summary["team_steps"] >= steps and all((folder / f).exists() for f in files)


@pytest.mark.slow
@pytest.mark.ray
def test_failed_run_reported_others_go_on_then_skip(tmp_path: Path) -> None:
    """As Ray tasks: a run whose folder holds a stray file fails with train's own one-line
    error as the log's last line; the other run trains into the folder ``cliffbot train``
    writes. The rerun on the local pool skips it and trains the repaired one."""
    pytest.importorskip("ray")
    path = write(tmp_path, TINY)
    out = tmp_path / "out"
    (out / "ppo_s1").mkdir(parents=True)
    (out / "ppo_s1" / "notes.txt").write_text("not a run\n")
    assert main([str(path), "--out", str(out), "--backend", "ray", "--max-parallel", "2"]) == 1
    report = json.loads((out / "sweep.json").read_text())
    status = {r["name"]: r for r in report["runs"]}
    assert status["ppo_s0"]["status"] == "done" and trained(out / "ppo_s0", 128)
    assert status["ppo_s1"]["status"] == "failed"
    assert "already holds files" in status["ppo_s1"]["error"]
    (out / "ppo_s1" / "notes.txt").unlink()
    mtime = (out / "ppo_s0" / "summary.json").stat().st_mtime_ns
    assert main([str(path), "--out", str(out), "--max-parallel", "1"]) == 0
    status = {r["name"]: r["status"] for r in json.loads((out / "sweep.json").read_text())["runs"]}
    assert status == {"ppo_s0": "skipped", "ppo_s1": "done"}
    assert (out / "ppo_s0" / "summary.json").stat().st_mtime_ns == mtime
    assert trained(out / "ppo_s1", 128)


@pytest.mark.slow
def test_killed_sweep_leaves_no_process_and_resumes(tmp_path: Path) -> None:
    """SIGKILL of ``cliffbot sweep`` while its second run trains: every child is gone within
    a few seconds, the run keeps a checkpoint, and the rerun skips the first run and resumes
    the second from that checkpoint's team steps."""
    budget = 1024
    path = write(tmp_path, {**TINY, "timesteps": budget})
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "train.sweep", str(path), "--out", str(out), "--max-parallel", "1"],
        cwd=REPO,
        env=subprocess_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and proc.poll() is None:
        if list((out / "ppo_s1" / "checkpoints").glob("step_*")):
            break
        time.sleep(0.1)
    assert proc.poll() is None, "the sweep ended before its second run checkpointed"
    children = descendants([proc.pid])
    assert children
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(process_alive(p) for p in children):
        time.sleep(0.1)
    left = [p for p in children if process_alive(p)]
    for p in left:
        os.kill(p, signal.SIGKILL)
    assert not left, "processes outlived the killed sweep"
    assert trained(out / "ppo_s0", budget)
    assert not (out / "ppo_s1" / "summary.json").exists()
    from train.checkpoints import checkpoints

    assert checkpoints(out / "ppo_s1")
    ckpt = checkpoints(out / "ppo_s1")[0]
    kept = json.loads((ckpt / "state.json").read_text())["team_steps"]
    assert 0 < kept < budget

    assert main([str(path), "--out", str(out), "--max-parallel", "1"]) == 0
    status = {r["name"]: r["status"] for r in json.loads((out / "sweep.json").read_text())["runs"]}
    assert status == {"ppo_s0": "skipped", "ppo_s1": "done"}
    assert trained(out / "ppo_s1", budget)
    commands = (out / "ppo_s1" / "command.txt").read_text()
    assert "--resume" in commands
    assert f"from {kept:,}" in (out / "logs" / "ppo_s1.log").read_text()


def test_interrupt_once() -> None:
    """The first SIGTERM (or SIGINT) in the block raises KeyboardInterrupt; a second one, while
    the run saves its checkpoint, is ignored; after the block the old handlers are back."""
    from train.lifetime import interrupt_once

    before = signal.getsignal(signal.SIGTERM)
    saved = False
    with pytest.raises(KeyboardInterrupt):
        with interrupt_once():
            try:
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(5)  # the handler interrupts this
            except KeyboardInterrupt:
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.05)
                saved = True
                raise
    assert saved
    assert signal.getsignal(signal.SIGTERM) is before
