"""The episode runner of the benchmark, behind a small executor interface.

Work is cut into :class:`Unit` s: one policy member, one scenario and a fixed block of seeds
(:data:`BLOCK` of them). A unit steps its episodes together and asks the policy for the whole
batch's actions at once (a learned policy's forward pass costs about as much for ten rows as for
one). The cut depends only on the benchmark's configuration, never on the number of workers or
on what a resumed run already has, so every episode comes out bit-identical however it is run:
torch's matrix kernels can round differently for another batch size, and this keeps the batch
of every episode fixed.

Each finished episode is handed to a callback as an :class:`Episode` (its ``episodes.jsonl``
row, its trajectory when its seed is recorded, its step count). An :class:`Executor` runs units
and streams their episodes back: :class:`InProcess` runs them here, :class:`LocalPool` in a
process pool (forkserver, spawn where there is none), :class:`RayPool` as Ray tasks on a
local Ray instance or a cluster. The metrics never see which one ran.
"""

from __future__ import annotations

import dataclasses
import math
import multiprocessing as mp
import os
import queue
import re
import signal
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from cliffbot_env.envs import CliffDescentEnv
from cliffbot_env.radio import RadioConfig
from cliffbot_env.runner import EpisodeResult, run_episodes
from cliffbot_env.scenario import Scenario
from cliffbot_env.sim import CONTROL_DT
from eval.policies import make_policy
from train.lifetime import exit_with_parent

BLOCK = 10  # seeds per unit: part of the configuration (results depend on the batch)
VIDEO_EVERY = 4  # a video frame every n-th control step ...
VIDEO_FPS = 10  # ... played at 10 fps: four times real time
VIDEO_MAP = (300, 480)  # the renderer's largest map area (px); frames are about 512 x 480

#: the keys of one ``episodes.jsonl`` row, in order
ROW_KEYS = (
    "policy", "scenario", "seed", "success", "failure_reason", "final_error_m", "final_error_pct",
    "max_deviation_m", "time_s", "return", "peak_tension_ratio", "slack_time_s", "anchor_slip_m",
    "tether_catches", "catches_freed", "winch_energy_j", "winch_braking_energy_j",
)  # fmt: skip


@dataclass(frozen=True)
class Unit:
    """One block of episodes: a policy member on a scenario for some seeds.

    Attributes:
        policy: the member spec (the rows' ``policy``).
        scenario: the scenario's label (the rows' ``scenario``).
        spec: the resolved scenario (the a priori one; each reset samples from it).
        seeds: the episodes' reset seeds.
        record: seeds whose per-step trajectory is returned.
        video: seeds rendered to ``video_dir``.
        video_dir: where the GIFs go.
        video_names: file name (no folder) per video seed.
        decentralised: run through the PettingZoo env, each robot on its own observation
            (:class:`eval.radio.FlatTeam`); else the central team on ``CliffDescent-v0``.
        radio: with ``decentralised``, the radio of every episode (``None``: the scenario's).
    """

    policy: str
    scenario: str
    spec: Scenario
    seeds: tuple[int, ...]
    record: tuple[int, ...] = ()
    video: tuple[int, ...] = ()
    video_dir: str | None = None
    video_names: tuple[str, ...] = ()
    cost: float = field(default=1.0, compare=False)
    decentralised: bool = False
    radio: RadioConfig | None = None


@dataclass
class Episode:
    """One finished episode: its row, its trajectory (or ``None``), its steps, its video."""

    row: dict[str, Any]
    trajectory: dict[str, Any] | None
    steps: int
    video: str | None = None


def _float(x: Any) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def episode_row(
    policy: str, scenario: str, seed: int, ret: float, info: dict, truncated: bool
) -> dict:
    """The ``episodes.jsonl`` row from the final ``info`` (ground truth) and the return.

    A time-out (truncated, not successful) is reported as failure reason ``"timeout"``; the env
    itself gives ``None`` there.
    """
    success = bool(info["is_success"])
    reason = info["failure_reason"] or (None if success or not truncated else "timeout")
    row = {
        "policy": policy,
        "scenario": scenario,
        "seed": int(seed),
        "success": success,
        "failure_reason": reason,
        "final_error_m": _float(info["final_error_m"]),
        "final_error_pct": _float(info["final_error_pct"]),
        "max_deviation_m": _float(info["max_deviation_m"]),
        "time_s": round(float(info["time_s"]), 6),
        "return": _float(ret),
        "peak_tension_ratio": _float(info["peak_tension_ratio"]),
        "slack_time_s": round(float(info["slack_time_s"]), 6),
        "anchor_slip_m": _float(info["anchor_slip_m"]),
        "tether_catches": int(info["tether_catches"]),
        "catches_freed": int(info["catches_freed"]),
        "winch_energy_j": _float(info["winch_energy_j"]),
        "winch_braking_energy_j": _float(info["winch_braking_energy_j"]),
    }
    return {k: row[k] for k in ROW_KEYS}


