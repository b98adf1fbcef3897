"""``scripts/curriculum.py``: its cells, verdicts and decision on run folders and episode files
built so the answer is known, and its widened family against ``widen`` itself."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import pytest
from conftest import REPO

_spec = importlib.util.spec_from_file_location(
    "curriculum_page", REPO / "scripts" / "curriculum.py"
)
assert _spec is not None and _spec.loader is not None
page = importlib.util.module_from_spec(_spec)
sys.modules["curriculum_page"] = page
_spec.loader.exec_module(page)

SEEDS = (0, 1, 2)


def _runs(root: Path, wins: int, curriculum: bool) -> None:
    """``residual`` runs whose selected policy succeeds on ``wins`` of 20 validation seeds."""
    for seed in SEEDS:
        d = root / f"residual_s{seed}"
        (d / "best").mkdir(parents=True)
        hp = {"curriculum": {"max_scale": 4.0}} if curriculum else {}
        cfg = {"algo": "residual", "seed": seed, "hyperparams": hp}
        (d / "config.yaml").write_text(json.dumps(cfg))
        (d / "summary.json").write_text(json.dumps({"team_steps_per_s": 400.0}))
        ev = {"per_episode": [{"seed": 10000 + i, "success": i < wins, "final_error_m": 0.1}
                              for i in range(20)]}  # fmt: skip
        (d / "best" / "eval.json").write_text(json.dumps(ev))
        if curriculum:
            row = {"team_steps": 4096 * (seed + 1), "stage": 1, "scale": 1.5, "success": 0.9}
            (d / "curriculum.jsonl").write_text(json.dumps(row) + "\n")


def _episodes(folder: Path, scenario: str, rates: dict[str, float], ctrl_error: float) -> None:
    """30 episodes per policy: ``rates[policy]`` of them succeed (controller ``behavior``)."""
    folder.mkdir(parents=True, exist_ok=True)
    rows = []
    for policy, rate in rates.items():
        for i in range(30):
            error = ctrl_error if policy == "behavior" else 0.2
            rows.append(
                {"policy": policy, "scenario": scenario, "seed": 100000 + i,
                 "success": i < round(30 * rate), "final_error_m": error}
            )  # fmt: skip
    with (folder / "episodes.jsonl").open("a") as f:
        f.writelines(json.dumps(r) + "\n" for r in rows)


def _study(tmp: Path, wide_rate: float) -> tuple[Path, Path]:
    study, sweep = tmp / "study", tmp / "curriculum"
    _runs(study, wins=18, curriculum=False)
    _runs(sweep, wins=18, curriculum=True)
    base = {f"residual:{study}/residual_s{s}": 0.2 for s in SEEDS}
    cur = {f"residual:{sweep}/residual_s{s}": wide_rate for s in SEEDS}
    _episodes(sweep / "eval_x2_study", "train_x2", {"behavior": 0.5, **base}, 0.1)
    _episodes(sweep / "eval_x2_residual", "train_x2", {"behavior": 0.5, **cur}, 0.1)
    _episodes(sweep / "eval_test_study", "rock_corners", {"behavior": 0.4, **base}, 0.1)
    _episodes(sweep / "eval_test_residual", "rock_corners", {"behavior": 0.4, **cur}, 0.1)
    return study, sweep


def test_decision_and_verdicts_follow_the_episodes(tmp_path: Path) -> None:
    study, sweep = _study(tmp_path / "a", wide_rate=1.0)
    text = page.page(study, sweep, "cmd")
    assert "| `residual` | 90% [" in text  # 18 of 20 validation seeds
    # all 30 shared episodes solved: Wilson(30, 30), 30 / 33.84 = 0.886
    assert "| `residual+curriculum` | 90% [" in text and "100% [89, 100]; 0.2 m" in text
    assert "| `behavior` | – | 50% [" in text or "| `behavior` | 50% [" in text
    assert "* `train_x2`: `residual+curriculum` wins against the controller and wins" in text
    assert "it wins on the widened validation episodes and ties on the train family's" in text
    assert "its config takes the curriculum." in text
    # test families: 100% against the study's 20% and the controller's 40%
    assert "* `rock_corners`: `residual+curriculum` wins against the controller and wins" in text
    assert "| `residual` | 20% [" in text
    assert "x1.5 at 4,096" in text and "x1.5 at 12,288" in text
    same = page.page(*_study(tmp_path / "b", wide_rate=0.2), "cmd")
    assert "it ties on the widened validation episodes" in same
    assert "its config keeps training without it." in same


def test_unpaired_controller_episodes_are_refused(tmp_path: Path) -> None:
    study, sweep = _study(tmp_path, wide_rate=1.0)
    # a benchmark of a commit whose trajectories agree to 1e-9 pairs with the others
    _episodes(sweep / "eval_test_later", "rock_corners", {"behavior": 0.4}, 0.1 + 1e-9)
    assert "rock_corners" in page.page(study, sweep, "cmd")
    _episodes(sweep / "eval_test_study", "rock_corners", {"behavior": 0.4}, 0.3)  # others
    with pytest.raises(SystemExit, match="differs"):
        page.page(study, sweep, "cmd")
    with pytest.raises(SystemExit, match="no run config.yaml"):
        page._group(f"residual:{tmp_path}/nowhere")


def test_widened_family_draws_widen(tmp_path: Path) -> None:
    """The written YAML, read back as a scenario, has ``widen``'s ranges (x3: anchors 40-80 kg
    become 30-90, rocks 0-2 become 0-6)."""
    from cliffbot_env.envs.cliff_descent import resolve_scenario

    out = tmp_path / "train_x3.yaml"
    page.widen_family("train", 3.0, out)
    r = resolve_scenario(str(out), {}).randomize
    assert r.anchor_mass == pytest.approx((30.0, 90.0))
    assert r.rocks == (0, 6) and r.gravity == ("earth", "mars")
