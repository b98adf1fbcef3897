"""Decentralised evaluation over the radio: ``cliffbot eval --radio`` (:mod:`eval.radio`)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from conftest import REPO  # noqa: E402

from cliffbot_env.layout import AGENT_SENSOR_COLS  # noqa: E402
from cliffbot_env.radio import RadioConfig  # noqa: E402
from cliffbot_env.scenario import make_scenario  # noqa: E402
from eval import radio  # noqa: E402
from eval.benchmark import main  # noqa: E402
from eval.episodes import ROW_KEYS, Unit, run_unit  # noqa: E402
from eval.policies import PolicyGroup  # noqa: E402

MAPPO = "mappo:train/pretrained/mappo_train"


def episodes(unit: Unit) -> list[dict]:
    out: list = []
    run_unit(unit, out.append)
    return out


# ----------------------------------------------------------------------------- conditions
@pytest.mark.parametrize(
    ("text", "label", "config"),
    [
        ("clean", "clean", RadioConfig()),
        ("dropout=0", "clean", RadioConfig()),
        ("latency_s=0.20", "latency_s=0.2", RadioConfig(latency_s=0.2)),
        (
            "dropout=0.1, latency_s=0.2",
            "latency_s=0.2,dropout=0.1",
            RadioConfig(latency_s=0.2, dropout=0.1),
        ),
        ("scenario", "scenario", None),
    ],
)
def test_conditions_parse_to_one_label_each(text: str, label: str, config: object) -> None:
    c = radio.parse_condition(text)
    assert (c.label, c.radio) == (label, config)


@pytest.mark.parametrize(
    ("texts", "match"),
    [
        (["latency_s=-1"], "latency_s must be >= 0"),
        (["dropout=1.5"], "dropout must be in"),
        (["dropout=lots"], "dropout must be a number"),
        (["loss=0.1"], "unknown radio option"),
        (["noisy"], "must be key=value"),
        (["clean", "dropout=0.0"], "'clean' is given twice"),
    ],
)
def test_bad_conditions_are_refused_in_one_line(texts: list[str], match: str) -> None:
    with pytest.raises(ValueError, match=match) as e:
        radio.parse_conditions(texts)
    assert "\n" not in str(e.value)


def test_central_policies_and_radio_families_are_refused(tmp_path: Path) -> None:
    base = ["--scenarios", "default", "--episodes", "1", "--no-plots", "--out", str(tmp_path)]
    with pytest.raises(ValueError, match="acts on the whole team's observation") as e:
        main(["--radio", "clean", "--policies", "velocity-sync", *base])
    assert "\n" not in str(e.value)
    with pytest.raises(ValueError, match="--radio scenario"):
        main(["--policies", "behavior", *base[:1], "radio_faults", *base[2:]])
    with pytest.raises(ValueError, match="latency_s"):
        main(["--radio", "latency_s=-0.2", "--policies", "behavior", *base])


# ----------------------------------------------------------------------------- episodes
@pytest.mark.slow  # the fast loop leaves it to `make test`
def test_on_the_clean_radio_the_decentralised_controller_meets_the_central_episodes() -> None:
    """Expected: the central controller's episodes on CliffDescent-v0 (DecentralisedController
    on a clean radio gives every robot the central observation)."""
    spec = make_scenario("default")
    central = Unit("behavior", "default", spec, (3, 4))
    team = Unit("behavior", "default", spec, (3, 4), decentralised=True, radio=RadioConfig())
    a, b = episodes(central), episodes(team)
    assert [e.steps for e in a] == [e.steps for e in b]
    assert [e.row for e in a] == [e.row for e in b]


@pytest.mark.slow
def test_on_the_clean_radio_a_learned_team_meets_its_central_episodes(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Expected: the shipped MAPPO policy's episodes on CliffDescent-v0, where its actors read
    the robots' observations rebuilt from the joint one (the same batch of rows)."""
    monkeypatch.chdir(REPO)
    spec = make_scenario("train")
    seeds = (100_000, 100_001, 100_002)
    central = episodes(Unit(MAPPO, "train", spec, seeds))
    team = episodes(Unit(MAPPO, "train", spec, seeds, decentralised=True, radio=RadioConfig()))
    assert [e.row for e in central] == [e.row for e in team]
    late = episodes(
        Unit(MAPPO, "train", spec, seeds, decentralised=True, radio=RadioConfig(latency_s=0.2))
    )
    assert [e.row for e in late] != [e.row for e in central]  # the radio reaches the actors


