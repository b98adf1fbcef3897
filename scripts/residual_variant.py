"""Does an option of the residual route help? Its runs against the route without it; validation
decides, the test families are reported beside the decision.

    cliffbot sweep train/sweeps/OPTION.yaml --out runs/OPTION
    python scripts/curriculum.py widen train 2 runs/OPTION/train_x2.yaml
    cliffbot eval --scenarios runs/OPTION/train_x2.yaml --seed 10000 --episodes 30 \\
        --policies behavior 'residual:BASE_RUNS' 'residual:OPTION_RUNS' --video 0 \\
        --out runs/OPTION/eval_x2
    cliffbot eval --suite full --episodes 30 --policies behavior 'residual:BASE_RUNS' \\
        'residual:OPTION_RUNS' --video 0 --out runs/OPTION/eval_test
    python scripts/residual_variant.py OPTION BASE SWEEP   # docs/OPTION.md

The options (:data:`VARIANTS`): ``residual_actions`` (the correction changes the rappeller's
drive and the winches only; ``BASE`` is the study's folder, whose ``residual`` runs correct all
8 entries), ``residual_context`` (the learner also observes the controller's view; its sweep
trains both arms, so ``BASE`` and ``SWEEP`` are the same folder), ``use_sde`` (gSDE
exploration; ``BASE`` is the residual_context sweep's folder), ``replay`` (failure replay,
train/replay.py; its sweep trains both arms too), ``residual_goal`` (the output moves the
controller's waypoint; both arms in its sweep) and ``residual_long`` (2,000,000 team steps a
run; ``BASE`` is the residual_goal sweep's folder, whose base runs had 250,000). A run belongs
to the option's arm when its config sets the option, to the base when it sets none of them.
Compared seed for seed: the selected policies (``best/``) on the train family's validation
seeds (``best/eval.json``), on the train family widened x2 (validation seeds) and, reported
beside the decision and never used for it, on the test families. Learned cells pool the five
training seeds (two-level bootstrap: :func:`train.stats.runs_rate_interval`, as the
benchmark's summary computes it); the controller's: Wilson. The decision rule is the sweep
file's, fixed before the runs.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from eval.output import atomic_write  # noqa: E402
from eval.report import table  # noqa: E402
from train.config import read_yaml  # noqa: E402
from train.stats import iqm, runs_rate_interval, wilson_interval  # noqa: E402

BASE, CONTROLLER, ROUTE = "residual", "behavior", "residual"


@dataclass(frozen=True)
class Variant:
    """How the page names an option: its title, what the option's runs do, what the base's do,
    the config's two possible decisions and, for an option that is no hyperparameter, whether a
    run's config takes it."""

    title: str
    does: str
    base_does: str
    takes: str
    keeps: str
    sets: Callable[[dict[str, Any]], bool] | None = None


VARIANTS = {
    "residual_actions": Variant(
        "The residual's correction without the anchors' drives",
        "its correction changing the rappeller's drive and the two winches only",
        "whose correction changes all 8 action entries",
        "takes `residual_actions`.",
        "keeps correcting all 8 entries.",
    ),
    "residual_context": Variant(
        "The residual with the controller's view in its observation",
        "its observation also carrying the controller's view (its belief relative to the "
        "waypoint, its sub-goal, each line's payout less the straight distance to the belief, "
        "the lines it believes caught, dead reckoning, its mode: `CONTEXT_NAMES` in "
        "train/residual.py)",
        "which observe the env and the controller's action only",
        "takes `residual_context`.",
        "keeps observing the env and the controller's action only.",
    ),
    "use_sde": Variant(
        "The residual exploring with gSDE",
        "exploring with gSDE (`use_sde: true`, `log_std_init: -2.5`: noise a function of the "
        "state, its matrix drawn once a rollout of 256 steps)",
        "which explore with independent Gaussian noise every cycle",
        "takes `use_sde`.",
        "keeps independent Gaussian exploration.",
    ),
    "replay": Variant(
        "The residual training again on the levels it failed",
        "training with failure replay (`replay: {p: 0.5, size: 256, tries: 4}`, "
        "train/replay.py: half of the training episodes replay one of the last 256 training "
        "seeds whose episode failed, each until it succeeds or has been replayed 4 times)",
        "whose training episodes are all fresh draws of the family",
        "takes `replay`.",
        "keeps drawing every training episode afresh.",
    ),
    "residual_goal": Variant(
        "The residual moving the controller's goal",
        "its two outputs moving the waypoint the controller is given by up to 2 m an axis "
        "(`residual_goal: 2.0`, train/residual.py), the team acting the controller's action on "
        "it",
        "whose correction changes all 8 action entries",
        "takes `residual_goal`.",
        "keeps correcting the controller's action.",
    ),
    "residual_long": Variant(
        "The residual trained for eight times the budget",
        "trained longer",
        "trained for the shorter budget",
        "takes the longer budget.",
        "keeps the shorter budget.",
        sets=lambda cfg: int(cfg["timesteps"]) >= 2_000_000,
    ),
}


def _config(run: Path) -> dict[str, Any]:
    return read_yaml(run / "config.yaml")


