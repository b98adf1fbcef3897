"""``cliffbot eval``: benchmark policies against the behavior controller on paired episodes.

Examples::

    cliffbot eval                                   # the standard suite, shipped policies
    cliffbot eval --policies behavior random velocity-sync ppo:runs/ppo/run1 \\
        --scenarios default rock_field scenarios/heldout_mars_ledge.yaml --episodes 50
    cliffbot eval --policies behavior "ppo:runs/ppo/*_s*" --suite standard --out runs/eval/seeds
    cliffbot eval --radio clean latency_s=0.2 dropout=0.1 dropout=0.3 --scenarios train \
        --policies behavior "mappo:runs/mappo/*_s*" --out runs/eval/radio   # decentralised

(also ``python -m eval.benchmark ...``). Every policy meets the same episodes: episode ``i`` of
a scenario resets with seed ``--seed + i``. The same command writes the same ``episodes.jsonl``,
whatever ``--workers`` is. With ``--radio`` every policy runs decentralised through the
PettingZoo env, once per radio condition (:mod:`eval.radio`). Output folder ``--out``:

===========================  =================================================================
``run.json``                 the configuration (a different one in the same folder is refused)
``episodes.jsonl``           one row per episode (:data:`eval.episodes.ROW_KEYS`), sorted
``trajectories.jsonl``       per-step position, tensions, anchors of the recorded episodes
``summary.json``             the statistics (:func:`eval.summary.summarize`) and the timing
``report.md``                tables, plots (``plots/*.png``), links to videos (``videos/*.gif``)
``report.html``              the same as one HTML file with the plots inline (``eval.html``)
``*.partial.jsonl``          episodes finished so far; Ctrl-C keeps them and a rerun resumes
===========================  =================================================================
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import hashlib
import json
import os
import shlex
import signal
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from cliffbot_env import families
from cliffbot_env.scenario import Scenario, ScenarioError, make_scenario
from eval import plots, radio, report
from eval.episodes import BACKENDS, BLOCK, Episode, Unit, make_executor, slug, video_name
from eval.html import to_html
from eval.output import Output, append_to, atomic_write, dumps, read_jsonl, row_key
from eval.policies import PolicyGroup, parse_policies, step_cost
from eval.policies import usage as policy_usage
from eval.radio import DECENTRALISED, Condition
from eval.summary import repeated_warnings, summarize
from train.folder_lock import hold

PROG = "cliffbot eval"
REPO = Path(__file__).resolve().parents[1]
FORMAT = 1  # version of the output folder's layout

#: named scenario lists (``--suite``): randomised families only (:mod:`cliffbot_env.families`);
#: policies may train on ``train``, which no suite holds
SUITES: dict[str, tuple[str, ...]] = {
    "standard": (
        "nominal",  # where the controller is good: no loss expected
        "rock_corners",  # many rocks: lines catch on several corners
        "heavy_low_traction",  # heavy rappeller, light low-traction anchors near the edge
        "unseen_combo",  # Moon, wide, several breaks: combinations training never shows
    ),
    "full": (
        "nominal",
        "steep_heavy_noisy",
        "rock_corners",
        "heavy_low_traction",
        "degraded_angles",
        "unseen_combo",
    ),  # fmt: skip
}
#: seeds per scenario of each suite when ``--episodes`` is not given (standard with the default
#: policies: 135,323 env steps, 104 s on the 2-core machine, under the README job's 3 minutes)
SUITE_EPISODES = {"standard": 10, "full": 50}
DEFAULT_POLICIES = ("behavior", "behavior-paper", "random", "velocity-sync")
DEFAULT_EPISODES = 20
DEFAULT_SEED = 100_000  # far from training's evaluation seeds (10_000 + i), which pick best/


# ----------------------------------------------------------------------------- configuration
@contextlib.contextmanager
def _stop_on_signals():
    """SIGINT and SIGTERM stop the run alike: the handler raises ``KeyboardInterrupt``, and
    where a C callback swallowed it (pymunk frees its spaces through one), the next finished
    episode raises it again."""
    stop: list[int] = []

    def handler(signum: int, _frame: Any) -> None:
        stop.append(signum)
        raise KeyboardInterrupt

    old = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield stop
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)


def resolve_scenario(spec: str) -> Scenario:
    """A family name (:mod:`cliffbot_env.families`), a preset name or a YAML path (relative to
    the working folder, else to the repository)."""
    if spec in families.names():
        return families.family(spec)
    is_path = spec.endswith((".yaml", ".yml")) or os.sep in spec or "/" in spec
    if is_path and not os.path.isabs(spec) and not os.path.exists(spec):
        candidate = REPO / spec
        if candidate.exists():
            return make_scenario(str(candidate))
    return make_scenario(spec)


def scenario_digest(s: Scenario) -> str:
    """A short hash of every field of a scenario (a changed YAML is another configuration)."""
    text = json.dumps(dataclasses.asdict(s), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


#: the code that produces the episodes: a change there is another configuration
CODE_PACKAGES = ("cliffbot_env", "baselines")
CODE_MODULES = ("eval.episodes", "eval.policies", "eval.radio", "train.load", "train.adapter")


def code_digest() -> str:
    """A short hash of the source files that decide the episodes (simulator, policies, runner).

    Found without importing them; a package or module that is not there is left out.
    """
    import importlib.util

    files: list[Path] = []
    for name in CODE_PACKAGES:
        spec = importlib.util.find_spec(name)
        for folder in (spec.submodule_search_locations or []) if spec else []:
            files += sorted(Path(folder).rglob("*.py"))
    for name in CODE_MODULES:
        try:
            spec = importlib.util.find_spec(name)
        except ImportError:
            spec = None
        if spec is not None and spec.origin:
            files.append(Path(spec.origin))
    digest = hashlib.sha256()
    for f in files:
        digest.update(f.name.encode())
        digest.update(f.read_bytes())
    return digest.hexdigest()[:16]


def default_policies() -> list[str]:
    """The behavior controller (ours and the paper's), the two references, and every shipped
    pretrained policy.

    ``pretrained`` is always among them: a missing, empty or broken ``train/pretrained/`` (or no
    ``train`` package) fails in :func:`eval.policies.parse_policies` with one line, rather than
    a report that quietly lacks the learned policies.
    """
    return [*DEFAULT_POLICIES, "pretrained"]


def build_config(
    groups: Sequence[PolicyGroup],
    scenarios: Sequence[tuple[str, Scenario]],
    args: argparse.Namespace,
) -> dict[str, Any]:
    """What decides the results: two runs with the same config write the same episodes."""
    return {
        "format": FORMAT,
        "policies": [
            {"label": g.label, "members": list(g.members), "files": list(g.fingerprints)}
            for g in groups
        ],
        "scenarios": [{"label": label, "digest": scenario_digest(s)} for label, s in scenarios],
        "episodes": args.episodes,
        "seed": args.seed,
        "video": args.video,
        "trajectories": args.trajectories,
        "block": BLOCK,
        "code": code_digest(),
        **({"radio": [c.label for c in radio.parse_conditions(args.radio)]} if args.radio else {}),
    }


# ----------------------------------------------------------------------------- the run
def plan_units(
    groups: Sequence[PolicyGroup],
    scenarios: Sequence[tuple[str, Scenario]],
    args: argparse.Namespace,
    out: Output,
    conditions: Mapping[str, Condition] | None = None,
) -> list[Unit]:
    """Every unit of the benchmark, the expensive ones first (the cut never depends on workers).

    ``conditions``: the radio condition of each decentralised scenario label
    (:mod:`eval.radio`).
    """
    conditions = conditions or {}
    seeds = [args.seed + i for i in range(args.episodes)]
    record = tuple(seeds[: args.trajectories])
    video = tuple(seeds[: args.video])
    units = []
    for g in groups:
        for m, member in enumerate(g.members):
            for label, spec in scenarios:
                for b in range(0, len(seeds), BLOCK):
                    block = tuple(seeds[b : b + BLOCK])
                    vids = tuple(s for s in video if s in block) if m == 0 else ()
                    units.append(
                        Unit(
                            policy=member,
                            scenario=label,
                            spec=spec,
                            seeds=block,
                            record=tuple(s for s in record if s in block) if m == 0 else (),
                            video=vids,
                            video_dir=str(out.videos),
                            video_names=tuple(
                                video_name(slug(g.label), slug(label), s) for s in vids
                            ),
                            cost=step_cost(member) * spec.time_limit_s,
                            decentralised=label in conditions,
                            radio=conditions[label].radio if label in conditions else None,
                        )
                    )
    return sorted(units, key=lambda u: -u.cost * len(u.seeds))


def _needed(unit: Unit, rows: set, tracks: set, out: Output) -> bool:
    for s in unit.seeds:
        if (unit.policy, unit.scenario, s) not in rows:
            return True
    if any((unit.policy, unit.scenario, s) not in tracks for s in unit.record):
        return True
    return any(not (out.videos / n).exists() for n in unit.video_names)


def _progress(total: int, initial: int, enabled: bool) -> Any:
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(
        total=total, initial=initial, unit="ep", desc="episodes", dynamic_ncols=True,
        disable=None if enabled else True, smoothing=0.05,
    )  # fmt: skip


def _noisy(s: Scenario) -> bool:
    """Whether the sensors draw anything per reading (then every seed reads differently)."""
    return any(n.std > 0 or n.dropout > 0 or n.uniform[0] != n.uniform[1] for _, n in s.noise)


def distinct_episodes(spec: Scenario, seeds: Sequence[int]) -> int:
    """How many different episodes the seeds give a deterministic policy on ``spec``.

    Two seeds give the same episode when they draw the same concrete scenario and its sensors
    draw nothing per reading (no noise, no dropout); with such noise every seed is its own.
    """
    from cliffbot_env.envs import CliffDescentEnv

    env = CliffDescentEnv(scenario=spec)
    keys = set()
    for seed in seeds:
        env.reset(seed=seed)
        digest = scenario_digest(env.scenario)
        keys.add((digest, seed) if _noisy(env.scenario) else digest)
    env.close()
    return len(keys)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``cliffbot eval``."""
    from eval.cli import HelpFormatter

    p = argparse.ArgumentParser(
        prog=PROG,
        description="Benchmark policies against the behavior controller on paired episodes.",
        formatter_class=HelpFormatter,
        epilog=f"policies: {policy_usage()}\nsuites: "
        + ", ".join(f"{k} ({' '.join(v)})" for k, v in SUITES.items()),
    )
    p.add_argument(
        "--policies",
        nargs="+",
        metavar="SPEC",
        help="default: " + " ".join(DEFAULT_POLICIES) + " pretrained",
    )
    p.add_argument("--scenarios", nargs="+", metavar="NAME|YAML", help="presets or YAML files")
    p.add_argument(
        "--suite", choices=sorted(SUITES), help="a named scenario list (default: standard)"
    )
    p.add_argument(
        "--episodes", type=int, default=None,
        help=f"seeds per scenario (default: {DEFAULT_EPISODES}; a suite's own: "
        + ", ".join(f"{k} {v}" for k, v in SUITE_EPISODES.items()) + ")",
    )  # fmt: skip
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help="episode i resets with seed + i")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="local processes")
    p.add_argument("--out", default="runs/eval", help="output folder")
    p.add_argument("--video", type=int, default=1, metavar="K", help="GIFs per policy and scenario")
    p.add_argument(
        "--trajectories", type=int, default=3, metavar="K", help="seeds per scenario plotted"
    )
    p.add_argument(
        "--backend", choices=BACKENDS, default="auto",
        help="where episodes run: local processes, inline (this process), auto (inline if "
        "small), ray (Ray tasks: a local instance with --workers CPUs, or --address)",
    )  # fmt: skip
    p.add_argument(
        "--address", metavar="ADDR",
        help="with --backend ray: join the running Ray cluster at ADDR (host:port, or auto)",
    )  # fmt: skip
    p.add_argument(
        "--radio", nargs="+", metavar="COND",
        help="evaluate decentralised through the PettingZoo env, each robot on its own "
        "observation and the radio's team state, once per radio condition: clean, "
        "key=value,... (rate_hz, latency_s, dropout; e.g. latency_s=0.2,dropout=0.1) or "
        "scenario (the scenario's own radio); policies: " + ", ".join(DECENTRALISED)
        + " (default: the controllers, random and the multi-agent pretrained ones)",
    )  # fmt: skip
    p.add_argument("--no-plots", action="store_true", help="tables only: no PNGs")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--trust-pickle",
        action="store_true",
        help="allow policies saved in SB3's pickle formats (model.zip, vecnormalize.pkl), "
        "which can run code when loaded",
    )
    return p