@pytest.mark.slow  # the fast loop leaves it to `make test`
def test_the_runner_hands_each_robot_the_radio_state(monkeypatch: pytest.MonkeyPatch) -> None:
    """With every message lost, what the rappeller holds of anchor_0 stays anchor_0's own
    first reading (read off anchor_0's observation), whatever anchor_0 reads later."""
    seen: list[dict[str, np.ndarray]] = []
    n = len(AGENT_SENSOR_COLS["anchor_0"])

    class Spy:
        def __init__(self, inner: object) -> None:
            self.inner = inner

        def begin(self, slot: int, seed: int) -> None:
            self.inner.begin(slot, seed)

        def act(self, obs: np.ndarray, slots: list[int]) -> np.ndarray:
            seen.append({k: v.copy() for k, v in radio.split_observations(obs[0]).items()})
            return self.inner.act(obs, slots)

    real = radio.make_team_policy
    monkeypatch.setattr(radio, "make_team_policy", lambda *a: Spy(real(*a)))
    spec = make_scenario("default")
    episodes(Unit("behavior", "d", spec, (5,), decentralised=True, radio=RadioConfig(dropout=1)))
    first = seen[0]["anchor_0"][:n]
    assert len(seen) > 50
    for t, obs in enumerate(seen):
        assert np.array_equal(obs["rappeller_0"][11:18], first)
        assert obs["rappeller_0"][25] == np.float32(0.1 * t)
    assert not np.array_equal(seen[-1]["anchor_0"][:n], first)


# ----------------------------------------------------------------------------- the report
def _row(policy: str, scenario: str, seed: int, error: float, success: bool) -> dict:
    row = dict.fromkeys(ROW_KEYS, 0.0)
    row.update(
        policy=policy, scenario=scenario, seed=seed, success=success, final_error_m=error,
        failure_reason=None if success else "timeout", return_=None, tether_catches=0,
        catches_freed=0,
    )  # fmt: skip
    row.pop("return_")
    return row


def test_the_verdicts_follow_the_paired_episodes() -> None:
    """Rows built so that the answer is known: ``worse`` ends 0.4 m further on every seed
    under latency, ``better`` 0.15 m nearer, ``same`` equal, ``mixed`` half and half."""
    late = radio.parse_condition("latency_s=0.3")
    clean = radio.parse_condition("clean")
    seeds = range(10)
    cases = {
        "worse": lambda k: (0.1, 0.5),
        "better": lambda k: (0.3, 0.15),
        "same": lambda k: (0.3, 0.3),
        "mixed": lambda k: (0.1, 0.2) if k % 2 else (0.2, 0.1),
    }
    rows, groups = [], []
    for name, errors in cases.items():
        groups.append(PolicyGroup(name, "mappo", (f"{name}/s0", f"{name}/s1")))
        for member in groups[-1].members:
            for k in seeds:
                e0, e1 = errors(k)
                rows.append(_row(member, radio.label("s", clean), k, e0, e0 < 0.25))
                rows.append(_row(member, radio.label("s", late), k, e1, e1 < 0.25))
    cells = radio.condition_cells(rows, groups, ["s"], [clean, late], 0, None)
    found = radio.degradation(rows, groups, ["s"], late, cells, 0)
    assert found["worse"]["p_worse"] == 1.0 and found["worse"]["verdict"] == "degrades"
    assert found["better"]["p_worse"] == 0.0 and found["better"]["verdict"] == "improves"
    assert found["same"]["verdict"] == "unchanged"
    assert found["mixed"]["p_worse"] == 0.5 and found["mixed"]["verdict"] == "no clear change"
    assert (found["worse"]["success_clean"], found["worse"]["success"]) == (1.0, 0.0)
    assert cells[late.label]["worse"]["episodes"] == 20  # both training seeds pooled
    text = radio.sentence("worse", late.label, found["worse"])
    # success is error < 0.25: worse loses all 20 pairs, better gains all 20, mixed neither
    assert (found["worse"]["lost"], found["worse"]["gained"]) == (20, 0)
    assert (found["better"]["lost"], found["better"]["gained"]) == (0, 20)
    assert (found["same"]["lost"], found["mixed"]["lost"], found["mixed"]["gained"]) == (0, 0, 0)
    assert "100% on the clean radio, 0% here (-100 points), 20 paired episodes solved" in text
    assert "0.1 m -> 0.5 m" in text and text.endswith("it degrades.")


