"""Fig. 6: command fusion of Maintain Safe Heading and Motion to Goal (section 4.2).

"The rappeller is at the edge of the workspace directly below the right anchor, therefore the
output of Maintain Safe Heading prohibits headings 0 < theta < 180 deg [...]. Since the goal is
directly below the rappeller the output of Motion to Goal is a multi-valued function centered
about a zero degree heading [...]. These functions are combined (multiplied) and the resulting
heading is found using a center of gravity method [...]. This example outputs a heading of
-2.5 degrees."

We build that configuration as a ``CliffDescentEnv`` episode (lab geometry: fixed winches 1 m
apart, rappeller 1 m down at ``y = w``, goal 1 m straight below, no noise), and compute the
heading twice: from the behaviors' memberships (:mod:`baselines.fusion`) and through the whole
paper-configured controller on the env's observation, with the safe workspace ending at the
anchors' line as in the paper ("rappeller cannot move outside the two anchors";
``side_margin = 0``; the controller's default keeps a margin inside it, which moves the goal
in and turns the heading further: the report gives that heading too). Motion to Goal's
membership is the controller's triangle (``goal_half_width_deg``; docs/design.md: the width
that gives -2.5 deg; the paper does not print it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from baselines import BehaviorController
from baselines.communicate import snapshot
from baselines.fusion import fuse
from baselines.headings import BIN_DEG, GRID
from baselines.maintain_safe_heading import WorkspaceMap, safe_heading_membership, workspace_map
from baselines.motion_to_goal import goal_membership
from baselines.params import Params, TeamConfig
from cliffbot_env.envs.cliff_descent import CliffDescentEnv
from cliffbot_env.scenario import Scenario
from eval.paper.common import CONFIGS, Context, FigureResult, compare, resolve, verdict

PAPER_DEG = -2.5
TOLERANCE_DEG = 0.1


def scenario() -> Scenario:
    """The Fig. 6 configuration: below the right anchor, goal straight below."""
    return resolve(
        "lab_triangle_60",
        {"name": "fig6", "start": (1.0, 1.0), "waypoints": ((2.0, 1.0),), "noise": {}},
    )


@dataclass
class Fig6Data:
    """The memberships and headings of Fig. 6.

    Attributes:
        scenario: the configuration.
        params: the controller's parameters (side margin 0).
        wmap: Maintain Safe Heading's workspace.
        msh, mtg, fused: the memberships on the heading grid.
        heading_deg: fused heading from the memberships (deg; NaN if none).
        whole_deg: the whole controller's heading on the env's observation (deg).
        default_margin_deg: the whole controller's heading with its default side margin (deg).
        default_margin_m: that default side margin (m).
    """

    scenario: Scenario
    params: Params
    wmap: WorkspaceMap
    msh: np.ndarray
    mtg: np.ndarray
    fused: np.ndarray
    heading_deg: float
    whole_deg: float
    default_margin_deg: float
    default_margin_m: float

    @property
    def forbidden_deg(self) -> np.ndarray:
        """Bin centres (deg) Maintain Safe Heading forbids."""
        return np.degrees(GRID[self.msh == 0.0])

    @property
    def centroid_deg(self) -> float:
        """Centre of gravity of the left half of the triangle: ``-half_width / 3`` (deg)."""
        return -self.params.goal_half_width_deg / 3.0

    def checks(self) -> dict[str, bool]:
        """Both headings within 0.1 deg of the paper's; the forbidden set is (0, 180) deg."""
        deg = np.degrees(GRID)
        return {
            "within_0.1_deg": abs(self.heading_deg - PAPER_DEG) < TOLERANCE_DEG
            and abs(self.whole_deg - PAPER_DEG) < TOLERANCE_DEG,
            "forbids_0_to_180_deg": bool(
                np.array_equal(self.msh == 0.0, (deg > 0.0) & (deg < 180.0))
            ),
        }


