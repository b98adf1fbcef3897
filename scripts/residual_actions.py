"""Does the residual do better when its correction leaves the anchors alone? Validation decides.

    cliffbot sweep train/sweeps/residual_actions.yaml --out runs/residual_actions
    python scripts/curriculum.py widen train 2 runs/residual_actions/train_x2.yaml
    cliffbot eval --scenarios runs/residual_actions/train_x2.yaml --seed 10000 --episodes 30 \\
        --policies behavior 'residual:runs/study/residual_s*' \\
        'residual:runs/residual_actions/residual_s*' --video 0 --out runs/residual_actions/eval_x2
    cliffbot eval --suite full --episodes 30 --policies behavior \\
        'residual:runs/study/residual_s*' 'residual:runs/residual_actions/residual_s*' \\
        --video 0 --out runs/residual_actions/eval_test
    python scripts/residual_actions.py runs/study runs/residual_actions   # docs/residual_actions.md

Compares the study's ``residual`` runs (the correction changes all 8 action entries) with the
sweep's (``residual_actions``: the rappeller's drive and the winches), seed for seed: the
selected policies (``best/``) on the train family's validation seeds (``best/eval.json``), on
the train family widened x2 (validation seeds) and, reported beside the decision and never
used for it, on the test families. Learned cells pool the five training seeds (two-level
bootstrap: :func:`train.stats.seed_bootstrap_rate`, as the benchmark's summary computes it);
the controller's: Wilson. The decision rule is the sweep file's, fixed before the runs.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from eval.output import atomic_write  # noqa: E402
from eval.report import table  # noqa: E402
from train.config import read_yaml  # noqa: E402
from train.stats import iqm, seed_bootstrap_rate, wilson_interval  # noqa: E402

BASE, VARIANT, CONTROLLER = "residual", "residual+residual_actions", "behavior"
ROUTE = "residual"


def _config(run: Path) -> dict[str, Any]:
    return read_yaml(run / "config.yaml")


def arm_of(run: Path) -> str:
    """:data:`VARIANT` for a run whose config sets ``residual_actions``, else :data:`BASE`."""
    return VARIANT if _config(run)["hyperparams"].get("residual_actions") else BASE


def validation(sweep: Path) -> dict[str, Any]:
    """The selected policies of the sweep's finished ``residual`` runs on the train family's
    validation seeds: ``{"arm", "seeds", "rate", "ci", "error"}``."""
    runs = sorted(d for d in sweep.glob(f"{ROUTE}_s*") if (d / "best" / "eval.json").is_file())
    if not runs:
        raise SystemExit(f"residual_actions: no finished {ROUTE} run in {sweep}")
    arms = {arm_of(d) for d in runs}
    if len(arms) != 1:
        raise SystemExit(f"residual_actions: {sweep} mixes runs with and without the option")
    per_ep = [json.loads((d / "best" / "eval.json").read_text())["per_episode"] for d in runs]
    per_seed = [[float(e["success"]) for e in eps] for eps in per_ep]
    pooled = [x for s in per_seed for x in s]
    return {
        "arm": arms.pop(),
        "seeds": [_config(d)["seed"] for d in runs],
        "rate": sum(pooled) / len(pooled),
        "ci": seed_bootstrap_rate(per_seed),
        "error": iqm([e["final_error_m"] for eps in per_ep for e in eps]),
    }


def controller_validation(sweep: Path) -> dict[str, Any]:
    """The controller on the same validation seeds (each run's ``controller.json``, one level
    for all of them)."""
    levels = [json.loads(p.read_text()) for p in sorted(sweep.glob(f"{ROUTE}_s*/controller.json"))]
    per_ep = levels[0]["per_episode"]
    if any(lv["per_episode"] != per_ep for lv in levels):
        raise SystemExit(f"residual_actions: the runs of {sweep} measured different controllers")
    wins = sum(bool(e["success"]) for e in per_ep)
    return {
        "rate": wins / len(per_ep),
        "ci": wilson_interval(wins, len(per_ep)),
        "error": iqm([e["final_error_m"] for e in per_ep]),
    }


def benchmark(folder: Path) -> dict[str, dict[str, dict[str, Any]]]:
    """Per arm (or the controller) and scenario, a ``cliffbot eval`` run's cells."""
    path = folder / "summary.json"
    if not path.is_file():
        raise SystemExit(f"residual_actions: no summary.json in {folder} (run cliffbot eval)")
    summary = json.loads(path.read_text())
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for label in summary["policies"]:
        members = summary["members"][label]
        if label == CONTROLLER:
            arm = CONTROLLER
        else:
            arms = {arm_of(Path(m.split(":", 1)[1])) for m in members}
            if len(arms) != 1:
                raise SystemExit(f"residual_actions: {label} mixes runs with and without it")
            arm = arms.pop()
        out[arm] = {
            s: {
                "rate": c["success_rate"],
                "ci": tuple(c["success_ci95"]),
                "error": c["final_error_m"]["iqm"],
            }
            for s, c in summary["per_scenario"][label].items()
        }
    return out


