"""``cliffbot sweep FILE``: a grid of training runs, each a ``cliffbot train`` in its own process,
on a local pool or as Ray tasks (one CPU each, torch on one thread), then optionally a benchmark
of the trained policies pooled by route.

A sweep file (YAML, read like every config; ``train/sweeps/`` has examples)::

    routes: [ppo, mappo]            # --algo of each run
    seeds: [0, 1, 2, 3, 4]          # or a count: 5 -> 0..4
    env: CliffDescent-v0            # optional (default CliffDescent-v0)
    scenarios: [default]            # optional: presets or YAML files (relative to this file)
    timesteps: 300000               # budget of every run, in team steps
    hparams: {n_steps: 512}         # optional: overrides for every run
    grid: {ent_coef: [0.0, 0.01]}   # optional: one run per combination
    train: {eval_freq: 25000, eval_episodes: 20, save_freq: 50000, n_envs: 1}  # optional
    evaluate:                       # optional: the benchmark once every run is done
      suite: standard               # or scenarios: [...]
      episodes: 20
      policies: [behavior, random, velocity-sync]   # besides the trained ones

Run ``<route>[_<scenario>][_<key>-<value>...]_s<seed>`` trains into ``OUT/<run name>/`` (the
folder ``cliffbot train --out`` writes), its output in ``OUT/logs/<run name>.log``. A rerun
skips finished runs, resumes interrupted ones from their latest checkpoint (``cliffbot train
--resume``; a raised budget trains on), and restarts runs that died before their first
checkpoint. A failed run is reported with its log's last line; the others go on.
``OUT/sweep.json`` lists every run with its status and final metrics.
"""

from __future__ import annotations

import argparse
import contextlib
import itertools
import json
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from train.config import ROUTES, ConfigError, check_hyperparams, read_yaml, suggest
from train.lifetime import child_env, interrupt_once

PROG = "cliffbot sweep"
REPO = Path(__file__).resolve().parents[1]
KEYS = ("routes", "seeds", "env", "scenarios", "timesteps", "hparams", "grid", "train", "evaluate")
TRAIN_KEYS = ("n_envs", "eval_freq", "eval_episodes", "eval_seed", "save_freq")
EVAL_KEYS = ("suite", "scenarios", "episodes", "seed", "policies", "video")
DEFAULT_ENV = "CliffDescent-v0"


@dataclass(frozen=True)
class Run:
    """One training run of a sweep."""

    name: str
    route: str
    seed: int
    env: str
    scenario: str | None
    timesteps: int
    hparams: dict[str, Any] = field(default_factory=dict)
    train: dict[str, int] = field(default_factory=dict)
    group: str = ""  # the runs pooled in the benchmark share it (everything but the seed)

    def argv(self, folder: Path) -> list[str]:
        """``cliffbot train`` arguments: resume the folder if it has a checkpoint, else start."""
        from train.checkpoints import checkpoints

        if folder.is_dir() and checkpoints(folder):
            return ["--resume", str(folder), "-n", str(self.timesteps), "--threads", "1"]
        args = ["--algo", self.route, "--env", self.env, "--seed", str(self.seed)]
        args += ["-n", str(self.timesteps), "--threads", "1", "--out", str(folder)]
        if self.scenario:
            args += ["--scenario", self.scenario]
        if self.hparams:
            args += ["--hparams", *(f"{k}={json.dumps(v)}" for k, v in self.hparams.items())]
        for key, value in self.train.items():
            args += ["--" + key.replace("_", "-"), str(value)]
        return args


# ----------------------------------------------------------------------------- the file
def _list(value: Any, what: str, where: str) -> list[Any]:
    if isinstance(value, (str, int)) and not isinstance(value, bool):
        return [value]
    if not isinstance(value, list) or not value:
        raise ConfigError(f"{where}: {what} must be a value or a non-empty list, got {value!r}")
    return value


def _count(value: Any, what: str, where: str, low: int = 0) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ConfigError(f"{where}: {what} must be a whole number >= {low}, got {value!r}")
    return value


def _slug(value: Any) -> str:
    text = json.dumps(value) if not isinstance(value, str) else value
    return "".join(c if c.isalnum() or c in "._-" else "-" for c in text).strip("-") or "x"


