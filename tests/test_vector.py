"""The native batched vector env: each team follows the single env's trajectory exactly.

The reference is ``gym.make(id)`` (with its ``TimeLimit``) reset with ``seed + j`` and stepped
with team ``j``'s actions, reset by hand the way Gymnasium 1.x defines each autoreset mode.
"""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import cliffbot_env  # noqa: F401  (registers the ids)
from cliffbot_env import make_scenario
from cliffbot_env.envs.vector import CliffDescentVectorEnv
from cliffbot_env.scenario import Region
from cliffbot_env.sim import kernel as kn


def _actions(steps: int, n: int, seed: int, driven: bool, paid_out: bool = False) -> np.ndarray:
    acts = np.random.default_rng(seed).uniform(-1, 1, (steps, n, 8)).astype(np.float32)
    if driven:
        acts[:, :, 0], acts[:, :, 1] = 1.0, 0.0  # full speed down the slope, into the rocks
    if paid_out:
        acts[:, :, 2:4] = 1.0  # both winches paying out at full speed
    return acts


def _make_vec(n: int, mode: AutoresetMode, **kwargs) -> gym.vector.VectorEnv:
    return gym.make_vec(
        "CliffDescent-v0", num_envs=n, vectorization_mode="vector_entry_point",
        autoreset_mode=mode, **kwargs,
    )  # fmt: skip


#: the default cliff with an unsafe square across the way down from the start (0.8, 2.0)
UNSAFE = dataclasses.replace(
    make_scenario("default"),
    name="unsafe_square",
    unsafe=(Region(((1.3, 1.0), (1.8, 1.0), (1.8, 3.0), (1.3, 3.0))),),
)

#: (scenario, seed, steps, driven down the slope, time limit)
CASES = {
    "default": ("default", 3, 400, False, 120),
    "rock-contact": ("rock_field", 2, 450, True, None),
    "bump": ("bump_vertical_60", 2, 200, False, 100),
    "unsafe": (UNSAFE, 4, 200, True, None),
}


@pytest.mark.parametrize("case", CASES)
def test_teams_follow_the_single_env_with_next_step_autoreset(case: str) -> None:
    scenario, seed, steps, driven, limit = CASES[case]
    n = 3
    extra = {} if limit is None else {"max_episode_steps": limit}
    venv = _make_vec(n, AutoresetMode.NEXT_STEP, scenario=scenario, **extra)
    singles = [gym.make("CliffDescent-v0", scenario=scenario, **extra) for _ in range(n)]
    obs, _ = venv.reset(seed=seed)
    for j, env in enumerate(singles):
        assert np.array_equal(obs[j], env.reset(seed=seed + j)[0])
    acts = _actions(steps, n, seed, driven, paid_out=case == "unsafe")
    ended = [False] * n
    ends = contacts = bumped = unsafe = wrapped = 0
    for t in range(steps):
        obs, reward, terminated, truncated, info = venv.step(acts[t])
        contacts += sum(not e.sim._body_stale for e in venv.unwrapped.envs)
        wrapped += sum(bool(p.corners) for e in venv.unwrapped.envs for p in e.sim.paths)
        bumped += np.count_nonzero(venv.unwrapped.rows[1][:, kn.P_BUMP_X : kn.P_BUMP_Y + 1])
        for j, env in enumerate(singles):
            if ended[j]:  # next step: reset, the action ignored
                want = (env.reset()[0], 0.0, False, False, False)
            else:
                o, r, te, tr, i = env.step(acts[t, j])
                want = (o, r, te, tr, i["is_success"])
                unsafe += i.get("failure_reason") == "unsafe_region"
            got = (obs[j], reward[j], terminated[j], truncated[j], info["is_success"][j])
            assert np.array_equal(got[0], want[0]) and got[1:] == want[1:], f"step {t} team {j}"
            ended[j] = bool(terminated[j] or truncated[j])
            ends += ended[j]
    if case == "bump":
        assert bumped > 0  # the batch wrote bump forces at its rappellers
    if case == "rock-contact":
        assert contacts > 0  # pymunk resolved contacts for teams of the batch
        assert wrapped > 0  # and tethers of the batch wrapped on rock corners
    elif case == "unsafe":
        assert unsafe >= 2  # teams ended in the unsafe region, as their single envs did
    else:
        assert ends >= 2  # autoreset ran


