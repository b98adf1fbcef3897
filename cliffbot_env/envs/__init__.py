"""The environments: thin layers over :mod:`cliffbot_env.sim` and :mod:`cliffbot_env.task`."""

from cliffbot_env.envs.cliff_descent import CliffDescentEnv

__all__ = ["CliffDescentEnv"]
