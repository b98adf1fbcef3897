"""Where and why the behavior controller fails: its episodes of the test families, classified.

    python scripts/failures.py                     # the full suite, 30 seeds (about 1 min)
    python scripts/failures.py --scenarios rock_corners --episodes 10 --out /tmp/f.md
    python scripts/failures.py --scenarios runs/x/train_x2.yaml --seed 10000 \
        --policies behavior 'residual:runs/study/residual_s*' --out /tmp/f.md

Runs each policy (``cliffbot eval`` specs; a seed glob pools its runs) on the benchmark's
episodes (default: ``--suite full``, seeds 100,000 + i) and reads, at the end of each failed
episode, the ground truth (``info``) beside what the controller believed: its own position
estimate from its last command, for the controller and for the residual routes, which run
one inside (other policies have none, so "believes it arrived" cannot be told there). Each
failure gets one mechanism (:func:`classify`); the page counts them per scenario and policy.
Every number and label is computed from the episodes, with the thresholds of this module.
"""

from __future__ import annotations

import argparse
import math
import shlex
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


def _believed(policy: Any) -> tuple[float, float]:
    """The position the policy's controller believes (its last command's estimate); ``nan``
    for a policy that runs no controller."""
    slots = getattr(getattr(policy, "controller", policy), "slots", None)
    if not slots:
        return (math.nan, math.nan)
    estimate = slots[0].last_commands[0].estimate
    return (estimate.x, estimate.y)


def episode(scenario: Any, seed: int, member: str = "behavior") -> dict[str, Any]:
    """One episode of the policy ``member`` (a ``cliffbot eval`` spec of one policy) on
    ``scenario`` (a ``Scenario``, preset or family name) from ``reset(seed=seed)``: the fields
    :func:`classify` reads, the scenario's name and the seed."""
    from cliffbot_env.envs.cliff_descent import CliffDescentEnv
    from cliffbot_env.layout import OBS
    from cliffbot_env.scenario import make_scenario
    from cliffbot_env.sim import CONTROL_DT
    from eval.policies import make_policy

    scenario = make_scenario(scenario)
    env = CliffDescentEnv(scenario=scenario)  # as the benchmark runs it
    policy = make_policy(member, scenario)
    obs, info = env.reset(seed=seed)
    policy.begin(0, seed)
    window = int(round(WINDOW_S / CONTROL_DT))
    trail = [info["position"]]
    while True:
        action = policy.act(obs[None], [0])[0]
        waypoint = (float(obs[OBS["waypoint_x"]]), float(obs[OBS["waypoint_y"]]))
        estimate = _believed(policy)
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
        "estimate_to_waypoint": math.dist(estimate, waypoint),
        "true_to_waypoint": math.dist(info["position"], waypoint),
        "moved": math.dist(trail[0], trail[-1]),
        "tensions": tuple(info["tension_n"]),
        "wheel_slip": bool(info["wheel_slip"]),
    }


def page(rows: list[dict[str, Any]], command: str, seed: int = DEFAULT_SEED) -> str:
    """The Markdown page: per scenario and policy, the episodes of each mechanism; per
    policy, its most common one; then every failed episode."""
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    families = list(dict.fromkeys(r["family"] for r in rows))
    labels = Counter(classify(r) for r in rows)
    others = sorted(k for k in labels if k != "success" and k not in MECHANISMS)
    order = ["success", *MECHANISMS, *others]

    def line(where: str, who: str, mine: list[dict[str, Any]]) -> list[str]:
        count = Counter(classify(r) for r in mine)
        return [where, f"`{who}`", str(len(mine)), *(str(count[k]) for k in order)]

    body = [
        line(f, p, [r for r in rows if r["family"] == f and r["policy"] == p])
        for f in families
        for p in policies
    ]
    body += [line("all", p, [r for r in rows if r["policy"] == p]) for p in policies]
    title = "Where the controller fails" if policies == ["behavior"] else "Why episodes fail"
    lines = [
        f"# {title}",
        "",
        f"Generated by `{command}`; every number below is computed from the episodes. Do not "
        "edit by hand.",
        "",
        f"Each policy on the same episodes of each scenario (seeds {seed:,} + i, as "
        "`cliffbot eval`; a policy given as several training runs pools them). At the end of "
        "each failed episode the ground truth is read beside the position estimate of the "
        "controller the policy runs (the controller's own; inside a residual route, the one "
        "it corrects; other policies have none), and the failure gets one mechanism:",
        "",
        *(f"* `{k}`: {v}." for k, v in MECHANISMS.items()),
        "* any other label: the env's failure reason (the episode ended early).",
        "",
        table(["scenario", "policy", "episodes", *(f"`{k}`" for k in order)], body),
        "",
    ]
    for p in policies:
        failed = [r for r in rows if r["policy"] == p and not r["is_success"]]
        top = Counter(classify(r) for r in failed).most_common(1)
        if not top:
            lines.append(f"* `{p}`: no episode failed.")
            continue
        name, count = top[0]
        slack = [r for r in failed if classify(r) == "believes_arrived_slack"]
        lines.append(
            f"* `{p}`: the most common mechanism is `{name}`, {count} of {len(failed)} "
            f"failures ({100.0 * count / len(failed):.0f}%); of its {len(slack)} "
            f"`believes_arrived_slack` failures, {sum(r['wheel_slip'] for r in slack)} end "
            "with the wheels slipping (the encoders then read the commanded speed, not the "
            "body's)."
        )
    failed = [r for r in rows if not r["is_success"]]
    lines += ["", "Failed episodes:", ""]
    lines.append(
        table(
            [
                "scenario",
                "policy",
                "seed",
                "mechanism",
                "estimate to waypoint m",
                "true to waypoint m",
                f"moved in last {WINDOW_S:g} s, m",
                "tensions N",
                "wheels slip",
            ],  # fmt: skip
            [
                [
                    r["family"],
                    f"`{r['member']}`",
                    str(r["seed"]),
                    f"`{classify(r)}`",
                    f"{r['estimate_to_waypoint']:.2f}",
                    f"{r['true_to_waypoint']:.2f}",
                    f"{r['moved']:.2f}",
                    ", ".join(f"{t:.0f}" for t in r["tensions"]),
                    "yes" if r["wheel_slip"] else "no",
                ]  # fmt: skip
                for r in failed
            ],
        )
    )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenarios", nargs="+", default=list(SUITES["full"]),
                   help="families, presets or YAML files (default: the full suite)")  # fmt: skip
    p.add_argument("--policies", nargs="+", default=["behavior"], help="cliffbot eval specs")
    p.add_argument("--episodes", type=int, default=30)
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help="episode i resets with seed + i")
    p.add_argument("--out", default=str(REPO / "docs" / "failures.md"))
    a = p.parse_args(argv)
    from cliffbot_env.scenario import make_scenario
    from eval.policies import parse_policies

    groups = parse_policies(a.policies)
    seeds = [a.seed + i for i in range(a.episodes)]
    rows = [
        {**episode(scenario, seed, member), "policy": g.label, "member": member}
        for scenario in (make_scenario(s) for s in a.scenarios)
        for g in groups
        for member in g.members
        for seed in seeds
    ]
    args = sys.argv[1:] if argv is None else argv
    command = shlex.join(["python", "scripts/failures.py", *args])  # quoted as typed
    atomic_write(Path(a.out), page(rows, command, a.seed))
    print(f"{len(rows)} episodes -> {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
