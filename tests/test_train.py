"""``cliffbot train``: every route through the CLI on tiny budgets, resume, Ctrl-C, seeds,
the adapter and the multi-agent policy, and one-line errors for bad flags and broken files.

The CLI runs in this process (``cli.main``) on budgets of a few hundred team steps with one env,
64-step rollouts and 100-step episodes (``train_here``, tests/conftest.py); a fresh interpreter
(``python -m train``) pays about ten seconds before it trains, so only the tests about the
process itself start one: Ctrl-C, and the second run of the cross-process reproducibility
pairs.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import torch as th

pytest.importorskip("stable_baselines3")
pytest.importorskip("pettingzoo")

from conftest import REPO  # noqa: E402

from train import cli, config  # noqa: E402
from train.adapter import RowNormalize, RowsVecEnv  # noqa: E402
from train.envs import EnvSpec, make_team, make_vec_env  # noqa: E402
from train.load import LoadError, load_policy  # noqa: E402
from train.policies import TeamPolicy  # noqa: E402

ROUTES = config.ROUTES
TINY = [
    "--n-envs", "1", "--seed", "3",
    "--hparams", "n_steps=64", "batch_size=64", "n_epochs=1", "net_arch=[16,16]",
    "--env-kwargs", "max_episode_steps=100",
    "--eval-episodes", "2", "--eval-freq", "128", "--save-freq", "128",
]  # fmt: skip


def run_cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    """``python -m train ARGS`` from the repository root, in a fresh interpreter."""
    return subprocess.run(
        [sys.executable, "-m", "train", *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def policy_bytes(folder: Path) -> bytes:
    """The weights and optimizer state stored in a policy folder's ``model.pt``."""
    import torch as th

    t = th.load(folder / "model.pt", weights_only=True)
    out = [v.numpy().tobytes() for v in t["policy"].values()]
    for s in t["optimizer"]["state"].values():
        out += [v.numpy().tobytes() for v in s.values() if isinstance(v, th.Tensor)]
    return b"".join(out)


def evals(run: Path) -> list[dict]:
    return [json.loads(x) for x in (run / "evaluations.jsonl").read_text().splitlines()]


# ----------------------------------------------------------------------------- every route
@pytest.mark.slow
@pytest.mark.parametrize("algo", ROUTES)
def test_route_trains_checkpoints_and_resumes(
    tmp_path: Path, algo: str, train_here: Callable[..., subprocess.CompletedProcess]
) -> None:
    run = tmp_path / "run"
    r = train_here("--algo", algo, "-n", "256", *TINY, "--out", str(run))
    assert r.returncode == 0, r.stderr
    assert "team steps" in r.stdout
    if algo in config.MULTI_AGENT:
        assert "3 agent rows per team step" in r.stdout
    for name in (
        "config.yaml", "command.txt", "versions.json", "evaluations.jsonl", "summary.json",
        "learning_curve.png", "progress.csv", "final/model.pt", "final/vecnormalize.npz",
        "best/model.pt", "best/vecnormalize.npz", "best/eval.json", "final/checksums.json",
    ):  # fmt: skip
        assert (run / name).is_file(), name
    assert list((run / "tensorboard").glob("events.out.tfevents.*"))
    for steps in (128, 256):
        ckpt = run / "checkpoints" / f"step_{steps:09d}"
        for name in ("model.pt", "model.json", "vecnormalize.npz", "state.json", "checksums.json"):
            assert (ckpt / name).is_file(), (steps, name)
        assert json.loads((ckpt / "state.json").read_text())["team_steps"] == steps
    log = evals(run)
    assert [e["team_steps"] for e in log] == [0, 128, 256]
    for e in log:
        assert e["episodes"] == 2 and 0.0 <= e["success_rate"] <= 1.0
        assert [ep["seed"] for ep in e["per_episode"]] == [10000, 10001]
        assert {"return_mean", "final_error_m_mean", "success_ci95"} <= set(e)
    versions = json.loads((run / "versions.json").read_text())
    assert versions["packages"]["stable-baselines3"] and "git_commit" in versions
    summary = json.loads((run / "summary.json").read_text())
    assert summary["team_steps"] == 256
    assert summary["sb3_timesteps"] == 256 * (3 if algo in config.MULTI_AGENT else 1)
    assert 0.0 < summary["env_time_fraction"] < 1.0 and summary["team_steps_per_s"] > 0

    r = train_here("--resume", str(run), "-n", "384")
    assert r.returncode == 0, r.stderr
    assert "from 256" in r.stdout
    assert [e["team_steps"] for e in evals(run)] == [0, 128, 256, 384]
    state = json.loads((run / "checkpoints" / "step_000000384" / "state.json").read_text())
    assert state["team_steps"] == 384 and state["reason"] == "final"
    assert (run / "progress.resume-256.csv").is_file()
    assert (run / "command.txt").read_text().count("cliffbot train") == 2
    if algo in ("ppo", "mappo"):  # a finished run says so instead of training again (the
        r = train_here("--resume", str(run))  # CLI's check, before any route's code runs)
        assert r.returncode == 2 and "complete at 384 team steps" in r.stderr


