"""``cliffbot bench`` measures every row of its table in one run (no timing is asserted)."""

from __future__ import annotations

from eval import bench


def test_bench_rows_include_the_batched_env_at_every_size() -> None:
    rows = bench.run(0.02)
    names = [r["env"] for r in rows]
    for n in bench.BATCH_SIZES:
        assert f"CliffDescent-v0 batched, N={n}" in names
    assert all(r.get("steps_per_s", r.get("cycles_per_s", 0.0)) > 0.0 for r in rows)
    if "LunarLander-v3" in names:  # Box2D installed: every cliffbot rate is a ratio to it
        assert all("vs_lunarlander" in r for r in rows if r["env"].startswith("CliffDescent"))
    assert "batched" in bench.format_rows(rows)
