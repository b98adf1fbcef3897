"""The pymunk simulation of the cliff plane (no learning concepts here)."""

from cliffbot_env.sim.world import CONTROL_DT, SLACK_TENSION, Sim

__all__ = ["CONTROL_DT", "SLACK_TENSION", "Sim"]
