"""The residual route (``cliffbot train --algo residual``): controller plus learned correction.

Residual policy learning (Silver et al. 2018, Johannink et al. 2019): the team acts
``clip(a_ctrl + c, -1, 1)``, where ``a_ctrl`` is the behavior controller's action on the same
observation and ``c`` the learned policy's output. The policy observes the env's observation
followed by ``a_ctrl`` (``N_OBS + N_ACTIONS`` floats) and its actor's output layer starts at
zero (:func:`zero_output`), so the untrained deterministic policy *is* the controller, episode
for episode. The controller keeps its own memory (calibration, catch state) per episode.

With ``residual_goal: S`` (metres) the learned output is no correction of the action but a
move of the goal: two entries in [-1, 1], times ``S``, added to the waypoint the controller
is given on the next cycle (:func:`shift_goal`); the team acts the controller's action on that
moved waypoint. The learner still observes the env's observation (the true waypoint) and the
controller's action, and a zero output leaves the controller as it is. Why: the controller's
failures are lines caught on several rock corners (docs/failures.md), whose freeing takes
moves over metres and seconds that a per-cycle correction of the drives does not find; a
moved goal is such a move, carried out by the controller's own behaviors.

One composition, two forms, each with a training view and a benchmark policy:

* central (``--algo residual``): :class:`ResidualEnv` wraps ``CliffDescent-v0`` for training
  (observation + controller action in, correction out); :class:`ResidualPolicy` runs a
  trained correction beside a controller on the plain env (the benchmark's ``residual:PATH``).
* per robot (``--algo residual-roles``): every robot runs its own controller on its own view
  (:class:`baselines.DecentralisedController`) and a per-type actor corrects that robot's part
  of the action, seeing its own PettingZoo observation followed by its part of the controller's
  action. :class:`ResidualTeamEnv` wraps the PettingZoo env for training;
  :class:`ResidualPolicy` with :func:`roles_correction` runs it on ``CliffDescent-v0`` (the
  clean radio, where every robot's view is the joint observation) and
  :func:`place_controller` puts the controller's parts into the agent rows for the
  decentralised benchmark over the radio.

All build the controller from the env's a priori scenario (``base_scenario``: for a
randomised family, the unsampled one), as the benchmark builds its ``behavior`` policy, so the
comparison with the controller stays on the same observations, actions and seeds.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from baselines import ControllerPolicy
from baselines.decentralised import DecentralisedController
from cliffbot_env.layout import ACT, AGENT_ACTION_COLS, N_ACTIONS, N_OBS, OBS, observation_names

_WAYPOINT = [OBS["waypoint_x"], OBS["waypoint_y"]]

PRESET = "behavior"  # the controller preset the correction is learned on
MODES = ("fusion", "haul", "singularity", "abort")  # the controller's arbitration winners
#: the controller's view that ``residual_context`` appends (after its action): where it
#: believes the rappeller is relative to the waypoint, the point it pursues relative to that
#: belief, each line's payout less the straight distance from its anchor to the belief (a slack
#: or caught line reads long), which lines it believes caught, whether it is dead reckoning,
#: and its arbitration mode (one-hot)
CONTEXT_NAMES = (
    "belief_to_waypoint_x", "belief_to_waypoint_y", "target_x", "target_y",
    "excess_l", "excess_r", "caught_l", "caught_r", "dead_reckoning",
    *(f"mode_{m}" for m in MODES),
)  # fmt: skip
N_CONTEXT = len(CONTEXT_NAMES)


def augment(obs: np.ndarray, ctrl: np.ndarray, context: np.ndarray | None = None) -> np.ndarray:
    """The learner's observation: ``obs``, the controller's action and (``residual_context``)
    the controller's view, concatenated on the last axis."""
    parts = [obs, ctrl] if context is None else [obs, ctrl, context]
    return np.concatenate([np.asarray(p, np.float32) for p in parts], axis=-1)


def context_rows(obs: np.ndarray, commands: Sequence[Any]) -> np.ndarray:
    """The :data:`CONTEXT_NAMES` values ``(n, N_CONTEXT)`` of a batch of observations and the
    controller's :class:`baselines.waypoint_navigation.TeamCommand` on each."""
    return np.stack([_context(o, c) for o, c in zip(obs, commands)])


def _context(obs: np.ndarray, command: Any) -> np.ndarray:
    est = command.estimate
    excess = [
        obs[OBS[f"length_{side}"]]
        - np.hypot(est.x - obs[OBS[f"anchor_{side}_x"]], est.y - obs[OBS[f"anchor_{side}_y"]])
        for side in "lr"
    ]
    return np.array(
        [
            est.x - obs[OBS["waypoint_x"]],
            est.y - obs[OBS["waypoint_y"]],
            command.target[0] - est.x,
            command.target[1] - est.y,
            *excess,
            *map(float, command.caught),
            float(est.source == "dead_reckoning"),
            *(float(command.mode == m) for m in MODES),
        ],
        np.float32,
    )


