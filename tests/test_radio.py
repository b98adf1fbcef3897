"""The team radio as part of the scenario: fixed, drawn per episode, overridden, refused.

The radio model itself (rate, latency, dropout through the constructor) is tested in
``tests/test_pettingzoo.py``; here the radio comes from the scenario.
"""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from cliffbot_env import cliff_descent_v0  # noqa: E402
from cliffbot_env.layout import AGENT_SENSOR_COLS, AGENTS  # noqa: E402
from cliffbot_env.radio import Radio, RadioConfig  # noqa: E402
from cliffbot_env.randomize import sample  # noqa: E402
from cliffbot_env.scenario import (  # noqa: E402
    RadioLink,
    ScenarioError,
    make_scenario,
    scenario_from_dict,
)

FAULTS = {"radio_latency_s": (0.0, 0.4), "radio_dropout": (0.0, 0.5)}
# rappeller_0's copy of anchor_0's own sensors (its indices 0-6) and their age
RAPPELLER_SEES_ANCHOR_0, AGE = slice(11, 18), 25


def team(scenario: object = "train", **kwargs: object) -> object:
    return cliff_descent_v0.parallel_env(scenario=scenario, **kwargs)


def own(obs: np.ndarray, agent: str) -> np.ndarray:
    return obs[: len(AGENT_SENSOR_COLS[agent])]


# pay out both winches, anchors still, rappeller down the slope
DESCEND = {
    "anchor_0": np.array([0.3, 0.0, 0.0], np.float32),
    "anchor_1": np.array([0.3, 0.0, 0.0], np.float32),
    "rappeller_0": np.array([0.3, 0.0], np.float32),
}


def still(env: object) -> dict[str, np.ndarray]:
    return {a: np.zeros(env.action_space(a).shape, np.float32) for a in AGENTS}


def test_the_default_radio_is_the_clean_link() -> None:
    assert RadioLink() == RadioLink(rate_hz=10.0, latency_s=0.0, dropout=0.0)
    env = team("default")
    env.reset(seed=0)
    assert env.unwrapped.radio_config == RadioConfig() and env.unwrapped.radio_config.clean
    assert env.unwrapped.radio_override is None


def test_radio_ranges_draw_last_and_change_nothing_else() -> None:
    base = make_scenario("train")
    faulty = dataclasses.replace(base, randomize=dataclasses.replace(base.randomize, **FAULTS))
    for seed in range(5):
        plain = sample(base, np.random.default_rng(seed))
        drawn = sample(faulty, np.random.default_rng(seed))
        assert dataclasses.replace(drawn, radio=RadioLink()) == plain  # everything else as before
        # the two radio draws are the generator's next two uniforms after the plain draws
        rng = np.random.default_rng(seed)
        sample(base, rng)
        lat, drop = rng.uniform(*FAULTS["radio_latency_s"]), rng.uniform(*FAULTS["radio_dropout"])
        assert (drawn.radio.latency_s, drawn.radio.dropout) == (lat, drop)


def test_the_env_draws_its_radio_per_episode_and_records_it() -> None:
    env = team(randomize=FAULTS)
    seen = []
    for seed in range(6):
        env.reset(seed=seed)
        config = env.unwrapped.radio_config
        recorded = env.unwrapped.core.scenario_dict()
        assert recorded["radio"] == dataclasses.asdict(config)
        assert scenario_from_dict(recorded).radio == env.unwrapped.scenario.radio
        assert 0.0 <= config.latency_s <= 0.4 and 0.0 <= config.dropout <= 0.5
        seen.append((config.latency_s, config.dropout))
    assert len(set(seen)) == 6
    again = team(randomize=FAULTS)
    again.reset(seed=3)
    assert (again.unwrapped.radio_config.latency_s, again.unwrapped.radio_config.dropout) == seen[3]


def test_the_constructor_radio_overrides_the_scenario() -> None:
    env = team(randomize=FAULTS, radio={"dropout": 0.25})
    for seed in range(3):
        env.reset(seed=seed)
        assert env.unwrapped.radio_config == RadioConfig(dropout=0.25)
        assert env.unwrapped.scenario.radio != RadioLink(dropout=0.25)  # drawn, not used
    fixed = team({"radio": {"dropout": 0.9}}, radio={"latency_s": 0.3})
    fixed.reset(seed=0)
    assert fixed.unwrapped.radio_config == RadioConfig(latency_s=0.3)


def test_a_scenario_radio_of_full_dropout_freezes_the_team_state() -> None:
    """The stale value is anchor_0's own first reading, read from anchor_0's observation."""
    env = team({"radio": {"dropout": 1.0}})
    obs, _ = env.reset(seed=4)
    first = own(obs["anchor_0"], "anchor_0").copy()
    for t in range(1, 40):
        obs, *_ = env.step(DESCEND)
        assert np.array_equal(obs["rappeller_0"][RAPPELLER_SEES_ANCHOR_0], first)
        assert obs["rappeller_0"][AGE] == np.float32(t * 0.1)
    assert not np.array_equal(own(obs["anchor_0"], "anchor_0"), first)  # it did change


def test_a_late_scenario_radio_delivers_old_readings() -> None:
    """latency 0.5 s: at cycle t >= 5 the rappeller holds anchor_0's reading of cycle t - 5."""
    env = team({"radio": {"latency_s": 0.5}})
    obs, _ = env.reset(seed=2)
    history = [own(obs["anchor_0"], "anchor_0").copy()]
    for t in range(1, 30):
        obs, *_ = env.step(DESCEND)
        history.append(own(obs["anchor_0"], "anchor_0").copy())
        sent = max(0, t - 5)
        assert np.array_equal(obs["rappeller_0"][RAPPELLER_SEES_ANCHOR_0], history[sent])
        assert obs["rappeller_0"][AGE] == np.float32((t - sent) * 0.1)
    assert not np.array_equal(history[-1], history[-6])


