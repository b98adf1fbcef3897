"""``CliffDescent-v0``: one policy commands the whole cliff-descent team."""

from __future__ import annotations

import copy
import dataclasses
import math
import os
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from cliffbot_env.envs.actions import command_checked, command_rows
from cliffbot_env.layout import N_ACTIONS
from cliffbot_env.randomize import sample
from cliffbot_env.scenario import Scenario, make_scenario, scenario_from_dict
from cliffbot_env.sensors import SensorSuite, sensor_bounds, workspace_reach
from cliffbot_env.sim import Sim
from cliffbot_env.task import Task, check_info_format, tensor_info
from cliffbot_env.task_rows import OBSERVED

if TYPE_CHECKING:
    from cliffbot_env.render import Renderer


def resolve_scenario(scenario: Any, overrides: Mapping[str, Any]) -> Scenario:
    """The scenario from ``scenario`` (preset name, dict, dataclass, YAML path) and overrides."""
    base = make_scenario(scenario)
    return scenario_from_dict(dict(overrides), base=base) if overrides else base


_STEPPING = np.ones(1, np.int64)  # the single env's batch of one steps (command_rows)
_SHAPE = (N_ACTIONS,)
_COMPILED = (np.dtype(np.float32), np.dtype(np.float64))  # native floats: command_checked


def check_action(action: Any, shape: tuple[int, ...], who: str = "action") -> list[float]:
    """The action as a list of floats clipped to [-1, 1].

    NaN or infinity raise ``ValueError`` naming the index; a wrong shape raises with the
    expected shape, anything not numeric (strings, objects) says so. Finite values outside
    [-1, 1] are clipped.
    """
    try:
        a = action if isinstance(action, np.ndarray) else np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{who} must be numeric, got {type(action).__name__}") from None
    if a.dtype.kind not in "fiub":
        raise ValueError(f"{who} must be numeric, got an array of {a.dtype}")
    if a.shape != shape:
        raise ValueError(f"{who} has shape {a.shape}, expected {shape}")
    values = a.tolist()
    for i, v in enumerate(values):
        if not -1.0 <= v <= 1.0:  # rare: NaN, infinity or out of range
            if not math.isfinite(v):
                raise ValueError(f"{who}[{i}] is {v}: actions must be finite")
            values[i] = 1.0 if v > 1.0 else -1.0
    return values


class EpisodePickle(EzPickle):
    """``EzPickle`` that carries a running episode too: a pickled or deep-copied env rebuilds
    from its constructor arguments, then continues from ``get_state()`` (both envs use it)."""

    def __getstate__(self) -> dict[str, Any]:
        d = EzPickle.__getstate__(self)
        if getattr(self, "sim", None) is not None:
            d["episode"] = self.get_state()  # type: ignore[attr-defined]
        return d

    def __setstate__(self, d: dict[str, Any]) -> None:
        d = dict(d)
        episode = d.pop("episode", None)
        EzPickle.__setstate__(self, d)
        if episode is not None:
            self.set_state(episode)  # type: ignore[attr-defined]


