"""Where the batched env's step spends its time, and how many substeps its steps run.

    python scripts/batched_profile.py [N] [STEPS]
    python scripts/batched_profile.py --lines [N] [STEPS]   # needs line_profiler (pip)

``N`` teams (default 64) of the batched env (``full_info=False``) under seeded random
actions, 300 warm-up steps, then ``STEPS`` (default 1,500) steps: the substep counts of
the teams that stepped (mean, median, share above the least count, largest, the share of all
substeps those steps run and how many of them saw a line go taut), then a ``cProfile`` of
another ``STEPS`` steps, sorted by own time. docs/speed.md (round 7) quotes both. With
``--lines``, a line profile of ``STEPS`` steps instead (``CliffDescentVectorEnv.step``,
``advance`` and ``_bind``, microseconds; round 9 quotes it).
"""

from __future__ import annotations

import cProfile
import pstats
import sys

import numpy as np
from batched_rate import warmed  # scripts/, beside this file

from cliffbot_env.sim.kernel import S_TAUT


def main(n: int = 64, steps: int = 1500) -> None:
    venv, actions = warmed(n, warm_up=300)
    counts, taut = [], []
    for k in range(steps):
        venv.step(actions[k & 63])
        state, _, n = venv.unwrapped.rows
        counts.append(n.copy())
        taut.append(state[:, S_TAUT] != 0.0)  # a line went taut in this step
    c, t = np.concatenate(counts), np.concatenate(taut)
    t = t[c > 0]
    c = c[c > 0]  # a team that resets instead of stepping runs none
    least = int(c.min())
    more = c > least
    print(
        f"substeps a team step: mean {c.mean():.1f}, median {np.median(c):.0f}, "
        f"{100 * more.mean():.0f}% above {least}, largest {c.max()}; the steps above {least} "
        f"run {100 * c[more].sum() / c.sum():.0f}% of the substeps, and a line went taut in "
        f"{100 * t[more].mean():.0f}% of them ({100 * t[~more].mean():.1f}% of the others)"
    )
    profile = cProfile.Profile()
    profile.enable()
    for k in range(steps):
        venv.step(actions[k & 63])
    profile.disable()
    venv.close()
    pstats.Stats(profile).sort_stats("tottime").print_stats(20)


def lines(n: int = 64, steps: int = 1500) -> None:
    """A line profile of ``steps`` steps of the batched env's step, advance and binding."""
    from line_profiler import LineProfiler

    from cliffbot_env.envs.vector import CliffDescentVectorEnv as Vec

    venv, actions = warmed(n, warm_up=300)
    profile = LineProfiler(Vec.step, Vec.advance, Vec._bind)
    run = profile(lambda: [venv.step(actions[k & 63]) for k in range(steps)])
    run()
    venv.close()
    profile.print_stats(output_unit=1e-6)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--lines"]:
        lines(*[int(a) for a in sys.argv[2:4]])
    else:
        main(*[int(a) for a in sys.argv[1:3]])