def compose(ctrl: np.ndarray, correction: np.ndarray) -> np.ndarray:
    """The team's action: the controller's plus the correction, clipped to [-1, 1]."""
    return np.clip(np.asarray(ctrl, np.float32) + correction, -1.0, 1.0).astype(np.float32)


def shift_goal(obs: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """A copy of the observations ``obs`` with the waypoint moved by ``offset`` (m, last axis
    ``(x, y)``): what the controller is given under ``residual_goal``."""
    moved = np.array(obs, np.float32)
    moved[..., _WAYPOINT] += np.asarray(offset, np.float32)
    return moved


def goal_offset(output: np.ndarray, scale: float) -> np.ndarray:
    """The waypoint's move (m) of a learned output under ``residual_goal: scale``."""
    return (scale * np.clip(np.asarray(output, np.float32), -1.0, 1.0)).astype(np.float32)


def spread(correction: np.ndarray, actions: Sequence[str] | None) -> np.ndarray:
    """A correction of the entries ``actions`` names (all when ``None``) as a full one: zero on
    the entries it does not change (last axis)."""
    correction = np.asarray(correction, np.float32)
    if actions is None:
        return correction
    full = np.zeros((*correction.shape[:-1], N_ACTIONS), np.float32)
    full[..., [ACT[name] for name in actions]] = correction
    return full


class ResidualEnv(gym.Wrapper):
    """``CliffDescent-v0`` as the residual learner sees it (observation + controller action in,
    correction out). ``actions``: the entries the correction changes, in action order (the
    hyperparameter ``residual_actions``); ``None``, all 8. ``context``: the observation also
    carries the controller's view (:data:`CONTEXT_NAMES`, the hyperparameter
    ``residual_context``). ``goal`` > 0: the learner moves the controller's waypoint by up to
    ``goal`` m an axis instead (two outputs, the hyperparameter ``residual_goal``)."""

    def __init__(
        self,
        env: gym.Env,
        preset: str = PRESET,
        actions: Sequence[str] | None = None,
        context: bool = False,
        goal: float = 0.0,
    ) -> None:
        super().__init__(env)
        self.controller = ControllerPolicy(env.unwrapped.base_scenario, preset=preset)
        self.actions = None if actions is None else tuple(actions)
        self.context = context
        self.goal = goal
        box = env.observation_space
        assert isinstance(box, spaces.Box)
        ones = np.ones(N_ACTIONS, np.float32)
        low, high = [box.low, -ones], [box.high, ones]
        if context:
            low.append(np.full(N_CONTEXT, -np.inf, np.float32))
            high.append(np.full(N_CONTEXT, np.inf, np.float32))
        self.observation_space = spaces.Box(np.concatenate(low), np.concatenate(high))
        if self.actions is not None or goal:
            k = 2 if goal else len(self.actions or ())
            self.action_space = spaces.Box(-1.0, 1.0, (k,), np.float32)
        self._ctrl = np.zeros(N_ACTIONS, np.float32)
        self._offset = np.zeros(2, np.float32)

    def _observe(self, obs: np.ndarray) -> np.ndarray:
        given = shift_goal(obs, self._offset) if self.goal else obs
        self._ctrl = self.controller.act(given[None], [0])[0]
        view = context_rows(obs[None], self.controller.commands([0]))[0] if self.context else None
        return augment(obs, self._ctrl, view)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple:
        """Reset the env and start a fresh controller for the episode."""
        obs, info = self.env.reset(seed=seed, options=options)
        self.controller.begin(0, -1 if seed is None else seed)
        self._offset = np.zeros(2, np.float32)
        return self._observe(obs), info

    def step(self, action: Any) -> tuple:
        """Apply the correction to the controller's action on the last observation (under
        ``goal``: act the controller's action; the output moves the next cycle's waypoint)."""
        if self.goal:
            obs, reward, terminated, truncated, info = self.env.step(self._ctrl)
            self._offset = goal_offset(action, self.goal)
        else:
            correction = spread(action, self.actions)
            step = self.env.step(compose(self._ctrl, correction))
            obs, reward, terminated, truncated, info = step
        return self._observe(obs), reward, terminated, truncated, info


class ResidualPolicy:
    """A trained correction beside a controller, as a :class:`cliffbot_env.runner.BatchPolicy`
    on the plain env.

    Args:
        correction: maps a batch of augmented observations to a batch of corrections (the
            learned policy's deterministic ``predict``).
        scenario: the a priori scenario the controller is built for.
        preset: the controller's preset.
        actions: the entries the correction changes (the run's ``residual_actions``; ``None``:
            all).
        context: whether the correction observes the controller's view (the run's
            ``residual_context``).
        goal: > 0, the output moves the controller's waypoint (the run's ``residual_goal``).
    """

    def __init__(
        self,
        correction: Callable[[np.ndarray], np.ndarray],
        scenario: Any,
        preset: str = PRESET,
        actions: Sequence[str] | None = None,
        context: bool = False,
        goal: float = 0.0,
    ) -> None:
        self.correction = correction
        self.controller = ControllerPolicy(scenario, preset=preset)
        self.actions = None if actions is None else tuple(actions)
        self.context = context
        self.goal = goal
        self._offsets: dict[int, np.ndarray] = {}  # per slot, under ``goal``

    def begin(self, slot: int, seed: int) -> None:
        """A fresh controller (and waypoint) for the episode in ``slot``."""
        self.controller.begin(slot, seed)
        self._offsets[slot] = np.zeros(2, np.float32)

    def act(self, obs: np.ndarray, slots: Sequence[int]) -> np.ndarray:
        """The composed actions of the batch (under ``goal``: the controller's on the moved
        waypoints, the outputs moving the next cycle's)."""
        given = obs
        if self.goal:
            given = shift_goal(obs, np.stack([self._offsets[s] for s in slots]))
        ctrl = self.controller.act(given, slots)
        view = context_rows(obs, self.controller.commands(slots)) if self.context else None
        output = self.correction(augment(obs, ctrl, view))
        if self.goal:
            for s, out in zip(slots, goal_offset(output, self.goal).reshape(len(slots), 2)):
                self._offsets[s] = out
            return ctrl
        correction = spread(output, self.actions)
        return compose(ctrl, correction.reshape(ctrl.shape))


class ResidualTeamEnv:
    """The PettingZoo team env as the per-robot residual learners see it.

    Robot ``a`` observes its own observation followed by its part of its own controller's
    action (``AGENT_ACTION_COLS[a]``) and acts the correction of that part; the env steps
    ``clip(part + correction)``. Everything else (spaces of actions, ``state()``, the radio,
    rendering) is the wrapped env's.
    """

    def __init__(self, par_env: Any, preset: str = PRESET) -> None:
        self.par = par_env
        self.controller = DecentralisedController(par_env.base_scenario, preset=preset)
        self._spaces = {}
        for a in par_env.possible_agents:
            box, ones = par_env.observation_space(a), np.ones(len(AGENT_ACTION_COLS[a]))
            low, high = np.concatenate([box.low, -ones]), np.concatenate([box.high, ones])
            self._spaces[a] = spaces.Box(low.astype(np.float32), high.astype(np.float32))
        self._ctrl: dict[str, np.ndarray] = {}

    def __getattr__(self, name: str) -> Any:  # possible_agents, state, np_random, render, ...
        return getattr(self.__dict__["par"], name)

    def observation_space(self, agent: str) -> spaces.Box:
        """The robot's observation followed by its part of the controller's action."""
        return self._spaces[agent]

    def _observe(self, observations: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        self._ctrl = self.controller.act(observations)
        return {a: augment(o, self._ctrl[a]) for a, o in observations.items()}

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple:
        """Reset the env and every robot's controller."""
        observations, infos = self.par.reset(seed=seed, options=options)
        self.controller.reset()
        return self._observe(observations), infos

    def step(self, actions: dict[str, np.ndarray]) -> tuple:
        """Each robot's correction applied to its controller's part of the action."""
        composed = {a: compose(self._ctrl[a], c) for a, c in actions.items()}
        observations, *rest = self.par.step(composed)
        return (self._observe(observations), *rest)


def place_controller(rows: np.ndarray, layout: Any, ctrl: np.ndarray) -> np.ndarray:
    """Agent rows ``(..., n_agents, row_dim)`` with each robot's part of the joint controller
    actions ``ctrl`` ``(..., 8)`` after its observation, where :class:`ResidualTeamEnv` puts it."""
    rows = np.array(rows, np.float32)
    for k, agent in enumerate(layout.agents):
        cols = list(AGENT_ACTION_COLS[agent])
        start = layout.n_indicator + len(observation_names(agent))
        rows[..., k, start : start + len(cols)] = np.asarray(ctrl)[..., cols]
    return rows


def roles_correction(learned: Any) -> Callable[[np.ndarray], np.ndarray]:
    """A trained ``residual-roles`` policy as :class:`ResidualPolicy`'s correction on
    ``CliffDescent-v0`` (the clean radio): each robot's actor reads the robot's observation,
    rebuilt from the joint one, and its part of the central controller's action, which on the
    clean radio is what the robot's own controller commands.

    Args:
        learned: the run's :class:`train.load.LearnedPolicy`.
    """

    def correction(augmented: np.ndarray) -> np.ndarray:
        obs, ctrl = augmented[..., :N_OBS], augmented[..., N_OBS:]
        rows = place_controller(learned.rows_from_joint(obs), learned.layout, ctrl)
        return learned.joint_from_rows(learned.predict_rows(rows))

    return correction


def zero_output(model: Any) -> None:
    """Zero the actor's output layer(s) of an SB3 PPO model or policy (every role's head of a
    :class:`train.policies.TeamPolicy`): its deterministic action is then 0, the residual
    policy the controller itself."""
    import torch as th

    policy = getattr(model, "policy", model)
    heads = getattr(policy, "action_heads", None) or [policy.action_net]
    with th.no_grad():
        for head in heads:
            head.weight.zero_()
            head.bias.zero_()
