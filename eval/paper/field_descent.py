"""A 70-degree descent of the field cliff (abstract, sections 1, 6 and 7).

The paper's system "access[es] cliff walls at inclines up to 70 deg" and was tested in the
field; it gives no field numbers. Preset ``field_cliff``: a 30 m x 5 m face at 70 deg, anchors
5 m apart 1 m behind the edge, the rappeller from 1 m to waypoints at 10 m and 25 m down, with
the presets' mild sensor noise (0.5 deg gimbals, 1 cm winch encoders, 2 cm anchor positions).
We run the paper's controller and the default one, each with and without the anchor-placement
behavior built from section 6's rules (the paper's future work), over a few seeds.

:func:`measure` runs the episodes (no matplotlib), :func:`draw` makes the PNG, :func:`explain`
writes the rows, notes and checks from the measurement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cliffbot_env.scenario import Scenario
from eval.paper.common import (
    CONFIG_LABEL,
    Context,
    Episode,
    FigureResult,
    compare,
    episode_row,
    mean_sd,
    run_episode,
    verdict,
)

PRESET = "field_cliff"
SLACK_N = 0.5
Variant = tuple[str, bool]  # (controller configuration, anchor placement on)


def binned_median(
    x: np.ndarray, v: np.ndarray, width: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """Medians of ``v`` in bins of ``x`` (``width`` wide): ``(bin centres, medians)``."""
    edges = np.arange(np.floor(x.min()), x.max() + width, width)
    idx = np.digitize(x, edges)
    keep = [i for i in np.unique(idx) if np.sum(idx == i) >= 3]
    return (
        np.array([edges[i - 1] + width / 2 for i in keep]),
        np.array([np.median(v[idx == i]) for i in keep]),
    )


def name(variant: Variant) -> str:
    """A variant's label: the configuration, and whether anchor placement is on."""
    config, placement = variant
    return CONFIG_LABEL[config].split(" (")[0] + (", anchor placement" if placement else "")


@dataclass
class FieldData:
    """The descents.

    Attributes:
        variants: the ``(config, anchor placement)`` pairs run, in order.
        seeds: the seeds run per variant.
        rows: one row per episode.
        first: each variant's seed-0 episode (for the plots).
    """

    variants: list[Variant]
    seeds: range
    rows: list[dict]
    first: dict[Variant, Episode]

    @property
    def scenario(self) -> Scenario:
        """The field cliff as run."""
        return self.first[self.variants[0]].scenario

    def select(self, variant: Variant) -> list[dict]:
        """The rows of one variant."""
        config, placement = variant
        return [
            r for r in self.rows if r["config"] == config and r["anchor_placement"] == placement
        ]

    def aggregate(self) -> dict[Variant, dict]:
        """Per variant: success share, final error and deviation (mean, sd), peak T / F_max."""
        out = {}
        for v in self.variants:
            sel = self.select(v)
            out[v] = {
                "success": sum(r["success"] for r in sel) / len(sel),
                "error": mean_sd([r["final_error_m"] for r in sel]),
                "deviation": mean_sd([r["max_deviation_m"] for r in sel]),
                "peak": max(r["peak_tension_over_f_max"] for r in sel),
            }
        return out

    def spacing(self, placement: bool) -> float:
        """Mean anchor spacing at the end (m), with or without anchor placement."""
        sel = [r["anchor_spacing_end_m"] for r in self.rows if r["anchor_placement"] == placement]
        return float(np.mean(sel))

    def checks(self) -> dict[str, bool]:
        """Every descent reaches both waypoints with taut tethers under F_max; the default
        controller (where it ran) stops within the waypoint tolerance."""
        tol = self.scenario.waypoint_tolerance
        out = {
            "descends_70_deg": all(r["success"] for r in self.rows),
            "tethers_taut_under_f_max": all(
                r["slack_share"] == 0.0 and r["peak_tension_over_f_max"] < 1.0 for r in self.rows
            ),
        }
        default = [r for r in self.rows if r["config"] == "default"]
        if default:
            out["default_within_tolerance"] = all(r["final_error_m"] <= tol for r in default)
        return out


def measure(ctx: Context) -> FieldData:
    """The descent with both configurations, with and without anchor placement."""
    variants = (
        [("paper", False)]
        if ctx.fast
        else [("paper", False), ("default", False), ("paper", True), ("default", True)]
    )
    seeds = ctx.seeds(3)
    rows, first = [], {}
    for config, placement in variants:
        for seed in seeds:
            ep = run_episode(PRESET, config, seed, anchor_placement=placement)
            slack = float(np.mean(ep.tension[1:].min(axis=1) < SLACK_N))
            est_err = np.hypot(*(ep.est - ep.pos).T)
            rows.append(
                episode_row(
                    ep,
                    preset=PRESET,
                    alpha_deg=float(ep.scenario.slope[0][1]),
                    anchor_placement=placement,
                    peak_tension_over_f_max=round(
                        float(ep.tension.max()) / ep.scenario.tether.f_max, 4
                    ),
                    slack_share=round(slack, 4),
                    anchor_spacing_end_m=round(
                        float(ep.anchors[-1, 1, 1] - ep.anchors[-1, 0, 1]), 3
                    ),
                    max_estimate_error_m=round(float(est_err.max()), 4),
                    **{
                        f"waypoint_{a['waypoint'] + 1}_error_m": round(a["error_m"], 4)
                        for a in ep.arrivals
                    },
                )
            )
            first.setdefault((config, placement), ep)
        ctx.tick("field descent")
    return FieldData(variants, seeds, rows, first)


