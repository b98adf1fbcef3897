"""``cliff_descent_v0``: the cliff-descent team as a PettingZoo environment (three agents).

In the style of ``pettingzoo.butterfly.pistonball_v6``::

    from cliffbot_env import cliff_descent_v0

    env = cliff_descent_v0.parallel_env(max_cycles=600, scenario="default", radio=None)
    observations, infos = env.reset(seed=0)
    while env.agents:
        actions = {agent: env.action_space(agent).sample() for agent in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)

* ``parallel_env(**kwargs)``: the native :class:`~cliffbot_env.envs.team.CliffDescentTeamEnv`
  (all robots act at once; the documentation of agents, spaces, radio, state and reward is its
  docstring).
* ``raw_env(**kwargs)``: the AEC form without wrappers,
  ``pettingzoo.utils.conversions.parallel_to_aec_wrapper(parallel_env(**kwargs))``.
* ``env(**kwargs)``: the AEC form to use, ``raw_env`` wrapped in
  :class:`~cliffbot_env.envs.team.ActionCheckWrapper` (bad actions raise ``ValueError`` naming
  the agent at the call that passes them) and ``OrderEnforcingWrapper``; this is what
  ``parallel_to_aec`` builds, with the action check in between. PettingZoo's
  ``ClipOutOfBoundsWrapper`` (warns on every out-of-range action and asserts on NaN) and
  ``AssertOutOfBoundsWrapper`` (asserts) are not used: the env clips finite values itself,
  exactly as ``CliffDescent-v0`` does, and raises ``ValueError`` on NaN, infinity or a wrong
  shape, so the AEC and parallel forms behave the same.

Each takes ``max_cycles`` (default 600, as ``CliffDescent-v0``'s ``max_episode_steps``: the
episode is truncated after that many cycles or when the scenario's ``time_limit_s`` runs out,
whichever comes first; ``None``: the time limit alone), ``scenario``, ``render_mode``, ``radio``
and scenario overrides as keyword arguments.

Importing this module registers the environments with PettingZoo's registry where the installed
PettingZoo has one (1.27+; idempotent), in the ``aec`` and ``parallel`` registries, one id per
``CliffDescent*`` Gymnasium variant with the same scenario and step budget:

==================================  ===================  ==========
id                                  scenario             max_cycles
==================================  ===================  ==========
``cliffbot/cliff_descent_v0``       ``default``          600
``cliffbot/cliff_descent_hard_v0``  ``hard``             900
``cliffbot/cliff_descent_mars_v0``  ``mars``             600
``cliffbot/cliff_descent_lab_v0``   ``lab_triangle_60``  600
``cliffbot/cliff_descent_field_v0`` ``field_cliff``      4000
==================================  ===================  ==========

``pettingzoo.make("parallel", "cliffbot/cliff_descent_v0", radio={"dropout": 0.2})`` after
``import cliffbot_env.cliff_descent_v0``.
"""

from __future__ import annotations

import re
from typing import Any

import pettingzoo
from pettingzoo.utils import wrappers
from pettingzoo.utils.conversions import parallel_to_aec_wrapper

from cliffbot_env import VARIANTS
from cliffbot_env.envs.team import ActionCheckWrapper, CliffDescentTeamEnv

__all__ = ["CliffDescentTeamEnv", "env", "parallel_env", "raw_env", "register_envs"]


def parallel_env(**kwargs: Any) -> CliffDescentTeamEnv:
    """The parallel (native) form: ``CliffDescentTeamEnv(**kwargs)``."""
    return CliffDescentTeamEnv(**kwargs)


def raw_env(**kwargs: Any) -> pettingzoo.AECEnv:
    """The AEC form without wrappers."""
    return parallel_to_aec_wrapper(parallel_env(**kwargs))


def env(**kwargs: Any) -> pettingzoo.AECEnv:
    """The AEC form with the action check and the order-enforcing wrapper."""
    return wrappers.OrderEnforcingWrapper(ActionCheckWrapper(raw_env(**kwargs)))


def _pz_name(gym_id: str) -> str:
    """``CliffDescentHard-v0`` -> ``cliff_descent_hard_v0``."""
    name, version = gym_id.rsplit("-", 1)
    return re.sub(r"(?<!^)(?=[A-Z])", "_", name).lower() + "_" + version


def register_envs() -> None:
    """Register every variant with PettingZoo's registry, if it has one (safe to call twice)."""
    if not hasattr(pettingzoo, "register"):
        return
    for gym_id, (scenario, steps) in VARIANTS.items():
        env_id = f"cliffbot/{_pz_name(gym_id)}"
        for env_type, fn in (("aec", "env"), ("parallel", "parallel_env")):
            try:
                pettingzoo.spec(env_type, env_id)
                continue  # already registered
            except Exception:  # the registry's "not found" errors
                pass
            pettingzoo.register(
                env_type,
                env_id,
                entry_point=f"{__name__}:{fn}",
                max_cycles=steps,
                kwargs={"scenario": scenario},
            )


register_envs()
