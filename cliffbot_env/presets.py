"""Named scenarios: the paper's experiments (section 7) and the training distribution.

Each preset cites the figure it comes from. Lab presets use the paper's ramp: a 1 m wide by
2.5 m long workspace below fixed winches (anchors with ``max_speed = 0``; docs/design.md,
Reconstructions).
Field presets use mobile anchors on the plateau.

====================  =======================================================================
preset                source
====================  =======================================================================
default               training distribution of ``CliffDescent-v0`` (slope 45-70 deg, 1-3 WPs)
hard                  ``CliffDescent-v0`` hard variant: rocks, tether-angle bias, slope change
mars, moon            ``default`` under Mars / Moon gravity
lab_triangle_{a}      Fig. 12: triangle traverse (90 deg 30 cm, 0 deg 40 cm, -143 deg 50 cm)
sensor_0deg_{hl}      Fig. 13(a): 40 cm 0-deg traverse, 0 <= dphi_L <= 10 deg, high / low
sensor_90deg_{hl}     Fig. 13(b): 40 cm 90-deg traverse, -10 <= dphi_L <= 10 deg, high / low
bump_{dir}_{a}        Fig. 14: 8 cm trapezoid (40% of the wheel), vertical / horizontal
slope_change_{d}      Fig. 15: 30 deg slope becoming 30+d deg, vertical traverse
slope_change_diag_{d} Fig. 15: the same, diagonal traverse
singularity_retreat   Fig. 4: a climb toward the anchors' midpoint (tension rises)
field_cliff           section 6/7: the 30 m x 5 m field cliff at 70 deg
rock_field            Fig. 5: rocks between anchors and goal, where tethers catch
====================  =======================================================================
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

from cliffbot_env.scenario import (
    GRAVITY,
    Anchor,
    Bump,
    Noise,
    Randomization,
    Rock,
    Scenario,
)

FIXED = Anchor(max_speed=0.0)
MILD_NOISE = (
    ("phi_anchor_l", Noise(std=math.radians(0.5))),
    ("phi_anchor_r", Noise(std=math.radians(0.5))),
    ("phi_rappeller_l", Noise(std=math.radians(0.5))),
    ("phi_rappeller_r", Noise(std=math.radians(0.5))),
    ("length_l", Noise(std=0.01)),
    ("length_r", Noise(std=0.01)),
    ("tension_l", Noise(std=1.0)),
    ("tension_r", Noise(std=1.0)),
    ("wheel_speed", Noise(std=0.005)),
    ("inclinometer", Noise(std=math.radians(0.5))),
    ("anchor_l_x", Noise(std=0.02)),
    ("anchor_l_y", Noise(std=0.02)),
    ("anchor_r_x", Noise(std=0.02)),
    ("anchor_r_y", Noise(std=0.02)),
)


def _square(x: float, y: float, half: float) -> Rock:
    return Rock(
        ((x - half, y - half), (x + half, y - half), (x + half, y + half), (x - half, y + half))
    )


def default() -> Scenario:
    return Scenario(
        name="default",
        description="Field-scale cliff; slope, anchor spacing, start and 1-3 waypoints randomised.",
        figure="training distribution",
        slope=((0.0, 60.0),),
        width=4.0,
        anchor_x=-0.5,
        length=6.0,
        start=(0.8, 2.0),
        waypoints=((2.5, 2.0),),
        waypoint_tolerance=0.1,
        time_limit_s=60.0,
        noise=MILD_NOISE,
        randomize=Randomization(
            slope_deg=(45.0, 70.0),
            width=(3.0, 5.0),
            start_x=(0.5, 1.0),
            start_y_frac=(0.3, 0.7),
            waypoints=(1, 3),
            waypoint_x=(1.2, 4.0),
            waypoint_y_frac=(0.2, 0.8),
            traction_mu=(0.3, 0.7),
        ),
    )


def hard() -> Scenario:
    base = default()
    assert base.randomize is not None  # default() randomises
    return dataclasses.replace(
        base,
        name="hard",
        description="default plus rocks on the face, tether-angle bias and a slope change",
        time_limit_s=90.0,
        slope=((0.0, 55.0), (2.5, 70.0)),
        rocks=(_square(2.0, 0.8, 0.15), _square(3.0, 3.2, 0.2)),
        randomize=dataclasses.replace(base.randomize, phi_bias_deg=(-5.0, 5.0)),
    )


def _lab(name: str, alpha: float, start, waypoints, figure: str, **kw) -> Scenario:
    return Scenario(
        name=name,
        figure=figure,
        slope=kw.pop("slope", ((0.0, alpha),)),
        width=1.0,
        anchor_x=0.0,
        length=2.5,
        margin=0.2,
        start=start,
        waypoints=waypoints,
        waypoint_tolerance=0.02,
        time_limit_s=60.0,
        anchor=FIXED,
        substeps=10,  # short, stiff lab lines: 4.4 mm of 40-substep paths (scripts/convergence.py)
        rappeller=kw.pop("rappeller", None) or _lab_rappeller(),
        **kw,
    )


def _lab_rappeller():
    from cliffbot_env.scenario import Rappeller

    return Rappeller(max_speed=0.05, radius=0.08)


def _lab_triangle(alpha: float) -> Callable[[], Scenario]:
    def make() -> Scenario:
        return _lab(
            f"lab_triangle_{alpha:g}",
            alpha,
            start=(0.8, 0.35),
            waypoints=((0.8, 0.65), (1.2, 0.65), (0.8, 0.35)),
            figure="Fig. 12",
            description="Lab ramp triangle: 90 deg for 30 cm, 0 deg for 40 cm, -143 deg for 50 cm.",
        )

    return make


def _sensor(heading: int, where: str) -> Callable[[], Scenario]:
    high = where == "high"
    if heading == 0:
        x0 = 0.5 if high else 1.6
        start, goal, err = (x0, 0.5), (x0 + 0.4, 0.5), (0.0, math.radians(10))
    else:
        x0 = 0.6 if high else 2.0
        start, goal, err = (x0, 0.3), (x0, 0.7), (-math.radians(10), math.radians(10))
    noise = tuple((f"phi_{end}_l", Noise(uniform=err)) for end in ("anchor", "rappeller"))

    def make() -> Scenario:
        return _lab(
            f"sensor_{heading}deg_{where}",
            60.0,
            start=start,
            waypoints=(goal,),
            figure=f"Fig. 13({'a' if heading == 0 else 'b'})",
            description=f"40 cm {heading}-deg traverse {where} in the workspace, left angle error",
            noise=noise,
        )

    return make


def _bump(direction: str, alpha: float) -> Callable[[], Scenario]:
    if direction == "vertical":  # up the cliff across a ridge that runs along y
        start, goal, bump = (1.5, 0.5), (1.0, 0.5), Bump((1.25, 0.5), 90.0, 1.0)
    else:  # across the cliff over a ridge that runs along x
        start, goal, bump = (1.2, 0.2), (1.2, 0.8), Bump((1.2, 0.5), 0.0, 2.0)

    def make() -> Scenario:
        return _lab(
            f"bump_{direction}_{alpha:g}",
            alpha,
            start=start,
            waypoints=(goal,),
            figure="Fig. 14",
            description=f"Straight {direction} motion over an 8 cm trapezoid, 60-deg faces.",
            bumps=(bump,),
        )

    return make


def _slope_change(delta: float, diagonal: bool) -> Callable[[], Scenario]:
    start, goal = ((0.8, 0.3), (1.6, 0.7)) if diagonal else ((0.8, 0.5), (1.6, 0.5))

    def make() -> Scenario:
        return _lab(
            f"slope_change{'_diag' if diagonal else ''}_{delta:g}",
            30.0,
            start=start,
            waypoints=(goal,),
            figure="Fig. 15",
            description=f"30 deg becoming {30 + delta:g} deg at x = 1.2 m.",
            slope=((0.0, 30.0), (1.2, 30.0 + delta)),
        )

    return make


def singularity_retreat() -> Scenario:
    """A climb to 15 cm below the edge, midway between anchors 4 m apart standing 0.2 m back.

    There ``phi`` is about 80 deg and the static tension ``m g sin(a) / (2 cos(phi))`` about
    245 N, over ``F_max`` = 200 N: the anchors must retreat (and pay out) to finish.
    """
    return Scenario(
        name="singularity_retreat",
        figure="Fig. 4",
        description="Climb toward the anchors' midpoint: phi -> 90 deg, tension rises past F_max.",
        slope=((0.0, 60.0),),
        width=4.0,
        anchor_x=-0.2,
        length=4.0,
        start=(2.0, 2.0),
        waypoints=((0.15, 2.0),),
        waypoint_tolerance=0.05,
        time_limit_s=120.0,
    )


def field_cliff() -> Scenario:
    return Scenario(
        name="field_cliff",
        figure="section 6-7",
        description="The 30 m x 5 m field cliff at 70 deg, descended to 25 m.",
        slope=((0.0, 70.0),),
        width=5.0,
        anchor_x=-1.0,
        length=30.0,
        start=(1.0, 2.5),
        waypoints=((10.0, 2.0), (25.0, 3.0)),
        waypoint_tolerance=0.2,
        time_limit_s=400.0,
        noise=MILD_NOISE,
    )


def rock_field() -> Scenario:
    """A rock inside the triangle that the left tether sweeps on the straight path to the goal.

    Driven straight, the left tether catches the rock's corner; the rock lies outside the
    triangle of the anchors and the goal, so the catch can be relieved (Fig. 5: a sub-goal
    toward the anchor with the uncaught tether) and the goal reached with both lines straight.
    """
    return Scenario(
        name="rock_field",
        figure="Fig. 5",
        description="A rock that the straight path's left tether catches; freeable on the way.",
        slope=((0.0, 60.0),),
        width=3.0,
        anchor_x=-0.5,
        length=5.0,
        start=(1.0, 0.4),
        waypoints=((3.0, 2.4),),
        waypoint_tolerance=0.1,
        time_limit_s=90.0,
        rocks=(_square(1.3, 0.95, 0.08),),
    )


def _gravity(name: str) -> Callable[[], Scenario]:
    def make() -> Scenario:
        return dataclasses.replace(default(), name=name, gravity=GRAVITY[name])

    return make


PRESETS: dict[str, Callable[[], Scenario]] = {
    "default": default,
    "hard": hard,
    "mars": _gravity("mars"),
    "moon": _gravity("moon"),
    "singularity_retreat": singularity_retreat,
    "field_cliff": field_cliff,
    "rock_field": rock_field,
}
for _a in (30.0, 45.0, 60.0):
    PRESETS[f"lab_triangle_{_a:g}"] = _lab_triangle(_a)
    PRESETS[f"bump_vertical_{_a:g}"] = _bump("vertical", _a)
    PRESETS[f"bump_horizontal_{_a:g}"] = _bump("horizontal", _a)
for _h in (0, 90):
    for _w in ("high", "low"):
        PRESETS[f"sensor_{_h}deg_{_w}"] = _sensor(_h, _w)
for _d in (15.0, 30.0, 45.0):
    PRESETS[f"slope_change_{_d:g}"] = _slope_change(_d, False)
    PRESETS[f"slope_change_diag_{_d:g}"] = _slope_change(_d, True)
