"""``scripts/memory.py``: its pooled rates and verdicts on run folders built so the answer is
known."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

from conftest import REPO

_spec = importlib.util.spec_from_file_location("memory_page", REPO / "scripts" / "memory.py")
assert _spec is not None and _spec.loader is not None
memory = importlib.util.module_from_spec(_spec)
sys.modules["memory_page"] = memory
_spec.loader.exec_module(memory)


def _sweep(root: Path, stack: int, wins: list[int]) -> Path:
    """One ppo run per seed; seed i's evaluations succeed on ``wins[i]`` of 20 episodes."""
    for seed, w in enumerate(wins):
        d = root / f"ppo_s{seed}"
        (d / "best").mkdir(parents=True)
        hp = {"frame_stack": stack} if stack > 1 else {}
        (d / "config.yaml").write_text(json.dumps({"algo": "ppo", "seed": seed, "hyperparams": hp}))
        (d / "summary.json").write_text("{}")
        ev = {"team_steps": 0, "success_rate": w / 20, "return_mean": 0.0}
        ev["per_episode"] = [{"seed": 10000 + i, "success": i < w} for i in range(20)]
        (d / "evaluations.jsonl").write_text(json.dumps(ev) + "\n")
        (d / "best" / "eval.json").write_text(json.dumps(ev))
    return root


def test_pooled_rates_and_verdicts_follow_the_episodes(tmp_path: Path) -> None:
    base = _sweep(tmp_path / "a", 1, [2, 2, 2])  # 10% every seed
    better = _sweep(tmp_path / "b", 4, [20, 20, 20])  # 100% every seed
    text = memory.page(base, better, "cmd")
    assert "| `frame_stack: 1` | 0, 1, 2 | 10% [" in text
    # every one of the 20 shared episodes solved: Wilson(20, 20), 20 / 23.84 = 0.839
    assert "| `frame_stack: 4` | 0, 1, 2 | 100% [84, 100] | 100% [84, 100] |" in text
    assert "* selected policies: `frame_stack: 4` wins against `frame_stack: 1`." in text
    assert "`frame_stack: 4` wins on the selected policies, so the route's config takes" in text
    same = memory.page(base, _sweep(tmp_path / "c", 4, [2, 2, 2]), "cmd")
    assert "`frame_stack: 4` ties against" in same
    assert "so the route's config keeps `frame_stack: 1`" in same
    assert memory.verdict((0.1, 0.2), (0.3, 0.4)) == "loses"
