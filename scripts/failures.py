"""Where and why the behavior controller fails: its episodes of the test families, classified.

    python scripts/failures.py                     # the full suite, 30 seeds (about 3 min)
    python scripts/failures.py --families rock_corners --episodes 10 --out /tmp/f.md

Runs ``behavior`` on the benchmark's episodes (``cliffbot eval --suite full``: seeds
100,000 + i) and reads, at the end of each failed episode, the ground truth (``info``) beside
what the controller believed (its own position estimate, from its last command). Each failure
gets one mechanism (:func:`classify`); the page counts them per family. Every number and label
below is computed from the episodes, with the thresholds of this module.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections import Counter
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from baselines.params import Params  # noqa: E402
from eval.benchmark import DEFAULT_SEED, SUITES  # noqa: E402
from eval.output import atomic_write  # noqa: E402
from eval.report import table  # noqa: E402

#: the controller "believes it has arrived" when its estimate is this close to its waypoint (m)
BELIEVED_ARRIVED_M = 0.15
#: a rappeller that moved less than this (m) over the last :data:`WINDOW_S` is pinned
PINNED_M = 0.05
WINDOW_S = 20.0
#: a tether whose load cell reads below this (N) is slack, as the controller counts it
SLACK_N = Params().slack_tension

MECHANISMS = {
    "believes_arrived_slack": "timeout; the estimate sits at the waypoint, the rappeller does "
    "not, and a line is slack (its payout read as the distance)",
    "believes_arrived": "timeout; the estimate sits at the waypoint, the rappeller does not, "
    "both lines taut",
    "pinned": f"timeout; the rappeller moved under {PINNED_M} m in the last {WINDOW_S:g} s, its "
    "estimate away from the waypoint",
    "still_moving": "timeout while still on its way",
}


def classify(ep: dict[str, Any]) -> str:
    """The mechanism of one episode: ``"success"``, the env's ``failure_reason`` for a failure
    that ended the episode, or one of :data:`MECHANISMS` for a timeout.

    Args:
        ep: ``is_success``, ``failure_reason`` (``None`` for a timeout), ``estimate_to_waypoint``
            and ``true_to_waypoint`` (m, at the end), ``moved`` (m, true displacement over the
            last :data:`WINDOW_S`) and ``tensions`` (N, the two load cells at the end).
    """
    if ep["is_success"]:
        return "success"
    if ep["failure_reason"] not in (None, "timeout"):
        return str(ep["failure_reason"])
    if ep["estimate_to_waypoint"] < BELIEVED_ARRIVED_M < ep["true_to_waypoint"]:
        slack = min(ep["tensions"]) < SLACK_N
        return "believes_arrived_slack" if slack else "believes_arrived"
    if ep["moved"] < PINNED_M:
        return "pinned"
    return "still_moving"


def episode(scenario: Any, seed: int) -> dict[str, Any]:
    """One ``behavior`` episode of ``scenario`` (a ``Scenario`` or preset name) from
    ``reset(seed=seed)``: the fields :func:`classify` reads, its name and seed."""
    from baselines import BehaviorController
    from cliffbot_env.envs.cliff_descent import CliffDescentEnv
    from cliffbot_env.layout import OBS
    from cliffbot_env.scenario import make_scenario
    from cliffbot_env.sim import CONTROL_DT

    scenario = make_scenario(scenario)
    env = CliffDescentEnv(scenario=scenario)  # as the benchmark runs it
    controller = BehaviorController(scenario)
    obs, info = env.reset(seed=seed)
    window = int(round(WINDOW_S / CONTROL_DT))
    trail = [info["position"]]
    while True:
        action, _ = controller.predict(obs)
        waypoint = (float(obs[OBS["waypoint_x"]]), float(obs[OBS["waypoint_y"]]))
        estimate = controller.last_commands[0].estimate
        obs, _, terminated, truncated, info = env.step(action)
        trail = [*trail[-window:], info["position"]]
        if terminated or truncated:
            break
    env.close()
    return {
        "family": scenario.name,
        "seed": seed,
        "is_success": bool(info["is_success"]),
        "failure_reason": info["failure_reason"],
        "estimate_to_waypoint": math.dist((estimate.x, estimate.y), waypoint),
        "true_to_waypoint": math.dist(info["position"], waypoint),
        "moved": math.dist(trail[0], trail[-1]),
        "tensions": tuple(info["tension_n"]),
        "wheel_slip": bool(info["wheel_slip"]),
    }


def page(rows: list[dict[str, Any]], command: str) -> str:
    """The Markdown page: per family, the episodes of each mechanism."""
    families = list(dict.fromkeys(r["family"] for r in rows))
    labels = Counter(classify(r) for r in rows)
    others = sorted(k for k in labels if k != "success" and k not in MECHANISMS)
    order = ["success", *MECHANISMS, *others]
    per = {f: Counter(classify(r) for r in rows if r["family"] == f) for f in families}
    body = [[f, str(sum(per[f].values())), *(str(per[f][k]) for k in order)] for f in families]
    total = [["all", str(len(rows)), *(str(labels[k]) for k in order)]]
    failed = [r for r in rows if not r["is_success"]]
    top = Counter(classify(r) for r in failed).most_common(1)
    lines = [
        "# Where the controller fails",
        "",
        f"Generated by `{command}`; every number below is computed from the episodes. Do not "
        "edit by hand.",
        "",
        "The behavior controller (`behavior`) on the benchmark's episodes of each test family "
        f"(seeds {DEFAULT_SEED:,} + i, as `cliffbot eval --suite full`). At the end of each "
        "failed episode the ground truth is read beside the controller's own position estimate "
        "(its last command), and the failure gets one mechanism:",
        "",
        *(f"* `{k}`: {v}." for k, v in MECHANISMS.items()),
        "* any other label: the env's failure reason (the episode ended early).",
        "",
        table(["family", "episodes", *(f"`{k}`" for k in order)], body + total),
        "",
    ]
    if top:
        name, count = top[0]
        lines.append(
            f"The most common mechanism: `{name}`, {count} of {len(failed)} failures "
            f"({100.0 * count / len(failed):.0f}%)."
        )
        slack = [r for r in failed if classify(r) == "believes_arrived_slack"]
        slipping = sum(r["wheel_slip"] for r in slack)
        lines.append(
            f"Of the {len(slack)} `believes_arrived_slack` failures, {slipping} end with the "
            "rappeller's wheels slipping (the encoders then read the commanded speed, not the "
            "body's)."
        )
    else:
        lines.append("No episode failed.")
    lines += ["", "Failed episodes:", ""]
    lines.append(
        table(
            [
                "family",
                "seed",
                "mechanism",
                "estimate to waypoint m",
                "true to waypoint m",
                f"moved in last {WINDOW_S:g} s, m",
                "tensions N",
            ],  # fmt: skip
            [
                [
                    r["family"],
                    str(r["seed"]),
                    f"`{classify(r)}`",
                    f"{r['estimate_to_waypoint']:.2f}",
                    f"{r['true_to_waypoint']:.2f}",
                    f"{r['moved']:.2f}",
                    ", ".join(f"{t:.0f}" for t in r["tensions"]),
                ]  # fmt: skip
                for r in failed
            ],
        )
    )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--families", nargs="+", default=list(SUITES["full"]))
    p.add_argument("--episodes", type=int, default=30)
    p.add_argument("--out", default=str(REPO / "docs" / "failures.md"))
    a = p.parse_args(argv)
    from cliffbot_env.families import family

    seeds = [DEFAULT_SEED + i for i in range(a.episodes)]
    rows = [episode(family(f), seed) for f in a.families for seed in seeds]
    args = sys.argv[1:] if argv is None else argv
    command = " ".join(["python scripts/failures.py", *args])
    atomic_write(Path(a.out), page(rows, command))
    print(f"{len(rows)} episodes -> {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