# ----------------------------------------------------------------------------- reproducibility
@pytest.mark.slow
@pytest.mark.parametrize("algo", ["ppo", "residual", "mappo", "residual-roles"])
def test_same_seed_same_weights(
    tmp_path: Path, algo: str, train_here: Callable[..., subprocess.CompletedProcess]
) -> None:
    """Two runs of one seed, the second in a fresh interpreter for the two base routes (no
    state carried in the process: hash seed, global RNGs, caches), give the same weights."""
    args = ["--algo", algo, "-n", "192", *TINY, "--eval-episodes", "0", "--save-freq", "0"]
    a, b = tmp_path / "a", tmp_path / "b"
    assert train_here(*args, "--out", str(a)).returncode == 0
    again = run_cli if algo in ("ppo", "mappo") else train_here
    assert again(*args, "--out", str(b)).returncode == 0
    assert policy_bytes(a / "final") == policy_bytes(b / "final")
    assert (a / "final/vecnormalize.npz").read_bytes() == (
        b / "final/vecnormalize.npz"
    ).read_bytes()
    if algo in ("ppo", "mappo"):  # the seed reaches PPO the same way in every route
        c = tmp_path / "c"
        other = [x if x != "3" else "4" for x in args]  # --seed 4
        assert train_here(*other, "--out", str(c)).returncode == 0
        assert policy_bytes(a / "final") != policy_bytes(c / "final")


@pytest.mark.slow
def test_resume_is_reproducible(
    tmp_path: Path, train_here: Callable[..., subprocess.CompletedProcess]
) -> None:
    import shutil

    run = tmp_path / "run"
    args = ["--algo", "ppo-shared", "-n", "128", *TINY, "--eval-episodes", "0"]
    args += ["--env-kwargs", "max_cycles=100", "radio.dropout=0.3"]  # radio RNG reseeded too
    assert train_here(*args, "--out", str(run)).returncode == 0
    copy = tmp_path / "copy"
    shutil.copytree(run, copy)
    for r in (run, copy):
        assert train_here("--resume", str(r), "-n", "256", "-v", "0").returncode == 0
    assert policy_bytes(run / "final") == policy_bytes(copy / "final")