def test_same_step_autoreset_returns_the_last_observation_in_the_info() -> None:
    n, limit = 2, 30
    venv = _make_vec(n, AutoresetMode.SAME_STEP, max_episode_steps=limit)
    singles = [gym.make("CliffDescent-v0", max_episode_steps=limit) for _ in range(n)]
    venv.reset(seed=5)
    for j, env in enumerate(singles):
        env.reset(seed=5 + j)
    acts = _actions(2 * limit + 5, n, 5, False)
    finals = 0
    for t in range(len(acts)):
        obs, reward, terminated, truncated, info = venv.step(acts[t])
        for j, env in enumerate(singles):
            o, r, te, tr, _ = env.step(acts[t, j])
            assert (reward[j], terminated[j], truncated[j]) == (r, te, tr)
            if te or tr:
                finals += 1
                assert info["_final_obs"][j] and np.array_equal(info["final_obs"][j], o)
                o = env.reset()[0]
            else:
                assert "final_obs" not in info or not info["_final_obs"][j]
            assert np.array_equal(obs[j], o), f"step {t} team {j}"
    assert finals >= n  # every team truncated at the limit at least once


def test_make_vec_gives_the_native_env_with_its_autoreset_mode() -> None:
    venv = gym.make_vec("CliffDescent-v0", num_envs=4, vectorization_mode="vector_entry_point")
    assert isinstance(venv.unwrapped, CliffDescentVectorEnv)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert venv.observation_space.shape == (4, 25) and venv.action_space.shape == (4, 8)
    obs, _ = venv.reset(seed=0)
    assert obs.dtype == np.float32 and venv.single_observation_space.contains(obs[0])


def test_bad_actions_name_the_team_and_index() -> None:
    venv = CliffDescentVectorEnv(2)
    venv.reset(seed=0)
    bad = np.zeros((2, 8))
    bad[1, 3] = np.nan
    with pytest.raises(ValueError, match=r"actions\[1, 3\] is nan"):
        venv.step(bad)
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros((3, 8)))
    with pytest.raises(ValueError, match="num_envs"):
        CliffDescentVectorEnv(0)