def _r(x: float) -> float:
    return round(float(x), 4)


class _Track:
    """Per-step ground truth of one recorded episode (positions, tensions, anchors)."""

    def __init__(self, env: CliffDescentEnv, info: dict) -> None:
        s = env.scenario  # the concrete, sampled scenario of this episode
        self.geometry = {
            "width": s.width,
            "length": s.length,
            "anchor_x": s.anchor_x,
            "slope": [list(p) for p in s.slope],
            "start": list(s.start),
            "waypoints": [list(p) for p in s.waypoints],
            "rocks": [[list(v) for v in r.vertices] for r in s.rocks],
            "unsafe": [[list(v) for v in r.vertices] for r in s.unsafe],
            "f_max": s.tether.f_max,
            "dt": CONTROL_DT,
        }
        self.cols: dict[str, list] = {k: [] for k in ("x", "y", "t_l", "t_r", "anchors")}
        self.add(info)

    def add(self, info: dict) -> None:
        c = self.cols
        x, y = info["position"]
        c["x"].append(_r(x))
        c["y"].append(_r(y))
        tl, tr = info["tension_n"]
        c["t_l"].append(_r(tl))
        c["t_r"].append(_r(tr))
        c["anchors"].append([_r(v) for a in info["anchor_positions"] for v in a])

    def done(self, row: dict) -> dict:
        keys = ("policy", "scenario", "seed", "success", "failure_reason")
        return {**{k: row[k] for k in keys}, **self.geometry, **self.cols}


def run_unit(unit: Unit, emit: Callable[[Episode], None]) -> int:
    """Run the unit's episodes as one batch; ``emit`` each as it finishes. Returns their count."""
    if unit.decentralised:  # the PettingZoo env, each robot on its own observation
        from eval.radio import FlatTeam, make_team_policy

        policy = make_team_policy(unit.policy, unit.spec)

        def make_env() -> Any:
            return FlatTeam(unit.spec, unit.radio)
    else:
        policy = make_policy(unit.policy, unit.spec)

        def make_env() -> Any:
            return CliffDescentEnv(scenario=unit.spec)

    tracks: dict[int, _Track] = {}
    videos: dict[int, _Video] = {}

    def on_reset(slot: int, index: int, env: CliffDescentEnv, info: dict) -> None:
        seed = unit.seeds[index]
        if seed in unit.record:
            tracks[slot] = _Track(env, info)
        if seed in unit.video:
            videos[slot] = _Video(env)

    def on_step(slot: int, env: CliffDescentEnv, info: dict, steps: int, end: bool) -> None:
        if slot in tracks:
            tracks[slot].add(info)
        if slot in videos and (steps % VIDEO_EVERY == 0 or end):
            videos[slot].add()

    def on_end(ep: EpisodeResult, env: CliffDescentEnv) -> None:
        row = episode_row(unit.policy, unit.scenario, ep.seed, ep.ret, ep.info, ep.truncated)
        video = None
        if ep.slot in videos:
            name = unit.video_names[unit.video.index(ep.seed)]
            video = videos.pop(ep.slot).write(os.path.join(str(unit.video_dir), name))
        track = tracks.pop(ep.slot).done(row) if ep.slot in tracks else None
        emit(Episode(row, track, ep.steps, video))

    try:
        run_episodes(
            make_env,
            policy,
            unit.seeds,
            on_reset=on_reset,
            on_step=on_step,
            on_end=on_end,
        )
    finally:
        for v in videos.values():
            v.close()
    return len(unit.seeds)


class _Video:
    """Frames of one episode, drawn by a small renderer of its own (the env renders nothing).

    Drawing reads the simulation and never writes to it, so a recorded episode is the same
    episode as an unrecorded one.
    """

    def __init__(self, env: CliffDescentEnv) -> None:
        from cliffbot_env.render import Renderer

        self.env = env
        self.renderer = Renderer(
            env.base_scenario, "rgb_array", env.metadata, max_map_size=VIDEO_MAP
        )
        self.frames: list[np.ndarray] = []
        self.add()

    def add(self) -> None:
        self.frames.append(self.renderer.render(self.env.sim, self.env.task))

    def write(self, path: str) -> str:
        write_gif(path, self.frames, VIDEO_FPS)
        self.close()
        return path

    def close(self) -> None:
        self.renderer.close()
        self.frames = []


