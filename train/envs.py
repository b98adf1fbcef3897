"""Building the training and evaluation environments of each route.

``ppo`` trains on the Gymnasium env (``gym.make("cliffbot_env:<id>")``, the id form that
survives SB3's forkserver ``SubprocVecEnv``); the multi-agent routes train on the PettingZoo env
``cliffbot_env.cliff_descent_v0.parallel_env`` through :mod:`train.adapter`. For an env id the
PettingZoo env gets the id's scenario and the same step limit as ``max_cycles``, so both forms
run the same episodes. The step limit is the scenario's ``time_limit_s`` at 10 Hz (so
``--scenario field_cliff`` gets its 400 s), or ``max_episode_steps`` from ``--env-kwargs``.
"""

from __future__ import annotations

import functools
import multiprocessing
import signal
import time
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecEnvWrapper

import cliffbot_env
from train.adapter import RngAccess, RowLayout, RowsVecEnv, TeamRowsEnv
from train.config import MULTI_AGENT, ConfigError, suggest

ENV_IDS = tuple(cliffbot_env.VARIANTS)


@dataclass(frozen=True)
class EnvSpec:
    """Everything needed to build one env of a route (picklable for subprocesses)."""

    route: str
    env_id: str
    scenario: str | None = None  # None: the env id's own
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    indicator: str = "type"
    frame_stack: int = 1  # the last k observations (train/memory.py)
    residual_actions: tuple[str, ...] | None = None  # what the correction changes (None: all)
    residual_context: bool = False  # the correction also sees the controller's view
    residual_goal: float = 0.0  # > 0: the learner moves the controller's waypoint (m an axis)

    @property
    def multi_agent(self) -> bool:
        """Whether the route trains on the PettingZoo env."""
        return self.route in MULTI_AGENT

    @property
    def with_state(self) -> bool:
        """Whether rows carry ``state()`` (MAPPO's centralised critic)."""
        return self.route == "mappo"

    @property
    def scenario_name(self) -> str:
        """The scenario: ``--scenario`` or the env id's preset."""
        return self.scenario or cliffbot_env.VARIANTS[self.env_id][0]

    @property
    def rows_per_team(self) -> int:
        """Agent rows per team step (SB3 counts these as its timesteps)."""
        return 3 if self.multi_agent else 1


def check_env_id(env_id: str) -> str:
    """``env_id`` if it is a cliffbot env id; otherwise ConfigError with "did you mean"."""
    if env_id.startswith("cliffbot_env:"):
        env_id = env_id.split(":", 1)[1]
    if env_id not in cliffbot_env.VARIANTS:
        raise ConfigError(
            f"--env: unknown env id {env_id!r}{suggest(env_id, ENV_IDS)}; "
            f"known: {', '.join(ENV_IDS)}"
        )
    return env_id


STEP_LIMIT_KEYS = ("max_episode_steps", "max_cycles")
NOT_SCENARIO = ("scenario", "render_mode", "radio")  # env arguments that are not overrides


def _scenario_kwargs(spec: EnvSpec) -> tuple[dict[str, Any], int]:
    """The env's keyword arguments and its step limit: ``max_episode_steps`` or ``max_cycles``
    in ``env_kwargs`` (either name for either form), else the scenario's ``time_limit_s`` at
    10 Hz (for an env id with its own scenario: the id's ``max_episode_steps``)."""
    kwargs = dict(spec.env_kwargs)
    limit = None
    for key in STEP_LIMIT_KEYS:
        if key in kwargs:
            limit = kwargs.pop(key)
            if isinstance(limit, bool) or not isinstance(limit, int) or limit < 1:
                raise ConfigError(f"--env-kwargs: {key} must be a positive integer, got {limit!r}")
    if spec.scenario is not None:
        kwargs["scenario"] = spec.scenario
    if limit is None:  # the scenario's own budget, as cliffbot_env.make_env does
        scenario = base_scenario(spec)
        limit = scenario.max_steps
        # the env gets the resolved scenario: it is resolved once, here
        kwargs = {k: v for k, v in kwargs.items() if k in NOT_SCENARIO}
        kwargs["scenario"] = scenario
    return kwargs, limit


def base_scenario(spec: EnvSpec) -> Any:
    """The resolved scenario the envs of ``spec`` draw their episodes from."""
    from cliffbot_env.envs.cliff_descent import resolve_scenario

    skip = NOT_SCENARIO + STEP_LIMIT_KEYS
    overrides = {k: v for k, v in spec.env_kwargs.items() if k not in skip}
    return resolve_scenario(spec.scenario_name, overrides)


def make_single(spec: EnvSpec, render_mode: str | None = None) -> gym.Env:
    """The Gymnasium env of ``spec`` (with its TimeLimit), RNG access added.

    PettingZoo-only arguments (``radio``) are dropped: the single-agent env is the team with
    a perfect radio (how the behavior controller's reference level is measured).
    """
    kwargs, limit = _scenario_kwargs(spec)
    kwargs.pop("radio", None)
    if render_mode is not None:
        kwargs["render_mode"] = render_mode
    env = gym.make(f"cliffbot_env:{spec.env_id}", max_episode_steps=limit, **kwargs)
    return RngAccess(env)


def parallel_kwargs(spec: EnvSpec) -> dict[str, Any]:
    """The PettingZoo env's keyword arguments for ``spec`` (``max_cycles`` from the env id)."""
    kwargs, limit = _scenario_kwargs(spec)
    kwargs.setdefault("scenario", cliffbot_env.VARIANTS[spec.env_id][0])
    kwargs["max_cycles"] = limit
    return kwargs