@pytest.mark.slow
def test_ctrl_c_saves_a_checkpoint_and_resume_continues(
    tmp_path: Path, train_here: Callable[..., subprocess.CompletedProcess]
) -> None:
    run = tmp_path / "run"
    args = ["-n", "100000", *TINY, "--eval-freq", "64", "--save-freq", "0", "--out", str(run)]
    proc = subprocess.Popen(
        [sys.executable, "-m", "train", *args],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.time() + 60
    log = run / "evaluations.jsonl"
    while time.time() < deadline and (not log.exists() or len(log.read_text().splitlines()) < 3):
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted: checkpoint at" in out
    ckpts = sorted((run / "checkpoints").glob("step_*"))
    assert ckpts, "no checkpoint after Ctrl-C"
    state = json.loads((ckpts[-1] / "state.json").read_text())
    assert state["reason"] == "interrupted" and state["team_steps"] % 64 == 0
    steps = state["team_steps"]
    r = train_here("--resume", str(run), "-n", str(steps + 64), "-v", "0")
    assert r.returncode == 0, r.stderr
    assert json.loads((run / "summary.json").read_text())["team_steps"] == steps + 64


# ----------------------------------------------------------------------------- loading
@pytest.mark.slow
def test_load_policy_predicts_joint_and_team_actions(
    tmp_path: Path, train_here: Callable[..., subprocess.CompletedProcess]
) -> None:
    from cliffbot_env import cliff_descent_v0

    run, export = tmp_path / "run", tmp_path / "export"
    args = ["--algo", "ppo-roles", "-n", "64", *TINY, "--eval-episodes", "0"]
    r = train_here(*args, "--out", str(run), "--export", str(export))
    assert r.returncode == 0, r.stderr
    assert {p.name for p in export.iterdir()} >= {"model.pt", "vecnormalize.npz", "config.yaml"}
    assert not (export / "checkpoints").exists()
    (export / "stray.txt").write_text("x")
    r = train_here(*args, "--out", str(tmp_path / "run2"), "--export", str(export))
    assert r.returncode == 2 and "not an exported policy" in r.stderr
    policy = load_policy(export)
    par = cliff_descent_v0.parallel_env()
    observations, _ = par.reset(seed=1)
    core = par.merge_observations(observations)
    joint, _ = policy.predict(core)
    team = policy.act(observations)
    assert joint.shape == (8,)
    assert np.allclose(par.joint_action(team), np.clip(joint, -1, 1))


def test_export_of_best_copies_the_selected_policy(tmp_path: Path) -> None:
    from train.provenance import export_policy

    run = tmp_path / "run"
    for which in ("final", "best"):
        (run / which).mkdir(parents=True)
        for name in ("model.pt", "model.json", "vecnormalize.npz", "checksums.json"):
            (run / which / name).write_text(f"{which} {name}")
    (run / "best" / "eval.json").write_text("selection")
    (run / "config.yaml").write_text("algo: ppo")
    out = export_policy(run, tmp_path / "export", policy="best")
    assert (out / "model.pt").read_text() == "best model.pt"
    assert (out / "eval.json").read_text() == "selection"
    assert (out / "config.yaml").read_text() == "algo: ppo"
    out = export_policy(run, tmp_path / "export2")
    assert (out / "model.pt").read_text() == "final model.pt" and not (out / "eval.json").exists()
    with pytest.raises(ValueError, match="'final' or 'best'"):
        export_policy(run, tmp_path / "export3", policy="last")


@pytest.mark.slow
def test_broken_model_and_stats_files_give_one_line(
    tmp_path: Path, train_here: Callable[..., subprocess.CompletedProcess]
) -> None:
    run = tmp_path / "run"
    assert train_here("-n", "64", *TINY, "--eval-episodes", "0", "--out", str(run)).returncode == 0
    for name in ("model.pt", "model.json", "vecnormalize.npz"):
        f = run / "final" / name
        good = f.read_bytes()
        for data in (b"garbage", good[: len(good) // 2]):
            f.write_bytes(data)
            with pytest.raises(LoadError, match="does not match its checksum") as e:
                load_policy(run / "final")
            assert "\n" not in str(e.value) and str(f) in str(e.value)
        f.write_bytes(good)
    with pytest.raises(LoadError, match="does not exist"):
        load_policy(tmp_path / "nowhere")
    # through the CLI: resume with every checkpoint broken
    for ckpt in (run / "checkpoints").glob("step_*"):
        (ckpt / "model.pt").write_bytes(b"junk")
    r = train_here("--resume", str(run), "-n", "128")
    assert r.returncode == 2
    assert r.stderr.splitlines()[-1].count("model.pt") >= 1
    assert "has no loadable checkpoint" in r.stderr and "Traceback" not in r.stderr


# ----------------------------------------------------------------------------- bad flags
def _err(capsys: pytest.CaptureFixture, *argv: str) -> str:
    with pytest.raises(SystemExit) as e:
        cli.main(list(argv))
    assert e.value.code == 2
    return capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["--timestep", "5"], "did you mean '--timesteps'"),
        (["--time-steps", "5"], "did you mean '--timesteps'"),
        (["--algo", "mapo"], "did you mean 'mappo'"),
        (["--vec-env", "subprocess"], "did you mean 'subproc'"),
        (["-n", "ten"], "expected a whole number"),
    ],
)
def test_argparse_errors_suggest(capsys: pytest.CaptureFixture, argv: list, expected: str) -> None:
    assert expected in _err(capsys, *argv)


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["--env", "CliffDescnet-v0"], "unknown env id 'CliffDescnet-v0' (did you mean"),
        (["--scenario", "lab_triangel_60"], "did you mean 'lab_triangle_60'"),
        (["--scenario", "missing.yaml"], "does not exist"),
        (["--hparams", "n_step=64"], "unknown hyperparameter 'n_step' (did you mean 'n_steps'"),
        (["--hparams", "gamma=2"], "gamma must be in [0.0, 1.0]"),
        (["--hparams", "learning_rate=lin_x"], "lin_X"),
        (["--hparams", "indicator=agent"], "applies only to ppo-shared"),
        (["--hparams", "n_steps"], "expected key=value"),
        (["--env-kwargs", "gravty=mars"], "did you mean 'gravity'"),
        (["--env-kwargs", "max_episode_steps=0"], "max_episode_steps must be a positive integer"),
        (["--config", "nope.yaml"], "does not exist"),
        (["--device", "tpu9"], "is not a torch device"),
        (["--resume", "no/such/run"], "does not exist"),
    ],
)  # fmt: skip
def test_config_errors_are_one_line(
    capsys: pytest.CaptureFixture, tmp_path: Path, argv: list, expected: str
) -> None:
    code = cli.main([*argv, "--out", str(tmp_path / "x")] if "--resume" not in argv else argv)
    err = capsys.readouterr().err
    assert code == 2
    assert expected in err, err
    assert err.count("\n") == 1 and err.startswith("cliffbot train: error:")