def load_sweep(path: str | Path) -> tuple[list[Run], dict[str, Any] | None]:
    """The runs of a sweep file and its ``evaluate`` section, validated (one-line errors)."""
    from cliffbot_env.scenario import make_scenario
    from train.envs import check_env_id

    p = Path(path)
    data = read_yaml(p, "sweep file")
    where = str(p)
    if not isinstance(data, Mapping):
        raise ConfigError(f"sweep file {where!r} must hold a mapping (routes: ..., seeds: ...)")
    for key in data:
        if key not in KEYS:
            raise ConfigError(f"{where}: unknown key {key!r}{suggest(str(key), KEYS)}")
    for key in ("routes", "seeds", "timesteps"):
        if key not in data:
            raise ConfigError(f"{where}: {key!r} is missing")
    routes = _list(data["routes"], "routes", where)
    for r in routes:
        if r not in ROUTES:
            raise ConfigError(f"{where}: unknown route {r!r}{suggest(str(r), ROUTES)}")
    seeds_in = data["seeds"]
    if isinstance(seeds_in, int) and not isinstance(seeds_in, bool):
        seeds = list(range(_count(seeds_in, "seeds", where, low=1)))
    else:
        seeds = [_count(s, "a seed", where) for s in _list(seeds_in, "seeds", where)]
    if len(set(seeds)) != len(seeds):
        raise ConfigError(f"{where}: a seed is listed twice")
    timesteps = _count(data["timesteps"], "timesteps", where, low=1)
    env = check_env_id(str(data.get("env", DEFAULT_ENV)))
    scenarios: list[str | None] = [None]
    if data.get("scenarios") is not None:
        scenarios = []
        for s in _list(data["scenarios"], "scenarios", where):
            s = str(s)
            if s.endswith((".yaml", ".yml")) and not Path(s).is_absolute():
                s = str((p.parent / s).resolve())
            make_scenario(s)  # ScenarioError, one line, for an unknown preset or a bad file
            scenarios.append(s)
    hparams = data.get("hparams") or {}
    grid = data.get("grid") or {}
    train = data.get("train") or {}
    for name, section in (("hparams", hparams), ("grid", grid), ("train", train)):
        if not isinstance(section, Mapping):
            raise ConfigError(f"{where}: {name} must be a mapping")
    for key, value in train.items():
        if key not in TRAIN_KEYS:
            raise ConfigError(f"{where}: train: unknown key {key!r}{suggest(str(key), TRAIN_KEYS)}")
        _count(value, f"train: {key}", where, low=1 if key == "n_envs" else 0)
    axes = [(k, _list(v, f"grid: {k}", where)) for k, v in grid.items()]
    runs = []
    for route, scenario, combo, seed in itertools.product(
        routes, scenarios, itertools.product(*(v for _, v in axes)), seeds
    ):
        hp = {**hparams, **{k: v for (k, _), v in zip(axes, combo)}}
        check_hyperparams(hp, route, f"{where}: hparams/grid")
        parts = [route]
        if scenario is not None and len(scenarios) > 1:
            parts.append(_slug(Path(scenario).stem if scenario.endswith("ml") else scenario))
        parts += [f"{k}-{_slug(v)}" for (k, vals), v in zip(axes, combo) if len(vals) > 1]
        group = "_".join(parts)
        runs.append(
            Run(f"{group}_s{seed}", route, seed, env, scenario, timesteps, hp, dict(train), group)
        )
    evaluate = data.get("evaluate")
    if evaluate is not None:
        if not isinstance(evaluate, Mapping):
            raise ConfigError(f"{where}: evaluate must be a mapping ({', '.join(EVAL_KEYS)})")
        for key in evaluate:
            if key not in EVAL_KEYS:
                raise ConfigError(
                    f"{where}: evaluate: unknown key {key!r}{suggest(str(key), EVAL_KEYS)}"
                )
        evaluate = dict(evaluate)
    return runs, evaluate


# ----------------------------------------------------------------------------- one run
def _summary(folder: Path) -> dict[str, Any] | None:
    try:
        return json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return None


