"""Success rates of the behavior controller on every preset, as a Markdown table.

    python scripts/controller_report.py                  # every preset, 10 seeds (about 1 min)
    python scripts/controller_report.py --seeds 50 --presets default hard
    python scripts/controller_report.py --placement      # also: what anchor placement changes

Each preset runs with its own time budget (``time_limit_s``); metrics are the env's ground
truth (``info``), never the controller's estimates. Deterministic presets (no noise, no
randomisation: the lab ones, ``rock_field``, ``singularity_retreat``) give the same episode for
every seed.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

import cliffbot_env
from baselines.controller import BehaviorController, rollout
from cliffbot_env.presets import PRESETS


def run(preset: str, seeds: range, overrides: dict | None = None, **params) -> list[dict]:
    """Episodes of the controller on ``preset``: one ``info`` dict (plus modes) per seed.

    Args:
        preset: the preset's name.
        seeds: the reset seeds.
        overrides: scenario overrides for ``gym.make``.
        **params: controller parameters (``anchor_placement`` included).
    """
    env = cliffbot_env.make_env(preset, **(overrides or {}))
    policy = BehaviorController(env.unwrapped.base_scenario, **params)
    out = [{**rollout(policy, env, seed), "seed": seed} for seed in seeds]
    env.close()
    return out


def summary(preset: str, infos: list[dict]) -> dict:
    """One table row.

    Args:
        preset: the preset's name.
        infos: the episodes' final ``info`` dicts.
    """
    ok = [i for i in infos if i["is_success"]]
    steps = sum(sum(i["modes"].values()) for i in infos)
    modes: dict[str, int] = {}
    for i in infos:
        for k, v in i["modes"].items():
            modes[k] = modes.get(k, 0) + v
    return {
        "preset": preset,
        "episodes": len(infos),
        "success": len(ok),
        "final_error_m": float(np.median([i["final_error_m"] for i in infos])),
        "final_error_pct": float(np.median([i["final_error_pct"] for i in infos])),
        "max_deviation_m": float(np.median([i["max_deviation_m"] for i in infos])),
        "peak_tension_ratio": float(max(i["peak_tension_ratio"] for i in infos)),
        "catches": int(sum(i["tether_catches"] for i in infos)),
        "time_s": float(np.mean([i["time_s"] for i in infos])),
        "modes_pct": {k: round(100.0 * v / steps, 1) for k, v in sorted(modes.items())},
        "failures": [(i["seed"], i["failure_reason"]) for i in infos if not i["is_success"]],
    }


def table(rows: list[dict]) -> str:
    """Markdown table of :func:`summary` rows.

    Args:
        rows: the rows.
    """
    head = (
        "| preset | success | final error m (median) | max deviation m | peak T/F_max | "
        "catches | mean time s | arbitration modes (% of steps) |\n"
        "|---|---|---|---|---|---|---|---|\n"
    )
    lines = [
        f"| {r['preset']} | {r['success']}/{r['episodes']} | {r['final_error_m']:.3f} "
        f"| {r['max_deviation_m']:.3f} | {r['peak_tension_ratio']:.2f} | {r['catches']} "
        f"| {r['time_s']:.1f} | {', '.join(f'{k} {v}' for k, v in r['modes_pct'].items())} |"
        for r in rows
    ]
    return head + "\n".join(lines)


def placement_rows(seeds: range) -> list[dict]:
    """Anchor placement off and on, on ``default`` and with Fig. 13's left-angle error.

    Args:
        seeds: the reset seeds.
    """
    err = {"uniform": [-math.radians(10), math.radians(10)]}
    noisy = {"noise": {"phi_anchor_l": err, "phi_rappeller_l": err}}
    rows = []
    for label, overrides, params in (
        ("default", None, {}),
        ("default, +-10 deg left angle", noisy, {}),
        ("default, +-10 deg left angle, angles only", noisy, {"position_from": "angles"}),
    ):
        for on in (False, True):
            infos = run("default", seeds, overrides, anchor_placement=on, **params)
            row = summary(f"{label}, placement {'on' if on else 'off'}", infos)
            rows.append(row)
    return rows


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point.

    Args:
        argv: arguments (default: ``sys.argv[1:]``).
    """
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=10, help="seeds per preset (default 10)")
    ap.add_argument("--presets", nargs="*", default=list(PRESETS), help="presets to run")
    ap.add_argument("--placement", action="store_true", help="compare anchor placement")
    ap.add_argument("--json", help="also write the rows to this JSON file")
    args = ap.parse_args(argv)
    rows = []
    for preset in args.presets:
        t0 = time.perf_counter()
        rows.append(summary(preset, run(preset, range(args.seeds))))
        print(f"{preset}: {rows[-1]['success']}/{args.seeds} ({time.perf_counter() - t0:.1f} s)",
              file=sys.stderr)  # fmt: skip
    print(table(rows))
    if args.placement:
        extra = placement_rows(range(args.seeds))
        print("\nAnchor placement (section 6 rules):\n")
        print(table(extra))
        rows += extra
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
