"""The residual route (``cliffbot train --algo residual``): controller plus learned correction.

Residual policy learning (Silver et al. 2018, Johannink et al. 2019): the team acts
``clip(a_ctrl + c, -1, 1)``, where ``a_ctrl`` is the behavior controller's action on the same
observation and ``c`` the learned policy's output. The policy observes the env's observation
followed by ``a_ctrl`` (``N_OBS + N_ACTIONS`` floats) and its actor's output layer starts at
zero (:func:`zero_output`), so the untrained deterministic policy *is* the controller, episode
for episode. The controller keeps its own memory (calibration, catch state) per episode.

One composition, two carriers:

* :class:`ResidualEnv` wraps ``CliffDescent-v0`` for training: the learner's observation is
  the augmented one and its action the correction;
* :class:`ResidualPolicy` runs a trained correction beside a controller on the plain env
  (the benchmark's ``residual:PATH``), so the comparison with the controller stays on the same
  observations, actions and seeds.

Both build the controller from the env's a priori scenario (``base_scenario``: for a
randomised family, the unsampled one), as the benchmark builds its ``behavior`` policy.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from baselines import ControllerPolicy
from cliffbot_env.layout import N_ACTIONS

PRESET = "behavior"  # the controller preset the correction is learned on


def augment(obs: np.ndarray, ctrl: np.ndarray) -> np.ndarray:
    """The learner's observation: ``obs`` followed by the controller's action (last axis)."""
    return np.concatenate([np.asarray(obs, np.float32), np.asarray(ctrl, np.float32)], axis=-1)


def compose(ctrl: np.ndarray, correction: np.ndarray) -> np.ndarray:
    """The team's action: the controller's plus the correction, clipped to [-1, 1]."""
    return np.clip(np.asarray(ctrl, np.float32) + correction, -1.0, 1.0).astype(np.float32)


class ResidualEnv(gym.Wrapper):
    """``CliffDescent-v0`` as the residual learner sees it (observation + controller action in,
    correction out)."""

    def __init__(self, env: gym.Env, preset: str = PRESET) -> None:
        super().__init__(env)
        self.controller = ControllerPolicy(env.unwrapped.base_scenario, preset=preset)
        box = env.observation_space
        assert isinstance(box, spaces.Box)
        ones = np.ones(N_ACTIONS, np.float32)
        self.observation_space = spaces.Box(
            np.concatenate([box.low, -ones]), np.concatenate([box.high, ones]), dtype=np.float32
        )
        self._ctrl = np.zeros(N_ACTIONS, np.float32)

    def _observe(self, obs: np.ndarray) -> np.ndarray:
        self._ctrl = self.controller.act(obs[None], [0])[0]
        return augment(obs, self._ctrl)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple:
        """Reset the env and start a fresh controller for the episode."""
        obs, info = self.env.reset(seed=seed, options=options)
        self.controller.begin(0, -1 if seed is None else seed)
        return self._observe(obs), info

    def step(self, action: Any) -> tuple:
        """Apply the correction to the controller's action on the last observation."""
        obs, reward, terminated, truncated, info = self.env.step(compose(self._ctrl, action))
        return self._observe(obs), reward, terminated, truncated, info


class ResidualPolicy:
    """A trained correction beside a controller, as a :class:`cliffbot_env.runner.BatchPolicy`
    on the plain env.

    Args:
        correction: maps a batch of augmented observations to a batch of corrections (the
            learned policy's deterministic ``predict``).
        scenario: the a priori scenario the controller is built for.
    """

    def __init__(
        self, correction: Callable[[np.ndarray], np.ndarray], scenario: Any, preset: str = PRESET
    ) -> None:
        self.correction = correction
        self.controller = ControllerPolicy(scenario, preset=preset)

    def begin(self, slot: int, seed: int) -> None:
        """A fresh controller for the episode in ``slot``."""
        self.controller.begin(slot, seed)

    def act(self, obs: np.ndarray, slots: Sequence[int]) -> np.ndarray:
        """The composed actions of the batch."""
        ctrl = self.controller.act(obs, slots)
        correction = np.asarray(self.correction(augment(obs, ctrl)), np.float32)
        return compose(ctrl, correction.reshape(ctrl.shape))


def zero_output(model: Any) -> None:
    """Zero the actor's output layer of an SB3 PPO model: its deterministic action is then 0,
    the residual policy the controller itself."""
    import torch as th

    with th.no_grad():
        model.policy.action_net.weight.zero_()
        model.policy.action_net.bias.zero_()