class CliffDescentEnv(gym.Env, EpisodePickle):
    """
    ## Description
    Two anchor robots on the plateau above a cliff lower a rappeller robot down the face on two
    winch-driven tethers (Mumm et al., "Planetary Cliff Descent Using Cooperative Robots",
    Autonomous Robots 2004). One policy commands the whole team: the rappeller's drive, both
    winches and both anchors, and must bring the rappeller to each waypoint in turn while
    keeping the tethers taut, out of singularities and free of rocks. The physics is a pymunk
    simulation of the unrolled cliff plane (``cliffbot_env.sim``; docs/physics.md lists the
    paper's misprints and the corrected forms used).

    ## Action Space
    ``Box(-1, 1, (8,), float32)``, rescaled inside the env. Finite values outside [-1, 1] are
    clipped; NaN or infinity raise ``ValueError`` naming the index.

    | index | meaning                                | unit | range (at +-1)               |
    |-------|----------------------------------------|------|------------------------------|
    | 0, 1  | rappeller desired velocity (x, y)      | m/s  | +-``rappeller.max_speed``    |
    | 2, 3  | left / right winch speed (+ pays out)  | m/s  | +-``tether.winch_speed``     |
    | 4, 5  | left anchor desired velocity (x, y)    | m/s  | +-``anchor.max_speed``       |
    | 6, 7  | right anchor desired velocity (x, y)   | m/s  | +-``anchor.max_speed``       |

    The drive vector's norm is limited to the top speed; its direction is the steering target
    (steering is rate limited, and the wheels drive at the commanded speed times the cosine of
    the steering error). Fixed-winch scenarios (the lab) ignore indices 4-7.

    ## Observation Space
    ``Box(low, high, (25,), float32)`` with finite bounds; values are clipped into them. Indices
    0-21 are the sensors of ``cliffbot_env.sensors`` (noisy, as the scenario's noise models
    say), 22-24 the task:

    | index | meaning                                               | unit |
    |-------|-------------------------------------------------------|------|
    | 0-3   | left tether phi, beta at the anchor; phi, beta at the rappeller | rad |
    | 4-6   | left paid-out length, winch speed, load-cell tension  | m, m/s, N |
    | 7-13  | the same for the right tether                         |      |
    | 14    | wheel-encoder rim speed                               | m/s  |
    | 15-16 | cos, sin of the steering angle                        | -    |
    | 17    | inclinometer slope                                    | rad  |
    | 18-21 | left anchor x, y; right anchor x, y                   | m    |
    | 22-23 | current waypoint x, y                                 | m    |
    | 24    | time left, fraction of the episode budget             | -    |

    Ground truth (position, velocity, true tensions, ...) is in ``info``, never in the
    observation.

    ## Rewards
    The sum of the terms of ``cliffbot_env.task`` (progress, reach, tension, slack,
    anchor_slip, time, failure), each reported in ``info["reward_terms"]``.

    ## Starting State
    The scenario's start, at rest, with both tethers paid out to hold it in static
    equilibrium. The ``default`` scenario draws slope (45-70 deg), anchor spacing (3-5 m),
    start, 1-3 waypoints and traction on every reset from ``self.np_random``; a randomised
    scenario can also draw rocks, bumps, slope breaks, the team's masses, traction and motor
    force, gravity and the sensors' bias, noise and dropout (``Randomization``; the shipped
    families of ``cliffbot_env.families``, docs/families.md). Every drawn value is in
    ``env.unwrapped.scenario_dict()`` after reset.

    ## Episode End
    Terminated on success (every waypoint reached, ``info["is_success"]``) or failure
    (``info["failure_reason"]``: ``tether_broken``, ``anchor_fell``, ``left_workspace``,
    ``unsafe_region``). Truncated when the scenario's ``time_limit_s`` runs out: each id is
    registered with ``max_episode_steps`` equal to it (600 steps = 60 s for v0), so
    ``TimeLimit`` and the env agree, and the raw env truncates too. The observation's time left
    counts down the same budget. A smaller ``max_episode_steps`` truncates earlier; to lengthen
    episodes raise the budget itself: ``gym.make(id, time_limit_s=90, max_episode_steps=900)``.

    ## Arguments
    ``gym.make("CliffDescent-v0", scenario="default", render_mode=None, **overrides)``:
    ``scenario`` is a preset name (``cliffbot_env.presets``), a dict, a ``Scenario`` or a YAML
    path; ``overrides`` are scenario fields (e.g. ``gravity="mars"``,
    ``rappeller={"mass": 20}``). ``render_mode``: ``"human"`` or ``"rgb_array"``.
    ``info_format``: ``"dict"`` (the default, as above) or ``"tensor"``: only numpy scalars
    and fixed-shape ``float64`` arrays, the same keys at reset and step (``reward/<term>`` for each
    term, ``failure_code`` for ``failure_reason``: 0 none, 1 ``tether_broken``, 2
    ``anchor_fell``, 3 ``left_workspace``, 4 ``unsafe_region``, 5 ``unstable``;
    ``cliffbot_env.task.FAILURE_REASONS``), for TorchRL and vector envs. It changes the info
    only, never the trajectory.

    ## Snapshots
    ``env.unwrapped.get_state()`` returns a picklable snapshot of the running episode
    (simulation, task with its step counter, sensors with their pre-drawn noise, ``np_random``);
    ``set_state(state)`` continues that episode bit-identically, in this env or another made
    with the same arguments. ``copy.deepcopy(env)`` and ``pickle`` of a running env carry the
    episode the same way (before the first reset they carry the constructor arguments only).

    ## Version History
    - v0: initial release (cliffbot 0.1.0). Before the release, the physics round changed
      trajectories (friction ellipse, wheel brake, winch pull and drum limits, snatch substeps,
      anchor-end wrapping, signed load cells; success excludes failure): see the CHANGELOG.
      Added ``info_format="tensor"`` (infos TorchRL and vector envs can stack); the default
      ``"dict"`` info is unchanged. Added a native batched vector env (``gym.make_vec(id,
      num_envs=N)`` now builds it, ``cliffbot_env.envs.vector``); the substeps are compiled
      (docs/speed.md): trajectories unchanged, the anchors' slip agrees to 1e-9. ``scenario``
      also takes a family name (``scenario="train"``, :mod:`cliffbot_env.families`). Lengths
      are ``sqrt(x * x + y * y)`` where ``math.hypot`` and ``math.dist`` were (one function
      for the Python and the compiled code, docs/speed.md): the recorded episodes agree to
      1e-9 with the ones before, but a few long contact-rich episodes diverge (16 of the
      study's 3,960 benchmark episodes beyond 1e-9 m in final error, one changed outcome).
      The step counter and budget moved into the task's row (the snapshot's ``steps`` and
      ``budget`` keys are gone; trajectories unchanged). The slope profile moved into the
      kernel's parameter row, read by the compiled step: a scenario's ``slope`` holds at most
      31 segments (``ScenarioError`` beyond); trajectories unchanged; snapshots taken before
      do not restore. The observation reads the task's values from its row
      (``task_values()`` removed; ``env.task.rows`` at ``task_rows.OBSERVED``); a NumPy float
      action is checked in compiled code; trajectories and error messages unchanged.
      Snapshots of a face with rocks taken before this change do not restore (the sim keeps
      its rock boxes and the step's start as arrays now).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}
    action_space: spaces.Box
    observation_space: spaces.Box

    def __init__(
        self,
        scenario: str | Mapping[str, Any] | Scenario | os.PathLike | None = "default",
        render_mode: str | None = None,
        *,
        info_format: str = "dict",
        **overrides: Any,
    ) -> None:
        EzPickle.__init__(self, scenario, render_mode, info_format=info_format, **overrides)
        self.info_format = check_info_format(info_format)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode={render_mode!r} is not one of {self.metadata['render_modes']}"
            )
        self.base_scenario = resolve_scenario(scenario, overrides)
        self.render_mode = render_mode
        s = self.base_scenario
        self.action_space = spaces.Box(-1.0, 1.0, (N_ACTIONS,), np.float32)
        lo, hi = sensor_bounds(s)
        reach = workspace_reach(s)
        self._bounds = (np.append(lo, [-reach, -reach, 0.0]), np.append(hi, [reach, reach, 1.0]))
        self.observation_space = spaces.Box(
            self._bounds[0].astype(np.float32), self._bounds[1].astype(np.float32)
        )
        self._renderer: Renderer | None = None
        self.sim: Sim | None = None
        #: ``[True]`` once :meth:`reset` or :meth:`set_state` has replaced the episode's sim,
        #: task and sensors; a batch holding their rows shares one such list among its teams
        #: and clears it when it has bound the new ones (:class:`CliffDescentVectorEnv`)
        self.replaced = [True]

    # ------------------------------------------------------------------ API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.scenario = sample(self.base_scenario, self.np_random)
        self.sim = Sim(self.scenario)
        self.task = Task(self.scenario, self.sim)
        self.sensors = SensorSuite(self.scenario, self._bounds)
        self.replaced[0] = True
        obs = self._observe()
        if self.render_mode == "human":
            self.render()
        return obs, self._info(0.0, {})

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self.sim is None:
            raise RuntimeError("call reset() before step()")
        sim = self.sim
        if type(action) is np.ndarray and action.shape == _SHAPE and action.dtype in _COMPILED:
            bad = command_checked(sim.rows[1], action)  # checked and written in one call
            if bad >= 0:
                raise ValueError(f"action[{bad}] is {float(action[bad])}: actions must be finite")
        else:  # lists, ints, wrong shapes: checked in Python (one clear line for each)
            a = np.array((check_action(action, _SHAPE),), np.float64)
            command_rows(sim.rows[1], _STEPPING, a)  # its physical commands (the batch of one)
        sim.step_commanded()
        return self.after_physics()

    def after_physics(
        self, with_info: bool = True
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """The rest of :meth:`step` once the simulation has stepped (the batched env steps the
        physics of many teams at once, then calls this for each; ``with_info=False``: an empty
        info, which it builds itself)."""
        reward, terms, terminated, truncated = self.score()
        obs = self._observe()
        if self.render_mode == "human":
            self.render()
        info = self._info(reward, terms) if with_info else {}
        return obs, reward, terminated, truncated, info

    def score(self) -> tuple[float, dict[str, float], bool, bool]:
        """The task's part of :meth:`after_physics`: the step's reward, its terms and the end
        flags (:meth:`Task.update`, then :meth:`scored`)."""
        reward, terms = self.task.update()
        return reward, terms, *self.scored()

    def scored(self) -> tuple[bool, bool]:
        """The end flags of the step just scored (:meth:`Task.ends`: the batched env reads
        every team's from the task rows at once)."""
        return self.task.ends()

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode to make()")
            return None
        if self.sim is None:
            raise RuntimeError("call reset() before render()")
        if self._renderer is None:
            from cliffbot_env.render import Renderer

            self._renderer = Renderer(self.base_scenario, self.render_mode, self.metadata)
        return self._renderer.render(self.sim, self.task)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ------------------------------------------------------------------ snapshots
    def get_state(self) -> dict[str, Any]:
        """A deep copy of the running episode; :meth:`set_state` continues it bit-identically."""
        if self.sim is None:
            raise RuntimeError("call reset() before get_state()")
        return copy.deepcopy(
            {
                "env": "CliffDescent-v0",
                "base_scenario": self.base_scenario,
                "scenario": self.scenario,
                "sim": self.sim,
                "task": self.task,
                "sensors": self.sensors,
                "np_random": self.np_random,
            }
        )

    def set_state(self, state: Mapping[str, Any]) -> None:
        """Continue the episode of a :meth:`get_state` snapshot (taken by an env of the same
        scenario); the snapshot itself is not changed and can be restored again."""
        if not isinstance(state, Mapping) or state.get("env") != "CliffDescent-v0":
            raise ValueError("set_state needs a snapshot from CliffDescentEnv.get_state()")
        if state["base_scenario"] != self.base_scenario:
            raise ValueError("the snapshot was taken in an env with another scenario")
        s = copy.deepcopy(dict(state))
        self.scenario, self.sim, self.task = s["scenario"], s["sim"], s["task"]
        self.sensors, self._np_random = s["sensors"], s["np_random"]
        self.replaced[0] = True

    # ------------------------------------------------------------------ helpers
    def _observe(self) -> np.ndarray:
        assert self.sim is not None  # after reset()
        return self.sensors.observe(self.sim, self.np_random, self.task.rows, OBSERVED)

    def _info(self, reward: float, terms: dict[str, float]) -> dict[str, Any]:
        if self.info_format == "tensor":
            return tensor_info(self.task.metrics(), terms, self.task.success, self.task.failure)
        info = self.task.metrics()
        info["reward_terms"] = terms
        info["is_success"] = self.task.success
        info["failure_reason"] = self.task.failure
        return info

    def scenario_dict(self) -> dict[str, Any]:
        """The concrete scenario of the current episode as plain data."""
        return dataclasses.asdict(self.scenario)
