"""Parameters of the behavior controller, and what the team knows a priori.

:class:`Params` holds every gain, threshold and membership width of the controller. The paper
gives few numbers (the 10 Hz radio, the Fig. 6 fusion example, the static-force test); the rest
are our choices, each justified in the attribute's description. :class:`TeamConfig` is the
configuration a real team would know before the mission (robot masses, limits, tether
properties, the a priori workspace map); it is read from the scenario given to the controller.
Everything that is randomised per episode (slope, anchor spacing, positions) is measured.
"""

from __future__ import annotations

import math
import typing
from collections.abc import Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any

Polygon = tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class Params:
    """Gains, thresholds and membership functions of the behavior controller.

    Motion to Goal and position estimate:
        goal_half_width_deg: half-width of the triangular Motion-to-Goal heading membership
            centred on the goal direction. 7.5 deg is the width that gives Fig. 6's -2.5 deg
            (docs/design.md, Reconstructions).
        goal_widening_deg: half-widths tried in turn when the fused membership with the narrow
            one is empty (the goal direction points into an unsafe region); only when all are
            empty does the team abort. Ours: the paper aborts at once (``()``), which stops a
            rappeller that could still slide along a boundary or round a mapped rock toward its
            goal (100 deg lets it follow a rock's face; ``rock_field`` needs it).
        slow_radius: within this distance of the goal (m) the speed falls linearly, so the
            rappeller does not overshoot a small tolerance (the lab's is 2 cm). Ours; 0 drives
            at cruise speed up to the goal (the paper's).
        min_speed_frac: floor of that ramp, a fraction of the top speed, so it never stalls.
        speed_frac: cruise speed as a fraction of the rappeller's top speed.
        position_from: ``"fused"`` (weighted least squares over both ends' angles and both
            lengths, Appendix eq. 15-16), ``"angles"`` (the paper's: tether angles only, eq. 16)
            or ``"lengths"`` (eq. 15 only).
        sigma_phi_deg: angle reading error assumed by the estimator (deg): four times the
            presets' 0.5 deg gimbal noise, for the follower friction of section 6 (Fig. 13's
            errors reach 10 deg); the 1 cm length encoders then carry the fix wherever their
            geometry is good, the angles where it is not (near the top, across the slope).
        sigma_length: tether-length error assumed by the estimator (m); the encoder's 1 cm.
        robust_k: Huber threshold of the estimator, in units of sigma: readings further off
            than this (a sticking angle follower) are down-weighted. 1 rather than the usual
            1.345-2: on ``sensor_0deg_low`` (a 0-10 deg left-angle error) k = 2 reached the
            2 cm tolerance in 7 of 10 seeds, k = 1 in 10 of 10, with no loss on ``default``.
            ``None``: every reading keeps its full weight (plain least squares, the paper's).
        position_tau: time constant (s) of the filter that predicts the position with the
            winch-encoder velocity and corrects it toward each new fix; 0.3 s cuts the fix's
            noise by 2.5 and lags a 1 cm/step motion by nothing (the prediction carries it).
            0 uses each fix as it is (the paper's controller).
        anchor_tau: time constant (s) of the same filter on the anchors' reported positions
            (predicted with their commanded velocities); 0 uses the reports as they are.
    Calibration (at deployment, while the tethers are still straight):
        calibration_steps: steps at the episode's start over which the sensors are calibrated
            (3 s): the tethers start straight, so a gimbal's zero offset shows as a constant
            difference between its reading and the angle the lengths imply.
        calibrate_angles: estimate each tether-angle channel's offset (reading minus the
            angle at the position trilaterated from the lengths, averaged over the calibration
            steps) and subtract it afterwards (the ``hard`` preset draws offsets of +-5 deg per
            channel). The catch detector also zeroes each tether's bend over the same steps
            (a relative bias of its two gimbals would otherwise read as a permanent catch).
    Maintain Safe Heading:
        look_ahead: a heading is forbidden if moving this far (m) along it enters an unsafe
            region; 10 cm is 1-2 s of motion, beyond one step of the steering loop. Within
            this distance of the target only the way to it is tested (a heading that stops at
            a target on the map's boundary enters nothing, as the paper's rule has it).
        side_margin: the safe workspace stops this far (m) inside the anchors' span; near
            ``y = 0`` or ``y = w`` one tether carries all the load (a singularity, section 3.3).
        edge_margin: the safe workspace starts this far (m) below the cliff edge ``x = 0``
            (the rappeller's 10 cm radius plus 5 cm).
        body_clearance: added (m) to the rappeller's radius when the unsafe regions and the
            mapped rocks are grown into the regions its centre must not enter (3 cm: a margin
            for the position estimate's error, small enough to reach waypoints beside rocks).
        use_rock_map: put the scenario's rocks in the a priori map as regions the rappeller's
            body avoids (rocks big enough to catch a tether are visible from the plateau).
            Tethers still catch on them: that is Avoid Tether Catch's job.
    Avoid Tether Catch:
        catch_threshold_deg: a tether is caught when its angles at the anchor and at the
            rappeller differ by more than this (assumed; docs/design.md, Reconstructions).
        catch_confirm: consecutive steps the filtered difference must stay over the
            threshold (0.5 s): a catch persists, noise does not.
        catch_tau: time constant (s) of the low-pass filter on the difference.
        catch_noise_k: the threshold rises to this many standard deviations of the filtered,
            offset-corrected difference when the angle sensors are noisy. With the Fig. 13
            presets' +-10 deg errors on both gimbals of one tether, k = 4 raised false catches
            in 2 of 200 simulated 60 s episodes of noise alone, k = 5 in none; a noise-free 4
            deg catch is still confirmed 1 s after it happens.
        obstacle_radius: radius (m) of the unsafe disc kept around each estimated corner.
        corner_min_distance: an estimated corner closer than this (m) to either end of the
            tether, or above the edge, is rejected as angle noise.
        subgoal_distance: the sub-goal lies this far (m) from the corner toward the anchor of
            the uncaught tether (Fig. 5, lower left).
        subgoal_tolerance: the sub-goal counts as reached within this distance (m).
        field_goal_gain: weight of the attractive (positive) potential at the sub-goal
            (conic: its gradient has unit magnitude everywhere).
        field_repulse_gain: weight of the repulsive (negative) potentials at the obstacle, the
            anchors and the point where the catch was detected (Khatib's 1/rho form).
        field_influence: range (m) of the repulsive potentials.
        field_half_width_deg: half-width of the triangular heading membership centred on the
            potential field's descent direction.
    Avoid Singularities:
        singular_enter: the behavior takes over when the static tether force exceeds this
            fraction of ``F_max`` (ours: a 10% margin for the force rising while the team
            reacts; the paper's test is the force against ``F_max`` itself, 1).
        singular_exit: it hands back once the force is below this fraction (hysteresis).
        retreat_speed_frac: anchors retreat at this fraction of their top speed (Fig. 4).
        max_retreat: anchors retreat at most this far (m) behind their start line.
    Haul:
        haul_rel: Haul is active when the desired and measured velocities differ by more than
            this fraction of the desired speed ("distinctly different")...
        haul_abs: ...and by more than this absolute amount (m/s), above encoder noise.
        haul_align_deg: only while the wheels point within this angle of the desired heading,
            so that a turn in place (section 7.1) is not mistaken for a stall.
        haul_confirm: consecutive steps the discrepancy must persist.
        haul_tau: time constant (s) of the first-order low-pass filter on the velocity used
            for the winch speeds ("to prevent jerk in the transition").
    Velocity Sync:
        take_up_speed: a tether that reads slack (tension below ``slack_tension`` while the
            static model says it should carry load) is reeled in at this extra speed (m/s):
            the winch's low-level keep-tension loop (stability requirement 1, section 3.1).
        slack_tension: load-cell tension (N) below which a tether counts as slack.
    Anchor placement (section 6, off by default):
        place_vertical_deg: a leg within this angle of straight down or up is a "0 deg
            traverse": the anchors close in; otherwise they spread for tether angles near 45 deg.
        place_narrow_phi_deg: tether angle at the leg's far end aimed at for 0 deg traverses.
        place_general_phi_deg: tether angle at the leg's middle aimed at for general motion.
        place_min_half_span: the anchors never come closer than twice this (m).
        place_margin: the rappeller and the goal stay this far (m) inside the anchors' span.
        place_gain: proportional gain (1/s) of the anchors' motion toward their targets.
        place_room: how far (m) beyond their start positions the anchors may move across.
    """

    goal_half_width_deg: float = 7.5
    goal_widening_deg: tuple[float, ...] = (15.0, 30.0, 60.0, 100.0)
    slow_radius: float = 0.15
    min_speed_frac: float = 0.2
    speed_frac: float = 1.0
    position_from: str = "fused"
    sigma_phi_deg: float = 2.0
    sigma_length: float = 0.01
    robust_k: float | None = 1.0
    position_tau: float = 0.3
    anchor_tau: float = 1.0

    calibration_steps: int = 30
    calibrate_angles: bool = True

    look_ahead: float = 0.10
    side_margin: float = 0.10
    edge_margin: float = 0.15
    body_clearance: float = 0.03
    use_rock_map: bool = True

    catch_threshold_deg: float = 3.0
    catch_confirm: int = 5
    catch_tau: float = 0.5
    catch_noise_k: float = 5.0
    obstacle_radius: float = 0.25
    corner_min_distance: float = 0.15
    subgoal_distance: float = 0.6
    subgoal_tolerance: float = 0.1
    field_goal_gain: float = 1.0
    field_repulse_gain: float = 0.02
    field_influence: float = 0.5
    field_half_width_deg: float = 20.0

    singular_enter: float = 0.9
    singular_exit: float = 0.75
    retreat_speed_frac: float = 1.0
    max_retreat: float = 5.0

    haul_rel: float = 0.5
    haul_abs: float = 0.01
    haul_align_deg: float = 15.0
    haul_confirm: int = 3
    haul_tau: float = 0.5

    take_up_speed: float = 0.01
    slack_tension: float = 2.0

    place_vertical_deg: float = 30.0
    place_narrow_phi_deg: float = 15.0
    place_general_phi_deg: float = 45.0
    place_min_half_span: float = 0.5
    place_margin: float = 0.3
    place_gain: float = 0.5
    place_room: float = 2.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "goal_widening_deg", tuple(self.goal_widening_deg))  # from YAML
        if self.position_from not in ("fused", "angles", "lengths"):
            raise ValueError(f"position_from={self.position_from!r}: fused, angles or lengths")
        if not 0.0 < self.singular_exit < self.singular_enter:
            raise ValueError("need 0 < singular_exit < singular_enter")
        if self.robust_k is not None and not self.robust_k > 0.0:
            raise ValueError(f"robust_k={self.robust_k!r}: a positive number or None")
        if self.slow_radius < 0.0:
            raise ValueError(f"slow_radius={self.slow_radius!r} must be >= 0")

    @classmethod
    def names(cls) -> set[str]:
        """The names of all parameters."""
        return {f.name for f in fields(cls)}