def _same(a, b, where: str) -> None:
    """Equal infos: the same keys, and arrays (object arrays of arrays too) equal."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), f"{where}: {a.keys()} {b.keys()}"
        for key in a:
            _same(a[key], b[key], f"{where}/{key}")
    elif isinstance(a, np.ndarray) and a.dtype == object:
        assert b.dtype == object and len(a) == len(b), where
        for x, y in zip(a, b):
            _same(x, y, where)
    else:
        assert np.array_equal(np.asarray(a), np.asarray(b)), f"{where}: {a} != {b}"
        assert np.asarray(a).dtype == np.asarray(b).dtype, where


@pytest.mark.parametrize("info_format", ["dict", "tensor"])
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_infos_are_those_of_the_sync_vector_env(info_format: str, mode: AutoresetMode) -> None:
    """Gymnasium's SyncVectorEnv over gym.make envs is the reference: every step's result."""
    kwargs = {"num_envs": 3, "max_episode_steps": 60, "info_format": info_format}
    native = gym.make_vec("CliffDescent-v0", vectorization_mode="vector_entry_point",
                          autoreset_mode=mode, **kwargs)  # fmt: skip
    sync = gym.make_vec("CliffDescent-v0", vectorization_mode="sync",
                        vector_kwargs={"autoreset_mode": mode}, **kwargs)  # fmt: skip
    for a, b in zip(native.reset(seed=8), sync.reset(seed=8)):
        _same(a, b, "reset")
    acts = _actions(130, 3, 8, False)
    acts[:, 0] = [-1, 0, -1, -1, 1, 0, 1, 0]  # team 0's anchors drive over the edge (step 51)
    ends = []
    for t, act in enumerate(acts):
        got, want = native.step(act), sync.step(act)
        for part, (a, b) in enumerate(zip(got, want)):
            _same(a, b, f"step {t} part {part}")
        ends += [(t, j) for j in np.flatnonzero(got[2] | got[3])]
    assert len({t for t, _ in ends}) >= 2  # teams ended at different steps: partial infos


def _sorted(info: dict) -> dict:
    return {k: _sorted(v) if isinstance(v, dict) else v for k, v in sorted(info.items())}


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_lean_infos_are_the_sync_vector_envs_success_and_failure_code(mode: AutoresetMode) -> None:
    """``full_info=False``: only success and failure code, as Gymnasium's SyncVectorEnv stacks
    them (success from the dict infos, a bool array; the code from the tensor infos, int64;
    every team marked), and in same-step mode the last observation of each team that ended."""
    kwargs = {"num_envs": 3, "max_episode_steps": 60}
    lean = gym.make_vec("CliffDescent-v0", vectorization_mode="vector_entry_point",
                        autoreset_mode=mode, full_info=False, **kwargs)  # fmt: skip
    syncs = [gym.make_vec("CliffDescent-v0", vectorization_mode="sync", info_format=f,
                          vector_kwargs={"autoreset_mode": mode}, **kwargs)
             for f in ("dict", "tensor")]  # fmt: skip

    def reference(dict_info: dict, tensor_info: dict) -> dict:
        keys = ("is_success", "_is_success", "final_obs", "_final_obs", "_final_info")
        want = {k: dict_info[k] for k in keys if k in dict_info}
        if "final_info" in dict_info:
            want["final_info"] = reference(dict_info["final_info"], tensor_info["final_info"])
        return {**want, "failure_code": tensor_info["failure_code"],
                "_failure_code": tensor_info["_failure_code"]}  # fmt: skip

    got = lean.reset(seed=8)[1]
    _same(got, reference(*(env.reset(seed=8)[1] for env in syncs)), "reset")
    acts = _actions(130, 3, 8, False)
    acts[:, 0] = [-1, 0, -1, -1, 1, 0, 1, 0]  # team 0's anchors drive over the edge (step 51)
    failures = finals = 0
    for t, act in enumerate(acts):
        got = lean.step(act)[4]
        want = reference(*(env.step(act)[4] for env in syncs))
        _same(_sorted(got), _sorted(want), f"step {t}")
        final = got.get("final_info", {"failure_code": np.zeros(1)})
        failures += int((got["failure_code"] > 0).sum() + (final["failure_code"] > 0).sum())
        finals += "final_obs" in got
    assert failures >= 1  # a failure code other than 0 was compared
    if mode == AutoresetMode.SAME_STEP:
        assert finals >= 2


def test_a_team_snapshot_is_its_own_and_a_restored_team_steps_in_the_batch() -> None:
    """A team's rows live in the batch's arrays: its snapshot must not share them (a single
    env restored from it steps on its own, the batch unchanged by it), and a snapshot restored
    into a team makes the batch step the restored episode (the reference: a single env that
    restored the same snapshot, under the same actions)."""
    from cliffbot_env.envs.cliff_descent import CliffDescentEnv

    venv = _make_vec(2, AutoresetMode.NEXT_STEP, full_info=False)
    venv.reset(seed=11)
    acts = np.random.default_rng(11).uniform(-0.3, 0.3, (60, 2, 8)).astype(np.float32)
    for a in acts[:20]:
        venv.step(a)
    team = venv.unwrapped.envs[1]
    snap = team.get_state()

    def restored() -> CliffDescentEnv:
        env = CliffDescentEnv()
        env.reset(seed=0)
        env.set_state(snap)
        return env

    single = restored()
    alone = [single.step(a[1])[:2] for a in acts[20:40]]  # the batch's rows must not move
    assert team.sim.pos == snap["sim"].pos and team.sim.time == snap["sim"].time
    for a, (o, r) in zip(acts[20:40], alone):
        obs, reward, te, tr, _ = venv.step(a)
        assert not (te[1] or tr[1])
        assert obs[1].tobytes() == o.tobytes() and reward[1] == r
    team.set_state(snap)  # back to the snapshot, in the batch
    again = restored()
    for a in acts[20:40]:
        obs, reward, _, _, _ = venv.step(a)
        o, r, _, _, _ = again.step(a[1])
        assert obs[1].tobytes() == o.tobytes() and reward[1] == r