@pytest.mark.slow
def test_eval_radio_writes_a_table_per_condition(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(REPO)  # MAPPO is a path relative to the repository
    out = tmp_path / "radio"
    argv = [
        "--radio", "clean", "dropout=1", "--policies", "behavior", "random", MAPPO,
        "--scenarios", "default", "--episodes", "2", "--no-plots", "--video", "0",
        "--trajectories", "1", "--workers", "1", "--no-progress", "--out", str(out),
    ]  # fmt: skip
    assert main(argv) == 0
    rows = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert {r["scenario"] for r in rows} == {"default@clean", "default@dropout=1"}
    assert len(rows) == 3 * 2 * 2
    summary = json.loads((out / "summary.json").read_text())
    assert summary["radio"]["conditions"] == ["clean", "dropout=1"]
    against = summary["radio"]["against_clean"]["dropout=1"]
    # random's actions never read the observation: the radio cannot change its episodes
    assert against["random"]["verdict"] == "unchanged"
    for name, d in against.items():
        cell = summary["per_scenario"][name if name != MAPPO else MAPPO]["default@dropout=1"]
        assert d["success"] == cell["success_rate"]
    report = (out / "report.md").read_text()
    assert "## Per radio condition (decentralised)" in report
    assert "| policy | `clean` | `dropout=1` |" in report
    for name, d in against.items():
        assert radio.sentence(name, "dropout=1", d) in report
    assert json.loads((out / "run.json").read_text())["config"]["radio"] == ["clean", "dropout=1"]


def test_the_scenario_condition_runs_a_radio_family(tmp_path: Path) -> None:
    from cliffbot_env import families

    faults, train = families.family("radio_faults"), families.family("train")
    assert radio.has_radio_faults(faults) and not radio.has_radio_faults(train)
    own = radio.parse_condition("scenario")
    assert own.drops(faults) and not own.drops(train)
    assert not radio.parse_condition("latency_s=0.3").drops(train)
    out = tmp_path / "faults"
    argv = [
        "--radio", "scenario", "--policies", "random", "--scenarios", "radio_faults",
        "--episodes", "1", "--no-plots", "--video", "0", "--trajectories", "0",
        "--workers", "1", "--no-progress", "--out", str(out),
    ]  # fmt: skip
    assert main(argv) == 0
    (row,) = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert row["scenario"] == "radio_faults@scenario"
    report = (out / "report.md").read_text()
    assert "Add `--radio clean` to compare" in report


@pytest.mark.slow
def test_runs_trained_with_radio_faults_pool_as_training_seeds(tmp_path: Path) -> None:
    """Two tiny ppo-roles runs trained with radio faults drawn per episode, evaluated
    decentralised as one policy: every run meets every episode of every condition."""
    import yaml

    from train.cli import main as train_main

    faults = ["randomize.radio_latency_s=[0.0,0.3]", "randomize.radio_dropout=[0.0,0.3]"]
    for seed in (0, 1):  # in this process: a fresh interpreter only adds its imports
        argv = [
            "--algo", "ppo-roles", "--scenario", "train", "-n", "128", "--n-envs", "1",
            "--seed", str(seed), "--hparams", "n_steps=64", "batch_size=64", "n_epochs=1",
            "net_arch=[16,16]", "--eval-episodes", "1", "--eval-freq", "128",
            "--env-kwargs", "max_episode_steps=60", *faults,
            "--out", str(tmp_path / "runs" / f"roles_s{seed}"), "-v", "0",
        ]  # fmt: skip
        assert train_main(argv) == 0
        config = yaml.safe_load((tmp_path / "runs" / f"roles_s{seed}" / "config.yaml").read_text())
        assert config["env_kwargs"]["randomize"]["radio_dropout"] == [0.0, 0.3]
    out = tmp_path / "eval"
    spec = f"ppo-roles:{tmp_path}/runs/roles_s*"
    argv = [
        "--radio", "clean", "latency_s=0.2", "--policies", "behavior", spec,
        "--scenarios", "default", "--episodes", "2", "--no-plots", "--video", "0",
        "--trajectories", "0", "--workers", "1", "--no-progress", "--out", str(out),
    ]  # fmt: skip
    assert main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    cell = summary["radio"]["cells"]["latency_s=0.2"][spec]
    assert (cell["episodes"], cell["runs"]) == (4, 2)
    assert spec in summary["radio"]["against_clean"]["latency_s=0.2"]
