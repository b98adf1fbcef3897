"""From the PettingZoo team env to a Stable-Baselines3 ``VecEnv``: one row per robot.

Why our own adapter and not SuperSuit: see docs/design.md, Training (``PPO(seed=N)`` crashes on
``concat_vec_envs_v1`` with SB3 2.9.2; padding heterogeneous action spaces widens bounds and
adds log-prob noise). The adapter has two layers:

1. :class:`TeamRowsEnv`, a Gymnasium env over one ``ParallelEnv`` whose observation is a
   ``(n_agents, row_dim)`` array and whose action is ``(n_agents, act_dim)``. It is an
   ordinary env, so SB3's ``DummyVecEnv`` / ``SubprocVecEnv`` and ``Monitor`` run it
   unchanged (team episodes, team return, autoreset with ``terminal_observation``).
2. :class:`RowsVecEnv`, which flattens a VecEnv of ``n`` team envs into ``n * n_agents`` rows,
   the per-agent VecEnv that PPO trains on. Rows are team-major: row ``i * n_agents + k`` is
   agent ``k`` of team copy ``i``. Every row gets the team reward and the team's done flag.

Row layout (:class:`RowLayout`), the same for every agent::

    [ indicator (K) | own observation, zero-padded to own_dim | state (S, optional) ]

* indicator: one-hot of the robot's *type* (``type``: ``anchor``, ``rappeller``; the part of
  the agent name before the last ``_``, as SuperSuit's ``agent_indicator_v0(type_only=True)``)
  or of the agent itself (``agent``: ``anchor_0``, ``anchor_1``, ``rappeller_0``).
* own observation: the agent's PettingZoo observation. Observations shorter than the longest
  are zero-padded at the end (in ``cliff_descent_v0`` every robot's is 27 long: no padding).
* state: ``env.state()`` (ground truth, 29) for the centralised critic of MAPPO; the row then
  is MAPPO's *agent-specific global state* (state + the agent's own observation + its id).
  The actor never reads these columns (:class:`train.policies.TeamPolicy`).
* actions: every row carries ``act_dim = max`` entries (3); an agent with fewer (the
  rappeller: 2) uses the first ones and the rest are *padding*: dropped before the env step,
  and masked out of the log-probability and entropy by :class:`train.policies.TeamPolicy`,
  so they add no noise to the PPO ratio.

Normalisation (:class:`RowNormalize`): observation statistics are kept *per robot type* for the
own-observation columns (pooling would normalise an anchor's tension and the rappeller's wheel
speed, which share a column, with one scale), pooled for the state columns, and the indicator
columns are left as raw 0/1.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecEnv, VecNormalize
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices


def agent_type(agent: str) -> str:
    """``anchor_1`` -> ``anchor`` (PettingZoo's ``kind_index`` naming)."""
    return agent.rsplit("_", 1)[0]


@dataclass(frozen=True)
class RowLayout:
    """Where everything is in a row (see the module docstring)."""

    agents: tuple[str, ...]
    types: tuple[str, ...]  # robot types in order of first appearance
    indicator: str  # "type" or "agent"
    obs_dims: tuple[int, ...]  # per agent
    act_dims: tuple[int, ...]  # per agent
    state_dim: int  # 0: no state columns

    @property
    def n_indicator(self) -> int:
        """Number of indicator columns."""
        return len(self.types) if self.indicator == "type" else len(self.agents)

    @property
    def own_dim(self) -> int:
        """Width of the own-observation block (the longest observation)."""
        return max(self.obs_dims)

    @property
    def act_dim(self) -> int:
        """Width of a row's action (the longest action)."""
        return max(self.act_dims)

    @property
    def actor_dim(self) -> int:
        """Columns the actor reads: indicator and own observation."""
        return self.n_indicator + self.own_dim

    @property
    def row_dim(self) -> int:
        """Width of a row."""
        return self.actor_dim + self.state_dim

    def type_index(self, agent: str) -> int:
        """The index of ``agent``'s robot type."""
        return self.types.index(agent_type(agent))

    def indicator_types(self) -> list[int]:
        """The type index of each indicator column."""
        if self.indicator == "type":
            return list(range(len(self.types)))
        return [self.type_index(a) for a in self.agents]

    def type_act_dims(self) -> list[int]:
        """The action size of each type (agents of one type must agree)."""
        dims: dict[int, int] = {}
        for agent, d in zip(self.agents, self.act_dims):
            t = self.type_index(agent)
            if dims.setdefault(t, d) != d:
                raise ValueError(f"agents of type {self.types[t]!r} have different action sizes")
        return [dims[t] for t in range(len(self.types))]

    def indicator_row(self, agent: str) -> np.ndarray:
        """``agent``'s indicator one-hot."""
        onehot = np.zeros(self.n_indicator, np.float32)
        k = self.type_index(agent) if self.indicator == "type" else self.agents.index(agent)
        onehot[k] = 1.0
        return onehot

    def policy_kwargs(self) -> dict[str, Any]:
        """What :class:`train.policies.TeamPolicy` needs to know about the layout."""
        return {
            "n_indicator": self.n_indicator,
            "indicator_types": self.indicator_types(),
            "type_act_dims": self.type_act_dims(),
            "actor_dim": self.actor_dim,
        }

    def to_dict(self) -> dict[str, Any]:
        """The layout as plain data (stored in the run's config.yaml)."""
        return {
            "agents": list(self.agents),
            "types": list(self.types),
            "indicator": self.indicator,
            "obs_dims": list(self.obs_dims),
            "act_dims": list(self.act_dims),
            "state_dim": self.state_dim,
            "row_dim": self.row_dim,
        }


def make_layout(par_env: Any, indicator: str = "type", with_state: bool = False) -> RowLayout:
    """The row layout of a PettingZoo ``ParallelEnv``."""
    agents = tuple(par_env.possible_agents)
    types: list[str] = []
    for a in agents:
        if agent_type(a) not in types:
            types.append(agent_type(a))
    obs_dims, act_dims = [], []
    for a in agents:
        o, u = par_env.observation_space(a), par_env.action_space(a)
        if not isinstance(o, spaces.Box) or len(o.shape) != 1:
            raise ValueError(f"{a}: the adapter needs a flat Box observation, got {o}")
        if not isinstance(u, spaces.Box) or len(u.shape) != 1:
            raise ValueError(f"{a}: the adapter needs a flat Box action, got {u}")
        obs_dims.append(o.shape[0])
        act_dims.append(u.shape[0])
    state_dim = 0
    if with_state:
        state_dim = int(np.prod(par_env.state_space.shape))
    if indicator not in ("type", "agent"):
        raise ValueError(f"indicator must be 'type' or 'agent', got {indicator!r}")
    return RowLayout(agents, tuple(types), indicator, tuple(obs_dims), tuple(act_dims), state_dim)


class TeamRowsEnv(gym.Env):
    """A PettingZoo ``ParallelEnv`` as a Gymnasium env with one observation row per agent.

    ``reset``/``step`` return ``(n_agents, row_dim)`` observations, the team reward (the env is
    cooperative: every agent gets the same reward, the first agent's is taken), team-level
    ``terminated`` / ``truncated``, and the first agent's ``info`` (the team metrics:
    ``is_success``, ``failure_reason``, ``final_error_m``, ...).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, par_env: Any, indicator: str = "type", with_state: bool = False) -> None:
        self.par = par_env
        self.layout = L = make_layout(par_env, indicator, with_state)
        self.render_mode = getattr(par_env, "render_mode", None)
        n = len(L.agents)
        low = np.zeros((n, L.row_dim), np.float32)
        high = np.zeros((n, L.row_dim), np.float32)
        s_low = s_high = None
        if L.state_dim:
            s_low = np.asarray(par_env.state_space.low, np.float32).ravel()
            s_high = np.asarray(par_env.state_space.high, np.float32).ravel()
        self._onehots = []
        for k, a in enumerate(L.agents):
            space = par_env.observation_space(a)
            d = L.n_indicator
            high[k, :d] = 1.0
            low[k, d : d + space.shape[0]] = space.low
            high[k, d : d + space.shape[0]] = space.high
            if L.state_dim:
                low[k, L.actor_dim :] = s_low
                high[k, L.actor_dim :] = s_high
            self._onehots.append(L.indicator_row(a))
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (n, L.act_dim), np.float32)
        self._rows = np.zeros((n, L.row_dim), np.float32)
        for k in range(n):
            self._rows[k, : L.n_indicator] = self._onehots[k]

    def _observe(self, observations: dict[str, np.ndarray]) -> np.ndarray:
        L, rows = self.layout, self._rows.copy()
        d = L.n_indicator
        for k, a in enumerate(L.agents):
            o = observations[a]
            rows[k, d : d + o.shape[0]] = o
        if L.state_dim:
            rows[:, L.actor_dim :] = self.par.state()
        return rows

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset the team env; returns the rows and the team info."""
        observations, infos = self.par.reset(seed=seed, options=options)
        return self._observe(observations), dict(infos[self.layout.agents[0]])

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Step the team with one action row per agent (padding dropped)."""
        L = self.layout
        actions = {a: action[k, : L.act_dims[k]] for k, a in enumerate(L.agents)}
        observations, rewards, terms, truncs, infos = self.par.step(actions)
        first = L.agents[0]
        obs = self._observe(observations)
        return obs, float(rewards[first]), bool(terms[first]), bool(truncs[first]), infos[first]

    def render(self) -> Any:
        """The team env's frame."""
        return self.par.render()

    def close(self) -> None:
        """Close the env(s)."""
        self.par.close()

    # the trainer's access: RNG for checkpoints (in place: the team env exposes its generator
    # read-only) and the scenario for the curriculum
    def get_rng_state(self) -> dict[str, Any]:
        """The bit-generator state of the env's ``np_random`` (scenario draws, sensor noise)."""
        return copy.deepcopy(self.par.np_random.bit_generator.state)

    def set_rng_state(self, state: dict[str, Any]) -> None:
        """Restore :meth:`get_rng_state`'s state."""
        self.par.np_random.bit_generator.state = state

    def set_scenario(self, scenario: Any) -> None:
        """Draw the next episodes from ``scenario`` (the curriculum's widened ranges)."""
        self.par.core.base_scenario = scenario


class RngAccess(gym.Wrapper):
    """Gives a Gymnasium env the trainer's access :class:`TeamRowsEnv` has: its generator
    (checkpoints) and the scenario its episodes are drawn from (the curriculum); and the seed
    of its next reset (failure replay, train/replay.py)."""

    _next_seed: int | None = None

    def set_next_seed(self, seed: int | None) -> None:
        """The next reset that comes without a seed (an autoreset) resets with ``seed``."""
        self._next_seed = seed

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset; without a seed, with the one :meth:`set_next_seed` gave (then no more)."""
        if seed is None and self._next_seed is not None:
            seed, self._next_seed = self._next_seed, None
        return self.env.reset(seed=seed, options=options)

    def get_rng_state(self) -> dict[str, Any]:
        """The bit-generator state of the env's ``np_random``."""
        return copy.deepcopy(self.env.unwrapped.np_random.bit_generator.state)

    def set_rng_state(self, state: dict[str, Any]) -> None:
        """Restore :meth:`get_rng_state`'s state."""
        self.env.unwrapped.np_random.bit_generator.state = state

    def set_scenario(self, scenario: Any) -> None:
        """Draw the next episodes from ``scenario`` (the curriculum's widened ranges)."""
        self.env.unwrapped.base_scenario = scenario


class RowsVecEnv(VecEnv):
    """A VecEnv of ``n`` :class:`TeamRowsEnv` flattened into ``n * n_agents`` agent rows."""

    def __init__(self, venv: VecEnv, layout: RowLayout) -> None:
        self.venv = venv
        self.layout = layout
        self.n_agents = len(layout.agents)
        self.n_teams = venv.num_envs
        team_obs = venv.observation_space
        obs_space = spaces.Box(
            team_obs.low.min(axis=0), team_obs.high.max(axis=0), dtype=np.float32
        )
        act_space = spaces.Box(-1.0, 1.0, (layout.act_dim,), np.float32)
        super().__init__(self.n_teams * self.n_agents, obs_space, act_space)

    def _flat(self, obs: np.ndarray) -> np.ndarray:
        return obs.reshape(self.num_envs, -1)

    def reset(self) -> np.ndarray:
        """Reset the team env; returns the rows and the team info."""
        obs = self.venv.reset()
        self.reset_infos = [
            dict(info) for info in self.venv.reset_infos for _ in range(self.n_agents)
        ]
        return self._flat(obs)

    def step_async(self, actions: np.ndarray) -> None:
        """Send one action row per agent row."""
        self.venv.step_async(np.asarray(actions).reshape(self.n_teams, self.n_agents, -1))

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Rows, per-row rewards and dones, per-row infos."""
        obs, rewards, dones, infos = self.venv.step_wait()
        n = self.n_agents
        rows: list[dict[str, Any]] = []
        for info, done in zip(infos, dones):
            if not done:  # nothing per row: the rows share the team's info dict (read only)
                rows.extend([info] * n)
                continue
            terminal = info.get("terminal_observation")
            for k in range(n):
                row = dict(info)
                if k > 0:
                    row.pop("episode", None)  # one team episode, counted once
                if terminal is not None:
                    row["terminal_observation"] = terminal[k]
                rows.append(row)
        return self._flat(obs), np.repeat(rewards, n), np.repeat(dones, n), rows

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """Seeds the team copies: team ``i`` resets with ``seed + i`` next time."""
        return self.venv.seed(seed)

    def set_options(self, options: list[dict] | dict | None = None) -> None:
        """Reset options for the team copies."""
        self.venv.set_options(options)

    def close(self) -> None:
        """Close the env(s)."""
        self.venv.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        """One frame per team copy."""
        return self.venv.get_images()

    def _teams(self, indices: VecEnvIndices) -> list[int]:
        rows = self._get_indices(indices)
        return [i // self.n_agents for i in rows]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Attribute of each row's team env (rows of one team share it)."""
        teams = self._teams(indices)
        values = self.venv.get_attr(attr_name, sorted(set(teams)))
        by_team = dict(zip(sorted(set(teams)), values))
        return [by_team[t] for t in teams]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute of each row's team env."""
        self.venv.set_attr(attr_name, value, sorted(set(self._teams(indices))))

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **kwargs: Any
    ) -> list[Any]:
        """Call a method of each row's team env once per team; results repeated per row."""
        teams = self._teams(indices)
        unique = sorted(set(teams))
        values = self.venv.env_method(method_name, *method_args, indices=unique, **kwargs)
        by_team = dict(zip(unique, values))
        return [by_team[t] for t in teams]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        """Whether each row's team env is wrapped in ``wrapper_class``."""
        teams = self._teams(indices)
        unique = sorted(set(teams))
        by_team = dict(zip(unique, self.venv.env_is_wrapped(wrapper_class, unique)))
        return [by_team[t] for t in teams]


