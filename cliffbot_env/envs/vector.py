"""A native Gymnasium vector env: N cliff-descent teams whose physics steps in one kernel call.

``gym.make_vec("CliffDescent-v0", num_envs=N, vectorization_mode="vector_entry_point")``. Each
team is a :class:`CliffDescentEnv` (its scenario draw, task, sensors and generator) whose
kernel, task and sensor-noise rows live in the batch's arrays: the step's substep counts and
steering, its constants, the substeps of every team away from the rocks, the load cells, the
task's scores and the observations run in one call each of the compiled functions
(:func:`cliffbot_env.sim.begin.begin`, :func:`cliffbot_env.sim.kernel.prepare`, ``advance``,
``finish``, :func:`cliffbot_env.task_rows.score`, :func:`cliffbot_env.sensors.observe_rows`:
the functions the single env runs on its batch of one); a team near a rock runs
:func:`~cliffbot_env.sim.kernel.contact_advance` instead, chipmunk resolving its contacts.
The end flags and the task's observation values are read from the task rows for all teams at
once; what stays Python per team is the bump force (faces with bumps), the tether wraps (faces
with rocks), the unsafe regions (tasks with them), the leg switches, the noise draws and the
resets (docs/speed.md).
Team ``j`` reset with ``seed + j`` (as Gymnasium's ``SyncVectorEnv`` seeds) follows exactly the
trajectory of ``gym.make(id)`` reset with ``seed + j`` under the same actions.

Autoreset as Gymnasium 1.x defines it (``metadata["autoreset_mode"]``): ``NEXT_STEP`` (the
default) returns a team's last observation at the step its episode ends and resets it at its
next step (that step's action is ignored; reward 0, not terminated, not truncated);
``SAME_STEP`` resets it at once and returns the last observation in ``info["final_obs"]`` and
its info in ``info["final_info"]``. Infos are what ``SyncVectorEnv`` makes of the teams' infos
(in the env's ``info_format``: arrays over the teams, each key with its ``_key`` mask);
``full_info=False`` keeps only ``is_success`` and ``failure_code``
(``cliffbot_env.task.failure_code``), for loops that read no more (the bench, training).
``cores``: the teams' envs, built elsewhere (the PettingZoo teams' batch,
:mod:`cliffbot_env.envs.team_vector`, gives its teams' cores and steps them with
:meth:`CliffDescentVectorEnv.advance`); by default ``num_envs`` new ones.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from cliffbot_env.envs.actions import command_rows
from cliffbot_env.envs.cliff_descent import CliffDescentEnv
from cliffbot_env.layout import N_ACTIONS
from cliffbot_env.sensors import noise_rows, observe_rows, used_up
from cliffbot_env.sim import Sim
from cliffbot_env.sim import kernel as kn
from cliffbot_env.sim.begin import begin
from cliffbot_env.task import failure_code
from cliffbot_env.task_rows import (
    K_FAILURE,
    K_REACHED,
    K_REWARD,
    K_TERMINATED,
    K_TRUNCATED,
    N_TASK,
    OBSERVED,
    score,
)


class CliffDescentVectorEnv(VectorEnv):
    """``num_envs`` teams of ``CliffDescent-v0`` stepped together (see the module docstring)."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        scenario: Any = "default",
        render_mode: str | None = None,
        *,
        max_episode_steps: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        full_info: bool = True,
        cores: list[CliffDescentEnv] | None = None,
        **overrides: Any,
    ) -> None:
        if not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        if render_mode is not None:
            raise ValueError("the batched env does not render; use gym.make(id) for rendering")
        mode = AutoresetMode(autoreset_mode)
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ValueError(f"autoreset_mode must be next-step or same-step, got {mode.value}")
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.num_envs = num_envs
        if cores is not None and len(cores) != num_envs:
            raise ValueError(f"{len(cores)} cores for {num_envs} teams")
        self.envs = (
            list(cores)
            if cores is not None
            else [CliffDescentEnv(scenario, **overrides) for _ in range(num_envs)]
        )
        self.max_episode_steps = max_episode_steps
        self.full_info = full_info
        self.render_mode = None
        self.single_action_space = self.envs[0].action_space
        self.single_observation_space = self.envs[0].observation_space
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self._elapsed = np.zeros(num_envs, np.int64)  # steps of each team's episode
        self._done = np.zeros(num_envs, np.bool_)  # ended at the last step (next-step reset)
        self._rows = (
            np.zeros((num_envs, kn.N_STATE)),
            np.zeros((num_envs, kn.N_PARAMS)),
            np.zeros(num_envs, np.int64),
        )  # every team's kernel rows (state, parameters, substeps), the kernel's batch
        width = len(self.envs[0].observation_space.low)  # the bounds the suites clip to
        self._noise = noise_rows(num_envs, width)  # every team's sensor noise rows
        self._task = np.zeros((num_envs, N_TASK))  # every team's task row
        self._bound: list[Any] = [(None,) * 3] * num_envs  # the (sim, task, sensors) each row holds
        self._replaced = [True]  # set by any team's reset or set_state (CliffDescentEnv.replaced)
        for env in self.envs:
            env.replaced = self._replaced
        self._sims: list[Any] = [None] * num_envs  # the sims whose rows these are
        self._parts = np.zeros((3, num_envs), np.bool_)  # per team: rocks, bumps, unsafe regions
        self._rocky: list[int] = []  # the teams whose faces have rocks
        self._bumpy: list[int] = []  # the teams whose faces have bumps
        self._unsafe: list[int] = []  # the teams whose tasks have unsafe regions
        self._python = False  # whether any team has one of those (Python parts in a step)

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every team; ``seed`` an int seeds team ``j`` with ``seed + j``."""
        seeds: list[int | None]
        if seed is None or isinstance(seed, list):
            seeds = [None] * self.num_envs if seed is None else list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"{len(seeds)} seeds for {self.num_envs} teams")
        else:
            seeds = [seed + j for j in range(self.num_envs)]
        obs: list[np.ndarray] = []
        infos: list[dict[str, Any]] = []
        for env, s in zip(self.envs, seeds):
            o, info = env.reset(seed=s, options=options)
            obs.append(o)
            infos.append(self._team_info(env, info))
        self._elapsed[:] = 0
        self._done[:] = False
        return np.stack(obs), self._stack(infos)

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every team (a team that ended at the last step resets instead, next-step mode)."""
        if self.envs[0].sim is None:
            raise RuntimeError("call reset() before step()")
        rows = _check_actions(actions, self.num_envs)
        same_step = self.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
        done = self._done
        obs, reward, terminated, truncated = self.advance(rows, done)
        elapsed, live = self._elapsed, ~done
        elapsed += live
        elapsed[done] = 0
        if self.max_episode_steps is not None:  # TimeLimit's rule: truncated at the limit,
            truncated |= live & (elapsed >= self.max_episode_steps)  # terminated or not
        ended = terminated | truncated
        self._done = ended if not same_step else np.zeros(self.num_envs, np.bool_)
        if self.full_info:
            infos = self._infos(obs, reward, done, ended, same_step)
            return obs, reward, terminated, truncated, infos
        if done.any():
            for j in np.flatnonzero(done).tolist():  # next-step autoreset: this step resets them
                obs[j], _ = self.envs[j].reset()
        codes = self._task[:, K_FAILURE].astype(np.int64)  # 0 after a reset
        success = self.successes(terminated)
        if not same_step:
            codes[done] = 0
            return obs, reward, terminated, truncated, _lean(success, codes)
        final_obs: dict[int, np.ndarray] = {}  # the last observations of a same-step reset
        for j in np.flatnonzero(ended).tolist():
            final_obs[j] = obs[j].copy()
            obs[j], _ = self.envs[j].reset()  # its task row is the last episode's until _bind
            elapsed[j] = 0
        return obs, reward, terminated, truncated, _lean_final(success, codes, final_obs)

    def _infos(
        self,
        obs: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        ended: np.ndarray,
        same_step: bool,
    ) -> dict[str, Any]:
        """The full infos of a step, team by team (as ``SyncVectorEnv`` builds them), with the
        autoresets: the teams in ``done`` reset now (next-step), those in ``ended`` too in
        same-step mode, their last observation and info under ``final_obs`` and ``final_info``."""
        infos: list[dict[str, Any]] = []
        for j, env in enumerate(self.envs):
            if done[j]:
                obs[j], info = env.reset()
                infos.append(self._team_info(env, info))
                continue
            info = self._team_info(env, env._info(float(reward[j]), env.task.terms()))
            if same_step and ended[j]:
                final = {"final_obs": obs[j].copy(), "final_info": info}
                obs[j], info = env.reset()
                self._elapsed[j] = 0
                info = {**final, **self._team_info(env, info)}
            infos.append(info)
        return self._stack(infos)

    def advance(
        self, rows: np.ndarray, skip: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The teams' physics, task and observations of one step (what :meth:`step` does
        before its autoreset and infos; the PettingZoo teams' batch steps its cores with it,
        :mod:`cliffbot_env.envs.team_vector`).

        ``rows``: every team's checked action (``(num_envs, 8)`` float64 in [-1, 1]);
        ``skip[j]`` (a bool array): team ``j`` does not step (its observation row is zeros, its
        reward 0). Returns the observations (``(num_envs, 25)`` float32), rewards (float64) and
        each team's own end flags (bool arrays: its scenario's time budget; no step limit); the
        reward terms are in each team's task (``Task.terms``).
        """
        envs = self.envs
        sims = self._bind()
        state, params, counts = self._rows
        live = np.ones(self.num_envs, np.bool_) if skip is None else ~skip
        counts[:] = live  # a team that resets instead: the kernel skips its row
        command_rows(params, counts, rows)  # every team's physical commands
        steps = live.tolist() if self._python else ()  # the teams with Python parts, below
        for j in self._bumpy:
            if steps[j]:
                sims[j].write_bumps()
        begin(state, params, counts)
        # pymunk resolves the contacts of the teams near a rock (only a sim with rocks has any)
        contact = [j for j in self._rocky if steps[j] and sims[j].contact_next()]
        kn.prepare(state, params, counts)
        if contact:
            free = counts.copy()
            free[contact] = 0
            kn.advance(state, params, free, True)
            for j in contact:
                sims[j].contact_substeps(int(counts[j]))
        else:
            kn.advance(state, params, counts, True)
        kn.finish(state, params, counts)
        for j in self._rocky:
            if steps[j]:
                sims[j].end_step()  # the wraps
        for j in self._unsafe:
            if steps[j]:
                envs[j].task.before_score()
        score(state, self._task, counts)  # every team's task (Task.update)
        scored = self._task
        stepping = counts > 0
        reached = stepping & (scored[:, K_REACHED] != 0.0)
        if reached.any():
            for j in np.flatnonzero(reached).tolist():
                envs[j].task.after_score()  # the next leg
        # every team's end flags and task values from its row (Task.ends, Task.values); a
        # team that resets instead of stepping gets no flags and zeros
        terminated = live & (scored[:, K_TERMINATED] != 0.0)
        truncated = live & (scored[:, K_TRUNCATED] != 0.0)
        if skip is None:  # every team stepped
            reward = scored[:, K_REWARD].copy()
        else:
            reward = np.where(stepping, scored[:, K_REWARD], 0.0)  # Task.after_score's
        for j in np.flatnonzero(used_up(self._noise) & stepping).tolist():
            envs[j].sensors.draw(envs[j].np_random)  # the next block of its noise
        obs = observe_rows(state, params, counts, scored, OBSERVED, *self._noise)
        return obs, reward, terminated, truncated

    def successes(self, terminated: np.ndarray) -> np.ndarray:
        """Which teams' last steps (the flags :meth:`advance` returned) are successes: an end
        without a failure, read from the task rows (``Task.success``)."""
        return terminated & (self._task[:, K_FAILURE] == 0.0)

    @property
    def rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every team's kernel rows (state, parameters, substeps) as of the last step."""
        return self._rows

    def _bind(self) -> list[Sim]:
        """Keep each team's kernel, task and noise rows in the batch's arrays (again after a
        reset made a new sim, task and sensor suite, or a snapshot replaced them); the teams'
        sims."""
        if not self._replaced[0]:  # no team replaced its sim, task or sensors since the last
            return self._sims  # binding
        self._replaced[0] = False
        held = [(env.sim, env.task, env.sensors) for env in self.envs]
        if held == self._bound:  # the same objects (plain classes: equal only if identical)
            return self._sims
        state, params, counts = self._rows
        noise, bound, sims = self._noise, self._bound, self._sims
        rebound = False
        for j, env in enumerate(self.envs):
            if held[j] == bound[j]:
                continue
            sim, task, sensors = _sim(env), env.task, env.sensors
            sim.bind(state[j : j + 1], params[j : j + 1], counts[j : j + 1])
            task.bind(self._task[j : j + 1])
            sensors.bind(tuple(a[j : j + 1] for a in noise))
            bound[j], sims[j], rebound = (sim, task, sensors), sim, True
            self._parts[:, j] = sim.has_rocks, sim.has_bumps, task.has_unsafe
        if rebound:
            self._rocky, self._bumpy, self._unsafe = (
                np.flatnonzero(p).tolist() for p in self._parts
            )
            self._python = bool(self._parts.any())
        return sims

    def _stack(self, infos: list[dict[str, Any]]) -> dict[str, Any]:
        """The teams' infos as :func:`stack_infos` folds them; the lean infos of a step without
        a same-step reset (the same two keys in every team) directly."""
        if self.full_info or any(len(info) != 2 for info in infos):
            return stack_infos(list(enumerate(infos)), self.num_envs)
        return _lean(
            np.array([i["is_success"] for i in infos], np.bool_),
            np.array([i["failure_code"] for i in infos], np.int64),
        )

    def _team_info(self, env: CliffDescentEnv, info: dict[str, Any]) -> dict[str, Any]:
        """The team's own info, or with ``full_info=False`` its success and failure code."""
        if self.full_info:
            return info
        return {"is_success": env.task.success, "failure_code": failure_code(env.task.failure)}

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()


