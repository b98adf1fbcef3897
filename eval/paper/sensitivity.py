"""Sensitivity of Velocity Sync to tether-angle errors (section 6, eq. 10-14), for Fig. 9-10.

**Commanded velocity (eq. 11-14).** Anchors stationary at ``(0, 0)`` and ``(0, w)``. Eq. 11-12
write the rappeller's velocity in each tether's rotating frame: ``V_P = omega_i x R_i + s_i u_i``,
``u_i`` the true unit vector along tether ``i`` (eq. 18's signs: ``u_L = (cos phi_L, sin phi_L)``,
``u_R = (cos phi_R, -sin phi_R)``). The rotation term is perpendicular to ``u_i``, so equating the
two expressions and eliminating ``omega_L``, ``omega_R`` leaves ``u_L . V = s_L`` and
``u_R . V = s_R``: a 2x2 system for ``V_command``. Velocity Sync commands the winch speeds from the
*measured* angles (eq. 13-14): ``s_i = V_desired . T_i(phi_i + dphi_i)``. With no error
``V_command = V_desired``.

**Definitions of the sensitivity**, for a unit desired velocity at heading ``theta`` and an angle
error ``dphi`` (rad):

* ``angle`` (eq. 10 read literally): ``|angle(V_command) - angle(V_desired)| / dphi``;
* ``velocity`` (docs/design.md): ``|V_command - V_desired| / (|V_desired| dphi)``.

and for which tether errs: ``left`` (Fig. 10 says "relative to error in the left tether
vector"), ``right``, ``worst`` (the larger of the two single-tether values), ``sum`` (both
tethers err by ``dphi`` with the signs that add: the sum of the two single-tether values, to
first order) and ``both`` (both by ``+dphi``). ``dphi = 1 deg`` gives the derivative to within
1%; the lab's 10 deg is reported too.
"""

from __future__ import annotations

import numpy as np

WIDTH = 5.0  # m, the 30 m x 5 m workspace of section 6
LENGTH = 30.0  # m
X_TOP = 5.0  # m: the top of the region the ratios use (one workspace width below the anchors)
DEFINITIONS = ("velocity", "angle")
TETHERS = ("left", "worst", "sum", "both")


def commanded_velocity(
    x: np.ndarray,
    y: np.ndarray,
    heading: float,
    dphi_l: float = 0.0,
    dphi_r: float = 0.0,
    w: float = WIDTH,
) -> tuple[np.ndarray, np.ndarray]:
    """``V_command`` (eq. 11-14) for a unit desired velocity at ``heading`` (rad).

    Args:
        x: rappeller positions down the slope (m).
        y: rappeller positions across (m), same shape.
        heading: desired heading (rad), 0 down the slope, +90 deg toward the right anchor.
        dphi_l: error of the left tether angle used by Velocity Sync (rad).
        dphi_r: error of the right tether angle (rad).
        w: anchor spacing (m).
    """
    pl, pr = np.arctan2(y, x), np.arctan2(w - y, x)
    vdx, vdy = np.cos(heading), np.sin(heading)
    s_l = vdx * np.cos(pl + dphi_l) + vdy * np.sin(pl + dphi_l)  # eq. 14 with eq. 18's T_L
    s_r = vdx * np.cos(pr + dphi_r) - vdy * np.sin(pr + dphi_r)
    # [cos pl, sin pl; cos pr, -sin pr] (vx, vy) = (s_l, s_r)
    det = -np.cos(pl) * np.sin(pr) - np.sin(pl) * np.cos(pr)  # = -sin(pl + pr)
    vx = (-s_l * np.sin(pr) - np.sin(pl) * s_r) / det
    vy = (np.cos(pl) * s_r - np.cos(pr) * s_l) / det
    return vx, vy


def single(
    x: np.ndarray, y: np.ndarray, heading: float, dphi: float, tether: str, definition: str
) -> np.ndarray:
    """Sensitivity with the error on one tether (``left``/``right``) or both (``both``)."""
    dl = dphi if tether in ("left", "both") else 0.0
    dr = dphi if tether in ("right", "both") else 0.0
    vx, vy = commanded_velocity(x, y, heading, dl, dr)
    vdx, vdy = np.cos(heading), np.sin(heading)
    if definition == "velocity":
        return np.hypot(vx - vdx, vy - vdy) / dphi
    turn = np.arctan2(vy, vx) - heading
    return np.abs(np.arctan2(np.sin(turn), np.cos(turn))) / dphi


def sensitivity(
    x: np.ndarray, y: np.ndarray, heading: float, dphi: float, tether: str, definition: str
) -> np.ndarray:
    """The sensitivity map for a definition and a choice of erring tether (module docstring)."""
    if tether in ("left", "right", "both"):
        return single(x, y, heading, dphi, tether, definition)
    left = single(x, y, heading, dphi, "left", definition)
    right = single(x, y, heading, dphi, "right", definition)
    return np.maximum(left, right) if tether == "worst" else left + right


def grid(fast: bool = False, x_min: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """``(X, Y)`` meshgrid (indexing ``ij``: rows down the slope) over the workspace."""
    nx, ny = (60, 26) if fast else (237, 99)
    xs = np.linspace(x_min, LENGTH, nx)
    ys = np.linspace(0.05, WIDTH - 0.05, ny)
    return np.meshgrid(xs, ys, indexing="ij")


def row_mean(m: np.ndarray, xs: np.ndarray, x: float) -> float:
    """Mean of the map over the grid row nearest to ``x``."""
    return float(m[int(np.argmin(np.abs(xs - x)))].mean())


def value_at(m: np.ndarray, xs: np.ndarray, ys: np.ndarray, x: float, y: float) -> float:
    """The map at the grid point nearest to ``(x, y)``."""
    return float(m[int(np.argmin(np.abs(xs - x))), int(np.argmin(np.abs(ys - y)))])
