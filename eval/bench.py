"""``cliffbot bench``: environment throughput, measured against a peer in the same run.

Steps per second of ``CliffDescent-v0`` (made with ``gym.make``, so with its wrappers, no
rendering, one process) on the default scenario and on rocky ones (where pymunk resolves
contacts every substep), the reset time, and LunarLander-v3 (Box2D) through the same loop when
Box2D is installed; then the native batched env (``gym.make_vec(...,
vectorization_mode="vector_entry_point")``) at N = 1, 16, 64, 256 teams on one core, in team
steps per second, with the bound its compiled parts alone would allow at N = 64 (the step's
compiled calls timed: what removing every line of Python could reach), and the PettingZoo team
env beside multiwalker. Actions are sampled before the timed loop (``Box.sample`` costs
~20 us), and every loop runs untimed steps first (numba loading its compiled code, or
compiling it after a source edit, is not counted). Each row runs in three slices, each right
after a slice of LunarLander, and its ratio is the median of the three (:func:`paired`): the
machine's speed drifts within a run, and a peer timed once would carry that drift.
"""

from __future__ import annotations

import contextlib
import importlib
import json
import math
import statistics
import time
from collections.abc import Callable, Iterator
from typing import Any

import gymnasium as gym
import numpy as np

import cliffbot_env  # noqa: F401  (registers the envs)

CASES = (
    ("CliffDescent-v0", {}, "default scenario"),
    ("CliffDescent-v0", {"scenario": "rock_field"}, "rock field (contacts)"),
    ("CliffDescentHard-v0", {}, "hard: rocks, bias, slope change"),
)


WARM_UP = 256  # untimed steps before the clock starts (the batched env: 32), so that no rate
# counts numba loading or compiling the kernels (seconds after an edit of their source)


def steps_per_second(env: gym.Env, seconds: float, seed: int = 0) -> float:
    """Steps per second of ``env`` under pre-sampled random actions, resetting at episode end
    (after :data:`WARM_UP` untimed steps)."""
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(1024)]
    env.reset(seed=seed)
    step = env.step
    for k in range(WARM_UP):  # the compiled code loaded (or compiled) before the clock starts
        if any(step(actions[k])[2:4]):
            env.reset()
    n, t0 = 0, time.perf_counter()
    deadline = t0 + seconds
    while True:
        for _ in range(256):
            _, _, terminated, truncated, _ = step(actions[n & 1023])
            n += 1
            if terminated or truncated:
                env.reset()
        if time.perf_counter() >= deadline:
            return n / (time.perf_counter() - t0)


