"""Whole episodes agree to 1e-9 with those the code gave before the second speed round.

The reference ``tests/data/trajectories_fe6b8c6.npz`` was written by :func:`record` run on
commit fe6b8c6 (the tree before that round), for the cases below: the default scenario, the
rock field driven into its rocks (pymunk's contacts), the hard preset, the randomised training
family, angle sensors that drop out, uniform angle noise, and a line that catches a rock's
corner and frees it again. The second round (cached constants, compiled sensor noise, the
skipped tether sweeps) changed no bit. The third computes lengths as ``sqrt(x * x + y * y)``
(:func:`cliffbot_env.geometry.norm`) where ``math.hypot`` and ``math.dist`` rounded (now and
then) one bit differently, in the Python and the compiled code alike: every observation,
reward and metric of every step agrees to 1e-9 with the reference, and the end flags, the
catch counts and the contact steps are equal.
"""

from __future__ import annotations

import numpy as np
import pytest

from cliffbot_env.envs.cliff_descent import CliffDescentEnv
from cliffbot_env.scenario import Rock, Scenario
from tests.conftest import REPO

REFERENCE = REPO / "tests" / "data" / "trajectories_fe6b8c6.npz"
ROCK = Rock(((0.9, 0.45), (1.1, 0.45), (1.1, 0.55), (0.9, 0.55)))
WRAP = Scenario(
    slope=((0.0, 60.0),), width=2.0, anchor_x=-0.2, length=4.0, start=(1.6, 0.3),
    waypoints=((1.6, 1.5),), rocks=(ROCK,),
)  # fmt: skip
#: name: (scenario, seed, how the actions are driven)
CASES = {
    "default": ("default", 0, "random"),
    "rock_field": ("rock_field", 7, "into the rocks"),
    "hard": ("hard", 2, "random"),
    "train": ("train", 3, "random"),
    "dropout": ("degraded_angles", 4, "random"),
    "uniform": ("sensor_0deg_high", 6, "random"),
    "wrap": (WRAP, 5, "across the rock and back"),
}
VALUES = ("reward", "terminated", "truncated", "x", "y", "vx", "vy", "tension_l", "tension_r",
          "anchor_slip_m", "winch_energy_j", "winch_braking_energy_j", "max_deviation_m",
          "tether_catches", "catches_freed", "peak_tension_ratio", "contact")  # fmt: skip
EXACT = [VALUES.index(name) for name in VALUES if name in
         ("terminated", "truncated", "tether_catches", "catches_freed", "contact")]  # fmt: skip
TOLERANCE = 1e-9


def record(name: str) -> tuple[np.ndarray, np.ndarray]:
    """Observations (float32) and the :data:`VALUES` per step of 450 steps of case ``name``
    (``contact``: pymunk resolved the rappeller's contacts in that step)."""
    scenario, seed, how = CASES[name]
    acts = np.random.default_rng(seed).uniform(-1, 1, (450, 8)).astype(np.float32)
    if how == "into the rocks":
        acts[:, 0], acts[:, 1] = 1.0, 0.0
    elif how == "across the rock and back":  # the left line catches the corner, then frees it
        acts[:, 0], acts[:200, 1], acts[200:, 1] = 0.0, 0.8, -0.8
        acts[:200, 3], acts[200:, 3] = -0.5, 0.5
    env = CliffDescentEnv(scenario)
    obs, _ = env.reset(seed=seed)
    observations, values = [obs], []
    for a in acts:
        obs, r, te, tr, i = env.step(a)
        observations.append(obs)
        values.append([r, te, tr, *i["position"], *i["velocity"], *i["tension_n"],
                       i["anchor_slip_m"], i["winch_energy_j"], i["winch_braking_energy_j"],
                       i["max_deviation_m"], i["tether_catches"], i["catches_freed"],
                       i["peak_tension_ratio"], not env.sim._body_stale])  # fmt: skip
        if te or tr:
            obs, _ = env.reset()
            observations.append(obs)
    return np.array(observations), np.array(values, np.float64)


@pytest.mark.parametrize("name", CASES)
def test_episodes_agree_with_the_recorded_ones_to_1e_9(name: str) -> None:
    reference = np.load(REFERENCE)
    want_obs, want = reference[f"{name}_obs"], reference[f"{name}_values"]
    obs, values = record(name)
    assert obs.shape == want_obs.shape and values.shape == want.shape  # the same resets
    for t in range(len(want)):
        assert values[t, EXACT].tolist() == want[t, EXACT].tolist(), (name, t)  # flags exact
        err = np.abs(values[t] - want[t]).max()
        assert err <= TOLERANCE, (name, t, err)
    err = np.abs(obs.astype(np.float64) - want_obs.astype(np.float64)).max()
    assert err <= TOLERANCE, (name, err)


def test_the_reference_covers_contacts_wraps_and_ends() -> None:
    reference = np.load(REFERENCE)
    col = {name: k for k, name in enumerate(VALUES)}
    wrap = reference["wrap_values"]
    assert wrap[:, col["tether_catches"]].max() > 0 and wrap[:, col["catches_freed"]].max() > 0
    ends = sum(
        reference[f"{name}_values"][:, [col["terminated"], col["truncated"]]].any(axis=1).sum()
        for name in CASES
    )
    assert ends >= 1  # an episode ended and the env reset within the recorded steps
    assert reference["rock_field_values"][:, col["contact"]].sum() >= 10  # pymunk's contacts
