"""How much of the controller's failure is its position estimate? The controller told the truth.

    python scripts/oracle_position.py SCENARIO [SCENARIO ...] --seed 10000 --episodes 30 \\
        --out runs/oracle/validation.json
    python scripts/oracle_position.py --suite full --episodes 30 --out runs/oracle/test.json
    python scripts/oracle_position.py --page runs/oracle/validation.json runs/oracle/test.json \\
        --out docs/oracle_position.md

Runs the behavior controller twice on the same episodes (seeds ``seed + i``): as it is, and
with its position estimate replaced by the rappeller's true position, read from the simulation
before each step (:func:`told_the_truth`: ``estimate_position`` and ``track_position`` of
:mod:`baselines.waypoint_navigation` return it; everything downstream, the catch and sub-goal
logic included, then works from the truth). A diagnostic, not a policy: no policy sees the
ground truth, and nothing trains or selects on it. The gap bounds what any correction that
only fixes the controller's belief (a learned residual included) can buy on those episodes;
the failures left are the physics: lines caught on rocks, anchors that slip. Every number and
verdict on the page is computed from the episodes.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import shlex
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import cliffbot_env  # noqa: E402
from baselines import waypoint_navigation  # noqa: E402
from baselines.controller import BehaviorController  # noqa: E402
from baselines.motion_to_goal import Estimate  # noqa: E402
from eval.benchmark import SUITES  # noqa: E402
from eval.output import atomic_write  # noqa: E402
from eval.report import table  # noqa: E402
from train.stats import wilson_interval  # noqa: E402


@contextlib.contextmanager
def told_the_truth(position: list[float]) -> Iterator[None]:
    """Inside, the controller's estimate is ``position`` (a list the caller keeps current)."""
    est, track = waypoint_navigation.estimate_position, waypoint_navigation.track_position
    waypoint_navigation.estimate_position = lambda *a, **k: Estimate(*position, "tethers")
    waypoint_navigation.track_position = lambda previous, fix, *a: fix
    try:
        yield
    finally:
        waypoint_navigation.estimate_position, waypoint_navigation.track_position = est, track


def episode(scenario: str, seed: int, oracle: bool) -> dict[str, Any]:
    """One episode of the controller (``oracle``: told the true position): its outcome."""
    env = cliffbot_env.make_env(scenario)  # the scenario's own time budget, as the benchmark
    ctrl = BehaviorController(env.unwrapped.base_scenario)
    obs, _ = env.reset(seed=seed)
    truth = list(env.unwrapped.sim.pos)
    memory, start = None, np.array([True])
    with told_the_truth(truth) if oracle else contextlib.nullcontext():
        while True:
            truth[:] = env.unwrapped.sim.pos
            action, memory = ctrl.predict(obs[None], memory, start)
            start = np.array([False])
            obs, _, terminated, truncated, info = env.step(action[0])
            if terminated or truncated:
                break
    held = info["tether_catches"] - info["catches_freed"]
    return {"seed": seed, "success": bool(info["is_success"]), "error": info["final_error_m"],
            "failure": info["failure_reason"], "catches_held": held}  # fmt: skip


def run(scenarios: list[str], seed: int, episodes: int) -> dict[str, Any]:
    """Both controllers on ``episodes`` seeds of each scenario."""
    out: dict[str, Any] = {"seed": seed, "episodes": episodes, "scenarios": {}}
    for s in scenarios:
        seeds = range(seed, seed + episodes)
        out["scenarios"][s] = {
            arm: [episode(s, k, arm == "oracle") for k in seeds] for arm in ("behavior", "oracle")
        }
        print(s, {a: sum(e["success"] for e in v) for a, v in out["scenarios"][s].items()})
    return out


def _cell(eps: list[dict[str, Any]]) -> tuple[str, tuple[float, float]]:
    wins = sum(e["success"] for e in eps)
    lo, hi = wilson_interval(wins, len(eps))
    return f"{100 * wins / len(eps):.0f}% [{100 * lo:.0f}, {100 * hi:.0f}]", (lo, hi)


