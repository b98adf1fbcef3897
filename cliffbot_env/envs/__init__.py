"""The environments: thin layers over :mod:`cliffbot_env.sim` and :mod:`cliffbot_env.task`.

``CliffDescentEnv`` is the Gymnasium env of the whole team; ``CliffDescentTeamEnv`` (in
:mod:`cliffbot_env.envs.team`, needs pettingzoo) is the three-agent PettingZoo ParallelEnv,
usually made through :mod:`cliffbot_env.cliff_descent_v0`. :mod:`cliffbot_env.envs.vector`
steps N Gymnasium teams' physics in one kernel call, :mod:`cliffbot_env.envs.team_vector`
N PettingZoo teams through it (arrays of every robot's observation).
"""

from cliffbot_env.envs.cliff_descent import CliffDescentEnv

__all__ = ["CliffDescentEnv", "CliffDescentTeamEnv"]


def __getattr__(name: str):
    if name == "CliffDescentTeamEnv":  # lazy: pettingzoo is an optional extra
        from cliffbot_env.envs.team import CliffDescentTeamEnv

        return CliffDescentTeamEnv
    raise AttributeError(name)
