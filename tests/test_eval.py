"""``cliffbot eval`` (eval.benchmark): files, pairing, determinism, resume, statistics, errors.

The tiny benchmark is 2 policies x 2 scenarios x 3 seeds; one run goes through the command line
in a subprocess, the others call ``eval.benchmark.main`` in this process.
"""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, subprocess_env

from eval.benchmark import main
from eval.episodes import ROW_KEYS
from eval.policies import PolicyGroup
from eval.summary import summarize
from train import stats

TINY = [
    "--policies", "behavior", "random", "--scenarios", "default", "slope_change_30",
    "--episodes", "3", "--seed", "7", "--trajectories", "2", "--no-progress",
]  # fmt: skip
ENV = subprocess_env()


def cli(*args: str, cwd: Path = REPO) -> subprocess.CompletedProcess:
    """``python -m eval.benchmark ARGS`` in a subprocess."""
    return subprocess.run(
        [sys.executable, "-m", "eval.benchmark", *args],
        cwd=cwd,
        env=ENV,
        capture_output=True,
        text=True,
        timeout=300,
    )


def rows(folder: Path) -> list[dict]:
    return [json.loads(line) for line in (folder / "episodes.jsonl").read_text().splitlines()]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tiny benchmark run once through the command line (with a video per cell)."""
    out = tmp_path_factory.mktemp("eval") / "tiny"
    done = cli(*TINY, "--workers", "1", "--video", "1", "--out", str(out))
    assert done.returncode == 0, done.stderr
    return out


# ----------------------------------------------------------------------------- the run
@pytest.mark.slow
def test_files_and_keys(tiny: Path) -> None:
    for name in ("run.json", "episodes.jsonl", "trajectories.jsonl", "summary.json", "report.md"):
        assert (tiny / name).is_file(), name
    assert not (tiny / "episodes.partial.jsonl").exists()
    for png in ("intervals", "profiles", "strips", "trajectories", "tensions"):
        assert (tiny / "plots" / f"{png}.png").stat().st_size > 10_000
    gifs = sorted(p.name for p in (tiny / "videos").glob("*.gif"))
    assert len(gifs) == 4 and gifs[0] == "behavior__default__seed7.gif"
    table = rows(tiny)
    assert len(table) == 2 * 2 * 3
    assert all(list(r) == list(ROW_KEYS) for r in table)
    keys = [(r["policy"], r["scenario"], r["seed"]) for r in table]
    assert keys == sorted(keys)
    assert {r["failure_reason"] for r in table if not r["success"]} <= {
        "timeout", "left_workspace", "tether_broken", "anchor_fell", "unsafe_region",
    }  # fmt: skip
    report = (tiny / "report.md").read_text()
    assert "episodes/s" in report and "![Trajectories" in report
    assert "(videos/behavior__default__seed7.gif)" in report
    summary = json.loads((tiny / "summary.json").read_text())
    assert summary["aggregate"]["behavior"]["episodes"] == 6
    for scenario in ("default", "slope_change_30"):  # the references score 1 and 0 by definition
        cell = summary["per_scenario"]
        assert cell["behavior"][scenario]["normalized_score"]["iqm"] == pytest.approx(1.0)
        assert cell["random"][scenario]["normalized_score"]["iqm"] == pytest.approx(0.0, abs=1e-9)
    assert summary["aggregate"]["random"]["improvement_over_behavior"]["return"]["p"] is not None
    assert summary["run"]["timing"]["episodes_per_s"] > 0


@pytest.mark.slow
def test_pairing_same_seeds_and_start_states(tiny: Path) -> None:
    table = rows(tiny)
    seeds = {}
    for r in table:
        seeds.setdefault((r["policy"], r["scenario"]), []).append(r["seed"])
    assert all(v == [7, 8, 9] for v in seeds.values())
    tracks = [json.loads(line) for line in (tiny / "trajectories.jsonl").read_text().splitlines()]
    assert len(tracks) == 2 * 2 * 2  # --trajectories 2
    by_episode: dict[tuple, list[dict]] = {}
    for t in tracks:
        by_episode.setdefault((t["scenario"], t["seed"]), []).append(t)
    for (scenario, _), pair in by_episode.items():
        a, b = pair
        assert {a["policy"], b["policy"]} == {"behavior", "random"}
        for key in ("start", "waypoints", "width", "slope", "rocks"):
            assert a[key] == b[key], (scenario, key)
        assert (a["x"][0], a["y"][0], a["anchors"][0]) == (b["x"][0], b["y"][0], b["anchors"][0])
    # different seeds of the randomised scenario are different cliffs
    starts = {tuple(t["start"]) for t in tracks if t["scenario"] == "default"}
    assert len(starts) == 2


@pytest.mark.slow
def test_deterministic_across_runs_and_workers(tiny: Path, tmp_path: Path) -> None:
    out = tmp_path / "again"
    assert (
        main([*TINY, "--workers", "2", "--backend", "local", "--video", "1", "--out", str(out)])
        == 0
    )
    assert (out / "episodes.jsonl").read_bytes() == (tiny / "episodes.jsonl").read_bytes()
    assert (out / "trajectories.jsonl").read_bytes() == (tiny / "trajectories.jsonl").read_bytes()


@pytest.mark.slow
def test_resume_after_lost_rows(tiny: Path, tmp_path: Path) -> None:
    out = tmp_path / "resume"
    out.mkdir()
    shutil.copy(tiny / "run.json", out / "run.json")
    lines = (tiny / "episodes.jsonl").read_text().splitlines(keepends=True)
    # an interrupted run: 8 of 12 episodes kept, the last one torn mid-write
    (out / "episodes.partial.jsonl").write_text("".join(lines[:8]) + lines[8][:30])
    shutil.copy(tiny / "trajectories.jsonl", out / "trajectories.partial.jsonl")
    shutil.copytree(tiny / "videos", out / "videos")
    argv = [*TINY, "--workers", "1", "--video", "1", "--out", str(out), "--no-plots"]
    assert main(argv) == 0
    assert (out / "episodes.jsonl").read_bytes() == (tiny / "episodes.jsonl").read_bytes()
    timing = json.loads((out / "summary.json").read_text())["run"]["timing"]
    assert timing["resumed"] == 8 and timing["run_episodes"] == 4
    assert "came from an earlier, interrupted run" in (out / "report.md").read_text()
    # a complete folder: the same command rebuilds the report without running anything
    assert main(argv) == 0
    assert json.loads((out / "summary.json").read_text())["run"]["timing"]["run_episodes"] == 0


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_ctrl_c_keeps_episodes_and_resumes(tmp_path: Path, sig: int) -> None:
    """Ctrl-C (and SIGTERM alike) keeps the finished episodes; the same command resumes."""
    out = tmp_path / "interrupted"
    argv = [
        "--policies", "behavior", "--scenarios", "rock_field", "--episodes", "12",
        "--workers", "1", "--video", "0", "--no-plots", "--no-progress", "--out", str(out),
    ]  # fmt: skip
    proc = subprocess.Popen(
        [sys.executable, "-m", "eval.benchmark", *argv],
        cwd=REPO,
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    partial = out / "episodes.partial.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if partial.exists() and partial.read_text().count("\n") >= 1:
            break
        time.sleep(0.02)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "run the same command again to resume" in err
    kept = partial.read_text().splitlines()
    assert 1 <= len(kept) < 12
    assert main(argv) == 0
    final = (out / "episodes.jsonl").read_text().splitlines()
    assert len(final) == 12 and set(kept) <= set(final)
    assert json.loads((out / "summary.json").read_text())["run"]["timing"]["resumed"] == len(kept)


# ----------------------------------------------------------------------------- learned policies
@pytest.fixture(scope="module")
def ppo_runs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two untrained PPO run folders in train's layout (config.yaml, final/ policy files)."""
    import yaml
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from cliffbot_env.envs import CliffDescentEnv
    from train.checkpoints import save_folder
    from train.modelfiles import bundle_of

    root = tmp_path_factory.mktemp("runs")
    for seed in (0, 1):
        run = root / f"ppo_s{seed}"
        run.mkdir(parents=True)
        venv = VecNormalize(DummyVecEnv([lambda: CliffDescentEnv("default")]))
        model = PPO("MlpPolicy", venv, n_steps=64, seed=seed, device="cpu")
        save_folder(run / "final", bundle_of(model, venv))
        (run / "config.yaml").write_text(yaml.safe_dump({"algo": "ppo", "env": "CliffDescent-v0"}))
    return root


