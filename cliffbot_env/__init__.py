"""cliffbot: cooperative cliff-descent robots as Gymnasium and PettingZoo environments.

``import cliffbot_env`` registers the Gymnasium environments (idempotent):

============================  =====================  ==================
id                            scenario               max_episode_steps
============================  =====================  ==================
``CliffDescent-v0``           ``default``            600 (60 s)
``CliffDescentHard-v0``       ``hard``               900
``CliffDescentMars-v0``       ``mars``               600
``CliffDescentLab-v0``        ``lab_triangle_60``    600
``CliffDescentField-v0``      ``field_cliff``        4000
============================  =====================  ==================

Use ``gym.make("CliffDescent-v0")`` after ``import cliffbot_env``, or
``gym.make("cliffbot_env:CliffDescent-v0")`` with no import (the form that survives a spawned
subprocess, e.g. SB3's ``SubprocVecEnv``).
"""

from __future__ import annotations

import gymnasium as gym

from cliffbot_env.scenario import Scenario, ScenarioError, make_scenario

__version__ = "0.1.0"
__all__ = ["Scenario", "ScenarioError", "make_scenario", "register_envs", "__version__"]

ENTRY = "cliffbot_env.envs.cliff_descent:CliffDescentEnv"
VARIANTS = {
    "CliffDescent-v0": ("default", 600),
    "CliffDescentHard-v0": ("hard", 900),
    "CliffDescentMars-v0": ("mars", 600),
    "CliffDescentLab-v0": ("lab_triangle_60", 600),
    "CliffDescentField-v0": ("field_cliff", 4000),
}


def register_envs() -> None:
    """Register every cliffbot env id with Gymnasium (safe to call twice)."""
    for env_id, (scenario, steps) in VARIANTS.items():
        if env_id not in gym.registry:
            gym.register(
                env_id, entry_point=ENTRY, max_episode_steps=steps, kwargs={"scenario": scenario}
            )


register_envs()
