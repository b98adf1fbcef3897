"""The decentralised form of the controller: each robot of the PettingZoo env runs its own part.

As on the paper's robots (section 4.1, Communicate), robot ``r`` knows its own sensors and the
team state it last received over the radio. It rebuilds the team's view from those (its own
readings where it has them, the radio's copies for the others'), runs the behavior hierarchy
with its own memory, and applies only its own part of the team command. With the default clean
radio every robot sees exactly ``CliffDescent-v0``'s observation, so the two forms command the
same actions; with latency or dropout each robot acts on stale team state, which is the fault
worth studying.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from baselines.controller import BehaviorController
from cliffbot_env.layout import AGENT_ACTION_COLS, AGENTS, team_view_columns


class DecentralisedController:
    """:class:`BehaviorController` run by each robot on its own view (PettingZoo agents).

    ``act(observations)`` maps the parallel env's ``{agent: obs}`` to ``{agent: action}``;
    ``reset()`` starts a new episode. Parameters are those of :class:`BehaviorController`.
    """

    def __init__(self, scenario: Any = None, **params: Any) -> None:
        self.robots = {a: BehaviorController(scenario, **params) for a in AGENTS}
        self._view = {a: np.array(team_view_columns(a)) for a in AGENTS}
        self._part = {a: list(AGENT_ACTION_COLS[a]) for a in AGENTS}
        self._start = True

    def reset(self) -> None:
        """Forget every robot's memory (call at the start of each episode)."""
        self._start = True

    def team_view(self, agent: str, obs: np.ndarray) -> np.ndarray:
        """``agent``'s rebuilt team observation (``CliffDescent-v0``'s layout)."""
        return np.asarray(obs, dtype=np.float32)[self._view[agent]]

    def act(self, observations: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Each robot's own action from its own observation."""
        start = np.array([self._start])
        self._start = False
        out = {}
        for agent, obs in observations.items():
            joint, _ = self.robots[agent].predict(self.team_view(agent, obs), episode_start=start)
            out[agent] = np.asarray(joint, dtype=np.float32)[self._part[agent]]
        return out
