"""``--vec-env batched``: SB3's ``VecEnv`` over the native batched env (``ppo`` route; the
multi-agent routes' is :mod:`train.teambatch`).

:class:`BatchedVecEnv` steps ``n`` team copies through one
:class:`cliffbot_env.envs.vector.CliffDescentVectorEnv` (their physics in one kernel call) in
Gymnasium's same-step autoreset mode, which is SB3's: a finished team is reset in the same
step and its last observation is ``info["terminal_observation"]``, with
``info["TimeLimit.truncated"]``. Seeds follow SB3's ``VecEnv.seed`` (``seed + i`` for copy
``i``), so copy ``i`` runs the episodes of ``DummyVecEnv``'s copy ``i``. ``VecMonitor`` adds
the episode statistics that ``Monitor`` adds to each env of the other VecEnvs.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env import VecEnv, VecMonitor
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices

from cliffbot_env.envs.vector import CliffDescentVectorEnv
from train.config import ConfigError


class BatchedVecEnv(VecEnv):
    """SB3 ``VecEnv`` of ``n`` teams stepped by one ``CliffDescentVectorEnv``."""

    def __init__(self, n_envs: int, max_episode_steps: int, **env_kwargs: Any) -> None:
        self.venv = CliffDescentVectorEnv(
            n_envs,
            max_episode_steps=max_episode_steps,
            autoreset_mode=AutoresetMode.SAME_STEP,
            full_info=False,  # success and failure code: what training reads
            **env_kwargs,
        )
        self._actions: np.ndarray | None = None
        super().__init__(n_envs, self.venv.single_observation_space, self.venv.single_action_space)

    def reset(self) -> np.ndarray:
        """Reset every copy with the seeds of :meth:`seed` (then unseeded, as SB3 does)."""
        obs, info = self.venv.reset(seed=list(self._seeds))
        self.reset_infos = [{"is_success": bool(s)} for s in info["is_success"]]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Keep the actions for :meth:`step_wait`."""
        self._actions = np.asarray(actions)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Step every copy; finished copies come back reset (SB3's autoreset)."""
        obs, reward, terminated, truncated, info = self.venv.step(self._actions)
        dones = terminated | truncated
        infos: list[dict[str, Any]] = []
        final = info.get("_final_obs")
        for j in range(self.num_envs):
            d: dict[str, Any] = {
                "is_success": bool(info["is_success"][j]),
                "TimeLimit.truncated": bool(truncated[j] and not terminated[j]),
            }
            if final is not None and final[j]:
                d["terminal_observation"] = info["final_obs"][j]
            infos.append(d)
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def _teams(self, indices: VecEnvIndices) -> Sequence[int]:
        return list(self._get_indices(indices))

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self.venv.envs[i], attr_name) for i in self._teams(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for i in self._teams(indices):
            setattr(self.venv.envs[i], attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **kwargs: Any
    ) -> list[Any]:
        """``get_rng_state`` / ``set_rng_state`` (the checkpoints' generator access, as
        ``RngAccess`` gives the other VecEnvs), else the team env's own method."""
        out = []
        for i in self._teams(indices):
            env = self.venv.envs[i]
            if method_name == "get_rng_state":
                out.append(copy.deepcopy(env.np_random.bit_generator.state))
            elif method_name == "set_rng_state":
                env.np_random.bit_generator.state = method_args[0]
                out.append(None)
            else:
                out.append(getattr(env, method_name)(*method_args, **kwargs))
        return out

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._teams(indices)]


def make_batched(n_envs: int, route: str, kwargs: dict[str, Any], limit: int) -> VecEnv:
    """The ``--vec-env batched`` VecEnv: :class:`BatchedVecEnv` under ``VecMonitor``."""
    if route != "ppo":  # the multi-agent routes: train/teambatch.py
        raise ConfigError(
            f"--vec-env batched steps the plain Gymnasium env for the ppo route and the "
            f"PettingZoo teams for the multi-agent routes, not {route}"
        )
    kwargs = {k: v for k, v in kwargs.items() if k != "radio"}  # as make_single drops it
    return VecMonitor(BatchedVecEnv(n_envs, limit, **kwargs))
