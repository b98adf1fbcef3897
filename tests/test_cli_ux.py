"""What an RL-Zoo user expects of ``cliffbot``: ``--version``, defaults in every ``--help``,
plain help text, ``play`` of any policy route to a file or a window, and a warning when a step
limit exceeds the scenario's budget."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest
import tomllib
from conftest import REPO

from eval.cli import main, plain

PRETRAINED = REPO / "train" / "pretrained"


def _help(capsys: pytest.CaptureFixture[str], *argv: str) -> str:
    with pytest.raises(SystemExit) as e:
        main([*argv, "--help"])
    assert e.value.code == 0
    return " ".join(capsys.readouterr().out.split())  # wrapping undone


def test_version_is_the_package_version(capsys: pytest.CaptureFixture[str]) -> None:
    version = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["version"]
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"cliffbot {version}"


@pytest.mark.parametrize(
    ("command", "expected"),
    [
        ("play", ["--scenario SCENARIO preset name or YAML path (default: lab_triangle_60)",
                  "(default: runs/play.gif)", "policy to play (default: scripted)",
                  "the episode's seed (default: 0)", "(default: file)"]),
        ("eval", ["seeds per scenario (default: 20; a suite", "(default: 100000)",
                  "local processes (default: ", "output folder (default: runs/eval)"]),
        ("bench", ["time per measurement (default: 3.0)"]),
        ("train", ["budget in team steps (default: n_timesteps of", "random seed (default 0)",
                   "run folder (default runs/"]),
        ("paper", ["output folder (default out/paper)"]),
    ],
)  # fmt: skip
def test_help_shows_the_defaults(
    capsys: pytest.CaptureFixture[str], command: str, expected: list[str]
) -> None:
    text = _help(capsys, command)
    for piece in expected:
        assert piece in text, piece
    assert "(default: None)" not in text and "(default: False)" not in text


@pytest.mark.parametrize("command", ["bench", "play", "eval", "train", "paper"])
def test_help_has_no_restructuredtext_markup(
    capsys: pytest.CaptureFixture[str], command: str
) -> None:
    text = _help(capsys, command)
    assert "``" not in text and not re.search(r":(mod|class|func|data):`", text)


def test_plain_strips_roles_and_literals() -> None:
    text = "``cliffbot bench``: see :mod:`eval.bench` and :class:`~train.load.LearnedPolicy`::"
    assert plain(text) == "cliffbot bench: see eval.bench and LearnedPolicy:"


# ----------------------------------------------------------------------------- play
@pytest.mark.slow
@pytest.mark.parametrize(("route", "folder"), [("ppo", "ppo_train"), ("mappo", "mappo_train")])
def test_play_a_trained_policy_to_a_gif(tmp_path, route: str, folder: str) -> None:
    import imageio.v3 as iio

    from cliffbot_env import make_env
    from eval.play import play
    from train import load_policy

    path = PRETRAINED / folder
    out = tmp_path / "clip.gif"
    m = play("lab_triangle_60", str(out), policy=f"{route}:{path}", seed=2, max_steps=12)
    assert m["steps"] == 12 and iio.imread(out, index=None).shape[0] == 13
    # the same episode, stepped here with the loaded policy's own predict
    policy, env = load_policy(path), make_env("lab_triangle_60")
    obs, _ = env.reset(seed=2)
    ret = 0.0
    for _ in range(12):
        action, _ = policy.predict(obs[None], deterministic=True)
        obs, reward, *_ = env.step(action[0])
        ret += reward
    assert m["return"] == pytest.approx(ret, abs=1e-9)


@pytest.mark.slow
def test_play_refuses_a_route_that_does_not_match_the_run(tmp_path, capsys) -> None:
    spec = f"ppo:{PRETRAINED / 'mappo_train'}"
    code = main(["play", "--policy", spec, "--max-steps", "2", "--out", str(tmp_path / "x.gif")])
    assert code == 2
    assert "trained with route 'mappo'" in capsys.readouterr().err
    assert not (tmp_path / "x.gif").exists()


def test_play_behavior_spec_and_unknown_spec(tmp_path) -> None:
    from eval.play import play

    m = play("lab_triangle_60", str(tmp_path / "b.gif"), policy="behavior", max_steps=3)
    assert m["steps"] == 3 and m["frames"] == 4
    with pytest.raises(ValueError, match="did you mean 'behavior'"):
        play("lab_triangle_60", str(tmp_path / "c.gif"), policy="behaviour", max_steps=3)


def test_play_in_a_window_writes_nothing(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    code = main(["play", "--render", "human", "--fps", "1000", "--max-steps", "5"])
    assert code == 0
    assert not list(tmp_path.rglob("*.gif"))  # --out's default was not written


# ----------------------------------------------------------------------------- step limits
def test_a_step_limit_above_the_budget_warns_naming_time_limit_s() -> None:
    from cliffbot_env import make_env

    with pytest.warns(UserWarning, match=r"max_episode_steps=900 .* 600 steps .*time_limit_s=60"):
        make_env("default", max_episode_steps=900)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = make_env("default", max_episode_steps=900, time_limit_s=90)
        make_env("default", max_episode_steps=300)
    env.reset(seed=0)
    steps, truncated = 0, False
    while not truncated:  # idle: the raised budget really runs to 900 steps
        _, _, terminated, truncated, _ = env.step(np.zeros(8, np.float32))
        steps += 1
        assert not terminated
    assert steps == 900


# ----------------------------------------------------------------------------- sb3:MODEL.zip
@pytest.mark.slow
def test_eval_benchmarks_a_plain_sb3_model(tmp_path, capsys, monkeypatch) -> None:
    """PPO trained with SB3 alone (no cliffbot run folder), saved with its VecNormalize: its
    pickles are refused in one line, and benchmarked with ``--trust-pickle``."""
    import json

    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    import cliffbot_env  # noqa: F401  (registers the ids)

    venv = VecNormalize(make_vec_env("CliffDescent-v0", n_envs=1, seed=0))
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0)
    model.learn(128)
    model.save(tmp_path / "m.zip")
    venv.save(tmp_path / "v.pkl")
    spec = f"sb3:{tmp_path / 'm.zip'},{tmp_path / 'v.pkl'}"
    out = tmp_path / "bench"
    argv = ["eval", "--policies", "behavior", spec, "--scenarios", "lab_triangle_60",
            "--episodes", "2", "--video", "0", "--no-plots", "--backend", "inline",
            "--no-progress", "--out", str(out)]  # fmt: skip
    monkeypatch.setenv("CLIFFBOT_TRUST_PICKLE", "0")  # restored after the test
    assert main(argv) == 2 and "pickle" in capsys.readouterr().err
    assert main([*argv, "--trust-pickle"]) == 0, capsys.readouterr().err
    rows = [json.loads(x) for x in (out / "episodes.jsonl").read_text().splitlines()]
    mine = {r["seed"]: r for r in rows if r["policy"] == spec}
    assert len(mine) == 2
    # the same episode by hand: SB3's own predict on SB3's own normalisation
    stats = VecNormalize.load(tmp_path / "v.pkl", make_vec_env("CliffDescent-v0", n_envs=1))
    seed = min(mine)
    env = gym.make("CliffDescent-v0", scenario="lab_triangle_60")
    obs, _ = env.reset(seed=seed)
    ret, done = 0.0, False
    while not done:
        action, _ = model.predict(stats.normalize_obs(obs[None]), deterministic=True)
        obs, reward, terminated, truncated, _ = env.step(action[0])
        ret, done = ret + reward, terminated or truncated
    assert mine[seed]["return"] == pytest.approx(ret, abs=1e-6)


def test_sb3_spec_errors_are_one_line(tmp_path, capsys) -> None:
    code = main(["eval", "--policies", f"sb3:{tmp_path / 'missing.zip'}", "--out", str(tmp_path)])
    assert code == 2 and "does not exist" in capsys.readouterr().err
    code = main(["eval", "--policies", "sb3:model.pkl", "--out", str(tmp_path)])
    assert code == 2 and "sb3:MODEL.zip" in capsys.readouterr().err