def _degrees(heading: float | None) -> float:
    return math.degrees(heading) if heading is not None else float("nan")


def _controller_heading(s: Scenario, obs: np.ndarray, **params: float) -> float:
    policy = BehaviorController(s, **{**CONFIGS["paper"], **params})
    policy.predict(obs, episode_start=np.array([True]))
    return _degrees(policy.last_commands[0].heading)


def measure(ctx: Context) -> Fig6Data:
    """The fused heading from the memberships and from the whole controller."""
    s = scenario()
    env = CliffDescentEnv(s)
    obs, _ = env.reset(seed=0)
    env.close()
    policy = BehaviorController(s, **CONFIGS["paper"], side_margin=0.0)
    params = policy.params
    x, y = s.start
    wmap = workspace_map(snapshot(obs), TeamConfig.from_scenario(s), params)
    msh = safe_heading_membership(x, y, wmap, params.look_ahead)
    goal_dir = math.atan2(s.waypoints[0][1] - y, s.waypoints[0][0] - x)
    mtg = goal_membership(goal_dir, params.goal_half_width_deg)
    heading, fused = fuse(msh, mtg)
    ctx.tick("fig6")
    return Fig6Data(
        scenario=s,
        params=params,
        wmap=wmap,
        msh=msh,
        mtg=mtg,
        fused=fused,
        heading_deg=_degrees(heading),
        whole_deg=_controller_heading(s, obs, side_margin=0.0),
        default_margin_deg=_controller_heading(s, obs),
        default_margin_m=Params().side_margin,
    )


def draw(d: Fig6Data, out: Path) -> str:
    """The configuration and the three memberships."""
    from eval.paper.plot import blank_figure, save

    s, wmap, ours = d.scenario, d.wmap, d.heading_deg
    x, y = s.start
    deg = np.degrees(GRID)
    fig = blank_figure(figsize=(11.5, 4.2))
    plt_ax = fig.add_gridspec(3, 2, width_ratios=[0.8, 2.0], hspace=0.65, wspace=0.25)
    a0 = fig.add_subplot(plt_ax[:, 0])
    a0.plot([0, s.width], [0, 0], "s", color="#444", ms=6)
    a0.plot([0, y], [0, x], color="#999", lw=0.8, label="tethers")
    a0.plot([s.width, y], [0, x], color="#999", lw=0.8)
    a0.plot(y, x, "o", color="#1f77b4", ms=7, label="rappeller")
    a0.plot(s.waypoints[0][1], s.waypoints[0][0], "*", color="k", ms=9, label="goal")
    a0.axvspan(wmap.y_max, 1.3, color="#f4cccc", label="unsafe (outside the anchors)")
    a0.axvspan(-0.3, wmap.y_min, color="#f4cccc")
    h = math.radians(ours)
    a0.annotate(
        "",
        xy=(y + 0.45 * math.sin(h), x + 0.45 * math.cos(h)),
        xytext=(y, x),
        arrowprops={"arrowstyle": "-|>", "color": "#d62728", "lw": 1.5},
    )
    a0.set(
        xlim=(-0.3, 1.3),
        ylim=(2.2, -0.15),
        xlabel="y across (m)",
        ylabel="x down (m)",
        title="Configuration",
    )
    a0.legend(fontsize=6.5, loc="lower left")
    panels = (
        (d.msh, "Maintain Safe Heading", (-180, 180)),
        (
            d.mtg,
            f"Motion to Goal (triangle, half-width {d.params.goal_half_width_deg:g}°)",
            (-20, 20),
        ),
        (d.fused, "product; centre of gravity", (-20, 20)),
    )
    for i, (mu, title, lim) in enumerate(panels):
        ax = fig.add_subplot(plt_ax[i, 1])
        ax.fill_between(deg, mu, step="mid", color="#9ecae1", lw=0)
        ax.plot(deg, mu, color="#1f77b4", lw=1.0)
        ax.set(xlim=lim, ylim=(0, 1.1), ylabel="μ", title=title)
        if i == 2:
            ax.axvline(ours, color="#d62728", lw=1.3, label=f"ours {ours:.2f}°")
            ax.axvline(PAPER_DEG, color="k", ls="--", lw=1.0, label=f"paper {PAPER_DEG:g}°")
            ax.legend(fontsize=6.5, loc="upper right")
            ax.set_xlabel("heading θ (deg); 0 = straight down, +90 = toward the right anchor")
    return save(fig, out, "fig6.png")