def write_gif(path: str, frames: Sequence[np.ndarray], fps: int) -> None:
    """A looping GIF with one palette for all frames, written atomically.

    One palette (fast octree, taken from the first and last frames side by side; the first
    frame's legend holds the whole tension colour scale) and no dithering: about ten times
    faster than imageio's per-frame quantisation and a fifth of the size, for flat-colour
    drawings.
    """
    from PIL import Image

    folder = os.path.dirname(path)
    if folder:
        os.makedirs(folder, exist_ok=True)
    sample = Image.fromarray(np.concatenate([frames[0], frames[-1]], axis=0))
    palette = sample.quantize(colors=255, method=Image.Quantize.FASTOCTREE)
    images = [
        Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE) for f in frames
    ]
    tmp = os.path.join(folder, f".{os.path.basename(path)}.tmp")
    images[0].save(
        tmp, format="GIF", save_all=True, append_images=images[1:], duration=1000 // fps, loop=0
    )
    os.replace(tmp, path)


# ----------------------------------------------------------------------------- executors
class Executor(Protocol):
    """Runs units and streams each finished episode to ``on_episode`` (in the caller's thread)."""

    workers: int

    def run(self, units: Sequence[Unit], on_episode: Callable[[Episode], None]) -> None:
        """Run every unit; return when all are done. ``KeyboardInterrupt`` stops early."""


class InProcess:
    """Run units one after the other in this process (small jobs, tests, debugging)."""

    workers = 1

    def run(self, units: Sequence[Unit], on_episode: Callable[[Episode], None]) -> None:
        for unit in units:
            run_unit(unit, on_episode)


_QUEUE: Any = None  # the worker's end of the episode stream


def _worker_init(q: Any) -> None:
    global _QUEUE
    _QUEUE = q
    exit_with_parent()  # a killed ``cliffbot eval`` leaves no worker behind
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C and stops us
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")


def _worker_run(unit: Unit) -> int:
    return run_unit(unit, _QUEUE.put)


def mp_context() -> Any:
    """forkserver where the platform has it (a clean, fast-forking parent), else spawn."""
    methods = mp.get_all_start_methods()
    return mp.get_context("forkserver" if "forkserver" in methods else "spawn")


class LocalPool:
    """Units in a local process pool; episodes come back through a queue as they finish.

    Args:
        workers: processes (at most one per unit is started).
    """

    def __init__(self, workers: int) -> None:
        self.workers = workers

    def run(self, units: Sequence[Unit], on_episode: Callable[[Episode], None]) -> None:
        ctx = mp_context()
        if ctx.get_start_method() == "forkserver":
            ctx.set_forkserver_preload(["eval.episodes"])
        q = ctx.Queue()
        expected = sum(len(u.seeds) for u in units)
        received = 0
        pool = ProcessPoolExecutor(
            max_workers=min(self.workers, len(units)),
            mp_context=ctx,
            initializer=_worker_init,
            initargs=(q,),
        )
        try:
            pending: set[Future] = {pool.submit(_worker_run, u) for u in units}
            while pending:
                try:
                    on_episode(q.get(timeout=0.05))
                    received += 1
                    continue
                except queue.Empty:
                    pass
                done, pending = wait(pending, timeout=0, return_when=FIRST_COMPLETED)
                for f in done:
                    f.result()  # a worker's exception surfaces here
            received += _drain(q, on_episode, expected - received)
            if received < expected:
                raise RuntimeError(f"lost {expected - received} episodes from the workers")
        except BaseException:
            _drain(q, on_episode, expected - received, block=False)
            _stop(pool)
            raise
        pool.shutdown(wait=True)
        q.close()


def _drain(q: Any, on_episode: Callable[[Episode], None], left: int, block: bool = True) -> int:
    """Hand on up to ``left`` queued episodes (waiting up to 10 s if ``block``); their count."""
    deadline = time.monotonic() + (10.0 if block else 0.0)
    got = 0
    while got < left:
        try:
            item = q.get(timeout=0.05) if block else q.get_nowait()
        except queue.Empty:
            if time.monotonic() > deadline:
                break
            continue
        except (OSError, ValueError, EOFError):
            break
        on_episode(item)
        got += 1
    return got


