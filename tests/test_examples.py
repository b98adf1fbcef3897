"""``examples/``: each script runs as its docstring says, on a tiny budget."""

from __future__ import annotations

import ast
import re
import subprocess
import sys

import pytest
from conftest import REPO, subprocess_env

EXAMPLES = REPO / "examples"


def run(script: str, *args: str, timeout: float = 240) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=subprocess_env(),
    )


@pytest.mark.slow
def test_cleanrl_style_ppo_runs_and_reports_the_episodes_that_ended() -> None:
    pytest.importorskip("torch")
    r = run(
        "cleanrl_ppo.py",
        "--total-timesteps", "256", "--num-envs", "2", "--num-steps", "128",
        "--max-episode-steps", "50", "--update-epochs", "1",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    lines = [x for x in r.stdout.splitlines() if x.startswith("iteration")]
    assert len(lines) == 1  # 256 steps = one iteration of 2 envs x 128 steps
    ended = int(re.search(r"(\d+) episodes ended", lines[0]).group(1))
    assert ended >= 2 * (128 // 50)  # 50-step episodes: at least two per env
    ret = float(re.search(r"return (-?[\d.]+)", lines[0]).group(1))
    assert -100.0 < ret < 100.0  # a number (nan if no episode had been counted)


@pytest.mark.slow
def test_torchrl_usage_runs_both_wrappers() -> None:
    pytest.importorskip("torchrl")
    pytest.importorskip("pettingzoo")
    r = run("torchrl_usage.py", "--steps", "30")
    assert r.returncode == 0, r.stderr
    assert "team env: 30 cycles, groups ['anchor', 'rappeller']" in r.stdout
    assert "CliffDescent-v0: 30 steps" in r.stdout
    assert "reward terms of the last cycle: progress" in r.stdout


def test_rllib_example_parses_and_documents_its_install_line() -> None:
    """RLlib cannot share our environment (it pins gymnasium 1.2.2): the script is checked
    here and run in its own virtual environment (see its docstring)."""
    source = (EXAMPLES / "rllib_ppo.py").read_text()
    doc = ast.get_docstring(ast.parse(source))
    assert 'pip install "ray[rllib]==' in doc and "examples/rllib_ppo.py" in doc
    assert "ParallelPettingZooEnv" in source
    r = run("rllib_ppo.py", "--help", timeout=60)  # ray is imported only inside main()
    assert r.returncode == 0 and "--iterations" in r.stdout, r.stderr


@pytest.mark.slow
def test_rllib_ppo_trains_where_ray_is_installed() -> None:
    pytest.importorskip("ray.rllib")
    args = ("--iterations", "1", "--batch", "400", "--max-cycles", "50")
    r = run("rllib_ppo.py", *args, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "iteration 1:" in r.stdout
