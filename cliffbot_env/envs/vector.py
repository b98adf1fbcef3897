"""A native Gymnasium vector env: N cliff-descent teams whose physics steps in one kernel call.

``gym.make_vec("CliffDescent-v0", num_envs=N, vectorization_mode="vector_entry_point")``. Each
team is a :class:`CliffDescentEnv` (its scenario draw, task, sensors and generator), but the
substeps of every team away from the rocks run in one call of the compiled kernel
(:func:`cliffbot_env.sim.kernel.advance` over the batch: the same function the single env runs
on its batch of one), and only the teams near a rock step through pymunk, substep by substep.
Team ``j`` reset with ``seed + j`` (as Gymnasium's ``SyncVectorEnv`` seeds) follows exactly the
trajectory of ``gym.make(id)`` reset with ``seed + j`` under the same actions.

Autoreset as Gymnasium 1.x defines it (``metadata["autoreset_mode"]``): ``NEXT_STEP`` (the
default) returns a team's last observation at the step its episode ends and resets it at its
next step (that step's action is ignored; reward 0, not terminated, not truncated);
``SAME_STEP`` resets it at once and returns the last observation in ``info["final_obs"]`` and
its info in ``info["final_info"]``. Infos are arrays over the teams: ``is_success`` and
``failure_code`` (``cliffbot_env.task.failure_code``), each with its ``_key`` mask.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from cliffbot_env.envs.cliff_descent import CliffDescentEnv
from cliffbot_env.layout import N_ACTIONS
from cliffbot_env.sim import kernel as kn
from cliffbot_env.task import failure_code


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
        self.envs = [CliffDescentEnv(scenario, **overrides) for _ in range(num_envs)]
        self.max_episode_steps = max_episode_steps
        self.render_mode = None
        self.single_action_space = self.envs[0].action_space
        self.single_observation_space = self.envs[0].observation_space
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self._elapsed = np.zeros(num_envs, np.int64)
        self._done = np.zeros(num_envs, np.bool_)  # ended at the last step (next-step reset)

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every team; ``seed`` an int seeds team ``j`` with ``seed + j``."""
        if seed is None or isinstance(seed, list):
            seeds = [None] * self.num_envs if seed is None else list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"{len(seeds)} seeds for {self.num_envs} teams")
        else:
            seeds = [seed + j for j in range(self.num_envs)]
        obs = [env.reset(seed=s, options=options)[0] for env, s in zip(self.envs, seeds)]
        self._elapsed[:] = 0
        self._done[:] = False
        n = self.num_envs
        return np.stack(obs), _infos(np.zeros(n, np.bool_), np.zeros(n, np.int64))

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every team (a team that ended at the last step resets instead, next-step mode)."""
        if self.envs[0].sim is None:
            raise RuntimeError("call reset() before step()")
        rows = _check_actions(actions, self.num_envs)
        n_env = self.num_envs
        same_step = self.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
        stepping = [j for j in range(n_env) if not self._done[j]]
        states, params, counts, begun = [], [], [], []
        for j in stepping:
            env = self.envs[j]
            st, pr, n, contact, pending = env.sim.begin_step(*env.commands(rows[j]))
            states.append(st)
            params.append(pr)
            counts.append(0 if contact else n)  # contact teams run through pymunk below
            begun.append((contact, n, pending))
        if stepping:
            state, param = np.array(states), np.array(params)
            kn.advance(state, param, np.array(counts, np.int64), True)
            for k, j in enumerate(stepping):
                contact, n, _ = begun[k]
                if contact:
                    self.envs[j].sim.contact_substeps(state[k], param[k], n)
            done_rows = state.tolist()
        obs = [None] * n_env
        reward = np.zeros(n_env, np.float64)
        terminated = np.zeros(n_env, np.bool_)
        truncated = np.zeros(n_env, np.bool_)
        success = np.zeros(n_env, np.bool_)
        code = np.zeros(n_env, np.int64)
        for j in range(n_env):
            if self._done[j]:  # next-step autoreset
                obs[j] = self.envs[j].reset()[0]
                self._elapsed[j] = 0
        final_obs, final_j = [], []
        for k, j in enumerate(stepping):
            env = self.envs[j]
            env.sim.end_step(done_rows[k], begun[k][2])
            o, r, te, tr, _ = env.after_physics(with_info=False)
            self._elapsed[j] += 1
            if self.max_episode_steps is not None and self._elapsed[j] >= self.max_episode_steps:
                tr = True  # TimeLimit's rule: truncated at the limit, terminated or not
            obs[j], reward[j], terminated[j], truncated[j] = o, r, te, tr
            success[j], code[j] = env.task.success, failure_code(env.task.failure)
            if same_step and (te or tr):
                final_obs.append(o)
                final_j.append(j)
                obs[j] = env.reset()[0]
                self._elapsed[j] = 0
        info = _infos(success, code)
        if final_j:
            info.update(_finals(final_obs, final_j, success, code, n_env))
        self._done = (terminated | truncated) if not same_step else np.zeros(n_env, np.bool_)
        return np.stack(obs), reward, terminated, truncated, info

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()


def _check_actions(actions: Any, n_env: int) -> list[list[float]]:
    """The actions as rows of Python floats clipped to [-1, 1]; ``ValueError`` on a wrong shape,
    a non-numeric array or a NaN or infinity (naming the team and the index)."""
    try:
        a = np.asarray(actions, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"actions must be numeric, got {type(actions).__name__}") from None
    if a.shape != (n_env, N_ACTIONS):
        raise ValueError(f"actions have shape {a.shape}, expected {(n_env, N_ACTIONS)}")
    if not np.isfinite(a).all():
        j, i = map(int, np.argwhere(~np.isfinite(a))[0])
        raise ValueError(f"actions[{j}, {i}] is {a[j, i]}: actions must be finite")
    return np.clip(a, -1.0, 1.0).tolist()


def _infos(success: np.ndarray, code: np.ndarray) -> dict[str, Any]:
    mask = np.ones(len(success), np.bool_)
    return {"is_success": success, "_is_success": mask, "failure_code": code,
            "_failure_code": mask}  # fmt: skip


def _finals(
    final_obs: list[np.ndarray], teams: list[int], success: np.ndarray, code: np.ndarray, n: int
) -> Mapping[str, Any]:
    """``final_obs`` and ``final_info`` of the teams that ended this step (same-step mode)."""
    mask = np.zeros(n, np.bool_)
    mask[teams] = True
    obs = np.empty(n, dtype=object)
    for o, j in zip(final_obs, teams):
        obs[j] = o
    final = {"is_success": np.where(mask, success, False), "_is_success": mask,
             "failure_code": np.where(mask, code, 0), "_failure_code": mask}  # fmt: skip
    return {"final_obs": obs, "_final_obs": mask, "final_info": final, "_final_info": mask}