@pytest.mark.slow
def test_ppo_training_seeds_pooled(ppo_runs: Path, tmp_path: Path) -> None:
    out = tmp_path / "ppo"
    spec = f"ppo:{ppo_runs}/ppo_s*"
    argv = [
        "--policies", "behavior", spec, "--scenarios", "default", "--episodes", "2", "--video",
        "0", "--trajectories", "1", "--no-plots", "--no-progress", "--out", str(out),
    ]  # fmt: skip
    assert main(argv) == 0
    members = {r["policy"] for r in rows(out)}
    assert members == {"behavior", f"ppo:{ppo_runs}/ppo_s0", f"ppo:{ppo_runs}/ppo_s1"}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["aggregate"][spec]["runs"] == 2 and summary["aggregate"][spec]["episodes"] == 4
    assert summary["aggregate"][spec]["improvement_over_behavior"] is not None


@pytest.mark.slow  # the fast loop leaves it to `make test`
def test_broken_model_files(ppo_runs: Path, tmp_path: Path) -> None:
    bad = tmp_path / "bad"
    shutil.copytree(ppo_runs / "ppo_s0", bad)
    base = ["--scenarios", "default", "--episodes", "1", "--out", str(tmp_path / "o")]
    (bad / "final" / "model.pt").write_bytes(b"this is not a model file")
    with pytest.raises(ValueError, match="model.pt.* does not match its checksum"):
        main(["--policies", f"ppo:{bad}", *base])
    good = (ppo_runs / "ppo_s0" / "final" / "model.pt").read_bytes()
    (bad / "final" / "model.pt").write_bytes(good[: len(good) // 3])
    with pytest.raises(ValueError, match="model.pt"):
        main(["--policies", f"ppo:{bad}", *base])
    with pytest.raises(ValueError, match="does not exist"):
        main(["--policies", f"ppo:{tmp_path}/missing", *base])
    with pytest.raises(ValueError, match="trained with route 'ppo'"):
        main(["--policies", f"mappo:{ppo_runs}/ppo_s0", *base])
    with pytest.raises(ValueError, match="no run matches"):
        main(["--policies", f"ppo:{tmp_path}/nothing_*", *base])
    assert not (tmp_path / "o").exists()  # nothing written


# ----------------------------------------------------------------------------- bad input
@pytest.mark.slow
def test_unknown_policy_is_one_line_from_the_cli(tmp_path: Path) -> None:
    done = cli("--policies", "behaviour", "--scenarios", "default", "--out", str(tmp_path / "o"))
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "unknown policy 'behaviour'" in lines[0]
    assert "did you mean 'behavior'" in lines[0]
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--policies", "random", "--scenarios", "defualt"], "unknown scenario 'defualt'"),
        (["--policies", "behavior:no_such_gain=1", "--scenarios", "default"], "no_such_gain"),
        (["--policies", "random:x=1", "--scenarios", "default"], "takes no options"),
        (["--policies", "random", "random", "--scenarios", "default"], "listed twice"),
        (["--policies", "random", "--scenarios", "default", "default"], "listed twice"),
        (["--policies", "random", "--scenarios", "nope/missing.yaml"], "does not exist"),
        (["--policies", "random", "--episodes", "0"], "--episodes must be at least 1"),
    ],
)
def test_bad_input(argv: list[str], message: str, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=message):
        main([*argv, "--out", str(tmp_path / "o")])
    assert not (tmp_path / "o").exists()


