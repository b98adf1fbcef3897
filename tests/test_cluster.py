"""``cliffbot eval --backend ray``: the same episodes as the local pool, resume, a worker killed
mid-task, and a two-node cluster on this machine (``ray.cluster_utils.Cluster``).

The expectation is the local backend's output (in-process episodes, another code path): Ray
must change where units run, never what they produce. Marked ``ray`` and skipped without Ray.
"""

from __future__ import annotations

import json
import os
import signal
import threading
import time
from pathlib import Path

import pytest

from eval.benchmark import main
from train.lifetime import descendants

ray = pytest.importorskip("ray")
pytestmark = [pytest.mark.ray, pytest.mark.slow]

TINY = [
    "--policies", "behavior", "random", "--scenarios", "default", "slope_change_30",
    "--episodes", "4", "--seed", "7", "--trajectories", "2", "--video", "1", "--no-progress",
    "--no-plots",
]  # fmt: skip


@pytest.fixture(scope="module")
def local(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tiny benchmark in this process (the reference)."""
    out = tmp_path_factory.mktemp("local") / "out"
    assert main([*TINY, "--backend", "inline", "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def local_ray():
    """A local Ray instance with 2 CPUs for this module (the executor uses it as it is)."""
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def same_output(a: Path, b: Path) -> None:
    for name in ("episodes.jsonl", "trajectories.jsonl"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    gifs = sorted(p.name for p in (a / "videos").glob("*.gif"))
    assert gifs and gifs == sorted(p.name for p in (b / "videos").glob("*.gif"))
    for name in gifs:
        assert (a / "videos" / name).read_bytes() == (b / "videos" / name).read_bytes(), name


def _task_workers() -> list[int]:
    """Ray worker processes of this test process running a unit (their title names the task)."""
    found = []
    for pid in descendants([os.getpid()]):
        try:
            title = Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace")
        except OSError:
            continue
        if title.startswith("ray::_ray_unit"):
            found.append(pid)
    return found


def test_worker_killed_mid_task_is_retried_and_resume(
    local: Path, local_ray, tmp_path: Path
) -> None:
    """SIGKILL of the worker running a unit: Ray reruns the unit, and the output is complete,
    without a doubled row, and the same as the local run; a resumed run is the same too."""
    killed: list[int] = []

    def killer() -> None:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not killed:
            for pid in _task_workers():
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
                break
            time.sleep(0.05)

    thread = threading.Thread(target=killer, daemon=True)
    thread.start()
    out = tmp_path / "killed"
    assert main([*TINY, "--backend", "ray", "--workers", "2", "--out", str(out)]) == 0
    thread.join()
    assert killed, "no Ray worker was seen running a unit"
    same_output(local, out)
    keys = [
        (r["policy"], r["scenario"], r["seed"])
        for r in map(json.loads, (out / "episodes.jsonl").read_text().splitlines())
    ]
    assert len(keys) == len(set(keys)) == 16
    # resume: keep 5 of the 16 rows as an interrupted run's partial file, drop the rest
    kept = (out / "episodes.jsonl").read_text().splitlines()[:5]
    (out / "episodes.jsonl").unlink()
    (out / "episodes.partial.jsonl").write_text("\n".join(kept) + "\n")
    assert main([*TINY, "--backend", "ray", "--workers", "2", "--out", str(out)]) == 0
    same_output(local, out)
    timing = json.loads((out / "summary.json").read_text())["run"]["timing"]
    assert timing["resumed"] == 5 and timing["run_episodes"] == 11


def test_two_node_cluster(local: Path, tmp_path: Path) -> None:
    """A head and a worker node (1 CPU each) on this machine: units run on both nodes."""
    from ray.cluster_utils import Cluster

    if ray.is_initialized():
        ray.shutdown()
    cluster = Cluster(
        initialize_head=True,
        head_node_args={"num_cpus": 1, "include_dashboard": False},
    )
    try:
        cluster.add_node(num_cpus=1)
        cluster.wait_for_nodes()
        out = tmp_path / "cluster"
        argv = [*TINY, "--backend", "ray", "--address", cluster.address, "--out", str(out)]
        assert main(argv) == 0
        same_output(local, out)
        timing = json.loads((out / "summary.json").read_text())["run"]["timing"]
        assert timing["nodes"] == 2
        from train.cluster import ray_session

        with ray_session(1) as local_instance:  # no address: its own instance beside the
            assert len(local_instance.nodes()) == 1  # cluster (ray.init alone would join it)
            assert local_instance.cluster_resources()["CPU"] == 1
    finally:
        cluster.shutdown()