def rows(result: dict[str, Any]) -> list[list[str]]:
    """Per scenario: both successes, the paired counts and the computed verdict."""
    out = []
    for name, arms in result["scenarios"].items():
        (c_text, c_ci), (o_text, o_ci) = _cell(arms["behavior"]), _cell(arms["oracle"])
        pairs = list(zip(arms["behavior"], arms["oracle"], strict=True))
        fixed = sum(o["success"] and not b["success"] for b, o in pairs)
        lost = sum(b["success"] and not o["success"] for b, o in pairs)
        failed = sum(not b["success"] for b, _ in pairs)
        left = [o for o in arms["oracle"] if not o["success"]]
        caught = sum(o["catches_held"] > 0 for o in left)
        verdict = (
            "the truth wins (disjoint intervals)"
            if o_ci[0] > c_ci[1]
            else "the truth loses (disjoint intervals)"
            if o_ci[1] < c_ci[0]
            else "tie (the intervals overlap)"
        )
        share = f"{fixed} of {failed}" if failed else "none failed"
        held = f"{caught} of {len(left)}" if left else "none failed"
        out.append([f"`{Path(name).stem}`", c_text, o_text, share, str(lost), held, verdict])
    return out


def page(results: list[dict[str, Any]], command: str) -> str:
    """The Markdown of docs/oracle_position.md."""
    lines = [
        "# The controller told its true position",
        "",
        f"Generated by `{command}` from the runs of `scripts/oracle_position.py`; every number "
        "and verdict is computed from the episodes. Do not edit by hand.",
        "",
        "The behavior controller on the same episodes twice: as it is, and with its position "
        "estimate replaced by the rappeller's true position every step (a diagnostic: no "
        "policy sees the truth). Its failures that the truth fixes are failures of its belief; "
        "a learned correction that fixed the belief perfectly could win those and no more "
        "(on these episodes, with the controller's own motion). The rest are the physics: "
        "the last column counts the failures left, told the truth, that end with a line still "
        "caught on a rock (catches less catches freed, the env's counters). "
        "Success [Wilson 95%].",
    ]
    for result in results:
        lines += [
            "",
            f"## Seeds {result['seed']:,} + i, {result['episodes']} episodes a scenario",
            "",
            table(
                [
                    "scenario",
                    "controller",
                    "told the truth",
                    "failures fixed",
                    "lost",
                    "its failures with a catch held at the end",
                    "verdict",
                ],  # fmt: skip
                rows(result),
            ),
        ]
    return "\n".join(lines) + "\n"


def cli(
    p: argparse.ArgumentParser,
    argv: list[str] | None,
    script: str,
    page: Callable[[list[dict[str, Any]], str], str],
    run: Callable[[list[str], argparse.Namespace], dict[str, Any]],
) -> int:
    """A diagnostic script's command line: ``--page`` writes the page from runs, otherwise
    ``run`` on the scenarios writes one run's JSON (``p`` may hold the script's own options)."""
    p.add_argument("scenarios", nargs="*", help="presets, families or YAML files")
    p.add_argument("--suite", choices=sorted(SUITES))
    p.add_argument("--seed", type=int, default=100_000)
    p.add_argument("--episodes", type=int, default=30)
    p.add_argument("--page", nargs="+", type=Path, help="write the page from these runs")
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args(argv)
    if args.page:
        results = [json.loads(f.read_text()) for f in args.page]
        command = f"python scripts/{script} " + shlex.join(sys.argv[1:] or argv or [])
        atomic_write(args.out, page(results, command))
        return 0
    scenarios = list(args.scenarios) + list(SUITES[args.suite] if args.suite else ())
    if not scenarios:
        p.error("give scenarios or --suite")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(args.out, json.dumps(run(scenarios, args), indent=1))
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    return cli(p, argv, "oracle_position.py", page, lambda s, a: run(s, a.seed, a.episodes))


if __name__ == "__main__":
    raise SystemExit(main())
