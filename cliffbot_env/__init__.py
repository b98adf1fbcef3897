"""cliffbot: cooperative cliff-descent robots as Gymnasium and PettingZoo environments.

``import cliffbot_env`` registers the Gymnasium environments (idempotent):

============================  =====================  ==================
id                            scenario               max_episode_steps
============================  =====================  ==================
``CliffDescent-v0``           ``default``            600 (60 s)
``CliffDescentHard-v0``       ``hard``               900 (90 s)
``CliffDescentMars-v0``       ``mars``               600
``CliffDescentLab-v0``        ``lab_triangle_60``    600
``CliffDescentField-v0``      ``field_cliff``        4000 (400 s)
============================  =====================  ==================

Use ``gym.make("CliffDescent-v0")`` after ``import cliffbot_env``, or
``gym.make("cliffbot_env:CliffDescent-v0")`` with no import (the form that survives a spawned
subprocess, e.g. SB3's ``SubprocVecEnv``). ``max_episode_steps`` is each preset's own
``time_limit_s`` at 10 Hz, so the ``TimeLimit`` wrapper and the env's budget agree.

Each id also has a native batched vector env: ``gym.make_vec("CliffDescent-v0", num_envs=N,
vectorization_mode="vector_entry_point")`` (``cliffbot_env.envs.vector``; docs/speed.md).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from cliffbot_env.scenario import Scenario, ScenarioError, make_scenario

__version__ = "0.1.0"
__all__ = [
    "Scenario", "ScenarioError", "check_step_limit", "make_env", "make_scenario", "register_envs",
    "__version__",
]  # fmt: skip

ENTRY = "cliffbot_env.envs.cliff_descent:CliffDescentEnv"
VECTOR_ENTRY = "cliffbot_env.envs.vector:CliffDescentVectorEnv"
from cliffbot_env.scenario import get_preset  # noqa: E402

# id -> (scenario, max_episode_steps): the preset's own time budget at 10 Hz
VARIANTS = {
    env_id: (name, get_preset(name).max_steps)
    for env_id, name in {
        "CliffDescent-v0": "default",
        "CliffDescentHard-v0": "hard",
        "CliffDescentMars-v0": "mars",
        "CliffDescentLab-v0": "lab_triangle_60",
        "CliffDescentField-v0": "field_cliff",
    }.items()
}


def register_envs() -> None:
    """Register every cliffbot env id with Gymnasium (safe to call twice)."""
    for env_id, (scenario, steps) in VARIANTS.items():
        if env_id not in gym.registry:
            gym.register(
                env_id,
                entry_point=ENTRY,
                vector_entry_point=VECTOR_ENTRY,
                max_episode_steps=steps,
                kwargs={"scenario": scenario},
            )


register_envs()


def make_env(scenario: Any = "default", env_id: str = "CliffDescent-v0", **kwargs: Any) -> gym.Env:
    """``gym.make(env_id, scenario=scenario, **kwargs)`` with the scenario's own time budget.

    ``CliffDescent-v0``'s ``TimeLimit`` is the default scenario's 600 steps; a scenario with a
    longer ``time_limit_s`` (``field_cliff``: 400 s) would be cut there. This sets
    ``max_episode_steps`` from the resolved scenario unless given. The scenario is resolved
    once, here, and the env gets the resolved ``Scenario``.
    """
    from cliffbot_env.envs.cliff_descent import resolve_scenario

    env_args = ("render_mode", "max_episode_steps", "info_format")
    overrides = {k: v for k, v in kwargs.items() if k not in env_args}
    resolved = resolve_scenario(scenario, overrides)
    kwargs = {k: v for k, v in kwargs.items() if k in env_args}
    kwargs.setdefault("max_episode_steps", resolved.max_steps)
    check_step_limit(kwargs["max_episode_steps"], resolved)
    return gym.make(env_id, scenario=resolved, **kwargs)


def check_step_limit(max_episode_steps: int | None, scenario: Scenario) -> None:
    """Warn when ``max_episode_steps`` exceeds ``scenario``'s own budget (``time_limit_s``).

    The env truncates at its budget whatever ``TimeLimit`` says, so the larger limit would be
    silently ignored. (A bare ``gym.make(id, max_episode_steps=N)`` cannot be checked: Gymnasium
    gives that number to the ``TimeLimit`` wrapper only, never to the env.)
    """
    budget = scenario.max_steps
    if max_episode_steps is not None and max_episode_steps > budget:
        gym.logger.warn(
            f"max_episode_steps={max_episode_steps} exceeds the scenario's time budget of "
            f"{budget} steps (time_limit_s={scenario.time_limit_s:g}): episodes still end at "
            f"{budget} steps; raise time_limit_s too (time_limit_s={max_episode_steps / 10:g})"
        )