def is_finished(run: Run, folder: Path) -> bool:
    """Whether the run's folder holds a final policy trained to the run's budget."""
    summary = _summary(folder)
    return (
        summary is not None
        and summary.get("team_steps", 0) >= run.timesteps
        and (folder / "final").is_dir()
    )


def last_line(path: Path) -> str:
    """The last non-empty line of a log (at most 200 characters), or ``""``."""
    try:
        with path.open("rb") as fh:
            fh.seek(max(0, fh.seek(0, os.SEEK_END) - 8192))
            lines = [x for x in fh.read().decode(errors="replace").splitlines() if x.strip()]
    except OSError:
        return ""
    return lines[-1].strip()[:200] if lines else ""


def train_one(run: Run, out: str) -> dict[str, Any]:
    """Train (or resume, or skip) one run in a ``cliffbot train`` subprocess; its result.

    Runs where the sweep's tasks run: in a local pool's thread or in a Ray worker. The child is
    told to end with this process (:mod:`train.lifetime`); Ctrl-C here stops it cleanly.
    """
    root = Path(out)
    folder = root / run.name
    if is_finished(run, folder):
        return result(run, folder, "skipped")
    from train.checkpoints import checkpoints

    if (folder / "config.yaml").is_file() and not checkpoints(folder):
        shutil.rmtree(folder)  # a run that died before its first checkpoint: start again
    log = root / "logs" / f"{run.name}.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    env = child_env()
    env.update(OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", SDL_VIDEODRIVER="dummy")
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    with log.open("a") as fh:
        proc = subprocess.Popen(
            [sys.executable, "-m", "train", *run.argv(folder), "-v", "1"],
            stdout=fh,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            env=env,
        )
        _CHILDREN.add(proc)
        try:
            code = proc.wait()
        except BaseException:
            stop(proc)
            raise
        finally:
            _CHILDREN.discard(proc)
    if code == 0 and is_finished(run, folder):
        return result(run, folder, "done", code)
    return result(run, folder, "failed", code, last_line(log))


_CHILDREN: set[subprocess.Popen] = set()  # training processes started here, still running


def stop(proc: subprocess.Popen) -> None:
    """SIGTERM a training process (it saves a checkpoint and exits); wait up to a minute."""
    if proc.poll() is None:
        proc.terminate()
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(timeout=60)


def result(
    run: Run, folder: Path, status: str, code: int | None = None, error: str = ""
) -> dict[str, Any]:
    """A run's line in ``sweep.json``."""
    summary = _summary(folder) or {}
    final = summary.get("final_eval") or {}
    return {
        "name": run.name,
        "route": run.route,
        "seed": run.seed,
        "group": run.group,
        "status": status,
        "returncode": code,
        "error": error,
        "folder": str(folder),
        "team_steps": summary.get("team_steps"),
        "train_time_s": summary.get("train_time_s"),
        "success_rate": final.get("success_rate"),
        "return_mean": final.get("return_mean"),
        "final_error_m_mean": final.get("final_error_m_mean"),
        "best": summary.get("best"),
        "run": asdict(run),
    }


def progress_of(folder: Path) -> tuple[int, float | None]:
    """Team steps reached and the best evaluated success rate so far, from the run folder."""
    try:
        lines = (folder / "evaluations.jsonl").read_text().splitlines()
        evals = [json.loads(x) for x in lines if x.strip()]
    except (OSError, ValueError):
        evals = []
    steps = max((e["team_steps"] for e in evals), default=0)
    for ckpt in (folder / "checkpoints").glob("step_*"):
        with contextlib.suppress(ValueError):
            steps = max(steps, int(ckpt.name[5:]))
    best = max((e["success_rate"] for e in evals), default=None)
    return steps, best


# ----------------------------------------------------------------------------- backends
class _Local:
    """Runs in a local pool: ``max_parallel`` threads, each waiting on one training process."""

    def __init__(self, max_parallel: int) -> None:
        self.pool = ThreadPoolExecutor(max_workers=max_parallel)

    def submit(self, run: Run, out: str) -> Future:
        return self.pool.submit(train_one, run, out)

    def close(self) -> None:
        self.pool.shutdown(wait=False, cancel_futures=True)
        for proc in list(_CHILDREN):  # interrupted: stop the runs (each saves a checkpoint)
            stop(proc)
        self.pool.shutdown(wait=True)


class _Ray:
    """Runs as Ray tasks (1 CPU each); a task whose worker dies is run again (and resumes)."""

    def __init__(self, ray: Any) -> None:
        self.ray = ray
        self.task = ray.remote(num_cpus=1, max_retries=2)(train_one)
        self.refs: list[Any] = []

    def submit(self, run: Run, out: str) -> Future:
        ref = self.task.remote(run, out)
        self.refs.append(ref)
        return ref.future()

    def close(self) -> None:
        for ref in self.refs:
            with contextlib.suppress(Exception):
                self.ray.cancel(ref)


@contextlib.contextmanager
def _backend(name: str, max_parallel: int, address: str | None) -> Iterator[Any]:
    if name == "local":
        pool = _Local(max_parallel)
        try:
            yield pool
        finally:
            pool.close()
        return
    from train.cluster import ray_session

    with ray_session(max_parallel, address) as ray:
        pool = _Ray(ray)
        try:
            yield pool
        finally:
            pool.close()


# ----------------------------------------------------------------------------- the sweep
def table(runs: Sequence[Run], state: Mapping[str, str], out: Path) -> str:
    """The progress table: counts by status, then one line per run that is not waiting."""
    counts = {s: sum(1 for r in runs if state[r.name] == s) for s in STATUSES}
    head = " | ".join(f"{s} {n}" for s, n in counts.items())
    lines = [f"{PROG}: {head}"]
    best_all: float | None = None
    for r in runs:
        steps, best = progress_of(out / r.name)
        if best is not None:
            best_all = best if best_all is None else max(best_all, best)
        if state[r.name] != "waiting":
            shown = "-" if best is None else f"{100 * best:.0f}%"
            lines.append(
                f"  {r.name:<40s} {state[r.name]:<8s} {steps:>10,} / {r.timesteps:,} team steps"
                f"  best success {shown}"
            )
    lines.append(f"  best success so far: {'-' if best_all is None else f'{100 * best_all:.0f}%'}")
    return "\n".join(lines)


STATUSES = ("waiting", "running", "done", "skipped", "failed")


def run_sweep(
    runs: Sequence[Run],
    out: Path,
    backend: str = "local",
    max_parallel: int | None = None,
    address: str | None = None,
    every_s: float = 10.0,
    say: Callable[[str], None] = print,
) -> list[dict[str, Any]]:
    """Train every run (at most ``max_parallel`` at once); their results, in the runs' order."""
    out.mkdir(parents=True, exist_ok=True)
    limit = max_parallel or (os.cpu_count() or 1)
    state = {r.name: "waiting" for r in runs}
    results: dict[str, dict[str, Any]] = {}
    queue = list(runs)
    with _backend(backend, limit, address) as pool:
        running: dict[Future, Run] = {}
        shown = 0.0
        while queue or running:
            while queue and len(running) < limit:
                run = queue.pop(0)
                running[pool.submit(run, str(out))] = run
                state[run.name] = "running"
            done, _ = wait(list(running), timeout=1.0, return_when=FIRST_COMPLETED)
            for f in done:
                run = running.pop(f)
                try:
                    results[run.name] = f.result()
                except Exception as e:  # the task itself failed (not the training run)
                    msg = " ".join(str(e).split())[:200]
                    results[run.name] = result(run, out / run.name, "failed", None, msg)
                state[run.name] = results[run.name]["status"]
                if state[run.name] == "failed":
                    say(f"{PROG}: {run.name} failed: {results[run.name]['error']}")
            if done or time.monotonic() - shown > every_s:
                say(table(runs, state, out))
                shown = time.monotonic()
    return [results[r.name] for r in runs]


def pooled_policies(results: Sequence[dict[str, Any]]) -> list[str]:
    """``route:RUN1,RUN2,...`` per group of finished runs (training seeds pooled)."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for r in results:
        if r["status"] in ("done", "skipped"):
            groups.setdefault(r["group"], []).append(r)
    return [f"{rs[0]['route']}:{','.join(r['folder'] for r in rs)}" for rs in groups.values()]


def evaluation_argv(evaluate: Mapping[str, Any], policies: Sequence[str], out: Path) -> list[str]:
    """The ``cliffbot eval`` arguments of a sweep's ``evaluate`` section."""
    extra = [str(p) for p in _list(evaluate.get("policies", ["behavior"]), "policies", "evaluate")]
    argv = ["--policies", *extra, *policies, "--out", str(out / "eval"), "--no-progress"]
    if "suite" in evaluate:
        argv += ["--suite", str(evaluate["suite"])]
    if "scenarios" in evaluate:
        argv += ["--scenarios", *map(str, _list(evaluate["scenarios"], "scenarios", "evaluate"))]
    for key in ("episodes", "seed", "video"):
        if key in evaluate:
            argv += [f"--{key}", str(evaluate[key])]
    return argv


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``cliffbot sweep``."""
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Train a grid of runs (a YAML sweep file) locally or on a Ray cluster.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Examples: train/sweeps/*.yaml. The file's format: python -m pydoc train.sweep",
    )
    p.add_argument("file", help="the sweep file (YAML)")
    p.add_argument("--out", default="runs/sweep", help="the sweep's folder (default runs/sweep)")
    p.add_argument(
        "--backend", choices=("local", "ray"), default="local",
        help="local: a pool of training processes; ray: one Ray task per run",
    )  # fmt: skip
    p.add_argument("--address", metavar="ADDR", help="with --backend ray: a running cluster")
    p.add_argument(
        "--max-parallel", type=int, metavar="N", help="runs at once (default: CPUs here)"
    )
    p.add_argument("--no-eval", action="store_true", help="skip the file's evaluate section")
    return p


def main(
    argv: Sequence[str] | None = None,
    evaluate: Callable[[list[str]], int] | None = None,
) -> int:
    """Entry point of ``cliffbot sweep``; ``evaluate`` runs the benchmark (``cliffbot eval``'s
    ``main``, passed in by the command so that ``train`` never imports ``eval``).

    Exit status 0 when every run finished, 1 when one failed, 130 when interrupted.
    """
    args = build_parser().parse_args(list(sys.argv[1:] if argv is None else argv))
    if args.max_parallel is not None and args.max_parallel < 1:
        raise ConfigError(f"--max-parallel must be at least 1, got {args.max_parallel}")
    if args.address and args.backend != "ray":
        raise ConfigError("--address needs --backend ray")
    if args.backend == "ray":
        from train.cluster import require_ray

        require_ray()
    runs, eval_section = load_sweep(args.file)
    out = Path(args.out)
    t0 = time.perf_counter()
    try:
        with interrupt_once():
            results = run_sweep(runs, out, args.backend, args.max_parallel, args.address)
    except KeyboardInterrupt:
        print(
            f"{PROG}: interrupted; the same command resumes (finished runs are skipped)",
            file=sys.stderr,
        )
        return 130
    report: dict[str, Any] = {
        "file": str(Path(args.file).resolve()),
        "backend": args.backend,
        "max_parallel": args.max_parallel,
        "wall_s": round(time.perf_counter() - t0, 2),
        "runs": results,
        "evaluation": None,
    }
    failed = [r for r in results if r["status"] == "failed"]
    if eval_section is not None and not args.no_eval:
        if failed:
            print(f"{PROG}: {len(failed)} run(s) failed: no evaluation", file=sys.stderr)
        elif evaluate is None:
            print(f"{PROG}: the evaluation runs through `cliffbot sweep`", file=sys.stderr)
        else:
            eval_argv = evaluation_argv(eval_section, pooled_policies(results), out)
            code = evaluate(eval_argv)
            report["evaluation"] = {"argv": eval_argv, "returncode": code, "out": str(out / "eval")}
    (out / "sweep.json").write_text(json.dumps(report, indent=1) + "\n")
    done = sum(1 for r in results if r["status"] in ("done", "skipped"))
    print(f"{PROG}: {done} of {len(results)} runs finished; {out / 'sweep.json'}")
    return 1 if failed else 0


if __name__ == "__main__":
    try:
        raise SystemExit(main())
    except ValueError as e:  # ConfigError, ScenarioError: one line
        print(f"{PROG}: error: {e}", file=sys.stderr)
        raise SystemExit(2) from None
