"""Drawing helpers of ``cliffbot paper``: the report's style, the cliff's top view, saving PNGs.

Only the figures' ``draw`` functions import this module, so that measuring a figure never
loads matplotlib.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from cliffbot_env.scenario import Scenario  # noqa: E402

DPI = 110
STYLE = {
    "paper": {"color": "#1f77b4", "ls": (0, (1.2, 1.2)), "lw": 1.6},
    "default": {"color": "#d62728", "ls": (0, (5, 2)), "lw": 1.3},
}


def _style() -> None:
    plt.rcParams.update({"font.size": 8.5, "axes.titlesize": 9, "legend.fontsize": 7.5})


def figure(*args: Any, **kw: Any) -> tuple[Any, Any]:
    """``plt.subplots`` with the report's style (constrained layout unless told otherwise)."""
    _style()
    kw.setdefault("layout", "constrained")
    return plt.subplots(*args, **kw)


def blank_figure(**kw: Any) -> Any:
    """An empty ``plt.figure`` with the report's style (for grid layouts)."""
    _style()
    return plt.figure(**kw)


def save(fig: Any, out: Path, name: str) -> str:
    """Write ``fig`` as ``name`` into the folder ``out`` and close it; returns the name."""
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / name, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return name


def cliff_axes(ax: Any, s: Scenario, margin: float = 0.1) -> None:
    """Top view of the face as the paper draws it: ``y`` across, ``x`` down, edge at the top."""
    ax.axhspan(-1e3, 0.0, color="#ece7dc", zorder=0)
    ax.axhline(0.0, color="#8a7f66", lw=1.0, zorder=1)
    for y in (0.0, s.width):
        ax.axvline(y, color="#b9b09a", lw=0.6, ls=":", zorder=1)
    for x0, _deg in s.slope[1:]:
        ax.axhline(x0, color="#8a7f66", lw=0.8, ls=(0, (4, 3)), zorder=1)
    ax.set_xlabel("y across (m)")
    ax.set_ylabel("x down the slope (m)")
    ax.set_aspect("equal")
    ax.invert_yaxis()
    ax.margins(margin)


def plot_path(ax: Any, s: Scenario, **kw: Any) -> None:
    """The planned path (solid) with the waypoints marked."""
    p = np.array((s.start, *s.waypoints))
    ax.plot(p[:, 1], p[:, 0], "-", color="k", lw=1.3, label="desired path", zorder=3, **kw)
    ax.plot(p[0, 1], p[0, 0], "o", ms=4, color="k", zorder=3)
    ax.plot(p[1:, 1], p[1:, 0], "s", ms=3.5, mfc="none", color="k", zorder=3)