def test_snapshots_and_pickles_carry_the_episode_radio() -> None:
    env = team(randomize=FAULTS)
    env.reset(seed=1)
    for _ in range(5):
        env.step(still(env))
    state = env.unwrapped.get_state()
    copy = pickle.loads(pickle.dumps(env))
    assert copy.unwrapped.radio_config == env.unwrapped.radio_config
    other = team(randomize=FAULTS)
    other.reset(seed=2)  # another drawn radio, then the snapshot's
    other.unwrapped.set_state(state)
    assert other.unwrapped.radio_config == env.unwrapped.radio_config
    a, b, c = (e.step(still(e))[0] for e in (env, copy, other))
    assert all(np.array_equal(a[k], b[k]) and np.array_equal(a[k], c[k]) for k in AGENTS)
    with pytest.raises(ValueError, match="another radio"):
        team(randomize=FAULTS, radio={"dropout": 0.1}).unwrapped.set_state(state)


@pytest.mark.parametrize(
    ("spec", "field"),
    [
        ({"radio": {"latency_s": -0.1}}, "radio.latency_s"),
        ({"radio": {"dropout": 1.5}}, "radio.dropout"),
        ({"radio": {"rate_hz": 0.0}}, "radio.rate_hz"),
        ({"radio": {"drop": 0.1}}, "'drop'"),
        ({"randomize": {"radio_dropout": (0.2, 1.2)}}, "randomize.radio_dropout"),
        ({"randomize": {"radio_dropout": (0.3, 0.1)}}, "randomize.radio_dropout"),
        ({"randomize": {"radio_latency_s": (-1.0, 0.2)}}, "randomize.radio_latency_s"),
    ],
)
def test_bad_radio_fields_are_refused_in_one_line(spec: dict, field: str) -> None:
    with pytest.raises(ScenarioError) as e:
        scenario_from_dict({"preset": "default", **spec})
    assert field in str(e.value) and "\n" not in str(e.value)


def test_radio_faults_is_the_train_family_with_radio_ranges() -> None:
    from cliffbot_env import families

    train, faults = families.family("train"), families.family("radio_faults")
    assert "radio_faults" in families.test_families()
    assert faults.randomize.radio_latency_s == (0.0, 0.3)
    assert faults.randomize.radio_dropout == (0.0, 0.3)
    same = dataclasses.replace(
        faults,
        name=train.name,
        description=train.description,
        figure=train.figure,
        randomize=dataclasses.replace(faults.randomize, radio_latency_s=None, radio_dropout=None),
    )
    assert same == train
    env = team("radio_faults")
    delays = set()
    for seed in range(100_000, 100_010):
        env.reset(seed=seed)
        config = env.unwrapped.radio_config
        assert 0.0 <= config.latency_s <= 0.3 and 0.0 <= config.dropout <= 0.3
        delays.add(config.delay)
    assert delays <= {0, 1, 2, 3} and len(delays) > 1


def test_training_draws_radio_faults_through_env_kwargs() -> None:
    """A multi-agent route's training env gets the ranges as a scenario override (no train/
    code of its own): ``--env-kwargs randomize.radio_dropout=[0,0.3] ...``."""
    pytest.importorskip("stable_baselines3")
    from train.config import parse_pairs
    from train.envs import EnvSpec, make_team

    kwargs = parse_pairs(
        ["randomize.radio_latency_s=[0.0,0.3]", "randomize.radio_dropout=[0.0,0.3]"],
        "--env-kwargs",
        nested=True,
    )
    env = make_team(EnvSpec("mappo", "CliffDescent-v0", "train", kwargs)).par
    drawn = set()
    for seed in range(8):
        env.reset(seed=seed)
        config = env.unwrapped.radio_config
        assert 0.0 <= config.latency_s <= 0.3 and 0.0 <= config.dropout <= 0.3
        drawn.add((config.latency_s, config.dropout))
    assert len(drawn) == 8
    assert env.unwrapped.scenario.randomize is None  # a drawn, concrete episode


@pytest.mark.parametrize(
    "config", [RadioConfig(latency_s=0.25, dropout=0.4), RadioConfig(rate_hz=3.0, dropout=0.7)]
)
def test_each_link_delivers_its_sender_s_channels_as_the_model_says(config: RadioConfig) -> None:
    """The radio against the model written out link by link: each broadcast is due
    ``delay`` cycles later; receiver ``r`` takes sender ``s``'s channels and their send time
    only over a link that held (the dropout draws are the radio's own)."""
    owners = [AGENT_SENSOR_COLS[a] for a in AGENTS]
    radio = Radio(config, owners)
    rng = np.random.default_rng(0)
    readings = rng.normal(size=(300, 22)).astype(np.float32)
    radio.reset(readings[0], seed=4, reseed=True)
    draws = np.random.default_rng(np.random.SeedSequence(4).spawn(1)[0])  # the radio's stream
    known = np.repeat(readings[0][None], 3, axis=0)
    sent_at = np.zeros((3, 3), np.int64)
    pending = []
    for t in range(1, len(readings)):
        radio.step(readings[t])
        if t % config.period == 0:
            held = draws.random((3, 3)) >= config.dropout
            pending.append((t + config.delay, t, readings[t], held))
        while pending and pending[0][0] <= t:
            _, sent, values, held = pending.pop(0)
            for s, cols in enumerate(owners):
                for r in range(3):
                    if r != s and held[s, r]:
                        known[r, list(cols)] = values[list(cols)]
                        sent_at[r, s] = sent
        assert np.array_equal(radio.known, known), t
        assert np.array_equal(radio.sent_at, sent_at), t