def _check_args(args: argparse.Namespace) -> None:
    if args.episodes is None:  # a suite's own count (the default suite: DEFAULT_EPISODES)
        args.episodes = SUITE_EPISODES.get(args.suite, DEFAULT_EPISODES)
    if args.episodes < 1:
        raise ValueError(f"--episodes must be at least 1, got {args.episodes}")
    if args.workers < 1:
        raise ValueError(f"--workers must be at least 1, got {args.workers}")
    for flag in ("video", "trajectories"):
        if getattr(args, flag) < 0:
            raise ValueError(f"--{flag} must be 0 or more, got {getattr(args, flag)}")
    if args.seed < 0:
        raise ValueError(f"--seed must be 0 or more, got {args.seed}")
    if args.scenarios and args.suite:
        raise ValueError("give --scenarios or --suite, not both")
    if args.address and args.backend != "ray":
        raise ValueError("--address needs --backend ray")
    if args.backend == "ray":
        from train.cluster import require_ray

        require_ray()


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``cliffbot eval``; returns the exit status.

    Raises:
        ValueError: bad input (unknown policy, broken model file, occupied ``--out``), in one
            line; ``ScenarioError`` (a ``ValueError``) for an unknown scenario or key.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    _check_args(args)
    if args.trust_pickle:
        from train.modelfiles import TRUST_ENV

        os.environ[TRUST_ENV] = "1"  # inherited by the worker processes
    t0 = time.perf_counter()
    plan = _plan(args)
    command = " ".join([PROG, *(shlex.quote(a) for a in argv)])
    config = build_config(plan.groups, plan.scenarios, args)
    _lock = hold(args.out, "--out")  # one writer per folder, held until main returns
    out = Output(args.out)
    out.claim(config, command)

    rows = {row_key(r): r for r in read_jsonl([out.episodes, out.partial])}
    tracks = {row_key(t): t for t in read_jsonl([out.trajectories, out.partial_tracks])}
    conditions = {k: c for k, (c, _) in plan.radio_of.items()}
    units = plan_units(plan.groups, plan.scenarios, args, out, conditions)
    todo = [u for u in units if _needed(u, set(rows), set(tracks), out)]
    total = sum(len(u.seeds) for u in units)
    before = sum(1 for u in units for s in u.seeds if (u.policy, u.scenario, s) in rows)
    if todo:
        out.videos.mkdir(parents=True, exist_ok=True)
    executor = make_executor(args.workers, todo, args.backend, args.address)
    t_run = time.perf_counter()
    ran = _execute(
        executor, todo, out, rows, tracks, _progress(total, before, not args.no_progress)
    )
    if ran is None:
        kept = sum(1 for u in units for s in u.seeds if (u.policy, u.scenario, s) in rows)
        print(
            f"{PROG}: interrupted; {kept} of {total} episodes kept in {out.root}: "
            "run the same command again to resume",
            file=sys.stderr,
        )
        return 130
    wall = time.perf_counter() - t_run

    wanted = {(u.policy, u.scenario, s) for u in units for s in u.seeds}
    final_rows = [rows[k] for k in sorted(wanted)]
    recorded = {(u.policy, u.scenario, s) for u in units for s in u.record}
    final_tracks = [tracks[k] for k in sorted(recorded) if k in tracks]
    atomic_write(out.episodes, dumps(final_rows))
    atomic_write(out.trajectories, dumps(final_tracks))
    out.partial.unlink(missing_ok=True)
    out.partial_tracks.unlink(missing_ok=True)

    timing = {
        "wall_s": wall,
        "run_episodes": ran["episodes"],
        "run_steps": ran["steps"],
        "episodes_per_s": ran["episodes"] / wall if wall > 0 else 0.0,
        "steps_per_s": ran["steps"] / wall if wall > 0 else 0.0,
        "workers": executor.workers if todo else 0,
        "nodes": len(getattr(executor, "nodes", ())) or (1 if todo else 0),
        "resumed": before,
        "cpu_count": os.cpu_count(),
    }
    meta = {"command": command, "seed": args.seed, "episodes": args.episodes, "timing": timing}
    _write_report(plan, final_rows, final_tracks, out, args, meta, t0)
    print(
        f"\n{len(final_rows)} episodes; {ran['episodes']} run in {wall:.1f} s "
        f"({timing['episodes_per_s']:.2f} episodes/s); report: {out.report}"
    )
    return 0