def draw(d: FieldData, out: Path) -> str:
    """The descent's path, the estimate's error with depth, the tensions over time."""
    from eval.paper.plot import STYLE, cliff_axes, figure, plot_path, save

    fig, (a1, a2, a3) = figure(1, 3, figsize=(12.0, 5.0), gridspec_kw={"width_ratios": [0.7, 1, 1]})
    s = d.scenario
    cliff_axes(a1, s, margin=0.02)
    plot_path(a1, s)
    for (config, placement), ep in d.first.items():
        if placement:
            continue
        a1.plot(ep.pos[:, 1], ep.pos[:, 0], label=CONFIG_LABEL[config], **STYLE[config])
    a1.set(
        xlim=(-0.3, s.width + 0.3),
        ylim=(26.5, -1.5),
        title=f"Descent at {s.slope[0][1]:g}° (seed 0)",
    )
    a1.set_aspect("auto")
    a1.legend(fontsize=6, loc="lower left")
    for (config, placement), ep in d.first.items():
        depth, med = binned_median(ep.pos[:, 0], np.hypot(*(ep.est - ep.pos).T))
        a2.plot(
            depth,
            med,
            ls="-" if not placement else ":",
            marker="o",
            ms=2.5,
            lw=1.2,
            color=STYLE[config]["color"],
            label=name((config, placement)),
        )
    a2.set(
        yscale="log",
        xlabel="x down the slope (m)",
        ylabel="|estimate − truth| (m)",
        title="Position-estimate error with depth (median per metre)",
    )
    a2.legend(fontsize=6.5)
    ep = d.first[d.variants[0]]
    a3.plot(ep.t, ep.tension[:, 0], lw=1.0, label="left")
    a3.plot(ep.t, ep.tension[:, 1], lw=1.0, label="right")
    a3.axhline(s.tether.f_max, color="#d62728", lw=1.0, label="F_max")
    a3.set(xlabel="time (s)", ylabel="tension (N)", title="Tether tension (paper's controller)")
    a3.legend(fontsize=6.5)
    return save(fig, out, "field_descent.png")


def explain(d: FieldData, png: str) -> FigureResult:
    """The side-by-side rows, notes and checks, from the measurement."""
    agg, s, checks = d.aggregate(), d.scenario, d.checks()
    alpha, tol = s.slope[0][1], s.waypoint_tolerance
    last = s.waypoints[-1]
    fall_line_deg = math.degrees(math.atan2(s.width / 2, last[0] - s.anchor_x))
    gimbal_deg = math.degrees(s.noise_for("phi_anchor_l").std)
    first = agg[d.variants[0]]
    peak = max(a["peak"] for a in agg.values())
    taut = checks["tethers_taut_under_f_max"]
    side = [
        compare(
            f"descends a {alpha:g}° cliff",
            "yes (up to 70°, field-tested)",
            f"{first['success']:.0%} of {len(d.seeds)} seeds reached both waypoints "
            "(paper's controller)",
            verdict(checks["descends_70_deg"], "as described", "not every descent arrived"),
        ),
    ]
    for v, a in agg.items():
        side.append(
            compare(
                f"{name(v)}: final error / max deviation / peak T",
                "-",
                f"{a['error'][0]:.2f} ± {a['error'][1]:.2f} m / {a['deviation'][0]:.2f} m / "
                f"{a['peak']:.2f} F_max",
                "",
            )
        )
    arrived = verdict(
        checks["descends_70_deg"], "Every variant reaches both waypoints", "Not every run arrives"
    )
    tension = verdict(
        taut,
        f"with the tethers taut and at most {peak:.2f} F_max",
        "but a tether went slack or over F_max",
    )
    notes = [
        f"{arrived} {tension}. The paper's controller (position from the tether angles alone) "
        f"ends {first['error'][0]:.2f} m from the {last[0]:g} m waypoint on average: with "
        f"{s.width:g} m between the anchors both lines are within {fall_line_deg:.1f}° of the "
        f"fall line there, and {gimbal_deg:g}° of gimbal noise moves the triangulated position "
        "far down the slope. That is section 6's finding for a narrow workspace, seen in the "
        "position estimate."
    ]
    if "default_within_tolerance" in checks:
        dflt = agg[("default", False)]["error"][0]
        notes.append(
            "The default controller's winch lengths fix the depth: it ends "
            f"{dflt:.2f} m from the waypoint on average, "
            + verdict(
                checks["default_within_tolerance"],
                f"every run within the {100 * tol:g} cm tolerance.",
                f"not every run within the {100 * tol:g} cm tolerance.",
            )
        )
    if len(d.variants) == 4:

        def err(v: Variant) -> float:
            return agg[v]["error"][0]

        notes.append(
            "Anchor placement (section 6's rules, off by default in the controller) moves the "
            f"anchors from {s.width:g} m to {d.spacing(True):.1f} m apart here; the paper's "
            f"controller's final error goes from {err(('paper', False)):.2f} m to "
            f"{err(('paper', True)):.2f} m, the default's from {err(('default', False)):.2f} m "
            f"to {err(('default', True)):.2f} m."
        )
    else:
        notes.append("Anchor placement: run without --fast.")
    notes.append(f"Slack share: steps with a tether under {SLACK_N} N.")
    return FigureResult(
        key="field_descent",
        title=f"Field cliff: a {alpha:g}° descent to {last[0]:g} m",
        paper="The team accesses cliff walls at inclines up to 70°; tested in the field "
        "(no numbers given).",
        side_by_side=side,
        rows=d.rows,
        notes=notes,
        png=png,
        checks=checks,
        summary={
            f"{config}{'_placement' if placement else ''}_final_error_m": a["error"][0]
            for (config, placement), a in agg.items()
        },
    )


def run(ctx: Context) -> FigureResult:
    """The descent with both configurations, with and without anchor placement."""
    d = measure(ctx)
    return explain(d, draw(d, ctx.out))
