"""The sensors' noise as the noise models define it, reading by reading.

The expectation is built here from :class:`cliffbot_env.scenario.Noise`'s definition
(``reading = truth + bias + e``, ``e`` gaussian plus uniform, a lost reading repeats the last
one, every value clipped to the bounds) and the stream layout ``SensorSuite`` documents (per
block of ``BLOCK`` readings, first the gaussian draws, then the uniform ones), from a copy of
the generator: no call into the compiled noise.
"""

from __future__ import annotations

import copy

import numpy as np

from cliffbot_env.scenario import SENSOR_NAMES, Noise, Scenario
from cliffbot_env.sensors import BLOCK, SensorSuite, sensor_bounds, true_readings
from cliffbot_env.sim import Sim

NOISE = {
    "phi_anchor_l": Noise(std=0.02, bias=0.1),
    "phi_rappeller_l": Noise(uniform=(0.0, 0.17)),
    "length_l": Noise(std=0.01, dropout=0.3),
    "tension_r": Noise(bias=1e4),  # far past the bound: clipped
    "anchor_l_x": Noise(std=0.05, uniform=(-0.1, 0.2), dropout=0.5),
}


def test_noise_bias_uniform_dropout_and_clipping_reading_by_reading() -> None:
    s = Scenario(
        slope=((0.0, 40.0),), width=1.0, length=5.0, start=(1.0, 0.5), waypoints=((1.0, 0.5),),
        noise=tuple(NOISE.items()),
    )  # fmt: skip
    sim = Sim(s)
    suite = SensorSuite(s)
    rng = np.random.default_rng(7)
    mirror = copy.deepcopy(rng)
    n = len(SENSOR_NAMES)
    models = [dict(NOISE).get(name, Noise()) for name in SENSOR_NAMES]
    std = np.array([m.std for m in models])
    bias = np.array([m.bias for m in models])
    lo = np.array([m.uniform[0] for m in models])
    span = np.array([m.uniform[1] - m.uniform[0] for m in models])
    dropout = np.array([m.dropout for m in models])
    low, high = sensor_bounds(s)
    truth = np.array(true_readings(sim))
    last = None
    lost_total = clipped = 0
    for k in range(2 * BLOCK + 5):  # across two block boundaries
        if k % BLOCK == 0:
            normal = mirror.standard_normal((BLOCK, n)) * std
            unit = mirror.random((BLOCK, 2, n))
        row = k % BLOCK
        want = truth + (bias + lo) + normal[row] + span * unit[row, 0]
        lost = unit[row, 1] < dropout
        if last is not None:
            want[lost] = last[lost]
            lost_total += int(lost.sum())
        clipped += int((want > high).sum())
        want = np.minimum(np.maximum(want, low), high)
        last = want
        got = suite.observe(sim, rng)
        assert got.dtype == np.float32
        assert got.tobytes() == want.astype(np.float32).tobytes(), k
    assert lost_total > 50 and clipped == 2 * BLOCK + 5  # dropouts repeated, the bias clipped
