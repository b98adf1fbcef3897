"""The cliff-descent team as three PettingZoo agents over the ``CliffDescent-v0`` simulation."""

from __future__ import annotations

import copy
import dataclasses
import math
import os
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle
from pettingzoo import ParallelEnv
from pettingzoo.utils.wrappers import BaseWrapper

from cliffbot_env.envs.cliff_descent import CliffDescentEnv, EpisodePickle, check_action
from cliffbot_env.layout import (
    AGENT_ACTION_COLS,
    AGENT_ACTIONS,
    AGENT_SENSOR_COLS,
    AGENTS,
    N_ACTIONS,
    N_SENSORS,
    N_TASK,
    OBS,
    TASK_NAMES,
    joint_action_map,
    observation_names,
)
from cliffbot_env.radio import Radio, RadioConfig
from cliffbot_env.scenario import Scenario
from cliffbot_env.sensors import true_readings
from cliffbot_env.sim import CONTROL_DT, Sim

__all__ = ["ActionCheckWrapper", "CliffDescentTeamEnv", "observation_names"]

_N_CORE = N_SENSORS + N_TASK  # length of the single env's observation
_TASK_COLS = [OBS[name] for name in TASK_NAMES]


class CliffDescentTeamEnv(ParallelEnv, EpisodePickle):
    """
    ## Description
    The cliff-descent team of ``CliffDescent-v0`` (Mumm et al., "Planetary Cliff Descent Using
    Cooperative Robots", Autonomous Robots 2004) as three cooperating agents, one per robot: two
    anchors on the plateau, each with its winch and tether, and the rappeller on the cliff face.
    Each robot reads its own sensors and knows the rest of the team's state only from what it
    received over the radio (section 4.1, *Communicate*; :mod:`cliffbot_env.radio`). The same
    simulation, scenarios, sensor noise, reward and episode end as ``CliffDescent-v0``: the env
    drives one :class:`~cliffbot_env.envs.cliff_descent.CliffDescentEnv` and splits its joint
    action and observation by robot. For the same scenario, seed and actions the trajectories,
    rewards and end conditions are bit-identical to ``CliffDescent-v0`` fed the concatenated
    joint action (tested over whole episodes).

    ## Agents
    ``possible_agents = ["anchor_0", "anchor_1", "rappeller_0"]``: the left anchor (winch at
    ``y = 0``), the right anchor (``y = w``) and the rappeller. All three act at once; the physics
    steps once per cycle (0.1 s), after all three actions. The team ends an episode together:
    nobody is removed before the end, and after it ``agents`` is empty.

    ## Action Space
    ``Box(-1, 1, float32)`` per agent, rescaled inside the env as in ``CliffDescent-v0``. Finite
    values outside [-1, 1] are clipped; the joint action is their concatenation re-ordered into
    ``CliffDescent-v0``'s order (``ACTION_NAMES``).

    | agent       | index | meaning                             | unit | range at +-1              |
    |-------------|-------|-------------------------------------|------|---------------------------|
    | anchor_0    | 0     | left winch speed (+ pays out)       | m/s  | +-``tether.winch_speed``  |
    | anchor_0    | 1, 2  | left anchor desired velocity (x, y) | m/s  | +-``anchor.max_speed``    |
    | anchor_1    | 0     | right winch speed (+ pays out)      | m/s  | +-``tether.winch_speed``  |
    | anchor_1    | 1, 2  | right anchor velocity (x, y)        | m/s  | +-``anchor.max_speed``    |
    | rappeller_0 | 0, 1  | rappeller desired velocity (x, y)   | m/s  | +-``rappeller.max_speed`` |

    In ``CliffDescent-v0``'s joint action these are indices 2, 4, 5 (anchor_0), 3, 6, 7
    (anchor_1) and 0, 1 (rappeller_0).

    Fixed-winch scenarios (the lab) ignore the anchors' velocity entries.

    ## Observation Space
    ``Box(low, high, (27,), float32)`` per agent, finite bounds, values clipped into them. Each
    observation is: the robot's own sensors (noisy, as the scenario says; drawn exactly as
    ``CliffDescent-v0`` draws them, one call on the full sensor vector per cycle), the task, the
    other two robots' own-sensor vectors as last received over the radio (in ``possible_agents``
    order), and the age of the last message received from each. ``reach = |anchor_x| + length +
    width + 2 margin``; bounds as in ``cliffbot_env.sensors.sensor_bounds``.

    anchor_0 (anchor_1 is the same with the right tether, its own position, and anchor_0 in
    place of anchor_1 in the team block):

    | index | meaning                                               | unit | range               |
    |-------|-------------------------------------------------------|------|---------------------|
    | 0, 1  | own tether's phi, beta at the anchor gimbal           | rad  | +-pi, +-pi/2        |
    | 2     | paid-out tether length (winch encoder)                | m    | 0 .. max_length     |
    | 3     | winch speed (+ pays out)                              | m/s  | +-2 winch_speed     |
    | 4     | tension (load cell, mean over the cycle)              | N    | 0 .. 2 breaking_force|
    | 5, 6  | own position x, y                                     | m    | +-reach             |
    | 7, 8  | current waypoint x, y                                 | m    | +-reach             |
    | 9     | time left, fraction of the episode budget             | -    | 0 .. 1              |
    | 10-16 | anchor_1's own sensors (its indices 0-6), as received |      | as anchor_1's       |
    | 17-24 | rappeller_0's own sensors (its 0-7), as received      |      | as rappeller_0's    |
    | 25    | age of the last message from anchor_1                 | s    | 0 .. age_max_s      |
    | 26    | age of the last message from rappeller_0              | s    | 0 .. age_max_s      |

    rappeller_0:

    | index | meaning                                               | unit | range               |
    |-------|-------------------------------------------------------|------|---------------------|
    | 0, 1  | left tether's phi, beta at the rappeller gimbal       | rad  | +-pi, +-pi/2        |
    | 2, 3  | right tether's phi, beta at the rappeller gimbal      | rad  | +-pi, +-pi/2        |
    | 4     | wheel-encoder rim speed                               | m/s  | +-(4 max_speed + 1) |
    | 5, 6  | cos, sin of the steering angle                        | -    | +-1.5               |
    | 7     | inclinometer slope                                    | rad  | -0.1 .. pi/2        |
    | 8, 9  | current waypoint x, y                                 | m    | +-reach             |
    | 10    | time left, fraction of the episode budget             | -    | 0 .. 1              |
    | 11-17 | anchor_0's own sensors (its indices 0-6), as received |      | as anchor_0's       |
    | 18-24 | anchor_1's own sensors (its indices 0-6), as received |      | as anchor_1's       |
    | 25    | age of the last message from anchor_0                 | s    | 0 .. age_max_s      |
    | 26    | age of the last message from anchor_1                 | s    | 0 .. age_max_s      |

    ``observation_names(agent)`` lists the channels by name; :meth:`merge_observations` rebuilds
    ``CliffDescent-v0``'s 25-vector from the robots' own parts. With the default radio every
    robot receives the others' readings of the same cycle (ages 0). Ages saturate at
    ``age_max_s``, the longest episode at construction (``min(max_cycles * 0.1,
    time_limit_s)`` s).

    ## Radio
    The radio is part of the scenario (``Scenario.radio``: ``rate_hz``, ``latency_s``,
    ``dropout``; the defaults ``10.0, 0.0, 0.0`` are the paper's clean 10 Hz link), and a
    randomised scenario can draw ``latency_s`` and ``dropout`` per episode from the env's
    ``np_random`` (``randomize.radio_latency_s``, ``randomize.radio_dropout``; the values drawn
    are in ``env.core.scenario_dict()["radio"]``). The constructor's ``radio`` argument, when given,
    overrides the scenario's radio in every episode (fixed or drawn). ``radio_config`` is the
    radio of the current episode, ``radio_override`` the constructor's (``None``: the
    scenario's). The full model is in :mod:`cliffbot_env.radio`: broadcasts every
    ``round(10 / rate_hz)`` cycles, delivery ``ceil(latency_s / 0.1)`` cycles after sending,
    each sender-receiver link lost with probability ``dropout``; a lost message leaves the last
    one in place and the age says how old it is. At reset the robots exchange their first
    readings reliably (age 0), so with ``dropout=1`` the team state keeps those values for the
    whole episode. Dropouts come from the radio's own generator seeded from the reset seed, never
    from the env's ``np_random``: the sensor noise does not depend on the radio.

    ## State
    ``state()`` (``state_space``: ``Box((29,), float32)``, values clipped into it) is the full
    team state for centralised critics and it holds **ground truth**: the noise-free sensor
    values (indices 0-21, ``SENSOR_NAMES`` order, no bias, noise or dropout), the task (22-24:
    waypoint x, y, time left) and the rappeller's true position (25-26, m) and velocity
    (27-28, m/s, +-(``4 max_speed + 1 + sqrt(2 g reach)``)). Use it for critics only: a policy
    that reads it sees what no robot can measure.

    ## Rewards
    Cooperative: every agent gets the team reward of ``CliffDescent-v0`` (the same float), the
    sum of the terms of ``cliffbot_env.task`` reported in ``infos[agent]["reward_terms"]``.
    There are no per-agent terms. ``infos[agent]`` carries the same metrics as
    ``CliffDescent-v0``'s ``info`` (ground truth: position, tensions, ``is_success``,
    ``failure_reason``, ...), in either ``info_format``.

    ## Starting State
    As ``CliffDescent-v0``: the scenario's start at rest with both tethers holding it in static
    equilibrium; randomised scenarios draw from the env's ``np_random``.

    ## Episode End
    For all agents at once. Terminated on success or failure (``infos[agent]["is_success"]``,
    ``["failure_reason"]``); truncated after ``max_cycles`` cycles or when the scenario's time
    budget ``time_limit_s`` runs out (the "time left" channel reaches 0), whichever comes first,
    exactly as ``CliffDescent-v0`` under ``max_episode_steps``: ``max_cycles`` can shorten an
    episode, ``time_limit_s`` lengthens it (``max_cycles=None``: the budget alone). The time
    limit is a truncation, never a termination; a cycle that terminates is not also truncated.

    ## Bad input
    ``step`` raises ``ValueError`` naming the agent for a missing action, an action for an
    unknown agent or after the episode ended, NaN or infinity, a wrong shape or a non-numeric
    action. Nothing is silently ignored; only finite values outside [-1, 1] are clipped.

    ## Arguments
    ``CliffDescentTeamEnv(max_cycles=600, scenario="default", render_mode=None, radio=None,
    **overrides)``: ``scenario`` and ``overrides`` as for ``CliffDescent-v0`` (a preset name, a
    dict, a ``Scenario`` or a YAML path; scenario fields such as ``gravity="mars"``);
    ``radio``: ``None`` (the scenario's radio), a dict or a
    :class:`~cliffbot_env.radio.RadioConfig` (overrides the scenario's);
    ``render_mode``: ``"human"`` or ``"rgb_array"`` (the single-agent env's renderer).
    ``info_format``: ``"dict"`` or ``"tensor"``, as for ``CliffDescent-v0`` (``"tensor"`` for
    TorchRL's ``PettingZooWrapper``).
    ``env.unwrapped.get_state()`` / ``set_state(state)`` snapshot and continue the running
    episode bit-identically (the single env's snapshot, the radio with its generator, the cycle
    counter); ``copy.deepcopy`` and ``pickle`` of a running env carry the episode too.

    ## Version History
    - v0: initial release (cliffbot 0.1.0). Before the release, the physics round changed
      trajectories (friction ellipse, wheel brake, winch pull and drum limits, snatch substeps,
      anchor-end wrapping, signed load cells; success excludes failure): see the CHANGELOG.
      Added ``info_format="tensor"``; the default ``"dict"`` infos are unchanged.
      The radio became part of the scenario (``Scenario.radio``, drawn per episode with
      ``randomize.radio_latency_s`` / ``radio_dropout``); the ``radio`` argument still works
      and overrides it. With the default (clean) scenario radio every episode is unchanged.
      Lengths are ``sqrt(x * x + y * y)`` (as in ``CliffDescent-v0``, whose Version History
      says which trajectories that changes).
    """

    metadata = {
        "render_modes": ["human", "rgb_array"],
        "render_fps": 10,
        "name": "cliff_descent_v0",
        "is_parallelizable": True,
    }

    def __init__(
        self,
        max_cycles: int | None = 600,
        scenario: str | Mapping[str, Any] | Scenario | os.PathLike | None = "default",
        render_mode: str | None = None,
        radio: RadioConfig | Mapping[str, Any] | None = None,
        *,
        info_format: str = "dict",
        **overrides: Any,
    ) -> None:
        EzPickle.__init__(
            self, max_cycles, scenario, render_mode, radio, info_format=info_format, **overrides
        )
        if max_cycles is not None and (
            isinstance(max_cycles, bool) or not isinstance(max_cycles, int) or max_cycles < 1
        ):
            raise ValueError(f"max_cycles must be a positive int or None, got {max_cycles!r}")
        self.max_cycles = max_cycles
        self.radio_override = None if radio is None else RadioConfig.make(radio)
        self._core = CliffDescentEnv(scenario, render_mode, info_format=info_format, **overrides)
        self.info_format = info_format
        self.render_mode = render_mode
        self.base_scenario = s = self._core.base_scenario
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []

        own = {a: list(AGENT_SENSOR_COLS[a]) for a in AGENTS}
        self._own_cols = own
        self.radio_config = self._radio_for(s)
        self._radio = Radio(self.radio_config, [own[a] for a in AGENTS])
        # Index maps from a flat source vector to each agent's observation. Clean radio:
        # source = [core observation (25) | 0] (the team block is this cycle's readings).
        # Otherwise: [core (25) | known by robot 0, 1, 2 (3 x 22) | ages at robot 0, 1, 2 (3 x 3)].
        n = len(AGENTS)
        self._fast_index: dict[str, np.ndarray] = {}
        self._radio_index: dict[str, np.ndarray] = {}
        for r, agent in enumerate(AGENTS):
            others = [k for k in range(n) if k != r]
            team = [c for k in others for c in own[AGENTS[k]]]
            head = own[agent] + _TASK_COLS
            self._fast_index[agent] = np.array(head + team + [_N_CORE] * len(others), np.intp)
            base_k, base_a = _N_CORE + r * N_SENSORS, _N_CORE + n * N_SENSORS + r * n
            self._radio_index[agent] = np.array(
                head + [base_k + c for c in team] + [base_a + k for k in others], np.intp
            )
        self._use_radio(self.radio_config)
        self._zero = np.zeros(1, np.float32)

        budget = s.max_steps  # the single env's own time budget
        budget = min(max_cycles, budget) if max_cycles else budget
        self.age_max_s = float(np.float32(budget * CONTROL_DT))
        core_space = self._core.observation_space
        low = np.append(core_space.low, np.float32(0.0))
        high = np.append(core_space.high, np.float32(self.age_max_s))
        self.observation_spaces = {
            a: spaces.Box(low[self._fast_index[a]], high[self._fast_index[a]], dtype=np.float32)
            for a in AGENTS
        }
        self.action_spaces = {
            a: spaces.Box(-1.0, 1.0, (len(AGENT_ACTIONS[a]),), np.float32) for a in AGENTS
        }
        self._joint_map = joint_action_map()  # joint entry j is entry i of agent k's action
        self._shapes = {a: self.action_spaces[a].shape for a in AGENTS}

        reach = abs(s.anchor_x) + s.length + s.width + 2 * s.margin
        v_max = 4 * s.rappeller.max_speed + 1.0 + math.sqrt(2 * s.gravity * reach)
        s_low = np.concatenate([core_space.low, [-reach, -reach, -v_max, -v_max]])
        s_high = np.concatenate([core_space.high, [reach, reach, v_max, v_max]])
        self.state_space = spaces.Box(
            s_low.astype(np.float32), s_high.astype(np.float32), dtype=np.float32
        )
        self._state_low, self._state_high = self.state_space.low, self.state_space.high
        self._radio_seeded = False
        self._cycles = 0
        self._limit: int | None = max_cycles
        self._task = np.zeros(N_TASK, np.float32)

    # ------------------------------------------------------------------ spaces
    def observation_space(self, agent: str) -> spaces.Box:
        """The observation space of ``agent`` (the same object on every call)."""
        try:
            return self.observation_spaces[agent]
        except KeyError:
            raise ValueError(self._unknown(agent)) from None

    def action_space(self, agent: str) -> spaces.Box:
        """The action space of ``agent`` (the same object on every call)."""
        try:
            return self.action_spaces[agent]
        except KeyError:
            raise ValueError(self._unknown(agent)) from None

    @property
    def np_random(self) -> np.random.Generator:
        """The generator of the scenario draws and the sensor noise (the single env's)."""
        return self._core.np_random

    @property
    def scenario(self) -> Scenario:
        """The concrete scenario of the current episode (after :meth:`reset`)."""
        return self._core.scenario

    @property
    def core(self) -> CliffDescentEnv:
        """The ``CliffDescent-v0`` env this team drives (its renderer, task and scenario)."""
        return self._core

    @property
    def sim(self) -> Sim | None:
        """The simulation of the current episode (``None`` before :meth:`reset`)."""
        return self._core.sim

    # ------------------------------------------------------------------ API
    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        """Start an episode; returns per-agent observations and infos."""
        self._limit = self.max_cycles
        core_obs, info = self._core.reset(seed=seed, options=options)
        config = self._radio_for(self._core.scenario)
        if config != self._radio.config:  # this episode's radio: a new link, the same generator
            generator = self._radio._rng
            self._radio = Radio(config, [self._own_cols[a] for a in AGENTS])
            self._radio._rng = generator
            self._use_radio(config)
        self._radio.reset(
            core_obs[:N_SENSORS], seed, reseed=seed is not None or not self._radio_seeded
        )
        self._radio_seeded = True
        self._cycles = 0
        self.agents = list(AGENTS)
        return self._observe(core_obs), self._infos(info)

    def step(
        self, actions: Mapping[str, Any]
    ) -> tuple[
        dict[str, np.ndarray],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        """One cycle: all agents' actions, one physics step, the radio exchange."""
        joint = self.joint_action(actions)
        core_obs, reward, terminated, truncated, info = self._core.step(joint)
        truncated = self.end_cycle(core_obs, terminated, truncated)
        agents = self.agents
        observations = self._observe(core_obs)
        rewards = dict.fromkeys(agents, reward)
        terminations = dict.fromkeys(agents, terminated)
        truncations = dict.fromkeys(agents, truncated)
        infos = self._infos(info)
        if terminated or truncated:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def end_cycle(self, core_obs: np.ndarray, terminated: bool, truncated: bool) -> bool:
        """The team's part of :meth:`step` once the core has stepped to ``core_obs``: the
        cycle counter, the ``max_cycles`` truncation (returned: ``truncated`` or the limit) and
        the radio exchange (the PettingZoo teams' batch steps the cores together, then calls
        this for each, :mod:`cliffbot_env.envs.team_vector`)."""
        self._cycles += 1
        if self._limit is not None and self._cycles >= self._limit and not terminated:
            truncated = True
        if not self._clean:
            self._radio.step(core_obs[:N_SENSORS])
        self._task = core_obs[N_SENSORS:]
        return truncated

    @property
    def clean_radio(self) -> bool:
        """Whether this episode's radio is the clean link (the team block is this cycle's
        readings, every age 0)."""
        return self._clean

    def radio_block(self) -> np.ndarray:
        """What the robots know over the radio: the readings as each robot knows them (3 x 22)
        then the ages of the last messages at each robot (3 x 3, s, saturated at
        ``age_max_s``), float32; the tail of the source vector :meth:`observation_index`
        indexes (not kept up to date on the clean link)."""
        radio = self._radio
        ages = np.minimum(radio.ages(), self.age_max_s)
        return np.concatenate((radio.known.ravel(), ages.ravel().astype(np.float32)))

    def observation_index(self) -> np.ndarray:
        """``(n_agents, 27)``: agent ``k``'s observation is ``source[index[k]]`` for the source
        ``[core observation (25) | radio_block()]``. On the clean link the same index gives
        the same observations with the block ``[readings x 3 | zeros]``."""
        return np.stack([self._radio_index[a] for a in AGENTS])

    # ------------------------------------------------------------------ snapshots
    def get_state(self) -> dict[str, Any]:
        """A deep copy of the running episode; :meth:`set_state` continues it bit-identically."""
        return {
            "env": "cliff_descent_v0",
            "core": self._core.get_state(),
            **copy.deepcopy(
                {
                    "radio": self._radio,
                    "radio_config": self.radio_config,
                    "radio_override": self.radio_override,
                    "radio_seeded": self._radio_seeded,
                    "cycles": self._cycles,
                    "limit": self._limit,
                    "agents": self.agents,
                    "task": self._task,
                }
            ),
        }

    def set_state(self, state: Mapping[str, Any]) -> None:
        """Continue the episode of a :meth:`get_state` snapshot (the snapshot is not changed)."""
        if not isinstance(state, Mapping) or state.get("env") != "cliff_descent_v0":
            raise ValueError("set_state needs a snapshot from CliffDescentTeamEnv.get_state()")
        if state["radio_override"] != self.radio_override:
            raise ValueError("the snapshot was taken in an env with another radio")
        self._core.set_state(state["core"])
        s = copy.deepcopy({k: v for k, v in state.items() if k != "core"})
        self._radio, self._radio_seeded = s["radio"], s["radio_seeded"]
        self._use_radio(s["radio_config"])
        self._cycles, self._limit = s["cycles"], s["limit"]
        self.agents, self._task = s["agents"], s["task"]

    def state(self) -> np.ndarray:
        """The full team state with ground truth (see the class docstring, *State*)."""
        sim = self._core.sim
        if sim is None:
            raise RuntimeError("call reset() before state()")
        x = np.array(true_readings(sim) + [*self._task.tolist(), *sim.pos, *sim.vel])
        return np.clip(x.astype(np.float32), self._state_low, self._state_high)

    def render(self) -> np.ndarray | None:
        """A frame from the single env's renderer (``None`` in ``"human"`` mode)."""
        if self.render_mode is None:
            warnings.warn(
                "render() called without a render_mode; pass render_mode to the env",
                stacklevel=2,
            )
            return None
        return self._core.render()

    def close(self) -> None:
        """Close the renderer (safe to call twice)."""
        self._core.close()

    # ------------------------------------------------------------------ helpers
    def validate_action(self, agent: str, action: Any) -> list[float]:
        """``agent``'s action as clipped Python floats; ``ValueError`` naming the problem."""
        if agent not in self._shapes:
            raise ValueError(self._unknown(agent))
        if type(action) is not np.ndarray or action.dtype.kind != "f":
            try:
                action = np.asarray(action, dtype=np.float64)
            except (TypeError, ValueError) as e:
                raise ValueError(f"{agent} action {action!r} is not numeric: {e}") from None
        return check_action(action, self._shapes[agent], who=f"{agent} action")

    def joint_action(self, actions: Mapping[str, Any]) -> list[float]:
        """The joint action in ``CliffDescent-v0``'s order from a full dict of agent actions."""
        if self._core.sim is None:
            raise RuntimeError("call reset() before step()")
        live = self.agents
        if type(actions) is dict and len(actions) == len(live) and live:
            try:
                values = [self.validate_action(a, actions[a]) for a in AGENTS]
            except KeyError:
                pass  # a key is missing or unknown: diagnose below
            else:
                return [values[k][i] for k, i in self._joint_map]
        if not isinstance(actions, Mapping):
            raise ValueError(f"actions must be a dict {{agent: action}}, got {type(actions)}")
        for agent in actions:
            if agent not in live:
                if agent in self._shapes:
                    raise ValueError(
                        f"action for finished agent {agent!r}: the episode has ended, call reset()"
                    )
                raise ValueError(self._unknown(agent))
        if not live:
            raise RuntimeError("the episode has ended: call reset() before step()")
        missing = [a for a in live if a not in actions]
        if missing:
            raise ValueError(f"missing action for agent(s) {', '.join(missing)}")
        values = [self.validate_action(a, actions[a]) for a in AGENTS]
        return [values[k][i] for k, i in self._joint_map]

    def split_action(self, joint: Any) -> dict[str, np.ndarray]:
        """Per-agent actions (float32) from a ``CliffDescent-v0`` joint action."""
        j = np.asarray(joint, dtype=np.float32)
        if j.shape != (N_ACTIONS,):
            raise ValueError(f"joint action has shape {j.shape}, expected ({N_ACTIONS},)")
        return {a: j[list(AGENT_ACTION_COLS[a])].astype(np.float32) for a in AGENTS}

    def merge_observations(self, observations: Mapping[str, np.ndarray]) -> np.ndarray:
        """``CliffDescent-v0``'s observation (25 float32) from the robots' own sensor parts."""
        out = np.empty(_N_CORE, np.float32)
        for agent in AGENTS:
            obs = observations[agent]
            cols = self._own_cols[agent]
            out[cols] = obs[: len(cols)]
        out[N_SENSORS:] = observations[AGENTS[0]][len(self._own_cols[AGENTS[0]]) :][:N_TASK]
        return out

    def _radio_for(self, scenario: Scenario) -> RadioConfig:
        """The radio of an episode on ``scenario``: the constructor's, else the scenario's."""
        if self.radio_override is not None:
            return self.radio_override
        return RadioConfig.make(dataclasses.asdict(scenario.radio))

    def _use_radio(self, config: RadioConfig) -> None:
        self.radio_config = config
        self._clean = config.clean
        self._index = self._fast_index if self._clean else self._radio_index

    def _observe(self, core_obs: np.ndarray) -> dict[str, np.ndarray]:
        self._task = core_obs[N_SENSORS:]
        if self._clean:
            src = np.concatenate((core_obs, self._zero))
        else:
            src = np.concatenate((core_obs, self.radio_block()))
        index = self._index
        return {a: src[index[a]] for a in self.agents}

    def _infos(self, info: dict[str, Any]) -> dict[str, dict[str, Any]]:
        if self.info_format == "tensor":  # numbers and arrays: each agent its own copy
            arrays = {k for k, v in info.items() if isinstance(v, np.ndarray)}
            return {
                a: {k: v.copy() if k in arrays else v for k, v in info.items()} for a in self.agents
            }
        terms = info["reward_terms"]
        return {a: {**info, "reward_terms": dict(terms)} for a in self.agents}

    def _unknown(self, agent: Any) -> str:
        return f"unknown agent {agent!r}; agents are {', '.join(AGENTS)}"


class ActionCheckWrapper(BaseWrapper):
    """AEC wrapper: checks each action when it is given, not when the cycle completes.

    ``parallel_to_aec`` collects the actions of a cycle and steps the parallel env with the
    last one, so a bad action would surface one or two calls late. This wrapper raises the
    parallel env's ``ValueError`` (naming the agent) at the call that passes it, and
    ``ValueError`` for an action other than ``None`` for a finished agent (PettingZoo's
    converter would ``assert``). It takes the place of pistonball's ``ClipOutOfBoundsWrapper``
    / ``AssertOutOfBoundsWrapper``: the env clips finite values itself, as ``CliffDescent-v0``.
    """

    def step(self, action: Any) -> None:
        """Check ``action`` for the selected agent, then step."""
        agent = self.agent_selection
        if self.terminations.get(agent) or self.truncations.get(agent):
            if action is not None:
                raise ValueError(f"action for finished agent {agent!r}: pass None")
        else:
            self.unwrapped.validate_action(agent, action)
        super().step(action)

    def __str__(self) -> str:
        return str(self.env)
