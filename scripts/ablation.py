"""Ablation of the behavior controller's departures from the paper's controller.

``behavior`` (ours) departs from ``behavior-paper`` (the paper as published) in the fields that
:data:`baselines.params.DEPARTURES` lists. This runs ``cliffbot eval`` on one suite with
``behavior``, with each departure turned off in turn (its fields set to
:data:`baselines.params.PAPER`'s values, everything else ours) and with ``behavior-paper`` (all
of them off), on the same paired seeds, and writes a table of success and final error per
configuration::

    python scripts/ablation.py                          # standard suite, 20 seeds: out/ablation
    python scripts/ablation.py --md docs/ablation.md    # also write the table there

The episodes and the benchmark's own report are in the output folder; an interrupted run
resumes there.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from baselines.params import DEPARTURES, departure_off  # noqa: E402
from eval.benchmark import DEFAULT_SEED, cli  # noqa: E402
from eval.report import table  # noqa: E402


def _value(v: Any) -> str:
    """A parameter value as the text of a ``key=value`` policy option (YAML)."""
    if isinstance(v, str):
        return v
    return json.dumps(list(v) if isinstance(v, tuple) else v)


def spec_without(fields: Sequence[str]) -> str:
    """The ``behavior:key=value,...`` spec of ``behavior`` with one departure turned off.

    Args:
        fields: the departure's fields.
    """
    options = departure_off(fields)
    return "behavior:" + ",".join(f"{k}={_value(v)}" for k, v in options.items())


def configurations() -> list[tuple[str, str]]:
    """``(row label, policy spec)``: ours, each departure off, then the paper's."""
    rows = [("`behavior` (every departure on)", "behavior")]
    rows += [(f"without: {name}", spec_without(fields)) for name, fields in DEPARTURES]
    rows.append(("`behavior-paper` (every departure off)", "behavior-paper"))
    return rows


def _pct(c: dict[str, Any]) -> str:
    lo, hi = c["success_ci95"]
    return f"{100 * c['success_rate']:.0f}% [{100 * lo:.0f}, {100 * hi:.0f}]"


def _err(c: dict[str, Any]) -> str:
    e = c["final_error_m"]
    lo, hi = e["ci95"]
    if lo is None:
        return f"{e['iqm']:.3g}"
    return f"{e['iqm']:.3g} [{lo:.3g}, {hi:.3g}]"


def ablation_table(summary: dict[str, Any], rows: Sequence[tuple[str, str]]) -> str:
    """The markdown table: per configuration, success and final error over the suite, their
    change from ``behavior``, and the successes per scenario.

    Args:
        summary: the benchmark's ``summary.json``.
        rows: :func:`configurations`.
    """
    agg, per = summary["aggregate"], summary["per_scenario"]
    ours = agg["behavior"]
    scenarios = summary["scenarios"]
    head = [
        "configuration", "policy spec", "success [95% CI]", "change in success",
        "final error m, IQM [95% CI]", "change in final error m",
        "successes per scenario (" + ", ".join(f"`{s}`" for s in scenarios) + ")",
    ]  # fmt: skip
    body = []
    for label, spec in rows:
        c = agg[spec]
        d_success = 100 * (c["success_rate"] - ours["success_rate"])
        d_error = c["final_error_m"]["iqm"] - ours["final_error_m"]["iqm"]
        each = ", ".join(
            f"{per[spec][s]['successes']}/{per[spec][s]['episodes']}" for s in scenarios
        )
        body.append([
            label, f"`{spec}`", _pct(c), f"{d_success:+.0f} points", _err(c), f"{d_error:+.3g}",
            each,
        ])  # fmt: skip
    return table(head, body)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ablation; print the table (and write it to ``--md``)."""
    p = argparse.ArgumentParser(prog="scripts/ablation.py", description=__doc__.split("\n")[0])
    p.add_argument("--suite", default="standard", help="the benchmark suite (default: standard)")
    p.add_argument("--episodes", type=int, default=20, help="paired seeds per scenario")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help="episode i resets with seed + i")
    p.add_argument("--workers", type=int, default=None, help="local processes (eval's default)")
    p.add_argument("--out", default="out/ablation", help="the benchmark's output folder")
    p.add_argument("--md", default=None, help="also write the table (markdown) to this file")
    args = p.parse_args(argv)
    rows = configurations()
    command = [
        "--policies", *(spec for _, spec in rows), "--suite", args.suite,
        "--episodes", str(args.episodes), "--seed", str(args.seed), "--out", args.out,
        "--video", "0", "--no-plots", "--no-progress",
    ]  # fmt: skip
    if args.workers is not None:
        command += ["--workers", str(args.workers)]
    status = cli(command)
    if status != 0:
        return status
    summary = json.loads((Path(args.out) / "summary.json").read_text(encoding="utf-8"))
    shown = " ".join(["python scripts/ablation.py", *(sys.argv[1:] if argv is None else argv)])
    text = "\n".join([
        "# Ablation: the behavior controller's departures from the paper's",
        "",
        "`behavior` (ours) against `behavior-paper` (the paper's controller as published) and "
        "`behavior` with each of its departures (`baselines.params.DEPARTURES`) turned off "
        "alone. Generated by:",
        "",
        f"`{shown}`",
        "",
        f"Suite `{args.suite}`, {args.episodes} paired seeds per scenario from {args.seed}; "
        "final error is the interquartile mean over all the suite's episodes, with its "
        "stratified-bootstrap interval (the benchmark's statistics).",
        "",
        ablation_table(summary, rows),
        "",
    ])  # fmt: skip
    print(text)
    if args.md:
        Path(args.md).write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