@dataclasses.dataclass
class _Plan:
    """What a run evaluates: the policy groups and the scenarios (labels in report order);
    with ``--radio``, one scenario per base scenario and condition (``radio_of``: label ->
    (condition, scenario)) and the base scenarios' labels."""

    groups: list[PolicyGroup]
    labels: list[str]
    scenarios: list[tuple[str, Scenario]]
    conditions: list[Condition]
    radio_of: dict[str, tuple[Condition, Scenario]]
    base_labels: list[str]


def _plan(args: argparse.Namespace) -> _Plan:
    labels = list(args.scenarios or SUITES[args.suite or "standard"])
    if len(set(labels)) != len(labels):
        raise ValueError("a scenario is listed twice")
    scenarios = [(label, resolve_scenario(label)) for label in labels]
    if not args.radio:
        for label, spec in scenarios:
            if radio.has_radio_faults(spec):
                raise ValueError(
                    f"scenario {label!r} has radio faults, which the central team "
                    "(CliffDescent-v0) does not model: evaluate it decentralised with "
                    "--radio scenario"
                )
        groups = parse_policies(args.policies or default_policies())
        return _Plan(groups, labels, scenarios, [], {}, labels)
    conditions = radio.parse_conditions(args.radio)
    groups = parse_policies(args.policies or radio.default_policies())
    radio.check_policies(groups)
    radio_of = {radio.label(s, c): (c, spec) for s, spec in scenarios for c in conditions}
    scenarios = [(name, spec) for name, (_, spec) in radio_of.items()]
    return _Plan(groups, list(radio_of), scenarios, conditions, radio_of, labels)


