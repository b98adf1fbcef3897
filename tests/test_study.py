"""``scripts/study.py``: its verdicts and selections, on data built so the answer is known."""

from __future__ import annotations

import importlib.util
import json
import sys

from conftest import REPO

_spec = importlib.util.spec_from_file_location("study", REPO / "scripts" / "study.py")
assert _spec is not None and _spec.loader is not None
study = importlib.util.module_from_spec(_spec)
sys.modules["study"] = study
_spec.loader.exec_module(study)


def test_a_route_wins_or_loses_only_with_disjoint_intervals() -> None:
    ref = {"ci": (0.40, 0.60)}
    assert study.verdict({"ci": (0.61, 0.90)}, ref) == "wins"
    assert study.verdict({"ci": (0.10, 0.39)}, ref) == "loses"
    assert study.verdict({"ci": (0.55, 0.90)}, ref) == "ties"
    assert study.verdict({"ci": (0.10, 0.45)}, ref) == "ties"


def test_time_to_the_controllers_level_is_the_first_evaluation_at_or_above_it() -> None:
    curve = [{"team_steps": s, "success_rate": r} for s, r in [(0, 0.1), (5, 0.85), (9, 0.9)]]
    assert study.reach({"curve": curve, "controller": 0.85})["team_steps"] == 5
    assert study.reach({"curve": curve, "controller": 0.95}) is None


def test_the_recommended_seed_is_chosen_on_validation_only() -> None:
    def run(seed: int, success: float, ret: float) -> dict:
        return {"seed": seed, "best": {"success_rate": success, "return_mean": ret}}

    runs = {"ppo": [run(0, 0.8, 5.0), run(1, 0.9, 1.0), run(2, 0.9, 2.0), run(3, 0.9, 2.0)]}
    assert study.recommended(runs)["ppo"]["seed"] == 2  # best success, then return, then seed


def test_the_radio_section_is_taken_whole_from_the_radio_report(tmp_path) -> None:
    report = "# Report\n\n## Per radio condition (decentralised)\n\nTABLE\n\n### sub\n\nX\n"
    report += "\n## Next\n\nY\n"
    (tmp_path / "report.md").write_text(report)
    cell = {
        "nominal@clean": {"success_rate": 0.5, "success_ci95": [0.3, 0.7]},
        "nominal@dropout=0.3": {"success_rate": 0.25, "success_ci95": [0.1, 0.45]},
    }
    summary = {"radio": {"conditions": ["clean", "dropout=0.3"]}, "per_scenario": {"mappo": cell}}
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    text = study.radio_section(tmp_path, "cliffbot eval --radio clean")
    assert "TABLE" in text and "### sub" in text and "X" in text
    assert "Y" not in text and "## Next" not in text and "`cliffbot eval --radio clean`" in text
    # per family, each policy's cells in the conditions' order, with the benchmark's interval
    assert "`nominal`:\n\n| policy | `clean` | `dropout=0.3` |" in text
    assert "| `mappo` | 50% [30, 70] | 25% [10, 45] |" in text


def test_routes_trained_with_radio_faults_are_named_with_their_ranges() -> None:
    faulty = {"env_kwargs": {"randomize": {"radio_latency_s": [0.0, 0.3], "slope_deg": [1, 2]}}}
    assert study.radio_ranges(faulty) == {"radio_latency_s": [0.0, 0.3]}
    assert study.radio_ranges({"env_kwargs": {}}) == {}
    runs = {"a": [{"radio": study.radio_ranges(faulty)}], "b": [{"radio": {}}]}
    assert study._radio_trained(runs) == {"a": "latency_s 0.0-0.3"}


def test_routes_trained_with_a_curriculum_are_named_with_its_options() -> None:
    runs = {"a": [{"curriculum": {"max_scale": 4.0, "stages": 6}}], "b": [{"curriculum": None}]}
    assert study._curricula(runs) == {"a": "max_scale 4.0, stages 6"}