@dataclass(frozen=True)
class TeamConfig:
    """What the team knows before the mission (never per-episode randomised quantities).

    Attributes:
        mass: rappeller mass (kg).
        gravity: gravitational acceleration (m/s^2).
        radius: rappeller collision radius (m).
        max_speed: rappeller drive speed limit (m/s); action 0-1 scale.
        winch_speed: winch speed limit (m/s); action 2-3 scale.
        anchor_speed: anchor speed limit (m/s); action 4-7 scale; 0 for fixed winches.
        f_max: safe working tension, the singularity limit (N).
        ea: tether axial stiffness EA (N), for the stretch correction of lengths.
        min_length: length below which the tether stiffness stops growing (m).
        length: extent of the mapped face down the slope (m).
        anchor_x0: the anchors' start line (m), the reference of the retreat limit.
        unsafe: a priori unsafe regions (convex polygons, m).
        rocks: mapped rocks (convex polygons, m).
        dt: control step (s).
    """

    mass: float = 10.0
    gravity: float = 9.81
    radius: float = 0.1
    max_speed: float = 0.1
    winch_speed: float = 0.2
    anchor_speed: float = 0.1
    f_max: float = 200.0
    ea: float = 2.0e4
    min_length: float = 0.3
    length: float = 6.0
    anchor_x0: float = -0.5
    unsafe: tuple[Polygon, ...] = field(default=())
    rocks: tuple[Polygon, ...] = field(default=())
    dt: float = 0.1

    @property
    def fixed_anchors(self) -> bool:
        """Whether the anchors are fixed winches (the lab)."""
        return self.anchor_speed <= 0.0

    @classmethod
    def from_scenario(cls, s: Any) -> TeamConfig:
        """The a priori part of a :class:`cliffbot_env.scenario.Scenario`.

        Args:
            s: the scenario (its randomisation ranges and per-episode values are not used).
        """
        return cls(
            mass=s.rappeller.mass,
            gravity=s.gravity,
            radius=s.rappeller.radius,
            max_speed=s.rappeller.max_speed,
            winch_speed=s.tether.winch_speed,
            anchor_speed=s.anchor.max_speed,
            f_max=s.tether.f_max,
            ea=s.tether.ea,
            min_length=s.tether.min_length,
            length=s.length,
            anchor_x0=s.anchor_x,
            unsafe=tuple(tuple(r.vertices) for r in s.unsafe),
            rocks=tuple(tuple(r.vertices) for r in s.rocks),
        )


