"""N PettingZoo cliff-descent teams stepped together: their physics in one kernel call.

:class:`CliffDescentTeamVectorEnv` holds ``num_envs``
:class:`~cliffbot_env.envs.team.CliffDescentTeamEnv` and steps their cores with one
:class:`~cliffbot_env.envs.vector.CliffDescentVectorEnv` (its
:meth:`~cliffbot_env.envs.vector.CliffDescentVectorEnv.advance`: the kernel over every team,
the sensors in one call), then each team's cycle (its ``max_cycles`` limit and its radio,
:meth:`~cliffbot_env.envs.team.CliffDescentTeamEnv.end_cycle`). Every robot's observation
of every team comes from one gather over the teams' source rows (core observation and radio
block, :meth:`~cliffbot_env.envs.team.CliffDescentTeamEnv.observation_index`) and, with
``with_state``, every team's ``state()`` from one call of the compiled readings.

Arrays, not dicts: observations are ``(num_envs, n_agents, 27)`` in ``possible_agents``
order, actions the joint action of ``CliffDescent-v0`` per team (``(num_envs, 8)``; the
team env's ``joint_action`` order). Autoreset is same-step: a team that ends is reset at
once (unseeded, as a vector env resets) and its last observation and state come back in
:class:`TeamBatchStep`'s ``final_obs`` / ``final_state``. Team ``j`` reset with
``seeds[j]`` runs the episodes of a ``CliffDescentTeamEnv`` reset with it and reset again
(unseeded) at each episode end, under the same actions: the same observations, states,
rewards and end flags, bit for bit (tests/test_team_batch.py). It does not render.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from cliffbot_env.envs.team import CliffDescentTeamEnv
from cliffbot_env.envs.vector import CliffDescentVectorEnv, _check_actions
from cliffbot_env.layout import AGENTS, N_SENSORS
from cliffbot_env.sensors import N_READINGS, true_rows
from cliffbot_env.sim import kernel as kn


@dataclass
class TeamBatchStep:
    """What :meth:`CliffDescentTeamVectorEnv.step` returns for the batch."""

    obs: np.ndarray  # (n, n_agents, obs_dim) float32; reset observations for ended teams
    state: np.ndarray | None  # (n, state_dim) float32 with with_state, else None
    reward: np.ndarray  # (n,) float64, the team reward (every agent's)
    terminated: np.ndarray  # (n,) bool
    truncated: np.ndarray  # (n,) bool: time budget or max_cycles, never with terminated
    success: np.ndarray  # (n,) bool: is_success of the step (before any reset)
    final_obs: dict[int, np.ndarray]  # ended team -> its last observations
    final_state: dict[int, np.ndarray]  # ended team -> its last state (with with_state)


class CliffDescentTeamVectorEnv:
    """``num_envs`` PettingZoo teams stepped together (see the module docstring).

    Arguments are those of :class:`~cliffbot_env.envs.team.CliffDescentTeamEnv` (every
    team gets the same); ``with_state``: also return every team's ``state()``.
    """

    def __init__(
        self,
        num_envs: int,
        max_cycles: int | None = 600,
        scenario: Any = "default",
        radio: Any = None,
        *,
        with_state: bool = False,
        **overrides: Any,
    ) -> None:
        if not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        self.num_envs = num_envs
        self.teams = [
            CliffDescentTeamEnv(max_cycles, scenario, radio=radio, **overrides)
            for _ in range(num_envs)
        ]
        self.cores = CliffDescentVectorEnv(
            num_envs, cores=[t.core for t in self.teams], full_info=False
        )
        self.possible_agents = tuple(AGENTS)
        first = self.teams[0]
        self.with_state = with_state
        self._index = first.observation_index()
        self._state_low, self._state_high = first.state_space.low, first.state_space.high
        width = len(first.core.observation_space.low)
        n_agents = len(AGENTS)
        self._block = n_agents * N_SENSORS  # the readings part of the radio block
        self._src = np.zeros((num_envs, width + self._block + n_agents * n_agents), np.float32)
        self._width = width
        self._clean = np.ones(num_envs, np.bool_)  # each team's episode has the clean link

    def reset(
        self,
        seeds: Sequence[int | None] | None = None,
        options: Sequence[dict[str, Any] | None] | None = None,
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Reset team ``j`` with ``seeds[j]`` and ``options[j]``; every team's observations
        (and states)."""
        n = self.num_envs
        seeds = [None] * n if seeds is None else list(seeds)
        options = [None] * n if options is None else list(options)
        if len(seeds) != n or len(options) != n:
            raise ValueError(f"{len(seeds)} seeds and {len(options)} options for {n} teams")
        obs = np.empty((n, *self._index.shape), np.float32)
        state = self._state_rows() if self.with_state else None
        for j, team in enumerate(self.teams):
            obs[j] = self._reset_team(team, seeds[j], options[j], state, j)
        return obs, state

    def step(self, actions: Any) -> TeamBatchStep:
        """One cycle of every team: the joint actions ``(num_envs, 8)``, one physics step."""
        if self.teams[0].sim is None:
            raise RuntimeError("call reset() before step()")
        rows = _check_actions(actions, self.num_envs)
        core_obs, reward, te_a, tr_a = self.cores.advance(rows)
        ends = zip(self.teams, core_obs, te_a.tolist(), tr_a.tolist())
        tr_a[:] = [team.end_cycle(o, te, tr) for team, o, te, tr in ends]
        obs = self._observe(core_obs)
        state = self._state(core_obs) if self.with_state else None
        success = self.cores.successes(te_a)
        out = TeamBatchStep(obs, state, reward, te_a, tr_a, success, {}, {})
        for j in np.flatnonzero(te_a | tr_a).tolist():
            out.final_obs[j] = obs[j].copy()
            if state is not None:
                out.final_state[j] = state[j].copy()
            obs[j] = self._reset_team(self.teams[j], None, None, state, j)
        return out

    def close(self) -> None:
        """Close the teams."""
        for team in self.teams:
            team.close()

    # ------------------------------------------------------------------ helpers
    def _reset_team(
        self,
        team: CliffDescentTeamEnv,
        seed: int | None,
        options: dict[str, Any] | None,
        state: np.ndarray | None,
        j: int,
    ) -> np.ndarray:
        """Reset one team (its own ``reset``); its observations, its state into ``state[j]``."""
        observations, _ = team.reset(seed=seed, options=options)
        self._clean[j] = team.clean_radio  # the radio is drawn per episode
        if team.clean_radio:  # the clean link's ages are zero (_observe leaves them)
            self._src[j, self._width + self._block :] = 0.0
        if state is not None:
            state[j] = team.state()
        return np.stack([observations[a] for a in self.possible_agents])

    def _observe(self, core_obs: np.ndarray) -> np.ndarray:
        """Every robot's observation of every team: one gather over the source rows
        ``[core observation | radio block]``; on a clean link the block holds this cycle's
        readings and zero ages (what the team env's clean index reads)."""
        src, width, block = self._src, self._width, self._block
        src[:, :width] = core_obs
        clean = self._clean
        # the block's copies of the readings, one per robot (a view of the source rows)
        copies = src[:, width : width + block].reshape(len(src), -1, N_SENSORS)
        if clean.all():  # every team on the clean link (its ages stay zero: _reset_team)
            copies[:] = core_obs[:, None, :N_SENSORS]
        else:
            copies[clean] = core_obs[clean, None, :N_SENSORS]
            src[clean, width + block :] = 0.0
            for j in np.flatnonzero(~clean).tolist():
                src[j, width:] = self.teams[j].radio_block()
        return src[:, self._index]

    def _state_rows(self) -> np.ndarray:
        return np.empty((self.num_envs, len(self._state_low)), np.float32)

    def _state(self, core_obs: np.ndarray) -> np.ndarray:
        """Every team's ``state()``: true readings, task, true position and velocity."""
        kstate, kparams, _ = self.cores.rows
        x = self._state_rows()
        a, b = N_READINGS, N_READINGS + core_obs.shape[1] - N_SENSORS
        x[:, :a] = true_rows(kstate, kparams)  # each part rounded to float32 on its own
        x[:, a:b] = core_obs[:, N_SENSORS:]
        x[:, b:] = kstate[:, kn.S_PX : kn.S_VY + 1]
        return np.clip(x, self._state_low, self._state_high, out=x)
