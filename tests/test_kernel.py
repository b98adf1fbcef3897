"""The compiled substep kernel computes what the interpreter computes from the same code.

The interpreter's IEEE double arithmetic is the reference: a trajectory run with numba's JIT
disabled (``NUMBA_DISABLE_JIT=1``, the kernel executed as plain Python) must equal the compiled
one bit for bit over a whole episode with snatch substeps, contacts and anchor slides, so no
compiler setting (fast math, fused multiply-add) changes a result.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.conftest import REPO, subprocess_env

ROLLOUT = """
import json, sys
import numpy as np
from cliffbot_env.envs.cliff_descent import CliffDescentEnv
scenario, seed, steps, driven = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4] == "1"
acts = np.random.default_rng(seed).uniform(-1, 1, (steps, 8)).astype(np.float32)
if driven:
    acts[:, 0], acts[:, 1] = 1.0, 0.0  # full speed down the slope, into the rocks
env = CliffDescentEnv(scenario)
obs, _ = env.reset(seed=seed)
rows, contacts, snatches = [obs.astype(float).tolist()], 0, 0
for a in acts:
    obs, r, te, tr, info = env.step(a)
    contacts += not env.sim._body_stale  # pymunk resolved contacts this step
    snatches += env.sim.substeps_last == env.scenario.snatch_substeps
    rows.append(obs.astype(float).tolist() + [r, *info["position"], *info["velocity"],
                *info["tension_n"], info["anchor_slip_m"], info["winch_energy_j"]])
    if te or tr:
        obs, _ = env.reset()
        rows.append(obs.astype(float).tolist())
print(json.dumps({"rows": rows, "contacts": contacts, "snatches": snatches}))
"""

#: (scenario, seed, steps, driven into the rocks)
CASES = {"default": ("default", 4, 150, False), "rock-contact": ("rock_field", 1, 450, True)}


def _rollout(case: tuple, jit: bool) -> dict:
    env = subprocess_env(NUMBA_DISABLE_JIT="0" if jit else "1")
    args = [str(int(v)) if isinstance(v, bool) else str(v) for v in case]
    out = subprocess.run(
        [sys.executable, "-c", ROLLOUT, *args], env=env, cwd=REPO, capture_output=True,
        text=True, check=True, timeout=600,
    )  # fmt: skip
    return json.loads(out.stdout)


@pytest.mark.parametrize("case", CASES)
def test_compiled_kernel_equals_the_interpreted_kernel_bit_for_bit(case: str) -> None:
    compiled, interpreted = _rollout(CASES[case], True), _rollout(CASES[case], False)
    assert compiled["snatches"] > 0  # the fine substeps ran
    if case == "rock-contact":
        assert compiled["contacts"] > 0  # and pymunk's contact path
    assert len(compiled["rows"]) == len(interpreted["rows"])
    for t, (a, b) in enumerate(zip(compiled["rows"], interpreted["rows"])):
        assert a == b, f"{case}: step {t} differs"