def _processes(pool: ProcessPoolExecutor) -> Iterable[Any]:
    return list((getattr(pool, "_processes", None) or {}).values())


def _stop(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and end this pool's own worker processes (by their ids)."""
    procs = _processes(pool)
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(timeout=2.0)


def _ray_unit(unit: Unit) -> tuple[list[Episode], dict[str, bytes], str]:
    """A unit in a Ray worker: its episodes, its GIFs' bytes (by file name), the node's id.

    The GIFs are drawn into a temporary folder of the worker's node and sent back, so that
    they land in the output folder of the machine that runs ``cliffbot eval``.
    """
    import tempfile

    import ray

    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    episodes: list[Episode] = []
    with tempfile.TemporaryDirectory(prefix="cliffbot-video-") as tmp:
        run_unit(dataclasses.replace(unit, video_dir=tmp), episodes.append)
        gifs = {n: Path(tmp, n).read_bytes() for n in unit.video_names if Path(tmp, n).exists()}
    return episodes, gifs, ray.get_runtime_context().get_node_id()


class RayPool:
    """Units as Ray tasks (1 CPU each, spread over the nodes), on a local Ray instance with
    ``workers`` CPUs or on the cluster at ``address``.

    A unit's episodes come back together when its task ends (a block of :data:`BLOCK`). A task
    whose worker dies is run again by Ray (``retries`` times); its episodes are handed on
    once, from the run that finished, so none is lost or doubled. Ctrl-C cancels the tasks.

    Attributes:
        nodes: the ids of the Ray nodes that ran units (after :meth:`run`).
    """

    def __init__(self, workers: int, address: str | None = None, retries: int = 3) -> None:
        self.workers, self.address, self.retries = workers, address, retries
        self.nodes: set[str] = set()

    def run(self, units: Sequence[Unit], on_episode: Callable[[Episode], None]) -> None:
        from train.cluster import ray_session

        with ray_session(self.workers, self.address) as ray:
            task = ray.remote(num_cpus=1, max_retries=self.retries, scheduling_strategy="SPREAD")
            remote = task(_ray_unit)
            pending = {remote.remote(u): u for u in units}
            try:
                while pending:
                    done, _ = ray.wait(list(pending), num_returns=1, timeout=0.5)
                    for ref in done:
                        unit = pending.pop(ref)
                        episodes, gifs, node = ray.get(ref)
                        self.nodes.add(node)
                        for name, data in gifs.items():
                            _write_bytes(Path(str(unit.video_dir), name), data)
                        for ep in episodes:
                            if ep.video is not None:
                                ep.video = os.path.join(str(unit.video_dir), Path(ep.video).name)
                            on_episode(ep)
            except BaseException:
                for ref in pending:
                    ray.cancel(ref, force=True)
                raise


def _write_bytes(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


BACKENDS = ("auto", "local", "inline", "ray")


def make_executor(
    workers: int, units: Sequence[Unit], backend: str = "auto", address: str | None = None
) -> Executor:
    """The executor for ``backend``.

    ``inline``: :class:`InProcess`. ``local``: :class:`LocalPool` with ``workers`` processes
    (in-process for one worker). ``auto``: ``local``, except in-process for a small job (a
    pool's start-up, 1-5 s with torch, would cost more than it saves). ``ray``:
    :class:`RayPool` on the cluster at ``address``, or on a local Ray instance with ``workers``
    CPUs (however small the job).
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}")
    if backend == "ray":
        return RayPool(workers, address)
    if backend == "inline" or workers <= 1 or len(units) <= 1:
        return InProcess()
    if backend == "auto":
        steps = sum(len(u.seeds) * u.spec.max_steps * u.cost for u in units)
        if steps < 20_000:
            return InProcess()
    return LocalPool(workers)


def video_name(policy_slug: str, scenario_slug: str, seed: int) -> str:
    """The GIF file name of one episode."""
    return f"{policy_slug}__{scenario_slug}__seed{seed}.gif"


def slug(text: str) -> str:
    """A file-name-safe form of a policy or scenario label (``ppo:runs/a`` -> ``ppo-runs-a``)."""
    text = re.sub(r"\.ya?ml$", "", text)
    return re.sub(r"[^A-Za-z0-9._]+", "-", text).strip("-.")[:80] or "x"