def stack_infos(infos: list[tuple[int, dict[str, Any]]], n: int) -> dict[str, Any]:
    """The teams' infos (``(team, info)`` pairs) as Gymnasium's ``VectorEnv._add_info`` folds
    them, team by team, into arrays with ``_key`` masks (the same arrays and dtypes: the first
    team's value sets each key's type), built key by key instead of team by team."""
    by_key: dict[str, list[tuple[int, Any]]] = {}
    for j, info in infos:
        for key, value in info.items():
            by_key.setdefault(key, []).append((j, value))
    out: dict[str, Any] = {}
    for key, items in by_key.items():
        first = items[0][1]
        array: Any
        if key == "final_obs":
            array = np.full(n, None, dtype=object)
            for j, value in items:
                array[j] = value
        elif isinstance(first, dict):
            array = stack_infos(items, n)
        else:
            whole = len(items) == n
            if type(first) in (int, float, bool) or issubclass(type(first), np.number):
                if whole:
                    array = np.array([v for _, v in items], dtype=type(first))
                else:
                    array = np.zeros(n, dtype=type(first))
            elif isinstance(first, np.ndarray):
                if whole:
                    array = np.stack([v for _, v in items]).astype(first.dtype, copy=False)
                else:
                    array = np.zeros((n, *first.shape), dtype=first.dtype)
            else:
                array = np.full(n, None, dtype=object)
                whole = False
            if not whole:
                for j, value in items:
                    array[j] = value
        mask = np.zeros(n, dtype=np.bool_)
        mask[[j for j, _ in items]] = True
        out[key], out[f"_{key}"] = array, mask
    return out