#: The paper's controller as published (Mumm et al. 2004): each field the paper decides, set as
#: it says; every other field is :class:`Params`' (the paper gives no number for it).
PAPER = Params(
    position_from="angles",  # "position of the rover using tether angles" (4.1, eq. 16)
    robust_k=None,  # a plain fit of the angles: no down-weighting of a sticking follower
    calibrate_angles=False,  # no calibration step is described
    position_tau=0.0,  # no filter of the position ...
    anchor_tau=0.0,  # ... or of the anchors' reports is described
    goal_widening_deg=(),  # "no acceptable rappeller heading [...] abort" (4.2)
    slow_radius=0.0,  # no slow-down near the goal is described
    singular_enter=1.0,  # "static tether force [...] <= F_max" (4.1)
)

#: The controller's parameter presets, by policy name: ``behavior`` (ours, the benchmark's
#: reference) and ``behavior-paper`` (:data:`PAPER`). Nothing else differs between them.
PRESETS: dict[str, Params] = {"behavior": Params(), "behavior-paper": PAPER}


#: Each departure of ``behavior`` from :data:`PAPER`: ``(what it is, the fields that make it)``.
#: Together they cover every field where the two presets differ (a test holds this); turning
#: one off sets its fields to :data:`PAPER`'s values (``scripts/ablation.py`` measures each).
DEPARTURES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("position from angles and lengths (the paper: angles only)", ("position_from",)),
    ("robust (Huber) weights in the position fit", ("robust_k",)),
    ("angle calibration at deployment", ("calibrate_angles",)),
    ("position filter", ("position_tau",)),
    ("anchor-report filter", ("anchor_tau",)),
    ("goal-membership widening before an abort", ("goal_widening_deg",)),
    ("slow-down radius near the goal", ("slow_radius",)),
    ("Avoid Singularities at 0.9 F_max (the paper: F_max)", ("singular_enter",)),
)


