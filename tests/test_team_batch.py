"""``--vec-env batched`` for the multi-agent routes: the PettingZoo teams' batch
(cliffbot_env.envs.team_vector under train.teambatch) returns what the dummy path
(``LeanDummyVecEnv`` of ``Monitor(TeamRowsEnv)`` under ``RowsVecEnv``) returns, bit for bit:
rows, rewards, dones, ``terminal_observation``, ``TimeLimit.truncated``, ``is_success`` and
``Monitor``'s episode statistics, over whole episodes with their resets, with the radio's
latency and dropout drawn per episode (residual-roles' training config)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from cliffbot_env.envs.team import CliffDescentTeamEnv  # noqa: E402
from cliffbot_env.envs.team_vector import CliffDescentTeamVectorEnv  # noqa: E402
from cliffbot_env.layout import AGENTS  # noqa: E402
from cliffbot_env.scenario import RadioLink, make_scenario  # noqa: E402
from train.envs import EnvSpec, make_vec_env  # noqa: E402

RADIO = {"randomize": {"radio_latency_s": [0.0, 0.3], "radio_dropout": [0.0, 0.3]}}


def _compare(spec: EnvSpec, n: int, steps: int, seed: int, driven: bool = False) -> int:
    """Step both VecEnvs with the same actions; every part equal. Returns episodes ended.
    ``driven``: the rappeller drives at full speed down the slope (into the rocks)."""
    dummy, batched = make_vec_env(spec, n, "dummy"), make_vec_env(spec, n, "batched")
    for venv in (dummy, batched):
        venv.seed(seed)
    assert np.array_equal(dummy.reset(), batched.reset())
    for want, got in zip(dummy.reset_infos, batched.reset_infos):
        assert want["is_success"] == got["is_success"]
    shape = (steps, *batched.action_space.shape)
    rng = np.random.default_rng(seed)
    acts = rng.uniform(-1.2, 1.2, (shape[0], batched.num_envs, shape[1])).astype(np.float32)
    if driven:  # row 3 j + 2 is team j's rappeller: (x, y) drive
        acts[:, 2::3, 0], acts[:, 2::3, 1] = 1.0, 0.0
    ends = contacts = 0
    for t, a in enumerate(acts):
        want, got = dummy.step(a), batched.step(a)
        contacts += sum(not team.sim._body_stale for team in batched.venv.batch.teams)
        for k in range(3):  # rows, rewards, dones
            assert want[k].dtype == got[k].dtype, f"step {t}: part {k}"
            assert np.array_equal(want[k], got[k]), f"step {t}: part {k}"
        for row, (wi, gi) in enumerate(zip(want[3], got[3])):
            assert wi["is_success"] == gi["is_success"], f"step {t}, row {row}"
            assert wi["TimeLimit.truncated"] == gi["TimeLimit.truncated"], f"step {t}"
            assert ("terminal_observation" in wi) == ("terminal_observation" in gi)
            if "terminal_observation" in wi:
                assert np.array_equal(wi["terminal_observation"], gi["terminal_observation"])
            assert ("episode" in wi) == ("episode" in gi), f"step {t}, row {row}"
            if "episode" in wi:  # Monitor's statistics: one per team episode
                ends += 1
                assert gi["episode"]["r"] == wi["episode"]["r"]
                assert gi["episode"]["l"] == wi["episode"]["l"]
    states = [venv.env_method("get_rng_state") for venv in (dummy, batched)]
    assert states[0] == states[1]  # the generators drew the same numbers
    dummy.close()
    batched.close()
    assert contacts > 0 or not driven  # chipmunk resolved rock contacts in the batch
    return ends


ROUTES = {  # route: (env kwargs, team copies, steps, seed)
    "mappo": ({**RADIO, "max_episode_steps": 50}, 3, 160, 7),
    "ppo-roles": ({**RADIO, "max_episode_steps": 40}, 2, 130, 3),
    "residual-roles": ({**RADIO, "max_episode_steps": 30}, 2, 80, 5),
    "ppo-shared": ({"max_episode_steps": 30}, 2, 70, 1),  # the clean link
}


@pytest.mark.parametrize(
    "route",
    [pytest.param(r, marks=pytest.mark.slow) if r == "residual-roles" else r for r in ROUTES],
)
def test_batched_team_vec_env_matches_the_dummy_path(route: str) -> None:
    kwargs, n, steps, seed = ROUTES[route]
    ends = _compare(EnvSpec(route, "CliffDescent-v0", env_kwargs=kwargs), n, steps, seed)
    assert ends >= 2 * n  # every copy finished episodes and was reset


def test_rock_contacts_match() -> None:
    """Teams near the rocks step through chipmunk (``contact_substeps``) in the batch."""
    spec = EnvSpec("mappo", "CliffDescent-v0", "rock_field", {**RADIO, "max_episode_steps": 150})
    assert _compare(spec, 2, 320, 1, driven=True) >= 2


def test_episodes_that_end_before_the_step_limit_match() -> None:
    """Failures (terminated) and the scenario's own time budget, not only max_cycles."""
    spec = EnvSpec("mappo", "CliffDescent-v0", env_kwargs={**RADIO, "time_limit_s": 4.0})
    assert _compare(spec, 2, 120, 2) >= 4


