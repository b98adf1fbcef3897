"""``cliffbot paper``: the fast subset writes every file and key, and the paper's checks hold.

One fast run (a few seconds) is shared by the tests; the closed forms behind the figures are
checked on their own.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from eval.paper import FIGURES, main, stability
from eval.paper import sensitivity as sens
from eval.paper.common import segment_distance

KEYS = ("fig4", "fig6", "fig9", "fig10", "fig12", "fig13", "fig14", "fig15", "static_tension",
        "stability", "field_descent")  # fmt: skip


def _strict(name: str) -> None:
    raise ValueError(f"non-standard JSON constant {name}")


@pytest.fixture(scope="module")
def fast_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("paper")
    assert main(["--out", str(out), "--fast", "--quiet"]) == 0
    text = (out / "paper.json").read_text(encoding="utf-8")
    return out, json.loads(text, parse_constant=_strict)


@pytest.mark.slow
def test_files_and_keys(fast_run: tuple[Path, dict]) -> None:
    out, data = fast_run
    assert set(KEYS) <= set(data) and set(FIGURES) <= set(data) and "meta" in data
    md = (out / "paper.md").read_text(encoding="utf-8")
    for key in KEYS:
        entry = data[key]
        png = out / entry["png"]
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", key
        assert entry["png"] in md and f'id="{key}"' in md
        assert isinstance(entry["rows"], list) and entry["rows"], key
        assert all(isinstance(r, dict) for r in entry["rows"]), key
        assert entry["side_by_side"] and entry["paper"], key
        for row in entry["side_by_side"]:
            assert set(row) == {"quantity", "paper", "ours", "difference"}
    assert data["meta"]["fast"] is True


@pytest.mark.slow
def test_rows_carry_units(fast_run: tuple[Path, dict]) -> None:
    _, data = fast_run
    row = data["fig12"]["rows"][0]
    for key in ("max_deviation_m", "final_error_pct", "alpha_deg", "time_s"):
        assert key in row
    assert {"alpha_deg", "phi_deg", "rel_error_pct"} <= set(data["static_tension"]["rows"][0])


@pytest.mark.slow
def test_fig6_heading_is_minus_2_5_deg(fast_run: tuple[Path, dict]) -> None:
    _, data = fast_run
    s = data["fig6"]["summary"]
    assert s["heading_deg"] == pytest.approx(-2.5, abs=0.1)
    assert s["controller_heading_deg"] == pytest.approx(-2.5, abs=0.1)


@pytest.mark.slow
def test_static_tension_within_1pct(fast_run: tuple[Path, dict]) -> None:
    _, data = fast_run
    rows = [r for r in data["static_tension"]["rows"] if "rel_error_pct" in r]
    assert rows and max(abs(r["rel_error_pct"]) for r in rows) < 1.0
    assert data["static_tension"]["summary"]["dynamic_steady_max_pct"] < 2.0


@pytest.mark.slow
def test_stability_energy_rate_never_positive(fast_run: tuple[Path, dict]) -> None:
    _, data = fast_run
    s = data["stability"]
    assert s["summary"]["ode_max_energy_rate_normalized"] <= 0.0
    assert s["checks"]["ode_energy_rate_never_positive"]
    assert s["checks"]["sim_energy_never_rises_at_20_substeps"]
    assert s["summary"]["printed_sign_energy_growth"] > 1.0  # the printed sign is unstable


@pytest.mark.slow
def test_fig10_rises_at_least_threefold(fast_run: tuple[Path, dict]) -> None:
    _, data = fast_run
    assert data["fig10"]["summary"]["ratio_bottom_over_top"] >= 3.0
    assert data["fig10"]["summary"]["spread_across_over_down"] < 1.0


@pytest.mark.slow
def test_paper_orderings_where_the_model_says_so(fast_run: tuple[Path, dict]) -> None:
    _, data = fast_run
    assert data["fig13"]["checks"]["kinematic_orderings_match"]
    assert data["fig14"]["summary"]["worst_by_delay"] == "horizontal at 30°"
    assert data["fig15"]["checks"]["independent_of_change"]
    assert data["fig4"]["checks"]["retreat_happened"]


def test_commanded_velocity_is_exact_without_error() -> None:
    x, y = np.meshgrid(np.linspace(1, 30, 7), np.linspace(0.1, 4.9, 5))
    for heading in (0.0, math.pi / 2, -2.5):
        vx, vy = sens.commanded_velocity(x, y, heading)
        assert np.allclose(vx, math.cos(heading)) and np.allclose(vy, math.sin(heading))
    # first order in the left error: |dV| = |V . T_L'| / sin(phi_L + phi_R)
    pl, pr = math.atan2(2.0, 10.0), math.atan2(3.0, 10.0)
    got = sens.single(np.array(10.0), np.array(2.0), math.pi / 2, 1e-6, "left", "velocity")
    assert float(got) == pytest.approx(math.cos(pl) / math.sin(pl + pr), rel=1e-4)


def test_energy_rate_matches_corrected_eq8() -> None:
    rng = np.random.default_rng(0)
    z = np.column_stack([rng.uniform(0.2, 3, 50), rng.uniform(0.05, 0.95, 50),
                         rng.normal(0, 0.1, 50), rng.normal(0, 0.1, 50)])  # fmt: skip
    rate = stability.rate_along(z, 100.0, 1.0)
    assert np.allclose(rate, stability.rate_corrected(z, 100.0, 1.0), rtol=1e-12, atol=0)
    assert rate.max() <= 0.0


def test_segment_distance() -> None:
    assert segment_distance((1.0, 1.0), (0.0, 0.0), (2.0, 0.0)) == pytest.approx(1.0)
    assert segment_distance((3.0, 0.0), (0.0, 0.0), (2.0, 0.0)) == pytest.approx(1.0)
    assert segment_distance((0.0, 0.0), (1.0, 1.0), (1.0, 1.0)) == pytest.approx(math.sqrt(2))


def test_unknown_figure_is_refused(tmp_path: Path) -> None:
    with pytest.raises(SystemExit):
        main(["--out", str(tmp_path), "--figures", "fig99"])