def test_unknown_yaml_key(tmp_path: Path) -> None:
    bad = tmp_path / "heldout_bad.yaml"
    bad.write_text("preset: default\nslop: [[0.0, 50.0]]\n")
    with pytest.raises(ValueError, match="unknown key 'slop'.*did you mean 'slope'"):
        main(["--policies", "random", "--scenarios", str(bad), "--out", str(tmp_path / "o")])


@pytest.mark.slow
def test_out_holding_another_run_is_refused(tiny: Path, tmp_path: Path) -> None:
    before = {p: p.read_bytes() for p in tiny.rglob("*") if p.is_file()}
    argv = [*TINY, "--out", str(tiny)]
    argv[argv.index("--episodes") + 1] = "4"
    with pytest.raises(ValueError, match="holds another run's results.*'episodes' differs"):
        main(argv)
    with pytest.MonkeyPatch.context() as mp:  # the simulator or a policy changed since
        mp.setattr("eval.benchmark.code_digest", lambda: "0123456789abcdef")
        with pytest.raises(ValueError, match="'code' differs .the simulator"):
            main([*TINY, "--out", str(tiny)])
    other = tmp_path / "other"
    other.mkdir()
    (other / "episodes.jsonl").write_text("{}\n")
    with pytest.raises(ValueError, match="without a run.json"):
        main([*TINY, "--out", str(other)])
    assert {p: p.read_bytes() for p in tiny.rglob("*") if p.is_file()} == before