def test_config_file_validation(capsys: pytest.CaptureFixture, tmp_path: Path) -> None:
    cases = {
        "default:\n  n_stepz: 3\n": "unknown hyperparameter 'n_stepz' (did you mean 'n_steps'",
        "defualt:\n  n_steps: 3\n": "unknown section 'defualt' (sections are",
        "n_steps: 3\n": "top-level key 'n_steps' is a hyperparameter",
        "default: [1, 2\n": "is not valid YAML",
        "default:\n  net_arch: 64\n": "net_arch must be a list",
        "default:\n  learning_rate: !!python/object/apply:os.system ['true']\n": "not valid YAML",
    }
    for i, (text, expected) in enumerate(cases.items()):
        f = tmp_path / f"c{i}.yaml"
        f.write_text(text)
        code = cli.main(["--config", str(f), "--out", str(tmp_path / f"run{i}")])
        err = capsys.readouterr().err
        assert code == 2 and expected in err, (text, err)
        assert err.count("\n") == 1 and str(f) in err


def test_resume_refuses_other_flags_and_out_refuses_a_used_folder(
    capsys: pytest.CaptureFixture, tmp_path: Path
) -> None:
    (tmp_path / "used").mkdir()
    (tmp_path / "used" / "config.yaml").write_text("algo: ppo\nenv: CliffDescent-v0\n")
    assert cli.main(["--out", str(tmp_path / "used")]) == 2
    assert "already holds files" in capsys.readouterr().err
    assert cli.main(["--resume", str(tmp_path / "used"), "--seed", "3"]) == 2
    assert "--seed cannot change" in capsys.readouterr().err
    assert cli.main(["--resume", str(tmp_path / "used")]) == 2
    assert "lacks seed, timesteps" in capsys.readouterr().err
    full = {k: 1 for k in cli.REQUIRED} | {"algo": "ppo", "env": "CliffDescent-v0"}
    (tmp_path / "used" / "config.yaml").write_text(json.dumps(full))
    assert cli.main(["--resume", str(tmp_path / "used")]) == 2
    assert "has no loadable checkpoint" in capsys.readouterr().err


def test_values_are_parsed_without_eval() -> None:
    parsed = config.parse_pairs(
        ["a=3e-4", "b=[64, 64]", "c=null", "d=__import__('os').system('true')", "e.f=2"],
        "--x",
        nested=True,
    )
    assert parsed == {
        "a": 3e-4,
        "b": [64, 64],
        "c": None,
        "d": "__import__('os').system('true')",
        "e": {"f": 2},
    }


def test_shipped_configs_are_valid() -> None:
    from cliffbot_env.presets import PRESETS
    from train.envs import ENV_IDS

    for route in ROUTES:
        hp, used = config.load_route_config(route, None, ["CliffDescent-v0"], [*ENV_IDS, *PRESETS])
        assert used[0] == "default" and hp["n_timesteps"] > 0