class TypedRunningMeanStd(RunningMeanStd):
    """Running statistics of agent rows, kept per robot type for the own-observation columns.

    The indicator columns (first ``n_indicator``) tell the type of each row; the state columns
    (from ``actor_dim`` on) are pooled over all rows.
    """

    def __init__(self, layout: RowLayout, epsilon: float = 1e-4) -> None:
        super().__init__(epsilon=epsilon, shape=(layout.row_dim,))
        self.n_indicator = layout.n_indicator
        self.actor_dim = layout.actor_dim
        self.indicator_types = np.asarray(layout.indicator_types(), np.intp)
        self.n_types = len(layout.types)
        own = layout.actor_dim - layout.n_indicator
        self.own = [RunningMeanStd(epsilon, (own,)) for _ in range(self.n_types)]
        self.state = RunningMeanStd(epsilon, (layout.state_dim,)) if layout.state_dim else None

    def row_types(self, arr: np.ndarray) -> np.ndarray:
        """The type index of each row of ``arr`` (``(..., row_dim)``)."""
        return self.indicator_types[np.argmax(arr[..., : self.n_indicator], axis=-1)]

    def update(self, arr: np.ndarray) -> None:
        """Add a batch of rows (``(..., row_dim)``) to the per-type statistics."""
        arr = arr.reshape(-1, arr.shape[-1])
        types = self.row_types(arr)
        for t, rms in enumerate(self.own):
            sel = arr[types == t]
            if len(sel):
                rms.update(sel[:, self.n_indicator : self.actor_dim])
        if self.state is not None:
            self.state.update(arr[:, self.actor_dim :])
        self.count += arr.shape[0]

    def moments(self, arr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per-row mean and variance matching ``arr``'s shape (indicator: mean 0, var 1)."""
        types = self.row_types(arr)
        mean = np.zeros(arr.shape, np.float64)
        var = np.ones(arr.shape, np.float64)
        own_mean = np.stack([r.mean for r in self.own])
        own_var = np.stack([r.var for r in self.own])
        mean[..., self.n_indicator : self.actor_dim] = own_mean[types]
        var[..., self.n_indicator : self.actor_dim] = own_var[types]
        if self.state is not None:
            mean[..., self.actor_dim :] = self.state.mean
            var[..., self.actor_dim :] = self.state.var
        return mean, var


class RowNormalize(VecNormalize):
    """``VecNormalize`` for agent rows: per-type observation statistics, raw indicator.

    Saved and loaded exactly as ``VecNormalize`` (``save``, ``VecNormalize.load``); load it with
    ``training=False, norm_reward=False`` for evaluation.
    """

    def __init__(self, venv: VecEnv, layout: RowLayout, **kwargs: Any) -> None:
        super().__init__(venv, **kwargs)
        self.layout = layout
        self.obs_rms = TypedRunningMeanStd(layout)

    def _normalize_obs(self, obs: np.ndarray, obs_rms: RunningMeanStd) -> np.ndarray:
        if not isinstance(obs_rms, TypedRunningMeanStd):
            return super()._normalize_obs(obs, obs_rms)
        mean, var = obs_rms.moments(obs)
        out = np.clip((obs - mean) / np.sqrt(var + self.epsilon), -self.clip_obs, self.clip_obs)
        out[..., : obs_rms.n_indicator] = obs[..., : obs_rms.n_indicator]
        return out

    def _unnormalize_obs(self, obs: np.ndarray, obs_rms: RunningMeanStd) -> np.ndarray:
        if not isinstance(obs_rms, TypedRunningMeanStd):
            return super()._unnormalize_obs(obs, obs_rms)
        mean, var = obs_rms.moments(obs)
        out = obs * np.sqrt(var + self.epsilon) + mean
        out[..., : obs_rms.n_indicator] = obs[..., : obs_rms.n_indicator]
        return out