# ----------------------------------------------------------------------------- statistics
def test_wilson_interval_known_values() -> None:
    assert stats.wilson_interval(7, 10) == pytest.approx((0.39677, 0.89221), abs=1e-5)
    assert stats.wilson_interval(0, 10) == pytest.approx((0.0, 0.27753), abs=1e-5)
    assert stats.wilson_interval(10, 10) == pytest.approx((0.72247, 1.0), abs=1e-5)
    assert stats.wilson_interval(50, 100) == pytest.approx((0.40383, 0.59617), abs=1e-5)
    assert all(np.isnan(stats.wilson_interval(0, 0)))


def test_iqm_known_values() -> None:
    assert stats.iqm(range(1, 9)) == 4.5  # the mean of 3, 4, 5, 6
    assert stats.iqm([0, 0, 1, 1, 1, 1, 100, -100]) == 0.75  # the mean of 0, 1, 1, 1
    point, (lo, hi) = stats.iqm_ci([np.arange(20.0)], seed=3)
    assert point == 9.5 and lo < 9.5 < hi
    assert stats.iqm_ci([np.arange(20.0)], seed=3) == (point, (lo, hi))  # seeded
    assert stats.iqm_ci([np.full(5, 2.0)])[1] == (2.0, 2.0)  # no spread
    assert np.isnan(stats.iqm_ci([[1.0]])[1][0])  # one value: no interval


def test_bootstrap_is_stratified() -> None:
    # each resample keeps ten values per stratum: the pooled IQM of {0 x 10, 1 x 10} stays 0.5
    point, ci = stats.iqm_ci([np.zeros(10), np.ones(10)], seed=0)
    assert point == 0.5 and ci == (0.5, 0.5)


