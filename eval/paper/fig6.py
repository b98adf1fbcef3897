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
``side_margin = 0``; the controller's default keeps 10 cm inside it, which would move the goal
10 cm in and the heading to about -6 deg). Motion to Goal's membership is the
controller's triangle of half-width 7.5 deg (DESIGN.md section 8: the width that gives -2.5 deg;
the paper does not print it).
"""

from __future__ import annotations

import math

import numpy as np

from baselines import BehaviorController
from baselines.communicate import snapshot
from baselines.fusion import fuse
from baselines.headings import GRID
from baselines.maintain_safe_heading import safe_heading_membership, workspace_map
from baselines.motion_to_goal import goal_membership
from baselines.params import TeamConfig
from cliffbot_env.envs.cliff_descent import CliffDescentEnv
from eval.paper.common import CONFIGS, Context, FigureResult, blank_figure, compare, resolve, save

PAPER_DEG = -2.5


def scenario():
    """The Fig. 6 configuration: below the right anchor, goal straight below."""
    return resolve(
        "lab_triangle_60",
        {"name": "fig6", "start": (1.0, 1.0), "waypoints": ((2.0, 1.0),), "noise": {}},
    )


def run(ctx: Context) -> FigureResult:
    """The fused heading of Fig. 6, from the memberships and from the whole controller."""
    s = scenario()
    env = CliffDescentEnv(s)
    obs, _ = env.reset(seed=0)
    policy = BehaviorController(s, **CONFIGS["paper"], side_margin=0.0)
    policy.predict(obs, episode_start=np.array([True]))
    whole = policy.last_commands[0].heading
    env.close()

    state = snapshot(obs)
    config = TeamConfig.from_scenario(s)
    params = policy.params
    x, y = s.start
    wmap = workspace_map(state, config, params)
    msh = safe_heading_membership(x, y, wmap, params.look_ahead)
    goal_dir = math.atan2(s.waypoints[0][1] - y, s.waypoints[0][0] - x)
    mtg = goal_membership(goal_dir, params.goal_half_width_deg)
    heading, fused = fuse(msh, mtg)
    ours = math.degrees(heading) if heading is not None else float("nan")
    whole_deg = math.degrees(whole) if whole is not None else float("nan")
    forbidden = np.degrees(GRID[msh == 0.0])
    ctx.tick("fig6")

    deg = np.degrees(GRID)
    fig = blank_figure(figsize=(11.5, 4.2))
    plt_ax = fig.add_gridspec(3, 2, width_ratios=[0.8, 2.0], hspace=0.65, wspace=0.25)
    a0 = fig.add_subplot(plt_ax[:, 0])
    a0.plot([0, 1], [0, 0], "s", color="#444", ms=6)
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
        (msh, "Maintain Safe Heading", (-180, 180)),
        (mtg, "Motion to Goal (triangle, half-width 7.5°)", (-20, 20)),
        (fused, "product; centre of gravity", (-20, 20)),
    )
    for i, (mu, title, lim) in enumerate(panels):
        ax = fig.add_subplot(plt_ax[i, 1])
        ax.fill_between(deg, mu, step="mid", color="#9ecae1", lw=0)
        ax.plot(deg, mu, color="#1f77b4", lw=1.0)
        ax.set(xlim=lim, ylim=(0, 1.1), ylabel="μ", title=title)
        if i == 2:
            ax.axvline(ours, color="#d62728", lw=1.3, label=f"ours {ours:.2f}°")
            ax.axvline(PAPER_DEG, color="k", ls="--", lw=1.0, label="paper −2.5°")
            ax.legend(fontsize=6.5, loc="upper right")
            ax.set_xlabel("heading θ (deg); 0 = straight down, +90 = toward the right anchor")
    png = save(fig, ctx, "fig6.png")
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
                f"{whole_deg:.2f}°",
                f"{whole_deg - PAPER_DEG:+.2f}°",
            ),
            compare(
                "forbidden headings",
                "0° < θ < 180°",
                f"{forbidden.min():.2f}° to {forbidden.max():.2f}° (bin centres)",
                "same",
            ),
        ],
        rows=[
            {
                "source": "memberships",
                "heading_deg": round(ours, 4),
                "paper_heading_deg": PAPER_DEG,
                "difference_deg": round(ours - PAPER_DEG, 4),
                "goal_half_width_deg": params.goal_half_width_deg,
                "forbidden_min_deg": float(forbidden.min()),
                "forbidden_max_deg": float(forbidden.max()),
            },
            {
                "source": "whole controller",
                "heading_deg": round(whole_deg, 4),
                "paper_heading_deg": PAPER_DEG,
                "difference_deg": round(whole_deg - PAPER_DEG, 4),
            },
        ],
        notes=[
            "Headings on a grid of 0.5° bins (bin centres), as the controller uses; the centre "
            "of gravity of the left half of a 7.5° triangle is −7.5°/3 = −2.5° exactly, the grid "
            "gives it to 0.02°.",
            "The half-width 7.5° is the controller's documented choice (DESIGN.md section 8); "
            "the paper shows the function but prints no width.",
            "The workspace edge is the anchors' line (side_margin = 0), as in the paper. With the "
            "controller's default 10 cm side margin the goal straight below lies outside the "
            "safe box, is moved to the nearest safe point, and the heading becomes about −6°.",
        ],
        png=png,
        checks={"within_0.1_deg": abs(ours - PAPER_DEG) < 0.1 and abs(whole_deg - PAPER_DEG) < 0.1},
        summary={"heading_deg": ours, "controller_heading_deg": whole_deg, "paper_deg": PAPER_DEG},
    )
