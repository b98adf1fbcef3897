"""``use_sde``: gSDE exploration for the single-agent routes (SB3's state-dependent noise).

gSDE (Raffin et al., 2022) draws a matrix ``W`` and explores with ``latent(s) @ W``: between two
draws the noise is a function of the state, so the same observation gets the same noise,
which plain Gaussian noise never gives. The tests check that definition on the built model,
that the untrained residual is still the controller, and that a gSDE run loads for the
benchmark.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from test_residual import tiny_run_benchmarked

from train.cli import build_parser, resolve
from train.config import ConfigError, check_hyperparams
from train.run import Trainer


def test_use_sde_is_checked() -> None:
    hp = {"use_sde": True, "sde_sample_freq": 8}
    assert check_hyperparams(hp, "residual", "cfg") == hp
    assert check_hyperparams({"sde_sample_freq": -1}, "ppo", "cfg") == {"sde_sample_freq": -1}
    with pytest.raises(ConfigError, match="applies only to ppo, residual"):
        check_hyperparams({"use_sde": True}, "mappo", "cfg")
    with pytest.raises(ConfigError, match=r"-1 \(once a rollout\) or an integer >= 1"):
        check_hyperparams({"sde_sample_freq": 0}, "residual", "cfg")


def _model(tmp_path, *hparams: str):
    args = ["--algo", "residual", "--scenario", "train", "-n", "1024", "--n-envs", "2"]
    args += ["--out", str(tmp_path / "run"), "--hparams", *hparams]
    trainer = Trainer(resolve(build_parser().parse_args(args)), tmp_path / "run")
    trainer._build()
    return trainer.model


def _noise(model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Two stochastic actions and the deterministic one, all on the same observation."""
    obs = th.as_tensor(model.env.reset()[:1]).float()
    with th.no_grad():
        a1, a2 = (model.policy(obs, deterministic=False)[0].numpy() for _ in range(2))
        mean = model.policy(obs, deterministic=True)[0].numpy()
    return a1, a2, mean


def test_gsde_noise_is_a_function_of_the_state_between_draws(tmp_path) -> None:
    model = _model(tmp_path, "use_sde=true", "log_std_init=-2.5")
    assert model.use_sde and model.policy.use_sde
    model.policy.reset_noise(1)
    a1, a2, mean = _noise(model)
    np.testing.assert_array_equal(mean, 0.0)  # zero-initialised head: the controller
    np.testing.assert_array_equal(a1, a2)  # same state, same matrix: same noise
    assert np.abs(a1).max() > 1e-3
    model.policy.reset_noise(1)
    b1, _, _ = _noise(model)
    assert np.abs(b1 - a1).max() > 1e-3  # a new draw, new noise

    plain = _model(tmp_path, "log_std_init=-1.0")
    g1, g2, _ = _noise(plain)
    assert np.abs(g1 - g2).max() > 1e-3  # Gaussian: fresh noise on every call


@pytest.mark.slow
def test_a_gsde_run_is_benchmarked(tmp_path) -> None:
    _, ep = tiny_run_benchmarked(tmp_path / "run", "use_sde=true")
    assert ep.steps > 0
