"""``cliffbot paper``: the fast subset writes every file and key, and the paper's checks hold.

One fast run (a few seconds) is shared by the tests; the closed forms behind the figures are
checked on their own.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from cliffbot_env.scenario import make_scenario
from cliffbot_env.sim import Sim
from eval.cli import main as cliffbot
from eval.paper import FIGURES, field_descent, fig4, fig10, fig14, main, stability
from eval.paper import sensitivity as sens
from eval.paper.common import CONFIGS, Context, segment_distance

REPO = Path(__file__).resolve().parents[1]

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
    # the paper's worst case is horizontal at 30 deg; ours is horizontal at 60 deg since the
    # wheels brake apart from the motor (docs/physics.md): the direction is the check
    assert data["fig14"]["summary"]["worst_by_delay"].startswith("horizontal")
    assert data["fig14"]["checks"]["worst_case_horizontal_by_delay"]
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


# ------------------------------------------------------------------ measure / explain split
@pytest.mark.slow
def test_no_report_cites_the_team_notes(fast_run: tuple[Path, dict]) -> None:
    out, _ = fast_run
    for name in ("paper.md", "paper.json"):
        text = (out / name).read_text(encoding="utf-8")
        assert "DESIGN.md" not in text and "CONVENTIONS.md" not in text, name


@pytest.mark.slow
def test_measurements_do_not_load_matplotlib() -> None:
    code = (
        "import sys\n"
        "from pathlib import Path\n"
        "from eval.paper import fig4, fig6, fig10\n"
        "from eval.paper.common import Context\n"
        "ctx = Context(out=Path('unused'), fast=True)\n"
        "for module in (fig4, fig6, fig10):\n"
        "    module.measure(ctx)\n"
        "assert 'matplotlib' not in sys.modules, 'a measurement imported matplotlib'\n"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO), "SDL_VIDEODRIVER": "dummy"}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]


def test_spans_of_a_known_mask() -> None:
    mask = np.array([False, True, True, False, True])
    assert fig4.spans(mask) == [(1, 3), (4, 5)]
    assert fig4.spans(np.zeros(3, bool)) == []


OFF = {"singular_enter": 1e3, "singular_exit": 999.0}  # Avoid Singularities never takes over


@pytest.fixture(scope="module")
def fig4_on_off(tmp_path_factory: pytest.TempPathFactory) -> tuple[fig4.Fig4Data, ...]:
    ctx = Context(out=tmp_path_factory.mktemp("fig4"), fast=True)
    return fig4.measure(ctx), fig4.measure(ctx, **OFF)


def test_fig4_static_tension_at_the_goal_is_the_closed_form(fig4_on_off: tuple) -> None:
    d = fig4_on_off[0]
    s = d.episode.scenario
    x, y = s.waypoints[-1]
    phi = math.atan2(s.width / 2, x - s.anchor_x)
    alpha = math.radians(s.slope[0][1])
    want = s.rappeller.mass * s.gravity * math.sin(alpha) / (2 * math.cos(phi))
    assert d.without_n == pytest.approx(want, rel=1e-12)
    assert d.without_n > s.tether.f_max  # the preset is built to need the retreat


def test_fig4_verdicts_follow_the_run(fig4_on_off: tuple) -> None:
    on, off = fig4_on_off
    assert "singularity" in on.episode.modes and "singularity" not in off.episode.modes
    with_retreat = fig4.explain(on, "fig4.png")
    without = fig4.explain(off, "fig4.png")
    assert with_retreat.checks["retreat_happened"] and not without.checks["retreat_happened"]
    assert with_retreat.side_by_side[0]["difference"] == "as described"
    assert without.side_by_side[0]["difference"] != "as described"
    assert without.side_by_side[0]["ours"].startswith("no")
    assert not without.checks["rappeller_held_within_1cm"]  # nothing to hold without a retreat


@pytest.mark.slow
def test_a_failed_check_fails_the_command(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    monkeypatch.setitem(CONFIGS, "paper", {**CONFIGS["paper"], **OFF})
    args = ["--out", str(tmp_path), "--figures", "fig4", "--quiet"]
    assert cliffbot(["paper", *args]) == 1  # through the ``cliffbot`` command's dispatch
    assert "fig4.retreat_happened" in capsys.readouterr().err
    md = (tmp_path / "paper.md").read_text(encoding="utf-8")
    assert "retreat_happened ✗" in md and "`fig4.retreat_happened`" in md
    assert main([*args, "--allow-failures"]) == 0
    meta = json.loads((tmp_path / "paper.json").read_text(encoding="utf-8"))["meta"]
    assert "fig4.retreat_happened" in meta["checks_failed"]


def test_fig14_speeds_of_a_constructed_traverse() -> None:
    t = np.arange(0.0, 10.05, 0.1)
    along = 0.03 * t
    along[60:] = along[59] + 0.05 * (t[60:] - t[59])  # a faster stretch at the end
    scenario = SimpleNamespace(start=(1.0, 0.5), waypoints=((0.5, 0.5),))  # straight up
    ep = SimpleNamespace(scenario=scenario, t=t, pos=np.column_stack([1.0 - along, 0.5 + 0 * t]))
    assert fig14.cruise_speed(ep) == pytest.approx(0.03, rel=1e-9)
    assert fig14.top_speed(ep) == pytest.approx(0.05, rel=1e-9)


@pytest.fixture(scope="module")
def fig14_fast(tmp_path_factory: pytest.TempPathFactory) -> fig14.Fig14Data:
    return fig14.measure(Context(out=tmp_path_factory.mktemp("fig14"), fast=True))


def test_fig14_worst_case_verdict_is_computed(
    fig14_fast: fig14.Fig14Data, monkeypatch: pytest.MonkeyPatch
) -> None:
    rows = fig14_fast.rows()
    longest = max((r for r in rows if r["config"] == "paper"), key=lambda r: r["delay_s"])
    got = fig14.explain(fig14_fast, rows, "fig14.png")
    assert got.side_by_side[0]["ours"].startswith(fig14.case(longest))
    other = next(
        (r["direction"], r["alpha_deg"]) for r in rows if r["delay_s"] < longest["delay_s"]
    )
    monkeypatch.setattr(fig14, "PAPER_WORST", other)
    flipped = fig14.explain(fig14_fast, rows, "fig14.png")
    assert flipped.side_by_side[0]["difference"] == "differs"
    # the check: a horizontal traverse is the worst case; a slow vertical one fails it
    assert got.checks["worst_case_horizontal_by_delay"] is (longest["direction"] == "horizontal")
    slow_up = [
        {**r, "delay_s": longest["delay_s"] + 1.0} if r["direction"] == "vertical" else r
        for r in rows
    ]
    assert not fig14.explain(fig14_fast, slow_up, "x").checks["worst_case_horizontal_by_delay"]


def test_fig14_tolerance_verdict_is_computed(fig14_fast: fig14.Fig14Data) -> None:
    rows = fig14_fast.rows()
    tol = fig14_fast.episodes[("vertical", 30, "paper")].scenario.waypoint_tolerance
    late = [{**r, "final_error_m": tol + 0.01} if i == 0 else r for i, r in enumerate(rows)]
    assert fig14.explain(fig14_fast, rows, "x").checks["final_error_within_tolerance"] is (
        max(r["final_error_m"] for r in rows) <= tol
    )
    got = fig14.explain(fig14_fast, late, "x")
    assert not got.checks["final_error_within_tolerance"]
    assert got.side_by_side[2]["difference"].startswith("over")


@pytest.mark.slow
def test_field_descent_verdict_follows_success(tmp_path: Path) -> None:
    d = field_descent.measure(Context(out=tmp_path, fast=True))
    good = field_descent.explain(d, "x")
    assert good.checks["descends_70_deg"] == all(r["success"] for r in d.rows)
    failed = replace(d, rows=[{**r, "success": False} for r in d.rows])
    bad = field_descent.explain(failed, "x")
    assert not bad.checks["descends_70_deg"]
    assert bad.side_by_side[0]["difference"] != "as described"
    assert bad.notes[0].startswith("Not every run arrives")


def test_fig10_top_of_the_map_is_the_first_order_value(tmp_path: Path) -> None:
    d = fig10.measure(Context(out=tmp_path, fast=True))
    xs, ys = d.X[:, 0], d.Y[0]
    j = int(np.argmin(np.abs(ys - sens.WIDTH / 2)))
    x, y = xs[0], ys[j]
    pl, pr = math.atan2(y, x), math.atan2(sens.WIDTH - y, x)
    # eq. 11-14 solved directly: u_L . V = V_d . u_L(phi_L + 1 deg), u_R . V = V_d . u_R(phi_R)
    dphi, v_d = math.radians(1.0), np.array([0.0, 1.0])
    u = np.array([[math.cos(pl), math.sin(pl)], [math.cos(pr), -math.sin(pr)]])
    rhs = [v_d @ (math.cos(pl + dphi), math.sin(pl + dphi)), v_d @ u[1]]
    want = float(np.linalg.norm(np.linalg.solve(u, rhs) - v_d)) / dphi
    assert float(d.top_row()[j]) == pytest.approx(want, rel=1e-9)
    first_order = math.cos(pl) / math.sin(pl + pr)  # the note's closed form, to first order
    assert float(d.top_row()[j]) == pytest.approx(first_order, rel=0.05)
    note = fig10.explain(d, "x").notes[1]
    assert f"reaches {float(d.top_row()[j]):.2f}" in note


def test_sim_public_methods() -> None:
    s = make_scenario("lab_triangle_60")
    sim = Sim(s)
    left, right = sim.length
    for i, length in enumerate((left, right)):
        assert sim.stiffness(i) == pytest.approx(s.tether.ea / length, rel=1e-12)
    sim.set_tether_lengths(left - 0.01, right - 0.02)
    assert sim.length == [left - 0.01, right - 0.02]
    assert sim.stiffness(1) == pytest.approx(s.tether.ea / (right - 0.02), rel=1e-12)
    sim.set_velocity(0.1, -0.2)
    assert sim.vel == (0.1, -0.2) and tuple(sim.body.velocity) == (0.1, -0.2)
    still = Sim(s)
    still.set_tether_lengths(left - 0.01, right - 0.02)
    for each in (sim, still):
        each.step(*(0.0,) * 8)
    moved = np.subtract(sim.pos, still.pos) @ np.array([0.1, -0.2]) / math.hypot(0.1, 0.2)
    assert moved > 0.001  # the push carried it along its direction before the lines stopped it
