"""``--vec-env batched`` for the multi-agent routes: SB3's ``VecEnv`` of team copies.

:class:`BatchedTeamVecEnv` is what ``LeanDummyVecEnv`` of ``Monitor(TeamRowsEnv)`` is to
:class:`train.adapter.RowsVecEnv` (which flattens it into agent rows), over one
:class:`cliffbot_env.envs.team_vector.CliffDescentTeamVectorEnv` (the teams' physics in one
kernel call): team observations ``(n_agents, row_dim)`` (indicator, own observation,
zero padding, ``state()`` for ``mappo``) built for every team at once, the team reward,
SB3's autoreset (a finished team is reset in the same step, its last rows in
``info["terminal_observation"]``, with ``info["TimeLimit.truncated"]``) and ``Monitor``'s
``info["episode"]`` (the same ``r`` and ``l``). Infos carry what training reads:
``is_success``, ``TimeLimit.truncated``, ``terminal_observation``, ``episode``. Seeds follow
SB3's ``VecEnv.seed`` (``seed + i`` for copy ``i``), so copy ``i`` runs the episodes of
``DummyVecEnv``'s copy ``i``, bit for bit (tests/test_team_batch.py).

``residual-roles``: each copy runs its own :class:`baselines.DecentralisedController`, as
:class:`train.residual.ResidualTeamEnv` does: every robot's row carries its part of its
controller's action after its observation, and the team steps the controller's action plus
the correction, clipped.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices

from cliffbot_env.envs.team_vector import CliffDescentTeamVectorEnv
from cliffbot_env.layout import AGENT_ACTION_COLS, joint_action_map
from train.adapter import RowLayout, TeamRowsEnv


class BatchedTeamVecEnv(VecEnv):
    """SB3 ``VecEnv`` of ``n`` team copies stepped by one ``CliffDescentTeamVectorEnv``.

    Args:
        proto: one team env of the route (:func:`train.envs.make_team`): its layout and
            spaces, which every copy shares.
        n_envs: team copies.
        kwargs: the PettingZoo env's keyword arguments (``max_cycles``, scenario, radio).
        residual: run each copy's controller (``residual-roles``).
    """

    def __init__(
        self, proto: TeamRowsEnv, n_envs: int, kwargs: dict[str, Any], residual: bool = False
    ) -> None:
        self.layout: RowLayout = proto.layout
        L = self.layout
        self.batch = CliffDescentTeamVectorEnv(n_envs, with_state=L.state_dim > 0, **kwargs)
        self.n_agents = len(L.agents)
        self._template = np.zeros((n_envs, self.n_agents, L.row_dim), np.float32)  # per copy
        self._template[:, :, : L.n_indicator] = [L.indicator_row(a) for a in L.agents]
        self._joint = tuple(np.array(ix, np.intp) for ix in zip(*joint_action_map()))
        self._parts = [len(AGENT_ACTION_COLS[a]) for a in L.agents]
        self._controllers: list[Any] = []
        if residual:
            from baselines.decentralised import DecentralisedController
            from train.residual import PRESET

            base = self.batch.teams[0].base_scenario
            self._controllers = [
                DecentralisedController(base, preset=PRESET) for _ in range(n_envs)
            ]
        self._ctrl = np.zeros((n_envs, self.n_agents, L.act_dim), np.float32)
        self._actions: np.ndarray | None = None
        self._rewards: list[list[float]] = [[] for _ in range(n_envs)]  # Monitor's episode
        self._t_start = time.time()
        super().__init__(n_envs, proto.observation_space, proto.action_space)

    # ------------------------------------------------------------------ VecEnv
    def reset(self) -> np.ndarray:
        """Reset every copy with the seeds of :meth:`seed` (then unseeded, as SB3 does)."""
        options = [o or None for o in self._options]  # DummyVecEnv passes none for {}
        obs, state = self.batch.reset(list(self._seeds), options)
        self._rewards = [[] for _ in range(self.num_envs)]
        for j in range(self.num_envs):
            self._begin(j)
            self._control(j, obs[j])
        self.reset_infos = [self._info(j) for j in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        return self._rows(obs, state, self._ctrl if self._controllers else None)

    def step_async(self, actions: np.ndarray) -> None:
        """Keep the actions ``(n, n_agents, act_dim)`` for :meth:`step_wait`."""
        self._actions = np.asarray(actions)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Step every copy; finished copies come back reset (SB3's autoreset)."""
        assert self._actions is not None, "step_async first"
        acts = self._actions
        if self._controllers:  # the controller's action plus the correction, clipped
            from train.residual import compose

            acts = compose(self._ctrl, acts)
        out = self.batch.step(acts[:, self._joint[0], self._joint[1]])
        ended = out.terminated | out.truncated
        final = {}
        for j in np.flatnonzero(ended).tolist():  # the last rows, then the reset copy's
            ctrl = self._control(j, out.final_obs[j])
            state = out.final_state.get(j)
            final[j] = self._rows(out.final_obs[j][None], _one(state), _one(ctrl))[0]
            self._begin(j)
        if self._controllers:
            for j in range(self.num_envs):
                self._control(j, out.obs[j])
        rows = self._rows(out.obs, out.state, self._ctrl if self._controllers else None)
        infos: list[dict[str, Any]] = []
        for j, reward in enumerate(out.reward.tolist()):
            self._rewards[j].append(reward)
            info: dict[str, Any] = {
                "is_success": bool(out.success[j]),
                "TimeLimit.truncated": bool(out.truncated[j] and not out.terminated[j]),
            }
            if ended[j]:
                info["terminal_observation"] = final[j]
                info["episode"] = self._episode(j)
                self._rewards[j] = []
                self.reset_infos[j] = self._info(j)
            infos.append(info)
        return rows, out.reward.astype(np.float32), ended, infos

    def close(self) -> None:
        """Close the teams."""
        self.batch.close()

    # ------------------------------------------------------------------ helpers
    def _rows(
        self, obs: np.ndarray, state: np.ndarray | None, ctrl: np.ndarray | None
    ) -> np.ndarray:
        """Team observations ``(n, n_agents, row_dim)`` from the robots' observations, the
        teams' states and the controllers' actions (residual), as
        :meth:`TeamRowsEnv._observe` builds them one team at a time."""
        L = self.layout
        rows = self._template[: obs.shape[0]].copy()
        d, width = L.n_indicator, obs.shape[2]
        rows[:, :, d : d + width] = obs
        if ctrl is not None:  # each robot's part after its observation, as ResidualTeamEnv
            for k, part in enumerate(self._parts):
                rows[:, k, d + width : d + width + part] = ctrl[:, k, :part]
        if state is not None:
            rows[:, :, L.actor_dim :] = state[:, None, :]
        return rows

    def _control(self, j: int, obs: np.ndarray) -> np.ndarray | None:
        """Copy ``j``'s controller acts on its robots' observations ``obs`` (residual: its
        action parts, also kept for the next step; otherwise ``None``)."""
        if not self._controllers:
            return None
        acts = self._controllers[j].act(dict(zip(self.layout.agents, obs)))
        ctrl = self._ctrl[j]
        for k, a in enumerate(self.layout.agents):
            ctrl[k, : self._parts[k]] = acts[a]
        return ctrl

    def _begin(self, j: int) -> None:
        """Copy ``j`` starts an episode: a fresh controller (residual)."""
        if self._controllers:
            self._controllers[j].reset()

    def _episode(self, j: int) -> dict[str, Any]:
        """``Monitor``'s statistics of copy ``j``'s episode that just ended."""
        rewards = self._rewards[j]
        return {
            "r": round(sum(rewards), 6),
            "l": len(rewards),
            "t": round(time.time() - self._t_start, 6),
        }

    def _info(self, j: int) -> dict[str, Any]:
        return {"is_success": bool(self.batch.teams[j].core.task.success)}

    def _teams(self, indices: VecEnvIndices) -> Sequence[int]:
        return list(self._get_indices(indices))

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """``layout``, else the team env's attribute."""
        if attr_name == "layout":
            return [self.layout for _ in self._teams(indices)]
        return [getattr(self.batch.teams[i], attr_name) for i in self._teams(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for i in self._teams(indices):
            setattr(self.batch.teams[i], attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **kwargs: Any
    ) -> list[Any]:
        """``get_rng_state`` / ``set_rng_state`` / ``set_scenario`` (the trainer's access,
        as :class:`TeamRowsEnv` gives it), else the team env's own method."""
        out: list[Any] = []
        for i in self._teams(indices):
            team = self.batch.teams[i]
            if method_name == "get_rng_state":
                out.append(copy.deepcopy(team.np_random.bit_generator.state))
            elif method_name == "set_rng_state":
                team.np_random.bit_generator.state = method_args[0]
                out.append(None)
            elif method_name == "set_scenario":
                team.core.base_scenario = method_args[0]
                out.append(None)
            else:
                out.append(getattr(team, method_name)(*method_args, **kwargs))
        return out

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._teams(indices)]


def _one(state: np.ndarray | None) -> np.ndarray | None:
    return None if state is None else state[None]


def make_team_batched(spec: Any, n_envs: int) -> VecEnv:
    """The ``--vec-env batched`` VecEnv of a multi-agent route: :class:`BatchedTeamVecEnv`
    flattened into agent rows (:class:`train.adapter.RowsVecEnv`)."""
    from train.adapter import RowsVecEnv
    from train.envs import make_team, parallel_kwargs

    proto = make_team(spec)
    try:
        venv = BatchedTeamVecEnv(
            proto, n_envs, parallel_kwargs(spec), residual=spec.route == "residual-roles"
        )
    finally:
        proto.close()
    return RowsVecEnv(venv, venv.layout)
