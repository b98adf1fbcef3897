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

import numpy as np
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


@pytest.mark.slow  # the fast loop leaves it to `make test`
@pytest.mark.parametrize("case", CASES)
def test_compiled_kernel_equals_the_interpreted_kernel_bit_for_bit(case: str) -> None:
    compiled, interpreted = _rollout(CASES[case], True), _rollout(CASES[case], False)
    assert compiled["snatches"] > 0  # the fine substeps ran
    if case == "rock-contact":
        assert compiled["contacts"] > 0  # and pymunk's contact path
    assert len(compiled["rows"]) == len(interpreted["rows"])
    for t, (a, b) in enumerate(zip(compiled["rows"], interpreted["rows"])):
        assert a == b, f"{case}: step {t} differs"


REFERENCE = REPO / "tests" / "data" / "sliding_anchors_5488914.npy"


def test_a_sliding_episode_agrees_with_the_python_loop_to_1e_9() -> None:
    """The one change of floating-point order: the anchor's slip per substep is
    ``sqrt(dx * dx + dy * dy)``, not ``math.hypot`` (libm's hypot, which numba calls, and
    CPython's round differently in the last bit about once in 170 calls). The reference is the
    pure-Python substep loop (commit 5488914) on an episode whose anchors slide all along:
    per step reward, position, velocity, tensions, slip and winch work, recorded by::

        env = CliffDescentEnv("default", anchor={"traction_mu": 0.2}); env.reset(seed=0)
        for a in np.random.default_rng(0).uniform(-1, 1, (400, 8)).astype(np.float32): ...
    """
    from cliffbot_env.envs.cliff_descent import CliffDescentEnv

    reference = np.load(REFERENCE)
    env = CliffDescentEnv("default", anchor={"traction_mu": 0.2})
    env.reset(seed=0)
    rows = []
    for a in np.random.default_rng(0).uniform(-1, 1, (400, 8)).astype(np.float32):
        _, r, _, _, i = env.step(a)
        rows.append([r, *i["position"], *i["velocity"], *i["tension_n"], i["anchor_slip_m"],
                     i["winch_energy_j"], i["winch_braking_energy_j"]])  # fmt: skip
    rows = np.array(rows)
    assert reference[-1, 7] > 0.1  # metres slid: the slip branch ran all episode
    np.testing.assert_allclose(rows, reference, rtol=0.0, atol=1e-9)


def test_direct_chipmunk_substeps_equal_pymunk_api_substeps() -> None:
    """The contact substeps read and write chipmunk's body in place and call ``cpSpaceStep``;
    the reference drives the same forces through pymunk's public API (``Body.force``,
    ``Space.step``, ``Body.position``): the same trajectory, bit for bit, against a rock."""
    import copy

    from cliffbot_env.envs.cliff_descent import CliffDescentEnv
    from cliffbot_env.sim import kernel as kn

    env = CliffDescentEnv("rock_field")
    env.reset(seed=1)
    acts = np.random.default_rng(1).uniform(-1, 1, (450, 8)).astype(np.float32)
    acts[:, 0], acts[:, 1] = 1.0, 0.0  # into the rocks: contacts from about step 370
    compared = 0
    for a in acts:
        sim = env.sim
        s = env.scenario  # the action space's mapping to physical commands (m/s)
        v, w, u = s.rappeller.max_speed, s.tether.winch_speed, s.anchor.max_speed
        c = np.clip(a, -1, 1).astype(float)
        ref = copy.deepcopy(sim)
        ref.command(*(c * (v, v, w, w, u, u, u, u)).tolist())
        n, contact = ref.begin_step()
        if contact:
            state, params, counts = ref._rows  # the step's constants, as Sim.step derives them
            kn.prepare(state, params, counts)
            row, par = state[0], params[0]
            body, space = ref.body, ref.space
            for _ in range(n):
                (px, py), (vx, vy) = body.position, body.velocity
                row[kn.S_PX], row[kn.S_PY], row[kn.S_VX], row[kn.S_VY] = px, py, vx, vy
                kn._substeps(row, par, 1, False)  # one substep's forces, pymunk integrates
                body.force = row[kn.S_FX], row[kn.S_FY]
                space.step(par[kn.P_H])
        env.step(a)
        if contact:
            compared += 1
            assert (tuple(body.position), tuple(body.velocity)) == (sim.pos, sim.vel)
    assert compared >= 3


def test_compiled_remainder_is_pythons_math_remainder() -> None:
    """The steering's angle wrap (``begin.remainder``, from ``fmod``) is ``math.remainder``
    bit for bit, compiled and interpreted: random angles, the ties at odd multiples of
    ``tau / 2`` (to the even quotient), zeros and the values next to the ties."""
    import math

    from cliffbot_env.sim.begin import remainder

    rng = np.random.default_rng(0)
    xs = [*rng.uniform(-4 * math.tau, 4 * math.tau, 20000).tolist(), 0.0, -0.0]
    for tie in (math.pi, -math.pi, 3 * math.pi, -3 * math.pi, 5 * math.pi, math.tau):
        xs += [tie, math.nextafter(tie, math.inf), math.nextafter(tie, -math.inf)]
    for x in xs:
        want = math.remainder(x, math.tau)
        for got in (remainder(x, math.tau), remainder.py_func(x, math.tau)):
            assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want), x
