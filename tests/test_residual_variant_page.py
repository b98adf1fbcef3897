"""``scripts/residual_variant.py``: its cells and decision on run folders and benchmark summaries
built so the answer is known."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import pytest
from conftest import REPO

_spec = importlib.util.spec_from_file_location(
    "residual_variant_page", REPO / "scripts" / "residual_variant.py"
)
assert _spec is not None and _spec.loader is not None
page = importlib.util.module_from_spec(_spec)
sys.modules["residual_variant_page"] = page
_spec.loader.exec_module(page)

ACTIONS = ["drive_x", "drive_y", "winch_l", "winch_r"]


def _runs(root: Path, wins: list[int], hp: dict | None, prefix: str = "residual") -> list[str]:
    """One residual run per seed; seed i's best/ succeeds on ``wins[i]`` of 20 episodes."""
    members = []
    for seed, w in enumerate(wins):
        d = root / f"{prefix}_s{seed}"
        (d / "best").mkdir(parents=True)
        hp = hp or {}
        cfg = {"algo": "residual", "seed": seed, "timesteps": 500000, "hyperparams": hp}
        (d / "config.yaml").write_text(json.dumps(cfg))
        eps = [{"seed": 10000 + i, "success": i < w, "final_error_m": 0.1} for i in range(20)]
        (d / "best" / "eval.json").write_text(json.dumps({"per_episode": eps}))
        ctrl = [{"success": i < 18, "final_error_m": 0.1} for i in range(20)]
        (d / "controller.json").write_text(json.dumps({"per_episode": ctrl}))
        members.append(f"residual:{d}")
    return members


def _summary(folder: Path, cells: dict[str, dict[str, tuple[float, float, float]]], members):
    """A benchmark summary: per label, per scenario ``(rate, lo, hi)``."""
    folder.mkdir(parents=True)
    per = {
        label: {
            s: {"success_rate": r, "success_ci95": [lo, hi], "final_error_m": {"iqm": 0.1}}
            for s, (r, lo, hi) in by.items()
        }  # fmt: skip
        for label, by in cells.items()
    }
    summary = {"policies": list(cells), "members": members, "per_scenario": per}
    (folder / "summary.json").write_text(json.dumps(summary))


@pytest.mark.parametrize(
    ("variant_x2", "variant_val", "takes"),
    [
        ((0.9, 0.85, 0.95), [16, 16, 16, 16, 16], True),  # wins wide, ties own: takes it
        ((0.9, 0.75, 0.95), [16, 16, 16, 16, 16], False),  # ties wide (0.75 < base's 0.8)
        ((0.9, 0.85, 0.95), [2, 2, 2, 2, 2], False),  # wins wide but loses on its own seeds
    ],
)
def test_decision_follows_the_rule(tmp_path, variant_x2, variant_val, takes) -> None:
    study, sweep = tmp_path / "study", tmp_path / "sweep"
    base = _runs(study, [16, 17, 16, 17, 16], None)
    variant = _runs(sweep, variant_val, {"residual_actions": ACTIONS})
    members = {"behavior": ["behavior"], "residual:a": base, "residual:b": variant}
    wide = "runs/x/train_x2.yaml"  # a YAML scenario's label is its path
    x2 = {"behavior": {wide: (0.7, 0.5, 0.8)}, "residual:a": {wide: (0.7, 0.6, 0.8)},
          "residual:b": {wide: variant_x2}}  # fmt: skip
    _summary(sweep / "eval_x2", x2, members)
    test = {"behavior": {"rock": (0.4, 0.3, 0.6), "nominal": (1.0, 0.9, 1.0)},
            "residual:a": {"rock": (0.4, 0.3, 0.5), "nominal": (1.0, 1.0, 1.0)},
            "residual:b": {"rock": (0.8, 0.7, 0.9), "nominal": (1.0, 1.0, 1.0)}}  # fmt: skip
    _summary(sweep / "eval_test", test, members)
    text = page.page("residual_actions", study, sweep, "cmd")
    assert ("takes `residual_actions`." in text) is takes
    assert ("keeps correcting all 8 entries." in text) is not takes
    # the controller's validation level: 18 of 20 (Wilson), from the runs' controller.json
    assert "| policy | train (validation) | train_x2 (validation) |" in text
    assert "| `behavior` | 90% [70, 97]; 0.1 m | 70% [50, 80]; 0.1 m |" in text
    assert "| `residual` | 82% [" in text  # 82 of 100 pooled
    assert (
        "* `rock`: `residual+residual_actions` wins against the controller and wins against "
        "`residual`; `residual` ties against the controller." in text
    )
    assert "* `nominal`: `residual+residual_actions` ties against the controller" in text


def test_the_study_must_hold_base_runs(tmp_path) -> None:
    _runs(tmp_path / "study", [10] * 5, {"residual_actions": ACTIONS})
    _runs(tmp_path / "sweep", [10] * 5, {"residual_actions": ACTIONS})
    with pytest.raises(SystemExit, match="no finished residual run in"):
        page.page("residual_actions", tmp_path / "study", tmp_path / "sweep", "cmd")


