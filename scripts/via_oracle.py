"""Can any plan solve the controller's failures? A best-of-K search with hindsight.

    python scripts/via_oracle.py rock_corners unseen_combo --plans 48 --out runs/via/test.json
    python scripts/via_oracle.py rock_corners unseen_combo --plans 96 --radius 3.0 \
        --out runs/via/test_r3.json
    python scripts/via_oracle.py rock_corners unseen_combo --plans 96 --push 0.5 --segment 10 \
        --out runs/via/push05.json
    python scripts/via_oracle.py rock_corners unseen_combo --plans 96 --push 1.0 --segment 5 \
        --out runs/via/push10.json
    python scripts/via_oracle.py --page runs/via/test.json runs/via/test_r3.json \
        runs/via/push05.json runs/via/push10.json --out docs/via_oracle.md

(the runs of docs/via_oracle.md; ``--episodes`` is 30 and ``--seed`` 100,000 by default).

For every episode the controller fails (seeds ``seed + i``, as ``cliffbot eval``), the
controller told the truth (:func:`oracle_position.told_the_truth`) is run again under
``--plans`` drawn plans, each a via-point per leg: the waypoint it is given is moved by an
offset drawn uniformly in a disc of ``--radius`` m until the rappeller is truly within
``--reach`` m of the moved point (or ``--hold`` s pass), then the true waypoint; or, with
``--push S``, a push per ``--segment`` s, uniform in ``[-S, S]`` on each of the 8 actions and
added to the controller's (clipped), the open-loop form of the ``residual`` route. The first
plan of every episode moves nothing (the truth alone). An episode that some plan solves is
solvable by that plan class; one that none solves is, as far as this search looks, not. A
diagnostic with privileged knowledge (the truth, and every plan tried on the same episode):
no policy sees either, nothing trains or selects on it. It bounds from above what a learned
route of that kind (``residual_goal``, ``residual``) could buy on these episodes,
and says whether the issue's target (a learned success interval above the controller's) is
within reach of such plans at all.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from multiprocessing import Pool
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "scripts"))

from oracle_position import cli, told_the_truth  # noqa: E402

import cliffbot_env  # noqa: E402
from baselines.controller import BehaviorController  # noqa: E402
from cliffbot_env.layout import N_ACTIONS, OBS  # noqa: E402
from eval.report import table  # noqa: E402
from train.stats import runs_rate_interval, wilson_interval  # noqa: E402

WAYPOINT = [OBS["waypoint_x"], OBS["waypoint_y"]]
CONTROL_HZ = 10
RUNS = 5  # training runs a route pools in the study
HEADER = [
    "scenario", "controller", "told the truth on its failures", "best plan",
    f"best plan as {RUNS} runs", "needed", "failures some plan solves",
    "median share of plans that solve a failure", "verdict",
]  # fmt: skip


def offsets(seed: int, plans: int, legs: int, radius: float) -> np.ndarray:
    """Per plan and leg, the via-point's offset (m): uniform in a disc; plan 0 is no move."""
    rng = np.random.default_rng(seed)
    r = radius * np.sqrt(rng.uniform(size=(plans, legs)))
    a = rng.uniform(0.0, 2 * np.pi, size=(plans, legs))
    out = np.stack([r * np.cos(a), r * np.sin(a)], axis=-1)
    out[0] = 0.0
    return out


def pushes(seed: int, plans: int, segments: int, size: float) -> np.ndarray:
    """Per plan and segment, a push added to the controller's 8 actions: uniform in
    ``[-size, size]``; plan 0 pushes nothing."""
    out = np.random.default_rng(seed).uniform(-size, size, (plans, segments, N_ACTIONS))
    out[0] = 0.0
    return out


