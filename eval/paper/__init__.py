"""``cliffbot paper``: every result of Mumm et al. (2004) reproduced in the simulator.

    cliffbot paper --out out/paper                 # everything (about a minute on 2 cores)
    cliffbot paper --out /tmp/p --fast             # the quick subset the tests run
    cliffbot paper --out /tmp/p --figures fig6 fig13
    cliffbot paper --out /tmp/p --allow-failures    # write the report even if a check fails

Writes ``DIR/paper.md`` (per figure: the paper's description and numbers, ours, the
difference, our PNG beside it, and why they differ), ``DIR/paper.json`` (the same numbers
under the figure keys ``static_tension``, ``stability``, ``fig4``, ``fig6``, ``fig9``,
``fig10``, ``fig12``, ``fig13``, ``fig14``, ``fig15``, ``field_descent``, plus ``meta``) and one
PNG per figure. One module per figure in this package; :mod:`eval.paper.common` holds the
controller runs (the controller decides its own arrivals) and the two controller
configurations compared throughout, :mod:`eval.paper.plot` the drawing helpers. Each figure
module has a ``measure`` (numbers and traces, no matplotlib), a ``draw`` (the PNG) and an
``explain`` (the side-by-side rows, notes and checks, all filled from the measurement).

Every figure carries named checks; the command exits with status 1 when one fails (after
writing the report), unless ``--allow-failures`` is given.
"""

from __future__ import annotations

import argparse
import importlib
import os
import platform
import sys
import time
from pathlib import Path

from eval.paper.common import CONFIGS, Context, FigureResult, failed_checks

FIGURES: dict[str, str] = {
    "static_tension": "static tether tension and the quasi-static claim (sections 3.3, 4.1)",
    "stability": "energy rate of eq. 6-8 along simulated motions (section 5.2)",
    "fig4": "singularity retreat: tension over time, rappeller held, anchors back",
    "fig6": "command fusion example: -2.5 deg",
    "fig9": "sensitivity map, 0 deg headings, several definitions",
    "fig10": "sensitivity map, 90 deg headings: five-fold rise",
    "fig12": "triangle traverse at 30/45/60 deg",
    "fig13": "sensor-error traverses, high and low",
    "fig14": "bump crossings, vertical and horizontal",
    "fig15": "slope changes of 15/30/45 deg",
    "field_descent": "70 deg descent of the field cliff",
}


def run(
    out: Path, fast: bool = False, figures: list[str] | None = None, progress: bool = True
) -> tuple[list[FigureResult], dict]:
    """Run the selected figures, write ``paper.md``, ``paper.json`` and the PNGs into ``out``.

    Args:
        out: output folder (created).
        fast: the quick subset (fewer seeds and grid points).
        figures: keys of :data:`FIGURES` (default: all, in order).
        progress: show a tqdm progress bar on stderr.

    Returns:
        The figures' results and the ``meta`` dict written to ``paper.json``.
    """
    from tqdm import tqdm

    from eval.paper.report import write_json, write_markdown

    keys = list(FIGURES) if not figures else [k for k in FIGURES if k in figures]
    out.mkdir(parents=True, exist_ok=True)
    bar = tqdm(
        total=len(keys), desc="cliffbot paper", unit="fig", disable=not progress, file=sys.stderr
    )
    ctx = Context(out=out, fast=fast, tick=lambda label: bar.set_postfix_str(label))
    results, timings = [], {}
    start = time.perf_counter()
    for key in keys:
        bar.set_postfix_str(key)
        t0 = time.perf_counter()
        results.append(importlib.import_module(f"eval.paper.{key}").run(ctx))
        timings[key] = round(time.perf_counter() - t0, 2)
        bar.update(1)
    bar.close()
    meta = {
        "command": "cliffbot paper --out "
        + str(out)
        + (" --fast" if fast else "")
        + (" --figures " + " ".join(keys) if figures else ""),
        "fast": fast,
        "figures": keys,
        "runtime_s": round(time.perf_counter() - start, 2),
        "runtime_per_figure_s": timings,
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "controller_configs": {k: dict(v) for k, v in CONFIGS.items()},
        "checks_total": sum(len(r.checks) for r in results),
        "checks_failed": failed_checks(results),
    }
    write_json(out / "paper.json", results, meta)
    write_markdown(out / "paper.md", results, meta)
    return results, meta


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``cliffbot paper``.

    Args:
        argv: arguments (default: ``sys.argv[1:]``).
    """
    from eval.cli import HelpFormatter

    ap = argparse.ArgumentParser(
        prog="cliffbot paper",
        description="Reproduce every result of Mumm et al. (2004) side by side with the paper.",
        formatter_class=HelpFormatter,
        epilog="figures: " + "; ".join(f"{k}: {v}" for k, v in FIGURES.items()),
    )
    ap.add_argument(
        "--out", type=Path, default=Path("out/paper"), help="output folder (default out/paper)"
    )
    ap.add_argument(
        "--fast",
        action="store_true",
        help="quick subset: fewer seeds and grid points (a few seconds)",
    )
    ap.add_argument(
        "--figures",
        nargs="+",
        choices=list(FIGURES),
        metavar="FIG",
        help="only these figures (default: all)",
    )
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    ap.add_argument(
        "--allow-failures",
        action="store_true",
        help="exit 0 even when a check fails (the report is written either way)",
    )
    args = ap.parse_args(argv)
    results, meta = run(args.out, args.fast, args.figures, progress=not args.quiet)
    failed = failed_checks(results)
    print(
        f"wrote {args.out / 'paper.md'}, {args.out / 'paper.json'} and {len(results)} PNGs "
        f"in {meta['runtime_s']:.1f} s"
    )
    if failed:
        print(
            f"{len(failed)} check(s) failed (see paper.md): " + ", ".join(failed), file=sys.stderr
        )
        return 0 if args.allow_failures else 1
    return 0


__all__ = ["FIGURES", "main", "run"]
