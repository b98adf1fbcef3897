"""``cliffbot bench`` measures every row of its table in one run (no timing is asserted)."""

from __future__ import annotations

import pytest

from eval import bench


@pytest.mark.slow  # the fast loop leaves it to `make test`
def test_bench_rows_include_the_batched_env_at_every_size() -> None:
    rows = bench.run(0.02, rounds=1)  # one slice per row: the rows, not the timing
    names = [r["env"] for r in rows]
    for n in bench.BATCH_SIZES:
        assert f"CliffDescent-v0 batched, N={n}" in names
    assert all(r.get("steps_per_s", r.get("cycles_per_s", 0.0)) > 0.0 for r in rows)
    if "LunarLander-v3" in names:  # Box2D installed: every cliffbot rate is a ratio to it
        assert all("vs_lunarlander" in r for r in rows if r["env"].startswith("CliffDescent"))
    assert "batched" in bench.format_rows(rows)


def test_the_bound_row_times_the_compiled_parts_of_the_step() -> None:
    import cliffbot_env.envs.vector as vector
    from cliffbot_env.sim import kernel

    originals = [kernel.advance, vector.begin, vector.score, vector.observe_rows]
    rate, share = bench.compiled_bound(4, 0.05)
    assert 0.0 < share < 1.0 and rate > 0.0  # part of the step, and only part
    assert [kernel.advance, vector.begin, vector.score, vector.observe_rows] == originals


def test_timing_compiled_adds_the_time_of_the_listed_functions(monkeypatch) -> None:
    """Two calls of a function that sleeps 20 ms add at least 40 ms; one of another that sleeps
    300 ms, not listed, adds nothing."""
    import sys
    import time
    import types

    fake = types.ModuleType("fake_compiled")
    fake.slow = lambda: time.sleep(0.02)
    fake.other = lambda: time.sleep(0.3)
    monkeypatch.setitem(sys.modules, "fake_compiled", fake)
    monkeypatch.setattr(bench, "COMPILED", {"fake_compiled": ("slow",)})
    kept, spent = fake.slow, [0.0]
    with bench.timing_compiled(spent):
        fake.slow()
        fake.slow()
        fake.other()
    assert 0.04 <= spent[0] < 0.3
    assert fake.slow is kept


def test_the_timed_loop_starts_after_the_warm_up(monkeypatch) -> None:
    """A fake env on a fake clock: each step takes 1 ms, the first 100 s (a compile). The rate
    must be 1,000 steps/s, the first step outside the timed window (counting it: about 10)."""
    import gymnasium as gym

    clock = [0.0]

    class Slow(gym.Env):
        action_space = gym.spaces.Box(-1.0, 1.0, (1,))
        observation_space = gym.spaces.Box(-1.0, 1.0, (1,))

        def reset(self, *, seed=None, options=None):
            return self.observation_space.low, {}

        def step(self, action):
            clock[0] += 100.0 if clock[0] == 0.0 else 1e-3
            return self.observation_space.low, 0.0, False, False, {}

    monkeypatch.setattr(bench.time, "perf_counter", lambda: clock[0])
    rate = bench.steps_per_second(Slow(), seconds=1.0)
    assert abs(rate - 1000.0) < 1.0


def test_each_ratio_is_taken_against_the_peer_timed_beside_it() -> None:
    """The machine slows to half and recovers across the rounds; the row does the same at
    twice the peer's rate. Paired slices read 2.0 every round (a peer timed once, at the
    start, would give the medians 150 / 100 = 1.5); the peer's slices come back in order."""
    peer_rates, row_rates = iter([100.0, 50.0, 75.0]), iter([200.0, 100.0, 150.0])
    calls: list[tuple[str, float]] = []

    def peer(s: float) -> float:
        calls.append(("peer", s))
        return next(peer_rates)

    def row(s: float) -> float:
        calls.append(("row", s))
        return next(row_rates)

    rate, ratio, seen = bench.paired(row, peer, seconds=3.0)
    assert (rate, ratio, seen) == (150.0, 2.0, [100.0, 50.0, 75.0])
    assert calls == [("peer", 1.0), ("row", 1.0)] * 3  # alternating, a third of the time each
    assert bench.paired(lambda s: 5.0, None, 3.0) == (5.0, None, [])
