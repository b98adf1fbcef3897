"""The learned-vs-scripted study's page (docs/results.md) from a finished sweep and its benchmark.

    cliffbot sweep train/sweeps/learned_vs_scripted.yaml --out runs/learned_vs_scripted
    python scripts/study.py runs/learned_vs_scripted            # writes docs/results.md

Reads every run folder of the sweep (``config.yaml``, ``evaluations.jsonl``: the validation
evaluations on the train family; ``controller.json``: the controller on the same validation
seeds; ``summary.json``) and the sweep's benchmark (``eval/summary.json``,
``eval/episodes.jsonl``). Every number and every verdict on the page is computed here from
those files: success per test family with 95% intervals (learned routes: all training seeds
pooled, the interval a two-level bootstrap over seeds and episodes,
:func:`train.stats.runs_rate_interval`, as the benchmark's summary computes it; scripted:
Wilson), final error, the probability of improvement over the controller on paired episodes,
wins and losses (disjoint intervals), the training curves and the time each route needs to
reach the controller's validation success.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from eval.output import atomic_write  # noqa: E402
from eval.report import table  # noqa: E402
from train.config import read_yaml  # noqa: E402

CONTROLLER = "behavior"
ROLE_ACTORS = ("ppo-roles", "residual-roles")  # routes with one actor per robot type
WEAK = 0.8  # a family where the controller succeeds less often than this is "weak" for it


def _jsonl(path: Path) -> list[dict[str, Any]]:
    return [json.loads(x) for x in path.read_text().splitlines() if x.strip()]


def load_runs(sweep: Path) -> dict[str, list[dict[str, Any]]]:
    """Per route, each finished run: seed, validation curve, controller level, cost."""
    runs: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for cfg_path in sorted(sweep.glob("*/config.yaml")):
        d = cfg_path.parent
        if not (d / "summary.json").exists():
            continue
        cfg = read_yaml(cfg_path)
        summary = json.loads((d / "summary.json").read_text())
        controller = json.loads((d / "controller.json").read_text())
        versions = json.loads((d / "versions.json").read_text())
        runs[cfg["algo"]].append(
            {
                "folder": d.name,
                "seed": cfg["seed"],
                "curve": _jsonl(d / "evaluations.jsonl"),
                "controller": controller["success_rate"],
                "summary": summary,
                "commit": versions.get("git_commit"),
                "radio": radio_ranges(cfg),
                "curriculum": cfg["hyperparams"].get("curriculum"),
                "best": json.loads((d / "best" / "eval.json").read_text()),
            }
        )
    return dict(runs)


def radio_ranges(cfg: dict[str, Any]) -> dict[str, Any]:
    """The radio faults a run drew per episode (``randomize.radio_*`` of its env kwargs)."""
    randomize = (cfg.get("env_kwargs") or {}).get("randomize") or {}
    return {k: v for k, v in randomize.items() if k.startswith("radio_")}


def _radio_trained(runs: dict[str, list[dict[str, Any]]]) -> dict[str, str]:
    """Per route whose runs drew radio faults: the ranges, in words."""
    out = {}
    for route, rs in runs.items():
        ranges = rs[0]["radio"]
        if ranges:
            out[route] = ", ".join(
                f"{k.removeprefix('radio_')} {v[0]}-{v[1]}" for k, v in ranges.items()
            )
    return out


def _curricula(runs: dict[str, list[dict[str, Any]]]) -> dict[str, str]:
    """Per route whose runs trained with a curriculum: its options, in words."""
    return {
        route: ", ".join(f"{k} {v}" for k, v in rs[0]["curriculum"].items())
        for route, rs in runs.items()
        if rs[0]["curriculum"]
    }


def reach(run: dict[str, Any]) -> dict[str, Any] | None:
    """The first validation evaluation at or above the controller's success on those seeds."""
    for e in run["curve"]:
        if e["success_rate"] >= run["controller"]:
            return e
    return None


def _pct(rate: float, ci: tuple[float, float]) -> str:
    return f"{100 * rate:.0f}% [{100 * ci[0]:.0f}, {100 * ci[1]:.0f}]"