def test_probability_of_improvement_and_normalisation() -> None:
    assert stats.improvement([2, 3, 4], [1, 3, 5]).tolist() == [1.0, 0.5, 0.0]
    assert stats.improvement([0.1, 0.2], [0.3, 0.1], higher_is_better=False).tolist() == [1.0, 0.0]
    p, (lo, hi) = stats.probability_of_improvement([[1.0, 1.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    assert p == 0.75 and lo <= p <= hi
    assert stats.normalize([0.0, 5.0, 10.0], 0.0, 10.0).tolist() == [0.0, 0.5, 1.0]
    assert np.isnan(stats.normalize([1.0], 2.0, 2.0)).all()
    frac, lo, hi = stats.performance_profile([[0.0, 1.0, 2.0, 3.0]], np.array([0.5, 2.5]))
    assert frac.tolist() == [0.75, 0.25] and (lo <= frac).all() and (frac <= hi).all()


def test_summary_on_constructed_episodes() -> None:
    def row(policy: str, scenario: str, seed: int, ret: float, err: float, ok: bool) -> dict:
        r = dict.fromkeys(ROW_KEYS, 0.0)
        r.update(policy=policy, scenario=scenario, seed=seed, success=ok, failure_reason=None)
        r.update({"return": ret, "final_error_m": err, "final_error_pct": 10 * err})
        r.update(tether_catches=0, catches_freed=0)
        return r

    episodes = []
    for s, scale in (("a", 1.0), ("b", 10.0)):
        for seed in range(8):
            episodes.append(row("random", s, seed, 0.0 * scale + seed * 0.01, 2.0, False))
            episodes.append(row("behavior", s, seed, 1.0 * scale + seed * 0.01, 0.1, True))
            episodes.append(row("mine", s, seed, 0.5 * scale + seed * 0.01, 0.05, seed < 6))
    groups = [PolicyGroup(p, p, (p,)) for p in ("behavior", "random", "mine")]
    summary = summarize(episodes, groups, ["a", "b"], seed=1)
    mine = summary["aggregate"]["mine"]
    assert mine["successes"] == 12 and mine["success_rate"] == 0.75
    assert mine["success_ci95"] == pytest.approx(list(stats.wilson_interval(12, 16)))
    assert mine["normalized_score"]["iqm"] == pytest.approx(0.5, abs=0.01)  # halfway, both scales
    assert mine["improvement_over_behavior"]["return"]["p"] == 0.0  # lower return on every pair
    assert (
        mine["improvement_over_behavior"]["final_error_m"]["p"] == 1.0
    )  # lower error on every pair
    for s in ("a", "b"):
        assert summary["per_scenario"]["behavior"][s]["normalized_score"]["iqm"] == pytest.approx(1)
        assert summary["per_scenario"]["random"][s]["normalized_score"]["iqm"] == pytest.approx(0)
    assert summary["aggregate"]["behavior"]["improvement_over_behavior"] is None


def test_success_interval_of_training_runs_spans_their_spread() -> None:
    """Two runs of one route, one solving all 16 episodes and one none: the two-level bootstrap
    resamples the runs, so a resample holds both runs (mean 1/2, probability 1/2) or one run
    twice (0 or 1, probability 1/4 each): its 95% interval is [0, 1]. Wilson over the 32
    pooled episodes would claim about [0.34, 0.66]."""

    def row(policy: str, seed: int, ok: bool) -> dict:
        r = dict.fromkeys(ROW_KEYS, 0.0)
        r.update(policy=policy, scenario="a", seed=seed, success=ok, failure_reason=None)
        r.update(tether_catches=0, catches_freed=0)
        return r

    episodes = [row(m, k, m == "run0") for m in ("run0", "run1") for k in range(16)]
    episodes += [row("behavior", k, True) for k in range(16)]
    groups = [PolicyGroup("behavior", "behavior", ("behavior",)),
              PolicyGroup("route", "route", ("run0", "run1"))]  # fmt: skip
    cell = summarize(episodes, groups, ["a"], seed=1)["aggregate"]["route"]
    assert cell["success_rate"] == 0.5 and cell["success_ci95"] == [0.0, 1.0]
    mine = [r for r in episodes if r["policy"] == "behavior"]
    one = summarize(mine, groups[:1], ["a"], seed=1)["aggregate"]["behavior"]
    assert one["success_ci95"] == pytest.approx(list(stats.wilson_interval(16, 16)))
