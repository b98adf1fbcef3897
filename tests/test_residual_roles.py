"""The per-robot residual route, ``residual-roles`` (train/residual.py, eval/radio.py).

Expectations come from the decentralised controller's own episodes (an untrained residual-roles
policy must be it, reward for reward, on a faulty radio too), from hand-placed rows, and from
the other carrier of the same composition, never from the route's output alone.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch as th

pytest.importorskip("pettingzoo")

from cliffbot_env.layout import AGENT_ACTION_COLS, observation_names  # noqa: E402
from cliffbot_env.radio import RadioConfig  # noqa: E402
from cliffbot_env.runner import run_episodes  # noqa: E402
from cliffbot_env.scenario import make_scenario  # noqa: E402
from eval.radio import ControllerTeam, FlatTeam, ResidualRolesTeam  # noqa: E402
from train.load import load_policy  # noqa: E402
from train.residual import (  # noqa: E402
    ResidualPolicy,
    ResidualTeamEnv,
    place_controller,
    roles_correction,
    zero_output,
)

SEEDS = (3, 11)
FAULTY = RadioConfig(latency_s=0.2, dropout=0.2)


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny residual-roles run (its weights are replaced in each test)."""
    from train.cli import main as train_main

    out = tmp_path_factory.mktemp("rr") / "run"
    args = ["--algo", "residual-roles", "--scenario", "train", "-n", "512", "--n-envs", "2"]
    args += ["--hparams", "n_steps=256", "batch_size=256", "n_epochs=1"]
    args += ["--eval-freq", "0", "--eval-episodes", "0", "--out", str(out)]
    assert train_main(args) == 0
    return out


def _learned(run: Path, zero: bool) -> object:
    learned = load_policy(run)
    if zero:
        zero_output(learned.model)
    else:  # a correction large enough to change the episodes
        gen = th.Generator().manual_seed(0)
        with th.no_grad():
            for head in learned.model.action_heads:
                head.weight.copy_(0.5 * th.randn(head.weight.shape, generator=gen))
    return learned


def _scenario() -> object:
    return make_scenario("train")


def _team_episodes(policy: object, radio: RadioConfig, batch: int = 2) -> list:
    env = lambda: FlatTeam(_scenario(), radio)  # noqa: E731
    return run_episodes(env, policy, SEEDS, batch=batch, keep_rewards=True)


def test_place_controller_puts_each_robots_part_after_its_observation() -> None:
    from train.envs import EnvSpec, layout_of

    layout = layout_of(EnvSpec("residual-roles", "CliffDescent-v0", "train"))
    ctrl = np.arange(1, 9, dtype=np.float32)  # joint action entry i holds i + 1
    rows = place_controller(np.zeros((len(layout.agents), layout.row_dim)), layout, ctrl)
    for k, agent in enumerate(layout.agents):
        start = layout.n_indicator + len(observation_names(agent))
        expected = [c + 1 for c in AGENT_ACTION_COLS[agent]]  # anchor_0: winch_l 3, ...
        assert rows[k, start : start + len(expected)].tolist() == expected
        assert np.count_nonzero(rows[k]) == len(expected)


def test_the_training_view_appends_each_robots_own_controller_part() -> None:
    from baselines.decentralised import DecentralisedController
    from cliffbot_env import cliff_descent_v0

    env = ResidualTeamEnv(cliff_descent_v0.parallel_env(scenario="train", radio=FAULTY))
    plain = cliff_descent_v0.parallel_env(scenario="train", radio=FAULTY)
    controller = DecentralisedController(plain.base_scenario, preset="behavior")
    obs, _ = env.reset(seed=5)
    raw, _ = plain.reset(seed=5)
    rng = np.random.default_rng(1)
    for _ in range(40):
        parts = controller.act(raw)
        for agent, o in obs.items():
            assert env.observation_space(agent).shape == o.shape
            np.testing.assert_array_equal(o, np.concatenate([raw[agent], parts[agent]]))
        corr = {a: rng.uniform(-0.5, 0.5, len(AGENT_ACTION_COLS[a])) for a in obs}
        composed = {a: np.clip(parts[a] + corr[a], -1, 1).astype(np.float32) for a in obs}
        obs, *_ = env.step(corr)
        raw, *_ = plain.step(composed)