def commits(*sweeps: Path) -> list[str]:
    """The code commits the ``residual`` runs of the sweep folders trained on (short)."""
    found = set()
    for sweep in sweeps:
        for v in sweep.glob(f"{ROUTE}_s*/versions.json"):
            found.add(str(json.loads(v.read_text()).get("git_commit") or "unknown")[:10])
    return sorted(found) or ["unknown"]


def verdict(a: dict[str, Any], b: dict[str, Any]) -> str:
    """``a`` against ``b``: ``wins``/``loses`` with disjoint success intervals, else ``ties``."""
    return "wins" if a["ci"][0] > b["ci"][1] else "loses" if a["ci"][1] < b["ci"][0] else "ties"


def decide(val: dict[str, dict[str, Any]], wide: dict[str, dict[str, Any]]) -> tuple[bool, str]:
    """The rule of the sweep file: win on the widened validation, do not lose on the own."""
    on_wide, on_val = verdict(wide[VARIANT], wide[BASE]), verdict(val[VARIANT], val[BASE])
    keep = on_wide == "wins" and on_val != "loses"
    return keep, (
        f"With `residual_actions` the residual {on_wide} on the widened validation episodes and "
        f"{on_val} on the train family's validation seeds, so its config "
        + ("takes `residual_actions`." if keep else "keeps correcting all 8 entries.")
    )


def _fmt(c: dict[str, Any] | None) -> str:
    if c is None:
        return "–"
    lo, hi = c["ci"]
    return f"{100 * c['rate']:.0f}% [{100 * lo:.0f}, {100 * hi:.0f}]; {c['error']:.3g} m"


def page(study: Path, sweep: Path, command: str) -> str:
    """The Markdown of docs/residual_actions.md."""
    base, variant = validation(study), validation(sweep)
    if base["arm"] != BASE or variant["arm"] != VARIANT:
        raise SystemExit("residual_actions: the study's runs must be the base, the sweep's not")
    val = {CONTROLLER: controller_validation(sweep), BASE: base, VARIANT: variant}
    wide_all = benchmark(sweep / "eval_x2")
    (wide_name,) = wide_all[CONTROLLER].keys()
    wide = {arm: cells[wide_name] for arm, cells in wide_all.items()}
    keep, sentence = decide(val, wide)
    arms = (CONTROLLER, BASE, VARIANT)
    body = [[f"`{a}`", _fmt(val.get(a)), _fmt(wide.get(a))] for a in arms]
    out = [
        "# The residual's correction without the anchors' drives",
        "",
        f"Generated by `{command}`; every number and verdict is computed from the run folders.",
        "",
        f"`residual` on the train family, seeds {', '.join(map(str, variant['seeds']))}, the "
        "study's config, budget, curriculum and selection, its correction changing the "
        "rappeller's drive and the two winches only (`train/sweeps/residual_actions.yaml`), "
        f"against runs of the study's `residual` config (seeds "
        f"{', '.join(map(str, base['seeds']))}, from the study folder given), whose correction "
        f"changes all 8 action entries. Trained on commit(s) {', '.join(commits(study, sweep))} "
        "(the runs' `versions.json`). Cells: success [95% interval]; final error IQM. "
        "Learned: the training seeds pooled, two-level bootstrap; controller: Wilson.",
        "",
        "## Validation (decides)",
        "",
        "The selected policies (`best/`) on the train family's 20 validation seeds "
        "(10,000 + i) and on 30 validation seeds of the train family widened x2 (`python "
        "scripts/curriculum.py widen train 2`); never a training seed, no test family.",
        "",
        table(["policy", "train (validation)", Path(wide_name).stem + " (validation)"], body),
        "",
        f"Decision (computed, the rule fixed before the runs): {sentence}",
        "",
    ]
    tests = benchmark(sweep / "eval_test")
    scenarios = list(tests[CONTROLLER])
    body = [[f"`{a}`", *(_fmt(tests.get(a, {}).get(s)) for s in scenarios)] for a in arms]
    out += [
        "## Test families (reported, never used to decide)",
        "",
        "The six test families of `--suite full`, 30 paired episodes each (seeds 100,000 + i).",
        "",
        table(["policy", *scenarios], body),
        "",
    ]
    for s in scenarios:
        v, b, c = tests[VARIANT][s], tests[BASE][s], tests[CONTROLLER][s]
        out.append(
            f"* `{s}`: `{VARIANT}` {verdict(v, c)} against the controller and {verdict(v, b)} "
            f"against `{BASE}`; `{BASE}` {verdict(b, c)} against the controller."
        )
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("study", type=Path, help="the study's sweep folder (its residual runs)")
    p.add_argument("sweep", type=Path, help="the residual_actions sweep's folder")
    p.add_argument("--out", type=Path, default=REPO / "docs" / "residual_actions.md")
    a = p.parse_args(argv)
    args = sys.argv[1:] if argv is None else argv
    command = shlex.join(["python", "scripts/residual_actions.py", *args])  # quoted as typed
    atomic_write(a.out, page(a.study, a.sweep, command))
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
