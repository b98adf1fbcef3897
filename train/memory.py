"""A short memory for feed-forward policies: the last ``k`` observations side by side.

``frame_stack: k`` (a hyperparameter of the ``ppo`` route) makes the policy observe its last
``k`` team observations, oldest first, flattened (``k * 25`` floats). At an episode's start
every slot holds its first observation (not zeros, which lie outside some channels' bounds).
:class:`FrameStacker` is the one implementation: :class:`FrameStack` uses it for training and
the in-training evaluation, the benchmark's learned policy for its episodes
(:class:`eval.policies.LearnedBatchPolicy`), so both see the same stacks.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces


class FrameStacker:
    """Per-slot stacks of the last ``k`` observations (oldest first)."""

    def __init__(self, k: int) -> None:
        self.k = k
        self._stacks: dict[int, np.ndarray] = {}

    def begin(self, slot: int) -> None:
        """A new episode in ``slot``: its next observation fills the whole stack."""
        self._stacks.pop(slot, None)

    def push(self, slot: int, obs: np.ndarray) -> np.ndarray:
        """Add ``obs`` to ``slot``'s stack; returns the stack, flattened (a copy)."""
        obs = np.asarray(obs, np.float32)
        stack = self._stacks.get(slot)
        if stack is None:
            stack = self._stacks[slot] = np.tile(obs, (self.k, 1))
        else:
            stack[:-1] = stack[1:]
            stack[-1] = obs
        return stack.reshape(-1).copy()


class FrameStack(gym.Wrapper):
    """An env whose observation is its last ``k`` observations (:class:`FrameStacker`)."""

    def __init__(self, env: gym.Env, k: int) -> None:
        super().__init__(env)
        box = env.observation_space
        assert isinstance(box, spaces.Box) and len(box.shape) == 1
        self.observation_space = spaces.Box(
            np.tile(box.low, k), np.tile(box.high, k), dtype=np.float32
        )
        self._stacker = FrameStacker(k)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple:
        """Reset the env; the stack holds the first observation ``k`` times."""
        obs, info = self.env.reset(seed=seed, options=options)
        self._stacker.begin(0)
        return self._stacker.push(0, obs), info

    def step(self, action: Any) -> tuple:
        """Step the env; the stack moves on by one observation."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._stacker.push(0, obs), reward, terminated, truncated, info
