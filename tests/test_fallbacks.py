"""No silent fallbacks: a broken piece fails in one line instead of leaving a result without it.

``cliffbot eval`` with its default policies must not print a table that quietly lacks the
shipped learned policies, and a training run must not quietly lose the behavior controller's
reference level.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import gymnasium as gym
import pytest

import baselines.controller
import train
from eval.benchmark import cli, default_policies
from eval.policies import parse_policies
from train.evaluate import controller_level


def test_default_policies_always_ask_for_the_shipped_ones() -> None:
    assert "pretrained" in default_policies()
    labels = [g.kind for g in parse_policies(default_policies())]
    assert {"ppo", "mappo"} <= set(labels)  # what train/pretrained/ ships


@pytest.mark.parametrize(
    "broken, message",
    [("bad_yaml", "config"), ("no_config", "has no config.yaml"), ("empty", "no pretrained")],
)
def test_broken_pretrained_folder_fails_in_one_line(
    broken: str,
    message: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture,
) -> None:
    """Beside a working shipped policy (a copy of ``ppo_train``), a broken one; or none."""
    shipped = tmp_path / "pretrained"
    shipped.mkdir()
    if broken != "empty":
        shutil.copytree(train.PRETRAINED / "ppo_train", shipped / "ppo_train")
        (shipped / "mappo_train").mkdir()
        if broken == "bad_yaml":
            (shipped / "mappo_train" / "config.yaml").write_text("algo: [unclosed\n")
        else:
            (shipped / "mappo_train" / "model.pt").write_bytes(b"")
    monkeypatch.setattr(train, "PRETRAINED", shipped)
    with pytest.raises(ValueError, match=message):
        parse_policies(default_policies())
    # from the command line: exit status 2 and one line on stderr, before any episode runs
    out = tmp_path / "eval"
    assert cli(["--episodes", "1", "--out", str(out), "--no-progress", "--no-plots"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("cliffbot eval: error:") and "\n" not in err
    assert not (out / "episodes.jsonl").exists()


def test_the_train_package_missing_is_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "train", None)  # import train -> ImportError
    with pytest.raises(ValueError, match="train package cannot be imported"):
        parse_policies(["pretrained"])


class _Broken:
    def __init__(self, *args: object, **kwargs: object) -> None:
        raise RuntimeError("the controller is broken")


def test_controller_level_raises_instead_of_returning_none(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(baselines.controller, "BehaviorController", _Broken)
    with pytest.raises(RuntimeError, match="broken"):
        controller_level(lambda: gym.make("cliffbot_env:CliffDescent-v0"), [0])


@pytest.mark.slow  # the fast loop leaves it to `make test`
def test_controller_level_runs_the_controller_on_every_seed() -> None:
    level = controller_level(lambda: gym.make("cliffbot_env:CliffDescent-v0"), [10_000, 10_001])
    assert [e["seed"] for e in level["per_episode"]] == [10_000, 10_001]
    assert level["episodes"] == 2
    # the same episodes as the controller run directly on the same seeds
    from baselines.controller import BehaviorController, rollout

    for e in level["per_episode"]:
        env = gym.make("cliffbot_env:CliffDescent-v0")
        direct = rollout(BehaviorController("default"), env, e["seed"])
        env.close()
        assert e["success"] == direct["is_success"]
        assert e["final_error_m"] == direct["final_error_m"]
