"""The channel layout: names and indices of observations and actions, per-agent parts and maps.

The one owner of where a value sits in a vector. ``CliffDescent-v0`` observes 25 channels
(:data:`OBS_NAMES`: the 22 sensors of :mod:`cliffbot_env.sensors`, then the task) and takes 8
actions (:data:`ACTION_NAMES`). The PettingZoo form splits both by robot (:data:`AGENTS`): each
robot acts on its own part of the joint action and reads its own sensors, the task, and the
other robots' sensors as received over the radio (:func:`observation_names`). Framework-free:
no Gymnasium or PettingZoo import, so the controller, training and the benchmark use it
without the multi-agent extra.

>>> OBS["time_left"], ACT["winch_l"], N_OBS, N_ACTIONS
(24, 2, 25, 8)
>>> AGENT_ACTION_COLS["anchor_0"]
(2, 4, 5)
"""

from __future__ import annotations

from cliffbot_env.scenario import SENSOR_NAMES

__all__ = [
    "ACT", "ACTION_NAMES", "AGENTS", "AGENT_ACTIONS", "AGENT_ACTION_COLS", "AGENT_SENSORS",
    "AGENT_SENSOR_COLS", "N_ACTIONS", "N_OBS", "N_SENSORS", "N_TASK", "OBS", "OBS_NAMES",
    "SENSOR_NAMES", "STATE_NAMES", "TASK_NAMES", "joint_action_map", "observation_names",
    "team_view_columns",
]  # fmt: skip

#: the task channels after the sensors: current waypoint (m) and the fraction of time left
TASK_NAMES = ("waypoint_x", "waypoint_y", "time_left")
#: every channel of ``CliffDescent-v0``'s observation, in order
OBS_NAMES = (*SENSOR_NAMES, *TASK_NAMES)
#: the joint action, in order: rappeller drive, winches, anchor drives (each in [-1, 1])
ACTION_NAMES = (
    "drive_x", "drive_y", "winch_l", "winch_r",
    "anchor_l_x", "anchor_l_y", "anchor_r_x", "anchor_r_y",
)  # fmt: skip

N_SENSORS = len(SENSOR_NAMES)
N_TASK = len(TASK_NAMES)
N_OBS = len(OBS_NAMES)
N_ACTIONS = len(ACTION_NAMES)
#: observation index of each channel name
OBS = {name: i for i, name in enumerate(OBS_NAMES)}
#: joint-action index of each action name
ACT = {name: i for i, name in enumerate(ACTION_NAMES)}

#: the robots of the PettingZoo form, in ``possible_agents`` order
AGENTS = ("anchor_0", "anchor_1", "rappeller_0")
#: each robot's part of the joint action (names from :data:`ACTION_NAMES`) ...
AGENT_ACTIONS: dict[str, tuple[str, ...]] = {
    "anchor_0": ("winch_l", "anchor_l_x", "anchor_l_y"),
    "anchor_1": ("winch_r", "anchor_r_x", "anchor_r_y"),
    "rappeller_0": ("drive_x", "drive_y"),
}
#: ... and the sensors on its own body (names from :data:`SENSOR_NAMES`), in observation order
AGENT_SENSORS: dict[str, tuple[str, ...]] = {
    "anchor_0": ("phi_anchor_l", "beta_anchor_l", "length_l", "winch_speed_l", "tension_l",
                 "anchor_l_x", "anchor_l_y"),
    "anchor_1": ("phi_anchor_r", "beta_anchor_r", "length_r", "winch_speed_r", "tension_r",
                 "anchor_r_x", "anchor_r_y"),
    "rappeller_0": ("phi_rappeller_l", "beta_rappeller_l", "phi_rappeller_r", "beta_rappeller_r",
                    "wheel_speed", "steer_cos", "steer_sin", "inclinometer"),
}  # fmt: skip
#: joint-action indices of each robot's action entries
AGENT_ACTION_COLS = {a: tuple(ACT[n] for n in names) for a, names in AGENT_ACTIONS.items()}
#: observation indices of each robot's own sensors
AGENT_SENSOR_COLS = {a: tuple(OBS[n] for n in names) for a, names in AGENT_SENSORS.items()}
#: the PettingZoo env's ``state()``: ground-truth sensors, the task, true position and velocity
STATE_NAMES = (*OBS_NAMES, "pos_x", "pos_y", "vel_x", "vel_y")


def observation_names(agent: str) -> tuple[str, ...]:
    """The channel names of ``agent``'s PettingZoo observation, in order.

    Its own sensors, the task, each other robot's sensors as ``"<robot>.<sensor>"`` (in
    :data:`AGENTS` order), then the age of the last message from each other robot.

    >>> observation_names("rappeller_0")[:9]
    ('phi_rappeller_l', 'beta_rappeller_l', 'phi_rappeller_r', 'beta_rappeller_r', \
'wheel_speed', 'steer_cos', 'steer_sin', 'inclinometer', 'waypoint_x')
    """
    others = [a for a in AGENTS if a != agent]
    names = [*AGENT_SENSORS[agent], *TASK_NAMES]
    for other in others:
        names += [f"{other}.{name}" for name in AGENT_SENSORS[other]]
    return (*names, *(f"{other}.age" for other in others))


def joint_action_map() -> list[tuple[int, int]]:
    """For each joint-action entry, ``(agent index in AGENTS, entry of that agent's action)``."""
    where = {name: (k, i) for k, a in enumerate(AGENTS) for i, name in enumerate(AGENT_ACTIONS[a])}
    return [where[name] for name in ACTION_NAMES]


def team_view_columns(agent: str) -> tuple[int, ...]:
    """Indices into ``agent``'s observation that rebuild the joint observation (25 channels).

    A robot's own readings where it has them, the radio's copies of the others'.
    """
    where: dict[str, int] = {}
    for i, name in enumerate(observation_names(agent)):
        where.setdefault(name.split(".")[-1], i)  # own readings come first
    return tuple(where[name] for name in OBS_NAMES)
