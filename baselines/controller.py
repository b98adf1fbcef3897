"""The paper's behavior-based controller as a policy for ``CliffDescent-v0``.

:class:`BehaviorController` has Stable-Baselines3's ``predict`` signature, so it runs wherever an
SB3 model does, ``evaluate_policy`` included::

    import gymnasium as gym
    import cliffbot_env
    from baselines import BehaviorController

    env = gym.make("CliffDescent-v0")
    policy = BehaviorController(env.unwrapped.base_scenario)
    obs, _ = env.reset(seed=0)
    action, state = policy.predict(obs)

It reads only the observation. From the scenario it takes what a team knows before the mission
(:class:`baselines.params.TeamConfig`: masses, gravity, limits, tether properties, the a priori
map), never per-episode randomised values: slope, anchor spacing and positions are measured.

Two parameter presets (:data:`baselines.params.PRESETS`), the benchmark's ``behavior`` and
``behavior-paper`` policies; no other code path differs between them:

* ``behavior-paper`` (:data:`baselines.params.PAPER`): the paper's controller as published.
* ``behavior`` (the default): ours, which departs from it in (:data:`baselines.params.DEPARTURES`)
  the position from a robust (Huber) weighted fit of both tethers' angles *and* lengths (the
  paper: angles only, eq. 16), a 3 s angle calibration at deployment, filters on the position
  and on the anchors' reports, widening of Motion to Goal's membership before an abort (the
  paper aborts at once), a slow-down radius near the goal, and Avoid Singularities at 0.9
  ``F_max`` (the paper: ``F_max``). ``scripts/ablation.py`` measures each on the benchmark.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import gymnasium as gym

from baselines.communicate import snapshot
from baselines.maintain_safe_heading import static_regions
from baselines.params import TeamConfig, check_type, split_params
from baselines.waypoint_navigation import Memory, TeamCommand, navigate
from cliffbot_env.layout import N_ACTIONS, N_OBS, OBS
from cliffbot_env.runner import FunctionPolicy, run_episodes

_TIME_LEFT = OBS["time_left"]


class BehaviorController:
    """The behavior hierarchy of Mumm et al. (2004), Fig. 3, as a team policy.

    Args:
        scenario: the scenario (a ``Scenario``, a preset name or ``None`` for ``default``) whose
            a priori configuration the team knows.
        preset: the parameter preset (:data:`baselines.params.PRESETS`): ``"behavior"``, ours,
            or ``"behavior-paper"``, the paper's controller as published.
        anchor_placement: move the anchors by the section 6 sensitivity rules (off by default,
            the paper's future work).
        **params: any field of :class:`baselines.params.Params` (gains, thresholds, widths), on
            top of the preset's.

    Per-episode memory (filters, catches, sub-goals) is kept per batch row and reset where
    ``episode_start`` is true, and also when the observed time left jumps up (a reset the caller
    did not announce).
    """

    def __init__(
        self,
        scenario: Any = None,
        *,
        preset: str = "behavior",
        anchor_placement: bool = False,
        **params: Any,
    ):
        from cliffbot_env.scenario import make_scenario

        check_type("anchor_placement", anchor_placement, False)
        self.scenario = make_scenario(scenario)
        self.config = TeamConfig.from_scenario(self.scenario)
        self.params = split_params(params, preset)
        self.anchor_placement = anchor_placement
        self.regions = static_regions(self.config, self.params)
        self._memory: list[Memory] = []
        self._time_left: list[float] = []
        self.last_commands: list[TeamCommand] = []

    def reset(self) -> None:
        """Forget every episode's memory."""
        self._memory, self._time_left = [], []

    def step(self, obs: np.ndarray, memory: Memory) -> tuple[TeamCommand, Memory]:
        """One control step for one observation: ``(command in SI units, new memory)``.

        Args:
            obs: one observation (25,).
            memory: the episode's memory (``Memory()`` at its start).
        """
        return navigate(
            snapshot(obs), memory, self.config, self.params, self.regions, self.anchor_placement
        )

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[Memory, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, tuple[Memory, ...]]:
        """Actions for one observation (25,) or a batch (n, 25), as SB3's ``predict``.

        Args:
            observation: the observation(s).
            state: the memories returned by the last call (one per row); ``None`` to use the
                controller's own.
            episode_start: per row, whether the episode has just begun (resets its memory).
            deterministic: ignored (the controller is deterministic); kept for SB3.

        Returns:
            The action(s), shaped like the input's batch, and the new memories.
        """
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        batch = obs.reshape(1, -1) if single else obs
        if batch.shape[1] != N_OBS:
            raise ValueError(
                f"observation has shape {obs.shape}, expected ({N_OBS},) or (n, {N_OBS})"
            )
        n = len(batch)
        memories = list(state) if state is not None else list(self._memory)
        if len(memories) != n:
            memories = [Memory() for _ in range(n)]
            self._time_left = [np.inf] * n
        if len(self._time_left) != n:
            self._time_left = [np.inf] * n
        starts = np.zeros(n, bool) if episode_start is None else np.asarray(episode_start, bool)
        actions = np.zeros((n, N_ACTIONS), dtype=np.float32)
        commands = []
        for k in range(n):
            left = float(batch[k, _TIME_LEFT])
            if starts.reshape(-1)[k] or left > self._time_left[k] + 1e-6:
                memories[k] = Memory()
            self._time_left[k] = left
            command, memories[k] = self.step(batch[k], memories[k])
            actions[k] = command.to_action(self.config)
            commands.append(command)
        self._memory = memories
        self.last_commands = commands
        out = tuple(memories)
        return (actions[0] if single else actions), out

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        """The action(s) for ``observation``, keeping memory internally.

        Args:
            observation: one observation (25,) or a batch (n, 25).
        """
        return self.predict(observation)[0]


class ControllerPolicy:
    """The controller as a :class:`cliffbot_env.runner.BatchPolicy`: one per batch slot.

    Each episode gets a fresh :class:`BehaviorController` (its per-episode memory) built for
    ``scenario`` with ``options`` (``preset`` and any :class:`baselines.params.Params` field).
    """

    def __init__(self, scenario: Any = None, **options: Any) -> None:
        self.scenario, self.options = scenario, options
        self.slots: dict[int, BehaviorController] = {}

    def begin(self, slot: int, seed: int) -> None:
        """A fresh controller for the episode starting in ``slot``."""
        self.slots[slot] = BehaviorController(self.scenario, **self.options)

    def act(self, obs: np.ndarray, slots: Sequence[int]) -> np.ndarray:
        """Each slot's controller on its own observation."""
        start = np.array([False])
        return np.stack(
            [self.slots[s].predict(o, episode_start=start)[0] for s, o in zip(slots, obs)]
        )

    def commands(self, slots: Sequence[int]) -> list[TeamCommand]:
        """Each slot's command of its last :meth:`act` (mode, estimate, target, catches)."""
        return [self.slots[s].last_commands[0] for s in slots]


def rollout(policy: BehaviorController, env: gym.Env, seed: int) -> dict:
    """One episode of ``policy`` on ``env`` from ``reset(seed=seed)`` (``env`` is left open).

    Returns the final ``info`` plus ``"modes"``: how many steps each arbitration mode
    (fusion, haul, singularity, ...) commanded the team.
    """
    modes: dict[str, int] = {}

    def act(obs: np.ndarray) -> np.ndarray:
        action, _ = policy.predict(obs)
        mode = policy.last_commands[0].mode
        modes[mode] = modes.get(mode, 0) + 1
        return action

    (ep,) = run_episodes(lambda: env, FunctionPolicy(act), [seed], close=False)
    return {**ep.info, "modes": modes}