def episode(job: tuple[str, int, np.ndarray | None, bool, dict[str, float]]) -> dict[str, Any]:
    """One episode: the controller (``oracle``: told the truth) under a plan, a via-point per
    leg or (``how["segment"]`` > 0) a push per segment of that many seconds."""
    scenario, seed, plan, oracle, how = job
    push = plan is not None and how.get("segment", 0.0) > 0
    env = cliffbot_env.make_env(scenario)
    ctrl = BehaviorController(env.unwrapped.base_scenario)
    obs, _ = env.reset(seed=seed)
    truth = list(env.unwrapped.sim.pos)
    memory, start, t = None, np.array([True]), 0
    leg, via_on, leg_steps, last = 0, plan is not None and not push, 0, obs[WAYPOINT].copy()
    with told_the_truth(truth) if oracle else contextlib.nullcontext():
        while True:
            truth[:] = env.unwrapped.sim.pos
            if not np.allclose(obs[WAYPOINT], last):  # the env moved on to the next leg
                leg, leg_steps, last = leg + 1, 0, obs[WAYPOINT].copy()
                via_on = plan is not None and not push and leg < len(plan)
            given = obs.copy()
            if via_on:
                given[WAYPOINT] += plan[leg]
                near = np.hypot(*(np.asarray(truth) - given[WAYPOINT])) < how["reach"]
                if near or leg_steps >= how["hold"] * CONTROL_HZ:
                    via_on = False
                    given = obs.copy()
            action, memory = ctrl.predict(given[None], memory, start)
            start = np.array([False])
            act = action[0]
            segment = t // max(1, round(how.get("segment", 0.0) * CONTROL_HZ))
            if push and segment < len(plan):
                act = np.clip(act + plan[segment], -1.0, 1.0).astype(np.float32)
            obs, _, terminated, truncated, info = env.step(act)
            leg_steps, t = leg_steps + 1, t + 1
            if terminated or truncated:
                break
    return {"seed": seed, "success": bool(info["is_success"]), "error": info["final_error_m"]}


def run(scenarios: list[str], args: argparse.Namespace) -> dict[str, Any]:
    """The controller on every episode, then the plans on each episode it fails."""
    out: dict[str, Any] = {"args": {k: v for k, v in vars(args).items() if k != "page"}}
    out["args"]["out"] = str(args.out)
    out["scenarios"] = {}
    how = {"reach": args.reach, "hold": args.hold, "segment": args.segment if args.push else 0.0}

    def draw(scenario: str, seed: int) -> np.ndarray:
        if args.push:  # pushes over the scenario's whole time budget
            steps = cliffbot_env.make_env(scenario).unwrapped.base_scenario.max_steps
            segments = int(np.ceil(steps / (args.segment * CONTROL_HZ)))
            return pushes(seed, args.plans, segments, args.push)
        return offsets(seed, args.plans, args.legs, args.radius)

    with Pool(args.workers) as pool:
        for s in scenarios:
            seeds = list(range(args.seed, args.seed + args.episodes))
            base = pool.map(episode, [(s, k, None, False, how) for k in seeds])
            failed = [b["seed"] for b in base if not b["success"]]
            jobs, owners = [], []
            for k in failed:
                for plan in draw(s, k):
                    jobs.append((s, k, plan, True, how))
                    owners.append(k)
            tried = pool.map(episode, jobs)
            per: dict[int, list[bool]] = {k: [] for k in failed}
            for k, t in zip(owners, tried, strict=True):
                per[k].append(t["success"])
            out["scenarios"][s] = {"controller": base, "plans": {str(k): v for k, v in per.items()}}
            solved = sum(any(v) for v in per.values())
            print(
                s, "controller", len(seeds) - len(failed), "failed", len(failed), "solvable", solved
            )
    return out


def _cell(k: int, n: int, interval: tuple[float, float] | None = None) -> str:
    """``k`` of ``n`` as a percentage with its interval (Wilson 95% unless given)."""
    interval = interval or wilson_interval(k, n)
    return f"{100 * k / n:.0f}% [{100 * interval[0]:.0f}, {100 * interval[1]:.0f}]"


def as_runs(k: int, n: int, runs: int = RUNS) -> tuple[float, float]:
    """The study's interval of ``runs`` training runs that each solve the same ``k`` of the
    ``n`` paired episodes (the two-level bootstrap, here one level: the runs agree)."""
    run = {i: float(i < k) for i in range(n)}
    return runs_rate_interval([run] * runs)


def needed(c_high: float, n: int) -> int | None:
    """The fewest successes of ``n`` whose :func:`as_runs` interval lies above ``c_high``."""
    return next((k for k in range(n + 1) if as_runs(k, n)[0] > c_high), None)


def rows(result: dict[str, Any]) -> list[list[str]]:
    """Per scenario: the controller, the truth alone, the best plan per episode, what the
    target needs, and the verdict: is the best plan, as the study would count it, a win?"""
    out = []
    for name, r in result["scenarios"].items():
        n = len(r["controller"])
        wins = sum(e["success"] for e in r["controller"])
        plans = list(r["plans"].values())
        truth = wins + sum(v[0] for v in plans)
        best = wins + sum(any(v) for v in plans)
        c_ci = wilson_interval(wins, n)
        b_ci = as_runs(best, n)
        need = needed(c_ci[1], n)
        share = [float(np.mean(v)) for v in plans]
        verdict = (
            "in reach: the best plans' interval lies above the controller's"
            if b_ci[0] > c_ci[1]
            else "out of reach: even the best plans' interval overlaps the controller's"
        )
        out.append([
            f"`{Path(name).stem}`", _cell(wins, n), _cell(truth, n), _cell(best, n),
            _cell(best, n, b_ci),
            f"{need} of {n}" if need is not None else "none", f"{best - wins} of {len(plans)}",
            f"{100 * np.median(share):.0f}%" if share else "-", verdict,
        ])  # fmt: skip
    return out