def _execute(
    executor: Any,
    todo: list[Unit],
    out: Output,
    rows: dict[Any, dict],
    tracks: dict[Any, dict],
    bar: Any,
) -> dict[str, int] | None:
    """Run the units, appending each new episode to the partial files as it ends (``rows``
    and ``tracks`` updated); the episodes and steps run, or ``None`` if interrupted."""
    ran = {"episodes": 0, "steps": 0}
    with append_to(out.partial) as fh_rows, append_to(out.partial_tracks) as fh_tracks:

        def on_episode(ep: Episode) -> None:
            if stop:
                raise KeyboardInterrupt
            key = row_key(ep.row)
            if ep.trajectory is not None and key not in tracks:
                fh_tracks.write(json.dumps(ep.trajectory) + "\n")
                fh_tracks.flush()
                tracks[key] = ep.trajectory
            if key in rows:  # a rerun unit's episode that was already kept
                return
            fh_rows.write(json.dumps(ep.row) + "\n")
            fh_rows.flush()
            rows[key] = ep.row
            ran["episodes"] += 1
            ran["steps"] += ep.steps
            if bar is not None:
                bar.update(1)

        try:
            with _stop_on_signals() as stop:
                executor.run(todo, on_episode)
        except KeyboardInterrupt:
            return None
        finally:
            if bar is not None:
                bar.close()
    return ran


