"""Avoid Singularities (paper sections 3.3 and 4.1, Fig. 4).

Detection with a static model: the tether forces that hold the rappeller against down-slope
gravity ``W = m g sin(alpha)``, solved exactly for two tethers,

    F_L e_L + F_R e_R = (-W, 0),    e_i = -(unit vector of tether i at the rappeller),

which below the anchors' midpoint is the paper's ``m g sin(alpha) / (2 cos(phi))``
(:func:`symmetric_force`) and grows without bound as ``phi -> 90 deg`` (the rappeller near the
anchors' line). The angles are the ones at the rappeller gimbal (the direction the rappeller is
pulled, right also for a caught tether), ``alpha`` the inclinometer's, ``m`` and ``g`` a priori.

When the larger force (model or load cell) exceeds ``singular_enter * F_max`` the behavior
takes over: the rappeller
halts, the anchors retreat from the edge (``-x``) and the winches pay out so the rappeller is
held in place (Velocity Sync with the anchors' velocity). It hands back when the force is below
``singular_exit * F_max``. Fixed winches cannot retreat, nor can anchors past ``max_retreat``:
then the team holds (aborts).
"""

from __future__ import annotations

from dataclasses import dataclass

from baselines.communicate import TeamState
from baselines.params import Params, TeamConfig
from cliffbot_env import geometry

Vec = tuple[float, float]


def static_tensions(
    phi_l: float, phi_r: float, slope: float, mass: float, gravity: float
) -> tuple[float, float]:
    """Static tether forces (N) of two straight tethers at angles ``phi_l``, ``phi_r`` at the
    rappeller: :func:`cliffbot_env.geometry.static_tensions` (negative: the tether would push;
    ``inf``: parallel tethers)."""
    return geometry.static_tensions(mass, gravity, slope, phi_l, phi_r)


def symmetric_force(phi: float, slope: float, mass: float, gravity: float) -> float:
    """The paper's ``m g sin(alpha) / (2 cos(phi))`` (N), section 3.3: both tethers at ``phi``
    (:func:`cliffbot_env.geometry.static_tension_midpoint`)."""
    return geometry.static_tension_midpoint(mass, gravity, slope, phi)


@dataclass(frozen=True)
class SingularityOutput:
    """What Avoid Singularities asks for this step.

    Attributes:
        active: whether the behavior has taken over.
        force: the larger static tether force (N).
        tensions: both static tether forces (N); negative means the tether would go slack.
        anchor_velocity: the anchors' velocity (m/s, the same for both) while active.
        hold: the team cannot retreat (fixed winches or at the retreat limit): abort and hold.
    """

    active: bool
    force: float
    tensions: tuple[float, float] = (0.0, 0.0)
    anchor_velocity: Vec = (0.0, 0.0)
    hold: bool = False


def avoid_singularities(
    state: TeamState,
    was_active: bool,
    config: TeamConfig,
    params: Params,
    caught: tuple[bool, bool] = (False, False),
) -> SingularityOutput:
    """Detect a tether singularity and command the retreat of Fig. 4.

    The force compared with the thresholds is the larger of the static model's and the load
    cells' (the model misses the wheels' and the dynamic share; the cells lag a step). With a
    tether caught on a rock the corner, not the anchor, holds that tether: a retreat cannot
    help, so the behavior leaves it to Avoid Tether Catch and only holds the team if the force
    passes ``F_max`` itself.

    Args:
        state: the team snapshot (angles at the rappeller, inclinometer, load cells, anchors).
        was_active: whether the behavior was active last step (hysteresis).
        config: ``mass``, ``gravity``, ``f_max``, ``anchor_speed``, ``anchor_x0``.
        params: ``singular_enter``, ``singular_exit``, ``retreat_speed_frac``, ``max_retreat``.
        caught: per tether, whether it is caught on a rock.
    """
    f_l, f_r = static_tensions(
        state.rappeller.phi_l, state.rappeller.phi_r, state.rappeller.slope, config.mass,
        config.gravity,
    )  # fmt: skip
    force = max(f_l, f_r, state.left.tension, state.right.tension)
    if any(caught):
        hold = force > config.f_max
        return SingularityOutput(hold, force, (f_l, f_r), hold=hold)
    limit = (params.singular_exit if was_active else params.singular_enter) * config.f_max
    if force <= limit:
        return SingularityOutput(False, force, (f_l, f_r))
    behind = min(state.left.x, state.right.x) <= config.anchor_x0 - params.max_retreat
    if config.fixed_anchors or behind:
        return SingularityOutput(True, force, (f_l, f_r), hold=True)
    speed = params.retreat_speed_frac * config.anchor_speed
    return SingularityOutput(True, force, (f_l, f_r), anchor_velocity=(-speed, 0.0))