def explain(d: Fig6Data, png: str) -> FigureResult:
    """The side-by-side rows, notes and checks, from the measurement."""
    ours, whole, params = d.heading_deg, d.whole_deg, d.params
    forbidden, checks = d.forbidden_deg, d.checks()
    hw = params.goal_half_width_deg
    return FigureResult(
        key="fig6",
        title="Fig. 6: command fusion of Maintain Safe Heading and Motion to Goal",
        paper="Rappeller at the workspace edge directly below the right anchor, goal straight "
        "below: Maintain Safe Heading forbids 0° < θ < 180°, Motion to Goal is centred on 0°; "
        "product and centre of gravity give −2.5°.",
        side_by_side=[
            compare(
                "fused heading (memberships)", "−2.5°", f"{ours:.2f}°", f"{ours - PAPER_DEG:+.2f}°"
            ),
            compare(
                "fused heading (whole controller, env observation)",
                "−2.5°",
                f"{whole:.2f}°",
                f"{whole - PAPER_DEG:+.2f}°",
            ),
            compare(
                "forbidden headings",
                "0° < θ < 180°",
                f"{forbidden.min():.2f}° to {forbidden.max():.2f}° (bin centres)"
                if forbidden.size
                else "none",
                verdict(checks["forbids_0_to_180_deg"], "same", "differs"),
            ),
        ],
        rows=[
            {
                "source": "memberships",
                "heading_deg": round(ours, 4),
                "paper_heading_deg": PAPER_DEG,
                "difference_deg": round(ours - PAPER_DEG, 4),
                "goal_half_width_deg": hw,
                "forbidden_min_deg": float(forbidden.min()) if forbidden.size else None,
                "forbidden_max_deg": float(forbidden.max()) if forbidden.size else None,
            },
            {
                "source": "whole controller",
                "heading_deg": round(whole, 4),
                "paper_heading_deg": PAPER_DEG,
                "difference_deg": round(whole - PAPER_DEG, 4),
            },
            {
                "source": "whole controller, default side margin",
                "side_margin_m": d.default_margin_m,
                "heading_deg": round(d.default_margin_deg, 4),
            },
        ],
        notes=[
            f"Headings on a grid of {BIN_DEG:g}° bins (bin centres), as the controller uses; the "
            f"centre of gravity of the left half of a {hw:g}° triangle is −{hw:g}°/3 = "
            f"{d.centroid_deg:.2f}° exactly, the grid gives it to "
            f"{abs(ours - d.centroid_deg):.2g}°.",
            f"The half-width {hw:g}° is the controller's documented choice (docs/design.md); "
            "the paper shows the function but prints no width.",
            "The workspace edge is the anchors' line (side_margin = 0), as in the paper. With the "
            f"controller's default {100 * d.default_margin_m:g} cm side margin the goal straight "
            "below lies outside the safe box, is moved to the nearest safe point, and the heading "
            f"becomes {d.default_margin_deg:.1f}°.",
        ],
        png=png,
        checks=checks,
        summary={
            "heading_deg": ours,
            "controller_heading_deg": whole,
            "paper_deg": PAPER_DEG,
            "default_side_margin_heading_deg": d.default_margin_deg,
        },
    )


def run(ctx: Context) -> FigureResult:
    """The fused heading of Fig. 6, from the memberships and from the whole controller."""
    d = measure(ctx)
    return explain(d, draw(d, ctx.out))