def _write_report(
    plan: _Plan,
    final_rows: list[dict[str, Any]],
    final_tracks: list[dict[str, Any]],
    out: Output,
    args: argparse.Namespace,
    meta: dict[str, Any],
    t0: float,
) -> None:
    """``summary.json``, ``report.md``, ``report.html`` and the plots; prints the table."""
    groups, labels = plan.groups, plan.labels
    seeds = [args.seed + i for i in range(args.episodes)]
    distinct = {
        label: len(seeds)
        if label in plan.radio_of and plan.radio_of[label][0].drops(s)
        else distinct_episodes(s, seeds)
        for label, s in plan.scenarios
    }
    summary = summarize(final_rows, groups, labels, seed=args.seed, distinct=distinct)
    sections = []
    if plan.conditions:
        text, numbers = radio.section(
            final_rows, groups, plan.base_labels, plan.conditions, args.seed, distinct
        )
        sections.append(("Per radio condition (decentralised)", text))
        summary["radio"] = numbers
    for line in repeated_warnings(summary):
        print(f"{PROG}: warning: {line}", file=sys.stderr)
    plot_files = (
        []
        if args.no_plots
        else _plots(final_rows, final_tracks, summary, groups, labels, out, args)
    )
    videos = [
        (g.label, label, s, f"videos/{video_name(slug(g.label), slug(label), s)}")
        for g in groups
        for label in labels
        for s in (args.seed + i for i in range(min(args.video, args.episodes)))
        if (out.videos / video_name(slug(g.label), slug(label), s)).exists()
    ]
    meta["timing"]["total_s"] = time.perf_counter() - t0
    text = report.markdown(summary, meta, plot_files, videos, sections)
    meta["timing"]["total_s"] = time.perf_counter() - t0
    atomic_write(out.summary, json.dumps({**summary, "run": meta}, indent=1) + "\n")
    atomic_write(out.report, text)
    atomic_write(out.root / "report.html", to_html(text, out.root))  # one file, images inline
    print(sections[0][1] if sections else report.aggregate_table(summary))