@pytest.mark.slow
@pytest.mark.slow  # the fast loop leaves it to `make test` (the trained fixture)
def test_untrained_residual_roles_is_the_decentralised_controller(run: Path) -> None:
    """On a faulty radio, so every robot's controller acts on its own stale view."""
    ours = _team_episodes(ResidualRolesTeam(_learned(run, zero=True), _scenario()), FAULTY)
    theirs = _team_episodes(ControllerTeam(_scenario(), {"preset": "behavior"}), FAULTY)
    for a, b in zip(ours, theirs, strict=True):
        assert a.steps == b.steps
        np.testing.assert_array_equal(a.rewards, b.rewards)


@pytest.mark.slow
@pytest.mark.slow  # the fast loop leaves it to `make test` (the trained fixture)
def test_training_view_and_benchmark_policy_run_the_same_episodes(run: Path) -> None:
    from cliffbot_env import cliff_descent_v0
    from train.adapter import TeamRowsEnv

    learned = _learned(run, zero=False)
    # one team a forward pass, as the training view steps it (a batch of other sizes may
    # round the network's matrix products differently)
    bench = _team_episodes(ResidualRolesTeam(learned, _scenario()), FAULTY, batch=1)
    for seed, b in zip(SEEDS, bench, strict=True):
        par = cliff_descent_v0.parallel_env(scenario="train", radio=FAULTY, max_cycles=None)
        env = TeamRowsEnv(ResidualTeamEnv(par), "type")
        rows, _ = env.reset(seed=seed)
        rewards, done = [], False
        while not done:
            action = np.clip(learned.predict_rows(rows), -1, 1)
            rows, r, term, trunc, _ = env.step(action)
            rewards.append(r)
            done = term or trunc
        np.testing.assert_array_equal(rewards, b.rewards)
    controller = _team_episodes(ControllerTeam(_scenario(), {"preset": "behavior"}), FAULTY)
    assert any(b.ret != c.ret for b, c in zip(bench, controller, strict=True))


@pytest.mark.slow  # the fast loop leaves it to `make test` (the trained fixture)
def test_on_the_clean_radio_the_central_form_meets_the_decentralised_episodes(run: Path) -> None:
    import gymnasium as gym

    learned = _learned(run, zero=False)
    team = _team_episodes(ResidualRolesTeam(learned, _scenario()), RadioConfig())
    env = lambda: gym.make("CliffDescent-v0", scenario="train")  # noqa: E731
    policy = ResidualPolicy(roles_correction(learned), _scenario())
    central = run_episodes(env, policy, SEEDS, batch=2, keep_rewards=True)
    for a, b in zip(central, team, strict=True):
        np.testing.assert_array_equal(a.rewards, b.rewards)


@pytest.mark.slow  # the fast loop leaves it to `make test` (the trained fixture)
def test_an_exported_residual_role_corrects_its_own_controller_part(
    run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import train.load
    from cliffbot_env import cliff_descent_v0
    from train.roles import export_roles, load_role

    learned = _learned(run, zero=False)
    monkeypatch.setattr(train.load, "load_policy", lambda path: learned)  # perturbed weights
    export_roles(run, tmp_path / "roles")
    roles = {t: load_role(tmp_path / "roles" / t) for t in ("anchor", "rappeller")}
    env = ResidualTeamEnv(cliff_descent_v0.parallel_env(scenario="train", radio=FAULTY))
    obs, _ = env.reset(seed=2)
    for _ in range(20):
        corrections = learned.act(obs)
        for agent, o in obs.items():
            n = len(observation_names(agent))
            got = roles[agent.split("_")[0]].act(o[:n], o[n:])
            expected = np.clip(o[n:] + np.clip(corrections[agent], -1, 1), -1, 1)
            np.testing.assert_allclose(got, expected, atol=1e-5)  # float32 normalisation
        with pytest.raises(ValueError, match="needs the controller's action part"):
            roles["anchor"].act(obs["anchor_0"][:n])
        obs, *_ = env.step(corrections)