def make_parallel(spec: EnvSpec, render_mode: str | None = None) -> Any:
    """The PettingZoo ``ParallelEnv`` of ``spec`` (``max_cycles`` from the env id)."""
    from cliffbot_env import cliff_descent_v0

    kwargs = parallel_kwargs(spec)
    if render_mode is not None:
        kwargs["render_mode"] = render_mode
    return cliff_descent_v0.parallel_env(**kwargs)


def make_team(spec: EnvSpec, render_mode: str | None = None) -> TeamRowsEnv:
    """The PettingZoo env of ``spec`` as a :class:`TeamRowsEnv` (for ``residual-roles``, the
    per-robot residual view of it)."""
    par = make_parallel(spec, render_mode)
    if spec.route == "residual-roles":
        from train.residual import ResidualTeamEnv

        par = ResidualTeamEnv(par)
    return TeamRowsEnv(par, spec.indicator, spec.with_state)


def make_learner(spec: EnvSpec) -> gym.Env:
    """The env as the route's learner sees it: agent rows (multi-agent routes), the residual
    view (observation + controller action in, correction out) or the plain team env."""
    if spec.multi_agent:
        return make_team(spec)
    if spec.route == "residual":
        from train.residual import ResidualEnv

        return ResidualEnv(
            make_single(spec),
            actions=spec.residual_actions,
            context=spec.residual_context,
            goal=spec.residual_goal,
        )
    if spec.frame_stack > 1:
        from train.memory import FrameStack

        return FrameStack(make_single(spec), spec.frame_stack)
    return make_single(spec)


def make_env(spec: EnvSpec) -> gym.Env:
    """One training env: the route's env wrapped in SB3's ``Monitor`` (team episodes).

    In a ``SubprocVecEnv`` worker, Ctrl-C is ignored: the main process catches it, saves a
    checkpoint (which needs the workers alive) and closes them.
    """
    if multiprocessing.parent_process() is not None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    return Monitor(make_learner(spec))


class LeanDummyVecEnv(DummyVecEnv):
    """``DummyVecEnv`` without its per-step deep copies (for flat Box observations).

    SB3's ``DummyVecEnv.step_wait`` deep-copies the observation buffer and every info dict
    each step: about 17 us of the ~80 us a cliffbot step costs there. Our envs return fresh
    observation arrays and fresh info dicts every step, so nothing needs copying; the
    semantics (autoreset, ``terminal_observation``, ``TimeLimit.truncated``) are SB3's.
    """

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Step every env, autoreset finished ones; no copies."""
        obs_buf = np.empty_like(self.buf_obs[None])
        rewards = np.empty(self.num_envs, np.float32)
        dones = np.empty(self.num_envs, bool)
        infos = []
        for i, env in enumerate(self.envs):
            obs, reward, terminated, truncated, info = env.step(self.actions[i])
            done = terminated or truncated
            info["TimeLimit.truncated"] = truncated and not terminated
            if done:
                info["terminal_observation"] = obs
                obs, self.reset_infos[i] = env.reset()
            obs_buf[i], rewards[i], dones[i] = obs, reward, done
            infos.append(info)
        self.buf_obs[None][:] = obs_buf
        return obs_buf, rewards, dones, infos


def make_vec_env(spec: EnvSpec, n_envs: int, vec_env: str = "dummy") -> VecEnv:
    """``n_envs`` team copies as the VecEnv PPO trains on (agent rows for multi-agent)."""
    if vec_env == "batched":  # the native batched envs (train/batched.py, train/teambatch.py)
        if spec.frame_stack > 1:
            raise ConfigError("--vec-env batched steps the plain env: no frame_stack")
        if spec.multi_agent:
            from train.teambatch import make_team_batched

            return make_team_batched(spec, n_envs)
        from train.batched import make_batched

        return make_batched(n_envs, spec.route, *_scenario_kwargs(spec))
    fns = [functools.partial(make_env, spec) for _ in range(n_envs)]
    if vec_env == "subproc":
        venv: VecEnv = SubprocVecEnv(fns)
    elif vec_env == "dummy":
        venv = LeanDummyVecEnv(fns)
    else:
        raise ConfigError(f"--vec-env must be dummy, subproc or batched, got {vec_env!r}")
    if spec.multi_agent:
        layout = venv.get_attr("layout", [0])[0]
        return RowsVecEnv(venv, layout)
    return venv


def layout_of(spec: EnvSpec) -> RowLayout | None:
    """The row layout of a multi-agent spec (``None`` for ``ppo``)."""
    if not spec.multi_agent:
        return None
    env = make_team(spec)
    try:
        return env.layout
    finally:
        env.close()


def check_spec(spec: EnvSpec) -> None:
    """Build one env and reset it once: bad scenarios and kwargs fail here, in one line."""
    env = make_team(spec) if spec.multi_agent else make_single(spec)
    try:
        env.reset(seed=0)
    finally:
        env.close()


class TimedVecEnv(VecEnvWrapper):
    """Measures the wall time spent inside the environments (step and reset)."""

    def __init__(self, venv: VecEnv) -> None:
        super().__init__(venv)
        self.env_time = 0.0

    def reset(self) -> Any:
        """Reset, timed."""
        t = time.perf_counter()
        obs = self.venv.reset()
        self.env_time += time.perf_counter() - t
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Send actions, timed."""
        t = time.perf_counter()
        self.venv.step_async(actions)
        self.env_time += time.perf_counter() - t

    def step_wait(self) -> Any:
        """Wait for the step, timed."""
        t = time.perf_counter()
        out = self.venv.step_wait()
        self.env_time += time.perf_counter() - t
        return out