def family_table(ev: Path) -> tuple[list[str], dict[str, dict[str, dict[str, Any]]]]:
    """Per policy (route name for learned groups) and family: success, interval, error, P."""
    summary = json.loads((ev / "summary.json").read_text())
    rows = _jsonl(ev / "episodes.jsonl")
    label_of = {}
    for label, members in summary["members"].items():
        kind = members[0].split(":", 1)[0]
        label_of[label] = kind if len(members) > 1 or ":" in members[0] else label
    outcomes: dict[tuple[str, str], dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    member_group = {m: g for g, ms in summary["members"].items() for m in ms}
    for r in rows:
        g = member_group[r["policy"]]
        outcomes[(g, r["scenario"])][r["policy"]].append(float(r["success"]))
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for group, per_family in summary["per_scenario"].items():
        name = label_of[group]
        out[name] = {}
        for fam, cell in per_family.items():
            per_member = list(outcomes[(group, fam)].values())
            learned = len(summary["members"][group]) > 1
            ci = tuple(cell["success_ci95"])  # learned: two-level (eval.summary.summarize)
            seed_rates = [sum(m) / len(m) for m in per_member]
            imp = cell.get("improvement_over_behavior") or {}
            out[name][fam] = {
                "success": cell["success_rate"],
                "ci": ci,
                "seed_rates": seed_rates if learned else None,
                "error_iqm": cell["final_error_m"]["iqm"],
                "p_return": (imp.get("return") or {}).get("p"),
                "p_error": (imp.get("final_error_m") or {}).get("p"),
                "p_error_ci": (imp.get("final_error_m") or {}).get("ci95"),
            }
    return summary["scenarios"], out


def verdict(cell: dict[str, Any], ref: dict[str, Any]) -> str:
    """``wins``/``loses`` when the 95% success intervals are disjoint, else ``ties``."""
    if cell["ci"][0] > ref["ci"][1]:
        return "wins"
    if cell["ci"][1] < ref["ci"][0]:
        return "loses"
    return "ties"


def curves_figure(runs: dict[str, list[dict[str, Any]]], path: Path) -> None:
    """Validation success vs team steps and vs wall time, every seed of every route."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (route, rs) in enumerate(sorted(runs.items())):
        for j, run in enumerate(rs):
            steps = [e["team_steps"] for e in run["curve"]]
            wall = [e["wall_time_s"] / 60 for e in run["curve"]]
            succ = [100 * e["success_rate"] for e in run["curve"]]
            kw = {"color": colors[k % len(colors)], "alpha": 0.7, "lw": 1.2}
            axes[0].plot(steps, succ, label=route if j == 0 else None, **kw)
            axes[1].plot(wall, succ, **kw)
    level = 100 * statistics.mean(r["controller"] for rs in runs.values() for r in rs)
    for ax in axes:
        ax.axhline(level, color="k", ls="--", lw=1, label="behavior controller")
        ax.grid(alpha=0.3)
    axes[0].set(xlabel="team steps", ylabel="validation success (%)")
    axes[1].set(xlabel="wall time (min, one core, shared)")
    axes[0].legend(fontsize=8)
    fig.suptitle("Training curves on the train family's validation seeds (all seeds)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def recommended(runs: dict[str, list[dict[str, Any]]]) -> dict[str, dict[str, Any]]:
    """Per route, the seed whose best/ scored highest on the train family's validation seeds
    (success, then return; ties to the lower seed): chosen without looking at a test family."""
    key = lambda r: (r["best"]["success_rate"], r["best"]["return_mean"], -r["seed"])  # noqa: E731
    return {route: max(rs, key=key) for route, rs in runs.items()}


def _eval_flags(sweep: Path) -> list[str]:
    """The benchmark's flags as the sweep ran it (policies and output folder left out)."""
    argv = json.loads((sweep / "sweep.json").read_text()).get("evaluation", {}).get("argv", [])
    flags, skip = [], False
    for a in argv:
        if a.startswith("--"):
            skip = a in ("--policies", "--out")
            if not skip and a != "--no-progress":
                flags.append(a)
        elif not skip:
            flags.append(a)
    return flags


def _fmt_minutes(seconds: float) -> str:
    return f"{seconds / 60:.1f} min"


def page(
    sweep: Path,
    runs: dict[str, list[dict[str, Any]]],
    figure: Path,
    command: str,
    radio: bool = False,
) -> str:
    """The Markdown of docs/results.md (``radio``: a radio section follows it)."""
    families, table_ = family_table(sweep / "eval")
    routes = sorted(runs)
    scripted = [p for p in table_ if p not in runs]
    ref = table_[CONTROLLER]
    any_run = next(iter(runs.values()))[0]
    budget = any_run["summary"]["team_steps"]
    n_eval = any_run["curve"][-1]["episodes"]
    commits = sorted({r["commit"] or "?" for rs in runs.values() for r in rs})
    radio_trained = _radio_trained(runs)
    episodes = json.loads((sweep / "eval" / "summary.json").read_text())["aggregate"]
    per_family_n = episodes[CONTROLLER]["episodes"] // len(families)
    parallel = json.loads((sweep / "sweep.json").read_text())["max_parallel"]
    out = [
        "# Results: learned policies against the paper's controller",
        "",
        f"Generated by `{command}` from the study's sweep",
        "(`cliffbot sweep train/sweeps/learned_vs_scripted.yaml`) and its benchmark; every",
        "number and verdict below is computed from those files. Do not edit by hand.",
        "",
        "## Setup",
        "",
        f"* Routes {', '.join(f'`{r}`' for r in routes)}, "
        f"{min(len(rs) for rs in runs.values())} training seeds each, "
        f"about {budget:,} team steps a run, on the `train` family only.",
        f"* Selection: each run keeps the policy (`best/`) that scored highest on {n_eval} "
        "validation episodes of the train family (seeds 10,000 + i, never a training episode's "
        "seed); the recommended seed of a route is the one whose `best/` scored highest there. "
        "No test family is seen before the final benchmark.",
        f"* Test: {len(families)} test families ({', '.join(families)}), {per_family_n} episodes "
        "each (seeds 100,000 + i), paired: every policy and training seed meets the same "
        f"episodes (`cliffbot eval {' '.join(_eval_flags(sweep))}`).",
        "* Learned cells pool all seeds: success with a 95% two-level bootstrap interval "
        "(training seeds, then episodes); scripted cells: Wilson interval. `seeds a-b%` is the "
        "range of the seeds' own success rates.",
        f"* Code: commit(s) {', '.join(c[:10] for c in commits)}; 2-core machine, at most one "
        f"core a run (up to {parallel} runs at once: `sweep.json`) and other work beside: rates "
        "are lower and wall times longer than on a quiet core.",
        *[
            f"* `{route}` trains and validates with radio faults drawn per episode ({ranges}; "
            "the PettingZoo env's radio); the test benchmark below runs it on the clean radio"
            + (", the radio section at the end under each condition." if radio else ".")
            for route, ranges in radio_trained.items()
        ],
        *[
            f"* `{route}` trains with the curriculum of train/curriculum.py ({c}; its config "
            "took it on validation alone, [curriculum.md](curriculum.md)); validation and the "
            "benchmark run the families as they are."
            for route, c in _curricula(runs).items()
        ],
        "",
        "## Success per test family",
        "",
    ]
    policies = [*scripted, *routes]
    head = ["family", *[f"`{p}`" for p in policies]]

    def success(c: dict[str, Any]) -> str:
        text = _pct(c["success"], c["ci"])
        if c["seed_rates"]:
            lo, hi = min(c["seed_rates"]), max(c["seed_rates"])
            text += f" (seeds {100 * lo:.0f}-{100 * hi:.0f}%)"
        return text

    out.append(table(head, [[f, *[success(table_[p][f]) for p in policies]] for f in families]))
    out += ["", "## Final error (IQM over episodes, m)", ""]
    errors = [[f, *[f"{table_[p][f]['error_iqm']:.3f}" for p in policies]] for f in families]
    out.append(table(head, errors))
    out += [
        "",
        "## Each route against the controller (`behavior`)",
        "",
        "A route *wins* (or *loses*) a family when its 95% success interval lies wholly above",
        "(below) the controller's; P(...) is the probability of improvement on paired episodes",
        "(1 better, 1/2 tie, 0 worse, averaged).",
        "",
        "| route | family | success verdict | P(return > behavior) | P(error < behavior) [95%] |",
        "|---|---|---|---|---|",
    ]
    wins: dict[str, list[str]] = defaultdict(list)
    losses: dict[str, list[str]] = defaultdict(list)
    closer: dict[str, list[str]] = defaultdict(list)  # P(error < behavior) interval above 1/2
    for route in routes:
        for fam in families:
            c = table_[route][fam]
            v = verdict(c, ref[fam])
            if v != "ties":
                (wins if v == "wins" else losses)[route].append(fam)
            p_r = "–" if c["p_return"] is None else f"{c['p_return']:.2f}"
            p_e = "–" if c["p_error"] is None else f"{c['p_error']:.2f}"
            if c["p_error_ci"]:
                p_e += f" [{c['p_error_ci'][0]:.2f}, {c['p_error_ci'][1]:.2f}]"
                if c["p_error_ci"][0] > 0.5:
                    closer[route].append(fam)
            out.append(f"| `{route}` | {fam} | {v} | {p_r} | {p_e} |")
    out += ["", "In words (computed):", ""]
    for route in routes:
        ties = [f for f in families if f not in wins[route] and f not in losses[route]]
        w, lo, t = (", ".join(x) or "none" for x in (wins[route], losses[route], ties))
        c = ", ".join(closer[route]) or "none"
        out.append(
            f"* `{route}`: success wins on {w}, loses on {lo}, ties on {t}; final error closer "
            f"to the goal than the controller's on paired episodes (P interval above 1/2) on {c}."
        )
    weak = [f for f in families if ref[f]["success"] < WEAK]
    rec = recommended(runs)
    out += ["", "## The study's targets (computed)", ""]
    out.append(
        f"* Families where the controller is weak (success below {100 * WEAK:.0f}%): "
        + (", ".join(weak) or "none")
        + "."
    )
    for fam in weak:
        beaten_by = [r for r in routes if fam in wins[r]]
        out.append(
            f"  * {fam}: "
            + (
                f"beaten with disjoint intervals by {', '.join(f'`{r}`' for r in beaten_by)}"
                if beaten_by
                else "no route beats the controller with disjoint intervals: target not met"
            )
            + "."
        )
    if "nominal" in families:
        for route in routes:
            v = verdict(table_[route]["nominal"], ref["nominal"])
            worse = "worse" if v == "loses" else "not worse"
            out.append(f"* nominal, `{route}`: {worse} than the controller beyond the intervals.")
    out += [
        "",
        "## Training curves",
        "",
        f"![training curves]({figure.relative_to(figure.parents[1])})",
        "",
        f"Validation success (train family, {n_eval} fixed seeds) of every seed of every route",
        "against team steps and wall time; the dashed line is the controller on the same seeds.",
        "",
        "## Time to the controller's validation success",
        "",
        *(
            [
                "The controller's level is its success on the validation seeds over the clean "
                "radio; "
                + ", ".join(f"`{r}`" for r in radio_trained)
                + " validates under its drawn radio faults, a harder test than the "
                "controller's.",
                "",
            ]
            if radio_trained
            else []
        ),
        "| route | seeds reaching it | team steps (median of those) | wall time (median) |",
        "|---|---|---|---|",
    ]
    for route in routes:
        hits = [e for e in (reach(r) for r in runs[route]) if e is not None]
        if hits:
            steps = statistics.median(e["team_steps"] for e in hits)
            wall = statistics.median(e["wall_time_s"] for e in hits)
            out.append(
                f"| `{route}` | {len(hits)} of {len(runs[route])} | {steps:,.0f} | "
                f"{_fmt_minutes(wall)} |"
            )
        else:
            out.append(f"| `{route}` | 0 of {len(runs[route])} | never | never |")
    out += [
        "",
        "## Training cost",
        "",
        "| route | runs | team steps/s (median) | wall time a run (median) | env share |",
        "|---|---|---|---|---|",
    ]
    for route in routes:
        s = [r["summary"] for r in runs[route]]
        out.append(
            f"| `{route}` | {len(s)} | {statistics.median(x['team_steps_per_s'] for x in s):,.0f}"
            f" | {_fmt_minutes(statistics.median(x['final_eval']['wall_time_s'] for x in s))}"
            f" | {100 * statistics.median(x['env_time_fraction'] for x in s):.0f}% |"
        )
    out += [
        "",
        "## Recommended policies (shipped in `train/pretrained/`)",
        "",
        "| route | seed | validation success of its best/ | at team steps |",
        "|---|---|---|---|",
    ]
    for route in routes:
        r = rec[route]
        out.append(
            f"| `{route}` | {r['seed']} | {100 * r['best']['success_rate']:.0f}% | "
            f"{r['best']['team_steps']:,} |"
        )
    return "\n".join(out) + "\n"


RADIO_HEAD = [
    "## Decentralised over the radio: learned roles against the decentralised controller",
    "",
    "Each robot acts on its own observation and the team state received over the radio;",
    "learned routes pool their training seeds (success intervals: the two-level bootstrap over",
    "seeds and episodes, as above). Every benchmark below runs the decentralised controller on",
    "the same paired episodes.",
    "",
]


def radio_section(radio: Path, command: str) -> str:
    """One decentralised evaluation's part of the section, as ``cliffbot eval --radio``
    computed it."""
    lines = (radio / "report.md").read_text().splitlines()
    start = next(i for i, x in enumerate(lines) if x.startswith("#") and "radio condition" in x)
    level = len(lines[start]) - len(lines[start].lstrip("#"))
    end = next(
        (
            i
            for i in range(start + 1, len(lines))
            if lines[i].startswith("#") and len(lines[i]) - len(lines[i].lstrip("#")) <= level
        ),
        len(lines),
    )
    head = [f"### From `{command}`", "", "(its report's section, verdicts computed there)", ""]
    return "\n".join(head + lines[start + 1 : end] + radio_families(radio)).rstrip() + "\n"


def radio_families(radio: Path) -> list[str]:
    """Success per family and radio condition, per policy: the pooled episodes' rate with its
    95% interval as the benchmark computed it (a policy given as several training runs: the
    two-level bootstrap over the runs, then their episodes; the controller: Wilson)."""
    summary = json.loads((radio / "summary.json").read_text())
    conditions = summary["radio"]["conditions"]
    per = summary["per_scenario"]
    policies = list(per)
    families = list(dict.fromkeys(k.split("@", 1)[0] for k in per[policies[0]]))
    out = [
        "",
        "Per family and radio condition: success [95%; training runs: two-level bootstrap "
        "over the runs and their episodes; the controller: Wilson].",
        "",
    ]
    for fam in families:
        rows = []
        for p in policies:
            cells = [per[p][f"{fam}@{c}"] for c in conditions]
            rows.append([f"`{p}`", *(_pct(c["success_rate"], c["success_ci95"]) for c in cells)])
        out += [f"`{fam}`:", "", table(["policy", *[f"`{c}`" for c in conditions]], rows), ""]
    return out


def ship(sweep: Path, runs: dict[str, list[dict[str, Any]]], out: Path) -> None:
    """Export each route's recommended seed to ``out/<route>_train``; for the routes with an
    actor per robot type, each type's actor alone in its ``roles/`` (:mod:`train.roles`)."""
    import shutil

    from train.provenance import export_policy
    from train.roles import export_roles

    for route, run in recommended(runs).items():
        dest = out / f"{route}_train"
        shutil.rmtree(dest / "roles", ignore_errors=True)  # made below, from the new policy
        export_policy(sweep / run["folder"], dest, policy="best")
        if route in ROLE_ACTORS:
            export_roles(dest, dest / "roles")
        print(f"shipped {route} seed {run['seed']} -> {dest}")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("sweep", type=Path, help="the study's sweep folder (with eval/)")
    p.add_argument("--out", type=Path, default=REPO / "docs" / "results.md")
    p.add_argument("--ship", type=Path, help="export each route's recommended policy here")
    p.add_argument(
        "--radio",
        type=Path,
        nargs="+",
        default=[],
        help="`cliffbot eval --radio` folders to include",
    )
    args = p.parse_args(argv)
    runs = load_runs(args.sweep)
    if not runs or not (args.sweep / "eval" / "summary.json").exists():
        print(f"study: {args.sweep} has no finished runs or no eval/ benchmark", file=sys.stderr)
        return 2
    figure = args.out.parent / "figures" / "study_curves.png"
    curves_figure(runs, figure)
    argv = sys.argv[1:] if argv is None else argv
    command = " ".join(["python scripts/study.py", *argv])
    text = page(args.sweep, runs, figure, command, radio=bool(args.radio))
    if args.radio:
        text += "\n" + "\n".join(RADIO_HEAD)
    for radio in args.radio:
        command = json.loads((radio / "run.json").read_text())["command"]
        text += "\n" + radio_section(radio, command)
    atomic_write(args.out, text)
    print(f"wrote {args.out} and {figure}")
    if args.ship:
        ship(args.sweep, runs, args.ship)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