def batched_steps_per_second(
    num_envs: int, seconds: float, seed: int = 0, compiled: list[float] | None = None
) -> float:
    """Team steps per second of the batched env of ``num_envs`` teams (pre-drawn actions);
    ``compiled``: a list whose ``[0]`` the timed functions add to (:func:`timing_compiled`),
    set to their share of the timed loop."""
    venv = gym.make_vec(
        "CliffDescent-v0",
        num_envs=num_envs,
        vectorization_mode="vector_entry_point",
        full_info=False,  # LunarLander's info is empty; ours would be stacked per key
    )
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1.0, 1.0, (64, num_envs, 8)).astype(np.float32)
    venv.reset(seed=seed)
    step = venv.step
    for k in range(WARM_UP // 8):
        step(actions[k & 63])
    if compiled is not None:
        compiled[0] = 0.0
    n, t0 = 0, time.perf_counter()
    deadline = t0 + seconds
    while True:
        for _ in range(8):
            step(actions[n & 63])
            n += 1
        if time.perf_counter() >= deadline:
            elapsed = time.perf_counter() - t0
            if compiled is not None:
                compiled[0] /= elapsed
            venv.close()
            return n * num_envs / elapsed


BATCH_SIZES = (1, 16, 64, 256)
#: the compiled parts of a batched step, by module: what would be left with no Python at all
COMPILED = {
    "cliffbot_env.sim.kernel": ("prepare", "advance", "finish", "contact_advance"),
    "cliffbot_env.envs.vector": ("command_rows", "begin", "score", "observe_rows"),
}


@contextlib.contextmanager
def timing_compiled(spent: list[float]) -> Iterator[None]:
    """Inside, every :data:`COMPILED` function adds its wall time to ``spent[0]``."""
    saved = [(importlib.import_module(m), name) for m, names in COMPILED.items() for name in names]
    originals = [getattr(module, name) for module, name in saved]

    def timed(f: Any) -> Any:
        def g(*args: Any) -> Any:
            t = time.perf_counter()
            out = f(*args)
            spent[0] += time.perf_counter() - t
            return out

        return g

    for (module, name), f in zip(saved, originals, strict=True):
        setattr(module, name, timed(f))
    try:
        yield
    finally:
        for (module, name), f in zip(saved, originals, strict=True):
            setattr(module, name, f)


def compiled_bound(num_envs: int, seconds: float, seed: int = 0) -> tuple[float, float]:
    """The batched env's team steps/s if only its compiled parts ran, and their share of the
    step (the same loop as :func:`batched_steps_per_second`, its compiled calls timed)."""
    spent = [0.0]
    with timing_compiled(spent):
        rate = batched_steps_per_second(num_envs, seconds, seed, compiled=spent)
    return rate / spent[0], spent[0]


def reset_time_ms(env: gym.Env, count: int = 200) -> float:
    t0 = time.perf_counter()
    for i in range(count):
        env.reset(seed=i)
    return 1e3 * (time.perf_counter() - t0) / count


ROUNDS = 3  # each row runs in this many slices, each right after a slice of the peer


def paired(
    measure: Callable[[float], float],
    peer: Callable[[float], float] | None,
    seconds: float,
    rounds: int = ROUNDS,
) -> tuple[float, float | None, list[float]]:
    """A row's rate and its ratio to the peer: ``rounds`` rounds of the peer then the row,
    ``seconds / rounds`` each (both functions of the seconds to run, returning a rate); the
    median of the row's rates, the median of its ratios to the peer's slice just before
    (``None`` without a peer) and the peer's rates. The machine's speed drifts within a run
    (LunarLander read 7,144 and 10,825 steps/s in two runs a minute apart): a peer timed
    once, at the start, would carry that drift into every ratio."""
    rates, ratios, seen = [], [], []
    for _ in range(rounds):
        p = peer(seconds / rounds) if peer is not None else None
        r = measure(seconds / rounds)
        rates.append(r)
        if p is not None:
            seen.append(p)
            ratios.append(r / p)
    return statistics.median(rates), statistics.median(ratios) if ratios else None, seen


def run(seconds: float = 3.0, rounds: int = ROUNDS) -> list[dict[str, Any]]:
    """Measure every case; returns rows of ``{"env", "what", "steps_per_s", ...}``, each
    cliffbot rate with its ratio to LunarLander timed beside it (:func:`paired`, in
    ``rounds`` slices)."""
    rows: list[dict[str, Any]] = []
    try:
        import Box2D  # noqa: F401

        lunar: gym.Env | None = gym.make("LunarLander-v3")
    except ImportError:
        lunar = None
    peer_rates: list[float] = []

    def peer(s: float) -> float:
        assert lunar is not None
        return steps_per_second(lunar, s)

    def add(row: dict[str, Any], measure: Callable[[float], float]) -> None:
        rate, ratio, seen = paired(measure, peer if lunar is not None else None, seconds, rounds)
        peer_rates.extend(seen)
        row["steps_per_s"] = rate
        if ratio is not None:
            row["vs_lunarlander"] = ratio
        rows.append(row)

    for env_id, kwargs, what in CASES:
        with gym.make(env_id, **kwargs) as env:
            add({"env": env_id, "what": what}, lambda s, env=env: steps_per_second(env, s))
            rows[-1]["reset_ms"] = reset_time_ms(env)
    for num_envs in BATCH_SIZES:
        add(
            {"env": f"CliffDescent-v0 batched, N={num_envs}",
             "what": "team steps, one core, lean info"},
            lambda s, n=num_envs: batched_steps_per_second(n, s),
        )  # fmt: skip
    shares: list[float] = []

    def bound(s: float) -> float:
        rate, share = compiled_bound(64, s)
        shares.append(share)
        return rate

    add({"env": "CliffDescent-v0 batched, N=64, bound", "what": "compiled parts alone"}, bound)
    rows[-1]["compiled_share"] = statistics.median(shares)
    if lunar is not None:
        lunar.close()
        rows.insert(0, {"env": "LunarLander-v3", "what": "Box2D peer (median of its slices)",
                        "steps_per_s": statistics.median(peer_rates)})  # fmt: skip
    try:
        from eval import bench_multiagent
    except ImportError:
        bench_multiagent = None
    if bench_multiagent is not None:
        rows += bench_multiagent.run(seconds, rounds)
    return rows


def format_rows(rows: list[dict[str, Any]]) -> str:
    """A plain-text table of the rows."""
    lines = [f"{'env':34s} {'what':34s} {'rate /s':>10s} {'reset ms':>9s} {'ratio':>7s}"]
    for r in rows:
        rate = r.get("steps_per_s", r.get("cycles_per_s", float("nan")))
        ratio = r.get("vs_lunarlander", r.get("vs_multiwalker"))
        lines.append(
            f"{r['env']:34s} {r.get('what', ''):34s} {rate:10,.0f} "
            f"{r.get('reset_ms', float('nan')):9.2f} "
            + (f"{ratio:6.2f}x" if ratio is not None else "")
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """``cliffbot bench [--seconds S] [--json FILE]``."""
    import argparse
    import platform

    from eval.cli import HelpFormatter, plain

    parser = argparse.ArgumentParser(
        prog="cliffbot bench", description=plain(__doc__), formatter_class=HelpFormatter
    )
    parser.add_argument("--seconds", type=float, default=3.0, help="time per measurement")
    parser.add_argument("--json", metavar="FILE", help="also write the rows as JSON")
    args = parser.parse_args(argv)
    if not (math.isfinite(args.seconds) and 0.0 < args.seconds <= 3600.0):
        parser.error(f"--seconds must be a finite time in (0, 3600], got {args.seconds}")
    rows = run(args.seconds)
    print(format_rows(rows))
    print(f"(python {platform.python_version()}, numpy {np.__version__}, {args.seconds:g} s each)")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(rows, fh, indent=2)
    return 0
