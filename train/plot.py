"""The learning-curve PNG of a run: success rate and return against team steps and wall time."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def learning_curve(
    evals: list[dict[str, Any]],
    out: str | Path,
    title: str,
    controller: dict[str, Any] | None = None,
) -> Path:
    """Write a 2 x 2 figure: success rate (top) and return (bottom) against team steps (left)
    and training wall time in minutes (right, evaluation time excluded).

    Success is shown with its Wilson 95% interval, return with +-1 std over the evaluation
    episodes. ``controller`` (the behavior controller's summary on the same evaluation seeds)
    is drawn as a horizontal band: its Wilson interval for success, +-1 std for return.
    """
    from matplotlib.figure import Figure  # no pyplot: no global figures, and a faster start

    out = Path(out)
    fig = Figure(figsize=(10, 6.5), layout="constrained")
    axes = fig.subplots(2, 2, sharey="row")
    steps = [e["team_steps"] for e in evals]
    minutes = [e["train_time_s"] / 60.0 for e in evals]
    sr = [e["success_rate"] for e in evals]
    sr_lo = [e["success_ci95"][0] for e in evals]
    sr_hi = [e["success_ci95"][1] for e in evals]
    ret = [e["return_mean"] for e in evals]
    ret_lo = [e["return_mean"] - e["return_std"] for e in evals]
    ret_hi = [e["return_mean"] + e["return_std"] for e in evals]
    for col, xs in enumerate((steps, minutes)):
        for row, (ys, lo, hi) in enumerate(((sr, sr_lo, sr_hi), (ret, ret_lo, ret_hi))):
            ax = axes[row][col]
            ax.fill_between(xs, lo, hi, alpha=0.25, color="C0", linewidth=0)
            ax.plot(xs, ys, "o-", color="C0", markersize=3, label="learned policy")
            if controller is not None:
                if row == 0:
                    band = controller["success_ci95"]
                    level = controller["success_rate"]
                else:
                    level = controller["return_mean"]
                    band = [level - controller["return_std"], level + controller["return_std"]]
                ax.axhspan(band[0], band[1], color="C1", alpha=0.2, linewidth=0)
                ax.axhline(level, color="C1", linestyle="--", label="behavior controller")
            ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("success rate")
    axes[1][0].set_ylabel("team return")
    axes[0][0].set_ylim(-0.02, 1.02)
    axes[1][0].set_xlabel("team steps")
    axes[1][1].set_xlabel("training wall time (min, evaluation excluded)")
    axes[0][0].legend(loc="upper left", fontsize=8)
    n = evals[-1]["episodes"] if evals else 0
    fig.suptitle(f"{title}  ({n} evaluation episodes per point, fixed seeds)", fontsize=10)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    return out
