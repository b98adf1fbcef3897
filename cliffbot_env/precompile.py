"""Compile every compiled function of the package once, so that later processes load them.

numba compiles a function at its first call and keeps the machine code in its cache folder
(``cache=True``; :mod:`cliffbot_env.compiled_cache` empties it when the sources change). A
process that finds the cache empty spends about 20 s compiling the kernels, and processes
that start together before any of them has written the cache each compile them all. Run
this once first (after installing, after an edit, before a parallel test run):

    python -m cliffbot_env.precompile

It steps each kind of env briefly, which calls every compiled function with the argument
types the envs use: the single env on a face with a rock and bumps, driven into the rock
(pymunk's contacts) with float64 and float32 actions, the batched env, and the PettingZoo
team env with its state and its batch of teams. Returns in about a second when the cache is
full.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from cliffbot_env.envs.cliff_descent import CliffDescentEnv
from cliffbot_env.envs.team import CliffDescentTeamEnv
from cliffbot_env.envs.team_vector import CliffDescentTeamVectorEnv
from cliffbot_env.envs.vector import CliffDescentVectorEnv
from cliffbot_env.scenario import Rock, make_scenario


def precompile() -> float:
    """Step every kind of env briefly (compiling what the cache lacks); the seconds it took."""
    t0 = time.perf_counter()
    base = make_scenario("default")  # a rock just below the start (0.8, 2.0), and bumps
    rock = Rock(((1.0, 1.8), (1.3, 1.8), (1.3, 2.2), (1.0, 2.2)))
    bumpy = dataclasses.replace(
        base, randomize=None, rocks=(rock,), bumps=make_scenario("bump_vertical_60").bumps
    )
    env = CliffDescentEnv(bumpy)
    env.reset(seed=0)
    down = np.array([1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0])  # into the rock, lines paid out
    for action in (down, down.astype(np.float32)):  # both action types the envs are given
        for _ in range(20):
            env.step(action)
    venv = CliffDescentVectorEnv(2, bumpy)
    venv.reset(seed=0)
    for _ in range(3):
        venv.step(np.zeros((2, 8)))
    team = CliffDescentTeamEnv()
    team.reset(seed=0)
    team.step({agent: team.action_space(agent).sample() for agent in team.agents})
    team.state()
    teams = CliffDescentTeamVectorEnv(2, with_state=True)
    teams.reset([0, 1])
    teams.step(np.zeros((2, 8)))
    for e in (env, venv, team, teams):
        e.close()
    return time.perf_counter() - t0


if __name__ == "__main__":
    print(f"cliffbot_env: compiled functions ready in {precompile():.1f} s")