def _joint_to_agents(env: CliffDescentTeamEnv, joint: np.ndarray) -> dict[str, Any]:
    return env.split_action(np.clip(joint, -1.0, 1.0))


@pytest.mark.parametrize("radio", ["clean", "drawn", "mixed"])
def test_team_vector_env_follows_the_team_env(radio: str) -> None:
    """Each team of the batch is a ``CliffDescentTeamEnv`` reset with its seed, reset again
    at each end: observations, state, reward, flags and success, bit for bit. ``mixed``: team 0
    starts on a faulty link among clean teams and turns to the clean link from its next episode
    after step 10 (its radio ages must read zero again, the batch's all-clean path)."""
    kw: dict[str, Any] = {"max_cycles": 45, **(RADIO if radio == "drawn" else {})}
    n = 3
    venv = CliffDescentTeamVectorEnv(n, with_state=True, **kw)
    singles = [CliffDescentTeamEnv(**kw) for _ in range(n)]
    clean = make_scenario("default")
    faulty = dataclasses.replace(clean, radio=RadioLink(latency_s=0.2, dropout=0.2))
    if radio == "mixed":
        for env in (venv.teams[0], singles[0]):
            env.core.base_scenario = faulty
    obs, state = venv.reset([5 + j for j in range(n)])
    assert state is not None
    for j, env in enumerate(singles):
        o, _ = env.reset(seed=5 + j)
        assert np.array_equal(obs[j], np.stack([o[a] for a in AGENTS]))
        assert np.array_equal(state[j], env.state())
    links = {tuple(team.clean_radio for team in venv.teams)}
    acts = np.random.default_rng(len(radio)).uniform(-1.2, 1.2, (150, n, 8)).astype(np.float32)
    ends = 0
    for t in range(len(acts)):
        if radio == "mixed" and t == 10:
            for env in (venv.teams[0], singles[0]):
                env.core.base_scenario = clean
        out = venv.step(acts[t])
        links.add(tuple(team.clean_radio for team in venv.teams))
        assert out.state is not None
        for j, env in enumerate(singles):
            o, r, te, tr, info = env.step(_joint_to_agents(env, acts[t, j]))
            first = AGENTS[0]
            want, want_state = np.stack([o[a] for a in AGENTS]), env.state()
            assert out.reward[j] == r[first] and out.success[j] == info[first]["is_success"]
            assert (out.terminated[j], out.truncated[j]) == (te[first], tr[first]), t
            if te[first] or tr[first]:
                ends += 1
                assert np.array_equal(out.final_obs[j], want), f"step {t}, team {j}"
                assert np.array_equal(out.final_state[j], want_state)
                o, _ = env.reset()
                want, want_state = np.stack([o[a] for a in AGENTS]), env.state()
            assert np.array_equal(out.obs[j], want), f"step {t}, team {j}"
            assert np.array_equal(out.state[j], want_state), f"step {t}, team {j}"
    assert ends >= 2 * n
    if radio == "mixed":  # team 0 ran faulty, then clean
        assert links == {(False, True, True), (True, True, True)}
    else:
        assert links == {(radio == "clean",) * n}