def _lean(success: np.ndarray, codes: np.ndarray) -> dict[str, Any]:
    """The lean infos (``full_info=False``) of every team, as :func:`stack_infos` folds them."""
    every = np.ones(len(codes), np.bool_)
    return {"is_success": success, "_is_success": every, "failure_code": codes,
            "_failure_code": every.copy()}  # fmt: skip


def _lean_final(
    success: np.ndarray, codes: np.ndarray, final_obs: dict[int, np.ndarray]
) -> dict[str, Any]:
    """The lean infos of a same-step autoreset step, as :func:`stack_infos` folds them: the
    teams that ended (``final_obs``, team to last observation) are reset (no success, code
    0), their last observation and lean info under ``final_obs`` and ``final_info``."""
    ended = np.zeros(len(codes), np.bool_)
    ended[list(final_obs)] = True
    out = _lean(success & ~ended, np.where(ended, 0, codes))
    if final_obs:
        last = np.full(len(codes), None, dtype=object)
        for j, o in final_obs.items():
            last[j] = o
        final = _lean(success & ended, np.where(ended, codes, 0))
        final["_is_success"], final["_failure_code"] = ended.copy(), ended.copy()
        out.update(final_obs=last, _final_obs=ended.copy(), final_info=final,
                   _final_info=ended.copy())  # fmt: skip
    return out


def _sim(env: CliffDescentEnv) -> Sim:
    assert env.sim is not None  # after reset()
    return env.sim


def _check_actions(actions: Any, n_env: int) -> np.ndarray:
    """The actions as a C-ordered float64 array clipped to [-1, 1] (the kernels' rows);
    ``ValueError`` on a wrong shape, a non-numeric array or a NaN or infinity (naming the team
    and the index)."""
    try:
        a = np.array(actions, dtype=np.float64, order="C")  # a copy: clipped in place below
    except (TypeError, ValueError):
        raise ValueError(f"actions must be numeric, got {type(actions).__name__}") from None
    if a.shape != (n_env, N_ACTIONS):
        raise ValueError(f"actions have shape {a.shape}, expected {(n_env, N_ACTIONS)}")
    if not np.isfinite(a).all():
        j, i = map(int, np.argwhere(~np.isfinite(a))[0])
        raise ValueError(f"actions[{j}, {i}] is {a[j, i]}: actions must be finite")
    return np.minimum(np.maximum(a, -1.0, out=a), 1.0, out=a)  # np.clip's values, cheaper