# ----------------------------------------------------------------------------- the adapter
def test_adapter_rows_indicator_and_terminal_rows() -> None:
    spec = EnvSpec("mappo", "CliffDescent-v0", env_kwargs={"max_episode_steps": 5})
    venv = make_vec_env(spec, 2)
    assert isinstance(venv, RowsVecEnv) and venv.num_envs == 6
    layout = venv.layout
    assert layout.types == ("anchor", "rappeller") and layout.act_dim == 3
    assert layout.row_dim == 2 + 27 + 29
    venv.seed(0)
    obs = venv.reset()
    assert obs.shape == (6, layout.row_dim)
    assert obs[:, :2].tolist() == [[1, 0], [1, 0], [0, 1]] * 2
    for _ in range(5):
        obs, rewards, dones, infos = venv.step(np.zeros((6, 3), np.float32))
    assert dones.all() and len(set(rewards.tolist())) <= 2  # the team reward on every row
    assert all(info["terminal_observation"].shape == (layout.row_dim,) for info in infos)
    assert sum("episode" in info for info in infos) == 2  # one team episode per team
    team = make_team(spec)
    rows, _ = team.reset(seed=0)
    assert np.array_equal(rows[:, layout.actor_dim :], np.repeat(team.par.state()[None], 3, 0))
    venv.close()


def test_row_normalize_keeps_types_apart_and_indicator_raw() -> None:
    spec = EnvSpec("ppo-shared", "CliffDescent-v0")
    venv = make_vec_env(spec, 1)
    norm = RowNormalize(venv, venv.layout)
    norm.seed(0)
    obs = norm.reset()
    for _ in range(20):
        obs, *_ = norm.step(np.zeros((3, 3), np.float32))
    assert obs[:, :2].tolist() == [[1, 0], [1, 0], [0, 1]]
    rms = norm.obs_rms
    assert rms.own[0].count > rms.own[1].count  # two anchor rows per team step, one rappeller
    # column 4 is tension for an anchor, wheel speed for the rappeller: scales kept apart
    assert rms.own[0].var[2 + 4 - 2] != rms.own[1].var[2 + 4 - 2]
    norm.close()


def test_padded_action_is_masked_out_of_log_prob_and_entropy() -> None:
    from gymnasium import spaces

    obs_space = spaces.Box(-10, 10, (2 + 4,), np.float32)
    act_space = spaces.Box(-1, 1, (3,), np.float32)
    for separate in (False, True):
        policy = TeamPolicy(
            obs_space,
            act_space,
            lambda _: 3e-4,
            n_indicator=2,
            indicator_types=[0, 1],
            type_act_dims=[3, 2],
            actor_dim=6,
            separate_roles=separate,
            net_arch=[8],
        )
        obs = th.tensor([[1, 0, 0.1, 0.2, 0.3, 0.4], [0, 1, 0.1, 0.2, 0.3, 0.4]])
        a1 = th.tensor([[0.1, 0.2, 0.3], [0.1, 0.2, 0.3]])
        a2 = th.tensor([[0.1, 0.2, -0.9], [0.1, 0.2, -0.9]])
        _, lp1, ent = policy.evaluate_actions(obs, a1)
        _, lp2, _ = policy.evaluate_actions(obs, a2)
        assert lp1[1] == lp2[1]  # the rappeller's third entry is padding
        assert lp1[0] != lp2[0]  # the anchor's is not
        assert ent[0] > ent[1]  # entropy of 3 entries vs 2 (equal stds at init)


@pytest.mark.slow
def test_an_interrupted_rollout_checkpoints_the_state_at_its_start(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Expected: the periodic checkpoint an uninterrupted run writes at the same step (the
    interrupted rollout's start), file for file: weights, statistics, RNG states."""
    import train.run
    from train.cli import main as train_main

    args = ["-n", "192", *TINY, "--save-freq", "64", "--eval-freq", "64"]
    assert train_main([*args, "--out", str(tmp_path / "a"), "-v", "0"]) == 0
    step = train.run._Callback._on_step

    def interrupt_in_the_third_rollout(self: train.run._Callback) -> bool:
        if self.model.num_timesteps == 128 + 40:
            raise KeyboardInterrupt
        return step(self)

    monkeypatch.setattr(train.run._Callback, "_on_step", interrupt_in_the_third_rollout)
    assert train_main([*args, "--out", str(tmp_path / "b"), "-v", "0"]) == 130
    a, b = (tmp_path / x / "checkpoints" / "step_000000128" for x in "ab")
    state_a, state_b = (json.loads((x / "state.json").read_text()) for x in (a, b))
    assert (state_a["reason"], state_b["reason"]) == ("periodic", "interrupted")
    assert policy_bytes(a) == policy_bytes(b)
    assert (a / "vecnormalize.npz").read_bytes() == (b / "vecnormalize.npz").read_bytes()
    for key in ("rng", "env_rng", "num_timesteps", "next_eval", "next_save", "best"):
        assert state_a[key] == state_b[key], key