def test_one_sweep_with_both_arms_splits_by_the_option(tmp_path) -> None:
    """``residual_context``'s sweep trains both arms: its runs are told apart by their config
    (and a residual-roles run beside them is no residual run)."""
    base = _runs(tmp_path, [10] * 5, {"residual_context": False}, "residual_residual_context-false")
    ours = _runs(tmp_path, [20] * 5, {"residual_context": True}, "residual_residual_context-true")
    roles = tmp_path / "residual-roles_s0"
    (roles / "best").mkdir(parents=True)
    (roles / "config.yaml").write_text(json.dumps({"algo": "residual-roles", "hyperparams": {}}))
    (roles / "best" / "eval.json").write_text(json.dumps({"per_episode": []}))
    assert page.validation(tmp_path, "residual_context", "residual")["rate"] == 0.5
    assert page.validation(tmp_path, "residual_context", "residual+residual_context")["rate"] == 1
    members = {"behavior": ["behavior"], "residual:a": base, "residual:b": ours}
    wide = "train_x2.yaml"
    x2 = {"behavior": {wide: (0.7, 0.5, 0.8)}, "residual:a": {wide: (0.7, 0.6, 0.8)},
          "residual:b": {wide: (0.9, 0.85, 0.95)}}  # fmt: skip
    _summary(tmp_path / "eval_x2", x2, members)
    test = {k: {"rock": v[wide]} for k, v in x2.items()}
    _summary(tmp_path / "eval_test", test, members)
    text = page.page("residual_context", tmp_path, tmp_path, "cmd")
    assert text.startswith("# The residual with the controller's view in its observation")
    assert "so its config takes `residual_context`." in text
    assert "Budget: 500,000 team steps a run, the base's 500,000." in text
    assert "* `rock`: `residual+residual_context` wins against the controller" in text


def test_validation_pools_the_seeds_with_the_two_level_bootstrap(tmp_path) -> None:
    """Seeds solving 0, 20, 0, 20, 20 of 20: the runs resampled are 5 draws of a 3-in-5 coin,
    whose mean is at most 1/5 with probability 0.087 and 5/5 with 0.078 (episodes within a
    constant run change nothing): the 95% interval is [0.2, 1.0], not Wilson's [0.50, 0.69]."""
    _runs(tmp_path, [0, 20, 0, 20, 20], None)
    cell = page.validation(tmp_path, "residual_actions", "residual")
    assert cell["rate"] == 0.6 and cell["ci"] == pytest.approx((0.2, 1.0))


def test_a_run_with_another_option_is_in_neither_arm(tmp_path) -> None:
    """``use_sde``'s base is the residual_context sweep's folder: its ``residual_context: true``
    runs are no base runs (5 plain runs at 10 of 20, 5 with the context at 20 of 20)."""
    plain = _runs(
        tmp_path, [10] * 5, {"residual_context": False}, "residual_residual_context-false"
    )
    context = _runs(
        tmp_path, [20] * 5, {"residual_context": True}, "residual_residual_context-true"
    )
    base = page.validation(tmp_path, "use_sde", "residual")
    assert base["rate"] == 0.5 and len(base["runs"]) == 5
    _summary(tmp_path / "eval", {"residual:a": {"rock": (1, 1, 1)}}, {"residual:a": context})
    with pytest.raises(SystemExit, match="in neither arm"):
        page.benchmark(tmp_path / "eval", "use_sde")
    assert plain  # the plain runs are the base arm above


def test_the_page_names_the_sweep_file_run_and_when_each_best_was_saved(tmp_path) -> None:
    _runs(tmp_path, [10, 10], None)
    for seed, steps in enumerate([0, 102400]):
        best = {"best": {"team_steps": steps}}
        (tmp_path / f"residual_s{seed}" / "summary.json").write_text(json.dumps(best))
        evals = [
            {"team_steps": 0, "success_rate": 0.9},
            {"team_steps": 9, "success_rate": seed / 4},
        ]
        lines = "\n".join(json.dumps(e) for e in evals) + "\n"
        (tmp_path / f"residual_s{seed}" / "evaluations.jsonl").write_text(lines)
    cell = page.validation(tmp_path, "use_sde", "residual")
    assert page.selected_at(cell) == "0, 102,400"
    assert page.last_evaluation(cell) == "0%, 25%"
    assert page.sweep_file(tmp_path, "use_sde") == "train/sweeps/use_sde.yaml"  # no sweep.json
    run_file = {"file": str(REPO / "train" / "sweeps" / "residual_sde.yaml")}
    (tmp_path / "sweep.json").write_text(json.dumps(run_file))
    assert page.sweep_file(tmp_path, "use_sde") == "train/sweeps/residual_sde.yaml"