def _plots(
    rows: list[dict[str, Any]],
    tracks: list[dict[str, Any]],
    summary: dict[str, Any],
    groups: Sequence[PolicyGroup],
    labels: Sequence[str],
    out: Output,
    args: argparse.Namespace,
) -> list[tuple[str, str]]:
    """Write the PNGs; ``(title, path relative to the report)`` of each."""
    first_member = {g.members[0]: g.label for g in groups}
    shown = [
        dict(t, policy=first_member[t["policy"]]) for t in tracks if t["policy"] in first_member
    ]
    names = [g.label for g in groups]
    faint = [g.label for g in groups if g.kind == "random"]
    made = [
        ("Interval estimates", plots.intervals(summary, out.plots / "intervals.png")),
        (
            "Performance profiles",
            plots.profiles(rows, summary, out.plots / "profiles.png", args.seed),
        ),
        ("Final error per scenario", plots.strips(rows, summary, out.plots / "strips.png")),
        (
            "Trajectories over the cliff (Fig. 12 style)",
            plots.trajectories(
                shown, names, labels, out.plots / "trajectories.png", args.trajectories, faint
            ),
        ),
        (
            "Tether tensions (Fig. 4 style)",
            plots.tensions(shown, names, labels, out.plots / "tensions.png", faint),
        ),
    ]
    return [(title, os.path.relpath(p, out.root)) for title, p in made if p is not None]


def cli(argv: Sequence[str] | None = None) -> int:
    """``main`` with bad input printed as one line (exit status 2), for ``python -m``."""
    try:
        return main(argv)
    except (ScenarioError, OSError, ValueError) as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(cli())
