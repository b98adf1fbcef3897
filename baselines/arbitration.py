"""Arbitration (paper section 4.2): one behavior decides the team's motion.

"The output of the command fusion described above, the Haul behavior, and the Avoid Singularities
behavior are considered in the arbitration decision. The Avoid Singularities behavior takes
priority, followed by the Haul behavior. If neither of these behaviors is active, the output of
the above command fusion is passed to the Velocity Sync behavior."

The winner fixes three things, handed on to Velocity Sync: the rappeller's drive command, the
rappeller velocity the winches follow, and the anchors' velocities.

==============  ==============  ===================  ===============================
mode            drive           winches follow       anchors
==============  ==============  ===================  ===============================
singularity     halt            measured velocity    retreat (-x)
haul            desired         filtered desired     fusion's (catch shift/placement)
fusion          desired         measured velocity    fusion's
abort           halt            measured velocity    still
==============  ==============  ===================  ===============================

``abort`` is the paper's "abort and wait for outside instruction": no acceptable heading, or a
singularity the team cannot retreat from.
"""

from __future__ import annotations

from dataclasses import dataclass

from baselines.avoid_singularities import SingularityOutput
from baselines.haul import HaulOutput

Vec = tuple[float, float]
STILL: tuple[Vec, Vec] = ((0.0, 0.0), (0.0, 0.0))


@dataclass(frozen=True)
class Decision:
    """The arbitrated motion, before Velocity Sync.

    Attributes:
        mode: ``"singularity"``, ``"haul"``, ``"fusion"`` or ``"abort"``.
        drive: the rappeller's desired velocity (m/s).
        follow: the rappeller velocity the winches follow (m/s).
        anchors: left and right anchor velocities (m/s).
    """

    mode: str
    drive: Vec
    follow: Vec
    anchors: tuple[Vec, Vec]


def arbitrate(
    singular: SingularityOutput,
    haul: HaulOutput,
    desired: Vec | None,
    measured: Vec,
    anchors: tuple[Vec, Vec],
) -> Decision:
    """Avoid Singularities over Haul over the fused output.

    Args:
        singular: Avoid Singularities' output.
        haul: Haul's output.
        desired: the fused desired rappeller velocity (m/s); ``None`` when fusion found no
            acceptable heading.
        measured: the rappeller velocity from the wheel encoders (m/s).
        anchors: the anchors' velocities from the fused level (tether-catch shift, placement).
    """
    if singular.active:
        if singular.hold:
            return Decision("abort", (0.0, 0.0), measured, STILL)
        retreat = singular.anchor_velocity
        return Decision("singularity", (0.0, 0.0), measured, (retreat, retreat))
    if desired is None:
        return Decision("abort", (0.0, 0.0), measured, STILL)
    if haul.active:
        return Decision("haul", desired, haul.velocity, anchors)
    return Decision("fusion", desired, measured, anchors)
