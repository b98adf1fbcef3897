"""Tethers follow both ends around rocks, and never start through one."""

from __future__ import annotations

import math

import pytest

from cliffbot_env.scenario import Anchor, Rappeller, Rock, Scenario
from cliffbot_env.sim import Sim
from cliffbot_env.sim.tether_path import segment_crosses_polygon

HELD = Rappeller(traction_mu=2.0, lateral_mu=2.0)  # wheels that hold it where it is


def polyline(points) -> float:
    return sum(math.dist(a, b) for a, b in zip(points, points[1:]))


def sweep_scenario() -> Scenario:
    """The left line from (0, 0) to (1.5, 0.5) passes y = 1/6 at x = 0.5; a rock's lowest
    corner sits at (0.5, 0.3). Moving the left anchor to y = 0.4 sweeps the line across it
    (the line meets the corner when the anchor is at y = 0.2)."""
    rock = Rock(((0.5, 0.3), (0.55, 0.4), (0.45, 0.4)))
    return Scenario(
        slope=((0.0, 30.0),), width=1.0, length=2.5, start=(1.5, 0.5), waypoints=((1.5, 0.5),),
        rocks=(rock,), rappeller=HELD, anchor=Anchor(max_speed=0.1, accel=1.0),
    )  # fmt: skip


def test_anchor_sweep_catches_the_corner() -> None:
    sim = Sim(sweep_scenario())
    assert not sim.paths[0].corners
    for _ in range(60):  # the left anchor drives +y at 0.1 m/s for 6 s, then stops
        sim.step(0, 0, 0.0, 0.0, 0.0, 0.1 if sim.anchor_pos[0][1] < 0.4 else 0.0, 0, 0)
    assert sim.anchor_pos[0][1] > 0.35
    assert sim.paths[0].corners == [(0.5, 0.3)]
    assert sim.paths[0].catches == 1
    pts = sim.tether_points(0)
    assert pts[1] == (0.5, 0.3)
    assert sim.path_length(0) == pytest.approx(polyline(pts), abs=1e-12)
    # the anchor came closer: take up the slack, then the wrapped path sets the tension
    for _ in range(20):
        sim.step(0, 0, -0.05, 0.0, 0, 0, 0, 0)
    for _ in range(20):
        sim.step(*(0.0,) * 8)
    assert sim.paths[0].corners == [(0.5, 0.3)]
    stretch = sim.path_length(0) - sim.length[0]
    assert stretch > 0.0
    assert sim.tension[0] == pytest.approx(sim.stiffness(0) * stretch, rel=0.05)


def test_anchor_sweep_back_releases_the_corner() -> None:
    sim = Sim(sweep_scenario())
    for _ in range(60):
        sim.step(0, 0, 0.0, 0.0, 0.0, 0.1 if sim.anchor_pos[0][1] < 0.4 else 0.0, 0, 0)
    assert sim.paths[0].corners
    for _ in range(80):
        sim.step(0, 0, 0.0, 0.0, 0.0, -0.1 if sim.anchor_pos[0][1] > 0.0 else 0.0, 0, 0)
    assert not sim.paths[0].corners and sim.paths[0].frees == 1


def test_start_through_a_rock_starts_wrapped() -> None:
    """A rock on the straight line from the left winch to the start: the line starts laid
    around its corner (as if lowered straight down the face), never through the rock."""
    rock = Rock(((0.6, 0.1), (0.8, 0.1), (0.8, 0.3), (0.6, 0.3)))
    s = Scenario(
        slope=((0.0, 60.0),), width=1.0, length=2.5, start=(1.4, 0.5), waypoints=((1.4, 0.5),),
        rocks=(rock,),
    )  # fmt: skip
    hull = list(rock.vertices)
    assert segment_crosses_polygon((0.0, 0.0), (1.4, 0.5), hull)  # the straight line would
    sim = Sim(s)
    pts = sim.tether_points(0)
    assert len(pts) > 2
    for a, b in zip(pts, pts[1:]):
        assert not segment_crosses_polygon(a, b, hull)
    assert sim.paths[0].catches == 0  # laid so at the start: not a catch of the episode
    # the start is static: each line holds its share of the load along its wrapped path
    for _ in range(30):
        sim.step(*(0.0,) * 8)
    assert math.hypot(*sim.vel) < 1e-3
    stretch = sim.path_length(0) - sim.length[0]
    assert sim.tension[0] == pytest.approx(sim.stiffness(0) * stretch, rel=0.05)


@pytest.mark.parametrize(
    "a, b, crosses",
    [((0, 0), (2, 2), True), ((0, 0), (0.5, 2), False), ((1.2, 1.2), (1.5, 1.5), True),
     ((0, 1), (2, 1), False), ((0, 1.5), (3, 1.5), True), ((0, 0), (3, 0.5), False)],
)  # fmt: skip
def test_segment_crosses_polygon(a, b, crosses) -> None:
    square = [(1.0, 1.0), (2.0, 1.0), (2.0, 2.0), (1.0, 2.0)]
    assert segment_crosses_polygon(a, b, square) is crosses


def test_one_anchor_sweep_catches_a_corner_below_the_line_it_ends_on() -> None:
    """The anchor jumps from (0, 0) to (0, 0.5) in one update, the rappeller held at
    (1.5, 0.5): the line sweeps from y = 1/6 at x = 0.5 to y = 0.5, across the corner
    (0.5, 0.3). The rappeller's end sweeps nothing and its sweep's box (y = 0.5 only) misses
    the rock's, so only the anchor's sweep (whose box spans y 0 to 0.5) catches it."""
    from cliffbot_env.sim.tether_path import TetherPath

    hull = [(0.5, 0.3), (0.55, 0.4), (0.45, 0.4)]
    boxes = [(0.45, 0.3, 0.55, 0.4, 0, 3)]
    path = TetherPath()
    path.update((0.0, 0.0), (0.0, 0.5), (1.5, 0.5), (1.5, 0.5), hull, boxes)
    assert path.corners == [(0.5, 0.3)] and path.catches == 1
    assert path.fixed_length == 0.0  # one corner: nothing between corners