def merged(results: list[dict[str, Any]]) -> dict[str, Any]:
    """Several searches of the same episodes as one: per failure, every plan of every search."""
    out: dict[str, Any] = {"scenarios": {}}
    for res in results:
        for name, r in res["scenarios"].items():
            into = out["scenarios"].setdefault(name, {"controller": r["controller"], "plans": {}})
            if into["controller"] != r["controller"]:
                raise ValueError(f"{name}: the searches ran different episodes")
            for k, v in r["plans"].items():
                into["plans"].setdefault(k, []).extend(v)
    return out


def title(a: dict[str, Any]) -> str:
    """A search's section title: its plan class and settings."""
    plan = (
        f"pushes uniform in [-{a['push']}, {a['push']}] on each action, a new one every "
        f"{a['segment']} s"
        if a.get("push")
        else f"via-points in a {a['radius']} m disc, reach {a['reach']} m, hold {a['hold']} s"
    )
    return f"{a['plans']} plans, {plan} (seeds {a['seed']:,} + i, {a['episodes']} episodes)"


def page(results: list[dict[str, Any]], command: str) -> str:
    """The Markdown of docs/via_oracle.md."""
    lines = [
        "# Can a plan solve the controller's failures?",
        "",
        f"Generated by `{command}` from the runs of `scripts/via_oracle.py`; every number and "
        "verdict is computed from the episodes. Do not edit by hand.",
        "",
        "Every episode the controller fails is run again under drawn plans, the controller "
        "told the truth (its position estimate replaced by the true position). A plan is of "
        "one of two kinds. A via-point per leg: the waypoint moved by an offset uniform in a "
        "disc until the rappeller is within a reach of it (or a hold time passes), then the "
        "true waypoint, the open-loop form of what `residual_goal` learns. Or a push per "
        "segment of time: an offset uniform in a box added to each of the controller's 8 "
        "actions (clipped to [-1, 1]), the open-loop form of the `residual` route's "
        "correction. The first plan of every episode moves nothing (`told the truth on its "
        "failures`). "
        "An episode the controller solves counts as solved; `best plan` counts a failed "
        "episode a success when any plan solves it: hindsight over many tries of the same "
        "episode, the truth given, so an upper bound, as far as the search looks, on what a "
        "learned route of that kind could reach on these episodes. The issue's target asks "
        "for a learned success interval above the controller's (Wilson 95%); a route's "
        "interval in the study is the two-level bootstrap over its training runs, so "
        f"`as {RUNS} runs` gives the best plan the interval of "
        f"{RUNS} runs that all reach it (the most favourable case), and `needed` the fewest "
        "successes with an interval so counted above the controller's. Controller, truth and "
        "best plan: Wilson 95%.",
    ]
    sections = [(title(res["args"]), res) for res in results]
    kinds = {"via-point": [r for r in results if not r["args"].get("push")]}
    kinds["push"] = [r for r in results if r["args"].get("push")]
    for kind, group in kinds.items():
        if len(group) > 1 and len(group) < len(results):
            sections.append((f"Every {kind} search together", merged(group)))
    if len(results) > 1:
        together = "Every search together (a failure counts as solved when any plan solves it)"
        sections.append((together, merged(results)))
    for head, res in sections:
        lines += ["", f"## {head}", "", table(HEADER, rows(res))]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--plans", type=int, default=32)
    p.add_argument("--legs", type=int, default=4, help="legs a plan moves (the rest unmoved)")
    p.add_argument("--radius", type=float, default=2.0)
    p.add_argument("--reach", type=float, default=0.3)
    p.add_argument("--hold", type=float, default=40.0)
    p.add_argument("--push", type=float, default=0.0, help="> 0: plans push the actions")
    p.add_argument("--segment", type=float, default=10.0, help="seconds a push is held")
    p.add_argument("--workers", type=int, default=2)
    return cli(p, argv, "via_oracle.py", page, run)


if __name__ == "__main__":
    raise SystemExit(main())
