"""The episode loop: any policy on any Gymnasium-style env, a batch of episodes stepped together.

Every place that runs whole episodes uses :func:`run_episodes`: training's evaluation and the
controller's reference level (:mod:`train.evaluate`), the benchmark (:mod:`eval.episodes`),
``cliffbot play`` and the controller's own tests and report (:func:`baselines.rollout`).

A policy is seen through :class:`BatchPolicy`: :meth:`~BatchPolicy.begin` when the episode in
a batch slot starts (with its reset seed), :meth:`~BatchPolicy.act` for the observations of the
slots still running, stacked in slot order. :class:`FunctionPolicy` wraps a plain batched
function. Up to ``batch`` envs run at once; when an episode ends and seeds are left, its env is
reset for the next seed (the slot keeps its number), otherwise the env is closed. Hooks see each
reset, each step and each finished episode, for trajectories and video frames; they read the
env and never change it.

>>> import gymnasium as gym
>>> import numpy as np
>>> policy = FunctionPolicy(lambda obs: np.zeros(len(obs), dtype=np.int64))  # always push left
>>> make = lambda: gym.make("CartPole-v1")
>>> out = run_episodes(make, policy, seeds=[0, 1, 2], batch=2, keep_rewards=True)
>>> [(e.seed, e.terminated, e.steps == len(e.rewards)) for e in out]
[(0, True, True), (1, True, True), (2, True, True)]
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

__all__ = ["BatchPolicy", "EpisodeResult", "FunctionPolicy", "run_episodes"]


class BatchPolicy(Protocol):
    """What the runner needs from a policy: batched actions, per-slot episode starts."""

    def begin(self, slot: int, seed: int) -> None:
        """The episode in batch slot ``slot`` starts now, reset with ``seed``."""

    def act(self, obs: np.ndarray, slots: Sequence[int]) -> np.ndarray:
        """One action per row of ``obs`` (the stacked observations of ``slots``)."""


class FunctionPolicy:
    """A stateless batched function ``obs -> actions`` as a :class:`BatchPolicy`."""

    def __init__(self, fn: Callable[[np.ndarray], np.ndarray]) -> None:
        self.fn = fn

    def begin(self, slot: int, seed: int) -> None:
        """Stateless: nothing to reset."""

    def act(self, obs: np.ndarray, slots: Sequence[int]) -> np.ndarray:
        """``fn(obs)``."""
        return self.fn(obs)


@dataclass
class EpisodeResult:
    """One finished episode.

    Attributes:
        index: its position in ``seeds``.
        seed: its reset seed.
        slot: the batch slot (env) it ran in.
        ret: the sum of its rewards, in step order.
        steps: the steps it took.
        info: the last ``info`` (the reset's for an episode of no steps).
        terminated: ended by the env (success or failure).
        truncated: ended by the env's time limit. An episode stopped by ``max_steps`` has
            neither flag set.
        rewards: the per-step rewards, when ``keep_rewards`` (else empty).
    """

    index: int
    seed: int
    slot: int
    ret: float
    steps: int
    info: dict[str, Any]
    terminated: bool
    truncated: bool
    rewards: list[float] = field(default_factory=list)


ResetHook = Callable[[int, int, Any, dict[str, Any]], None]  # slot, index, env, info
StepHook = Callable[[int, Any, dict[str, Any], int, bool], None]  # slot, env, info, steps, end
EndHook = Callable[[EpisodeResult, Any], None]  # result, env (not yet closed)


def run_episodes(
    make_env: Callable[[], Any],
    policy: BatchPolicy,
    seeds: Sequence[int],
    *,
    batch: int | None = None,
    max_steps: int | None = None,
    on_reset: ResetHook | None = None,
    on_step: StepHook | None = None,
    on_end: EndHook | None = None,
    keep_rewards: bool = False,
    close: bool = True,
) -> list[EpisodeResult]:
    """Run one episode per seed, ``batch`` envs at a time (default: all at once).

    Args:
        make_env: builds one env (called once per slot).
        policy: the :class:`BatchPolicy` (see :class:`FunctionPolicy`).
        seeds: the reset seeds, one episode each.
        batch: how many envs step together.
        max_steps: stop an episode after this many steps (neither terminated nor truncated).
        on_reset: ``(slot, index, env, info)`` after each reset.
        on_step: ``(slot, env, info, steps, end)`` after each step; ``end``: the episode ends
            here (terminated, truncated or stopped).
        on_end: ``(result, env)`` when an episode ends, before its env is reused or closed.
        keep_rewards: keep each step's reward in :attr:`EpisodeResult.rewards`.
        close: close each env when it has no more episodes to run (``False``: the caller's
            ``make_env`` hands out envs it closes itself).

    Returns:
        The episodes in ``seeds`` order.
    """
    seeds = list(seeds)
    n_envs = min(batch or len(seeds), len(seeds))
    envs: list[Any] = []
    queue = list(enumerate(seeds))
    results: dict[int, EpisodeResult] = {}
    # slot -> [episode index, seed, obs, return, steps, rewards]; insertion order is batch order
    active: dict[int, list[Any]] = {}

    def start(slot: int) -> None:
        index, seed = queue.pop(0)
        obs, info = envs[slot].reset(seed=seed)
        policy.begin(slot, seed)
        active[slot] = [index, seed, obs, 0.0, 0, []]
        if on_reset is not None:
            on_reset(slot, index, envs[slot], info)
        if max_steps is not None and max_steps <= 0:
            finish(slot, info, False, False)

    def finish(slot: int, info: dict[str, Any], terminated: bool, truncated: bool) -> None:
        index, seed, _, ret, steps, rewards = active.pop(slot)
        result = EpisodeResult(index, seed, slot, ret, steps, info, terminated, truncated, rewards)
        results[index] = result
        if on_end is not None:
            on_end(result, envs[slot])
        if queue:
            start(slot)
        elif close:
            envs[slot].close()

    try:
        for slot in range(n_envs):
            envs.append(make_env())
            start(slot)
        while active:
            slots = list(active)
            actions = policy.act(np.stack([active[k][2] for k in slots]), slots)
            for k, action in zip(slots, actions):
                obs, reward, terminated, truncated, info = envs[k].step(action)
                ep = active[k]
                ep[2], ep[3], ep[4] = obs, ep[3] + float(reward), ep[4] + 1
                if keep_rewards:
                    ep[5].append(float(reward))
                stop = max_steps is not None and ep[4] >= max_steps
                end = bool(terminated or truncated or stop)
                if on_step is not None:
                    on_step(k, envs[k], info, ep[4], end)
                if end:
                    finish(k, info, bool(terminated), bool(truncated))
    finally:
        if close:
            for env in envs:
                env.close()
    return [results[k] for k in range(len(seeds))]
