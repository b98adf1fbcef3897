"""Episode snapshots (issue 13, item 7): a restored episode continues bit-identically.

The reference is the original env continuing on its own: the snapshot taken at step ``K``
(get_state/set_state into a fresh env, ``copy.deepcopy``, ``pickle``) must give the same
observation bytes, rewards and flags at every later step, and the same next reset (the
generators continue, too).
"""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

from cliffbot_env.envs import CliffDescentEnv

K = 25
STEPS = 200


def _actions(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, (n, 8)).astype(np.float32)


def _continue(env: CliffDescentEnv, actions: np.ndarray) -> list[tuple]:
    out = []
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append((obs.tobytes(), r, term, trunc, info["is_success"]))
        if term or trunc:
            break
    obs, _ = env.reset()  # unseeded: np_random's stream continues
    out.append((obs.tobytes(),))
    return out


def _restore_fresh(env: CliffDescentEnv, scenario: str) -> CliffDescentEnv:
    other = CliffDescentEnv(scenario)
    other.reset(seed=12345)  # another episode, overwritten by the snapshot
    other.unwrapped.set_state(env.unwrapped.get_state())
    return other


COPIES = {
    "set_state": _restore_fresh,
    "deepcopy": lambda env, _: copy.deepcopy(env),
    "pickle": lambda env, _: pickle.loads(pickle.dumps(env)),
}


def _driven(n: int, seed: int) -> np.ndarray:
    acts = _actions(n, seed)
    acts[:, 0], acts[:, 1] = 1.0, 0.0  # full speed down the slope, into the rock
    return acts


#: (scenario, reset seed, actions, steps after K in reach of a rock, counted when written)
CASES = {
    "default": ("default", 7, _actions(K + STEPS), 0),
    "hard": ("hard", 7, _actions(K + STEPS), 0),
    "rock-contact": ("rock_field", 1, _driven(600, 1), 17),
}


@pytest.mark.parametrize("how", COPIES)
@pytest.mark.parametrize("case", CASES)
def test_single_env_snapshot_continues_bit_identically(case: str, how: str) -> None:
    scenario, seed, acts, near_rock = CASES[case]
    env = CliffDescentEnv(scenario)
    env.reset(seed=seed)
    for a in acts[:K]:
        env.step(a)
    copied = COPIES[how](env, scenario)
    reference = []
    contacts = 0
    for a in acts[K:]:
        obs, r, term, trunc, info = env.step(a)
        contacts += not env.sim._body_stale  # the rock's contact solver ran this step
        reference.append((obs.tobytes(), r, term, trunc, info["is_success"]))
        if term or trunc:
            break
    reference.append((env.reset()[0].tobytes(),))
    assert len(reference) > 20 and contacts >= near_rock
    assert _continue(copied, acts[K:]) == reference


def test_a_snapshot_can_be_restored_twice_and_is_not_changed() -> None:
    acts = _actions(K + 60, seed=1)
    env = CliffDescentEnv("default")
    env.reset(seed=3)
    for a in acts[:K]:
        env.step(a)
    snap = env.get_state()
    first = _continue(env, acts[K:])
    env.set_state(snap)
    assert _continue(env, acts[K:]) == first
    env.set_state(snap)
    assert _continue(env, acts[K:]) == first


def test_snapshot_errors_are_one_line() -> None:
    env = CliffDescentEnv("default")
    with pytest.raises(RuntimeError, match="reset"):
        env.get_state()
    env.reset(seed=0)
    other = CliffDescentEnv("hard")
    with pytest.raises(ValueError, match="another scenario"):
        other.set_state(env.get_state())
    with pytest.raises(ValueError, match="get_state"):
        env.set_state({"x": 1})


def _team_run(par, actions: np.ndarray) -> list[tuple]:
    out = []
    for a in actions:
        obs, rew, term, trunc, _ = par.step(par.split_action(a))
        out.append((tuple(o.tobytes() for o in obs.values()), tuple(rew.values())))
        if not par.agents:
            break
    obs, _ = par.reset()
    out.append(tuple(o.tobytes() for o in obs.values()))
    return out


@pytest.mark.parametrize("how", ["set_state", "deepcopy", "pickle"])
def test_team_env_snapshot_continues_bit_identically_with_a_lossy_radio(how: str) -> None:
    from cliffbot_env import cliff_descent_v0

    radio = {"dropout": 0.4, "latency_s": 0.2, "rate_hz": 5.0}
    acts = _actions(K + STEPS, seed=2)
    par = cliff_descent_v0.parallel_env(radio=radio)
    par.reset(seed=11)
    for a in acts[:K]:
        par.step(par.split_action(a))
    if how == "set_state":
        copied = cliff_descent_v0.parallel_env(radio=radio)
        copied.reset(seed=999)
        copied.unwrapped.set_state(par.unwrapped.get_state())
    elif how == "deepcopy":
        copied = copy.deepcopy(par)
    else:
        copied = pickle.loads(pickle.dumps(par))
    reference = _team_run(par, acts[K:])
    assert len(reference) > 20
    assert _team_run(copied, acts[K:]) == reference