def arm_of(run: Path, option: str) -> str | None:
    """``residual+OPTION`` for a run whose config sets ``option``, :data:`BASE` for one that
    sets none of :data:`VARIANTS`, ``None`` (in neither arm) for one that sets another."""
    cfg = _config(run)
    if _sets(cfg, option):
        return f"{BASE}+{option}"
    return None if any(_sets(cfg, other) for other in VARIANTS) else BASE


def _sets(cfg: dict[str, Any], option: str) -> bool:
    rule = VARIANTS[option].sets
    return rule(cfg) if rule else bool(cfg["hyperparams"].get(option))


def _runs(folder: Path, option: str, arm: str) -> list[Path]:
    """The finished ``residual`` runs of ``folder`` in ``arm``, by name."""
    found = []
    for d in sorted(folder.glob(f"{ROUTE}*_s*")):
        if (d / "best" / "eval.json").is_file() and _config(d)["algo"] == ROUTE:
            if arm_of(d, option) == arm:
                found.append(d)
    return found


def validation(folder: Path, option: str, arm: str) -> dict[str, Any]:
    """The selected policies of the folder's finished ``residual`` runs of ``arm`` on the
    train family's validation seeds: ``{"seeds", "rate", "ci", "error"}``."""
    runs = _runs(folder, option, arm)
    if not runs:
        raise SystemExit(f"residual_variant: no finished {arm} run in {folder}")
    per_ep = [json.loads((d / "best" / "eval.json").read_text())["per_episode"] for d in runs]
    pooled = [float(e["success"]) for eps in per_ep for e in eps]
    return {
        "seeds": [_config(d)["seed"] for d in runs],
        "budgets": sorted({int(_config(d)["timesteps"]) for d in runs}),
        "rate": sum(pooled) / len(pooled),
        "ci": runs_rate_interval([{e["seed"]: float(e["success"]) for e in eps} for eps in per_ep]),
        "error": iqm([e["final_error_m"] for eps in per_ep for e in eps]),
        "runs": runs,
    }


def controller_validation(runs: list[Path]) -> dict[str, Any]:
    """The controller on the same validation seeds (each run's ``controller.json``, one level
    for all of them)."""
    levels = [json.loads((d / "controller.json").read_text()) for d in runs]
    per_ep = levels[0]["per_episode"]
    if any(lv["per_episode"] != per_ep for lv in levels):
        raise SystemExit("residual_variant: the runs measured different controllers")
    wins = sum(bool(e["success"]) for e in per_ep)
    return {
        "rate": wins / len(per_ep),
        "ci": wilson_interval(wins, len(per_ep)),
        "error": iqm([e["final_error_m"] for e in per_ep]),
    }


def benchmark(folder: Path, option: str) -> dict[str, dict[str, dict[str, Any]]]:
    """Per arm (or the controller) and scenario, a ``cliffbot eval`` run's cells."""
    path = folder / "summary.json"
    if not path.is_file():
        raise SystemExit(f"residual_variant: no summary.json in {folder} (run cliffbot eval)")
    summary = json.loads(path.read_text())
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for label in summary["policies"]:
        members = summary["members"][label]
        if label == CONTROLLER:
            arm = CONTROLLER
        else:
            arms = {arm_of(Path(m.split(":", 1)[1]), option) for m in members}
            if len(arms) != 1 or None in arms:
                raise SystemExit(f"residual_variant: {label} mixes arms or is in neither arm")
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


def commits(runs: list[Path]) -> list[str]:
    """The code commits the runs trained on (short)."""
    found = set()
    for d in runs:
        v = d / "versions.json"
        if v.is_file():
            found.add(str(json.loads(v.read_text()).get("git_commit") or "unknown")[:10])
    return sorted(found) or ["unknown"]


def verdict(a: dict[str, Any], b: dict[str, Any]) -> str:
    """``a`` against ``b``: ``wins``/``loses`` with disjoint success intervals, else ``ties``."""
    return "wins" if a["ci"][0] > b["ci"][1] else "loses" if a["ci"][1] < b["ci"][0] else "ties"


def decide(
    option: str, val: dict[str, dict[str, Any]], wide: dict[str, dict[str, Any]]
) -> tuple[bool, str]:
    """The rule of the sweep file: win on the widened validation, do not lose on the own."""
    variant, text = f"{BASE}+{option}", VARIANTS[option]
    on_wide, on_val = verdict(wide[variant], wide[BASE]), verdict(val[variant], val[BASE])
    keep = on_wide == "wins" and on_val != "loses"
    return keep, (
        f"With `{option}` the residual {on_wide} on the widened validation episodes and "
        f"{on_val} on the train family's validation seeds, so its config "
        + (text.takes if keep else text.keeps)
    )


def sweep_file(sweep: Path, option: str) -> str:
    """The sweep file the folder's ``sweep.json`` names (relative to the repository), else the
    option's usual name."""
    try:
        path = Path(json.loads((sweep / "sweep.json").read_text())["file"])
    except (OSError, ValueError, KeyError):
        return f"train/sweeps/{option}.yaml"
    return str(path.relative_to(REPO)) if path.is_relative_to(REPO) else str(path)