def departure_off(fields_: Sequence[str]) -> dict[str, Any]:
    """The overrides of ``behavior`` that turn one departure off: ``PAPER``'s values.

    Args:
        fields_: the departure's fields (an entry of :data:`DEPARTURES`).
    """
    return {name: getattr(PAPER, name) for name in fields_}


def preset_overrides(name: str) -> dict[str, Any]:
    """The fields where preset ``name`` differs from :class:`Params`' defaults.

    Args:
        name: a key of :data:`PRESETS`.
    """
    base, preset = Params(), PRESETS[name]
    return {
        f.name: getattr(preset, f.name)
        for f in fields(Params)
        if getattr(preset, f.name) != getattr(base, f.name)
    }


def split_params(kwargs: dict[str, Any], preset: str = "behavior") -> Params:
    """Build :class:`Params` from a preset and keyword arguments, naming any unknown one.

    Args:
        kwargs: parameter names and values, on top of the preset's.
        preset: a key of :data:`PRESETS`.
    """
    if preset not in PRESETS:
        raise ValueError(f"unknown controller preset {preset!r}; presets are {', '.join(PRESETS)}")
    unknown = set(kwargs) - Params.names()
    if unknown:
        raise TypeError(f"unknown controller parameter(s): {', '.join(sorted(unknown))}")
    kinds, hints = Params(), typing.get_type_hints(Params)
    for name, value in kwargs.items():
        if value is None and type(None) in typing.get_args(hints[name]):
            continue  # an optional parameter switched off (e.g. robust_k=None)
        check_type(name, value, getattr(kinds, name))
    return replace(PRESETS[preset], **kwargs)


def check_type(name: str, value: Any, default: Any) -> None:
    """``value`` must have the kind of ``default`` (bool, whole number, finite number, text)."""
    if isinstance(default, bool):
        ok, kind = isinstance(value, bool), "true or false"
    elif isinstance(default, int):
        ok, kind = isinstance(value, int) and not isinstance(value, bool), "a whole number"
    elif isinstance(default, float):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        ok, kind = ok and math.isfinite(value), "a finite number"
    elif isinstance(default, str):
        ok, kind = isinstance(value, str), "text"
    elif isinstance(default, tuple):
        ok, kind = isinstance(value, (tuple, list)), "a list"
    else:
        ok, kind = isinstance(value, type(default)), type(default).__name__
    if not ok:
        raise TypeError(f"controller parameter {name} must be {kind}, got {value!r}")


DEG = math.pi / 180.0