def selected_at(arm: dict[str, Any]) -> str:
    """The team steps at which each run's ``best/`` was saved (its ``summary.json``)."""
    steps = []
    for d in arm["runs"]:
        try:
            steps.append(
                f"{int(json.loads((d / 'summary.json').read_text())['best']['team_steps']):,}"
            )
        except (OSError, ValueError, KeyError, TypeError):
            steps.append("?")
    return ", ".join(steps)


def last_evaluation(arm: dict[str, Any]) -> str:
    """Each run's last in-training evaluation on the validation seeds (``evaluations.jsonl``),
    as a percentage: where training left the policy, whichever ``best/`` kept."""
    rates = []
    for d in arm["runs"]:
        try:
            lines = (d / "evaluations.jsonl").read_text().splitlines()
            rates.append(f"{100 * float(json.loads(lines[-1])['success_rate']):.0f}%")
        except (OSError, ValueError, KeyError, IndexError):
            rates.append("?")
    return ", ".join(rates)


def _budgets(arm: dict[str, Any]) -> str:
    return " or ".join(f"{b:,}" for b in arm["budgets"])


def _fmt(c: dict[str, Any] | None) -> str:
    if c is None:
        return "–"
    lo, hi = c["ci"]
    return f"{100 * c['rate']:.0f}% [{100 * lo:.0f}, {100 * hi:.0f}]; {c['error']:.3g} m"


def page(option: str, study: Path, sweep: Path, command: str) -> str:
    """The Markdown of docs/OPTION.md: ``study`` holds the base runs, ``sweep`` the option's
    (and the evaluations)."""
    variant, text = f"{BASE}+{option}", VARIANTS[option]
    base, ours = validation(study, option, BASE), validation(sweep, option, variant)
    val = {CONTROLLER: controller_validation(ours["runs"]), BASE: base, variant: ours}
    wide_all = benchmark(sweep / "eval_x2", option)
    (wide_name,) = wide_all[CONTROLLER].keys()
    wide = {arm: cells[wide_name] for arm, cells in wide_all.items()}
    keep, sentence = decide(option, val, wide)
    arms = (CONTROLLER, BASE, variant)
    body = [[f"`{a}`", _fmt(val.get(a)), _fmt(wide.get(a))] for a in arms]
    out = [
        f"# {text.title}",
        "",
        f"Generated by `{command}`; every number and verdict is computed from the run folders.",
        "",
        f"`residual` on the train family, seeds {', '.join(map(str, ours['seeds']))}, the "
        f"study's config, curriculum and selection, {text.does} "
        f"(`{sweep_file(sweep, option)}`), against runs of the study's `residual` config (seeds "
        f"{', '.join(map(str, base['seeds']))}, from `{study}`), {text.base_does}. Budget: "
        f"{_budgets(ours)} team steps a run, the base's {_budgets(base)}. Trained on "
        f"commit(s) {', '.join(commits(base['runs'] + ours['runs']))} (the runs' "
        "`versions.json`). Cells: success [95% interval]; final error IQM. Learned: the "
        "training seeds pooled, two-level bootstrap; controller: Wilson.",
        "",
        "## Validation (decides)",
        "",
        "The selected policies (`best/`) on the train family's 20 validation seeds "
        "(10,000 + i) and on 30 validation seeds of the train family widened x2 (`python "
        "scripts/curriculum.py widen train 2`); never a training seed, no test family.",
        "",
        table(["policy", "train (validation)", Path(wide_name).stem + " (validation)"], body),
        "",
        f"Each run's `best/` was saved at team steps {selected_at(base)} (`{BASE}`, seed "
        f"order) and {selected_at(ours)} (`{variant}`); a policy selected at 0 is the untrained "
        "one, the controller itself. Their last evaluations in training (the same 20 "
        f"validation seeds) scored {last_evaluation(base)} (`{BASE}`) and "
        f"{last_evaluation(ours)} (`{variant}`).",
        "",
        f"Decision (computed, the rule fixed before the runs): {sentence}",
        "",
    ]
    tests = benchmark(sweep / "eval_test", option)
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
        v, b, c = tests[variant][s], tests[BASE][s], tests[CONTROLLER][s]
        out.append(
            f"* `{s}`: `{variant}` {verdict(v, c)} against the controller and {verdict(v, b)} "
            f"against `{BASE}`; `{BASE}` {verdict(b, c)} against the controller."
        )
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("option", choices=sorted(VARIANTS), help="the residual option compared")
    p.add_argument("study", type=Path, help="the folder of the base residual runs")
    p.add_argument("sweep", type=Path, help="the option's sweep folder (and its evaluations)")
    p.add_argument("--out", type=Path, help="default docs/OPTION.md")
    a = p.parse_args(argv)
    args = sys.argv[1:] if argv is None else argv
    command = shlex.join(["python", "scripts/residual_variant.py", *args])  # quoted as typed
    out = a.out or REPO / "docs" / f"{a.option}.md"
    atomic_write(out, page(a.option, a.study, a.sweep, command))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
