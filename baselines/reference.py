"""Velocity Sync alone: a weak scripted reference policy beside the behavior controller.

It drives the rappeller straight at the current waypoint and pays the winches out at its speed
along the tethers (the paper's Velocity Sync law, Appendix eq. 18), with the anchors still and
none of the other behaviors: no singularity check, no haul, no tether-catch handling. The
benchmark runs it as ``velocity-sync`` and ``cliffbot play`` as its ``scripted`` policy; it
shows what the full hierarchy adds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from cliffbot_env.geometry import tether_rates, tether_unit
from cliffbot_env.layout import ACT, N_ACTIONS, OBS
from cliffbot_env.scenario import Scenario
from cliffbot_env.sim import CONTROL_DT

# observation indices, per tether: (phi at the anchor, paid-out length, anchor x; anchor y next)
_TETHERS = (
    (OBS["phi_anchor_l"], OBS["length_l"], OBS["anchor_l_x"]),
    (OBS["phi_anchor_r"], OBS["length_r"], OBS["anchor_r_x"]),
)
_WAYPOINT = (OBS["waypoint_x"], OBS["waypoint_y"])
_STEER = (OBS["steer_cos"], OBS["steer_sin"])
_DRIVE = (ACT["drive_x"], ACT["drive_y"])
_WINCH = (ACT["winch_l"], ACT["winch_r"])


class VelocitySyncPolicy:
    """Drive to the current waypoint; pay the winches out at the rappeller's speed along them.

    Everything comes from the observation (:mod:`cliffbot_env.layout`) plus the scenario's
    published limits (top speeds, steering rate):

    * Position from each tether (Appendix eq. 15, :func:`cliffbot_env.geometry.tether_unit`):
      the anchor plus the paid-out length along the tether, averaged over the tethers that are
      not broken.
    * Desired velocity: toward the waypoint at the top speed, slowing down within ``slow_down``
      metres of it (never below 30% of the top speed, so it always arrives).
    * Velocity Sync (Appendix eq. 18, :func:`cliffbot_env.geometry.tether_rates`) of the
      velocity the wheels will actually deliver this step: the drive steers at a limited rate
      and drives at the commanded speed times the cosine of the remaining steering error, so a
      winch never pays out for motion that does not happen (which would drop the rappeller into
      a slack tether).

    Call it on one observation (``policy(obs)``), or drive it as a
    :class:`cliffbot_env.runner.BatchPolicy` (``begin`` / ``act``); it keeps no state.
    """

    def __init__(self, scenario: Scenario, slow_down: float = 0.06) -> None:
        self.max_speed = scenario.rappeller.max_speed
        self.winch_speed = scenario.tether.winch_speed
        self.turn = scenario.rappeller.steer_rate * CONTROL_DT
        self.slow_down = slow_down

    @staticmethod
    def position(obs: np.ndarray) -> tuple[float, float]:
        """The rappeller's position estimated from tether lengths, anchor angles and anchors."""
        estimates = []
        for i, (phi_i, len_i, ax_i) in enumerate(_TETHERS):
            phi, length = float(obs[phi_i]), float(obs[len_i])
            if length <= 0.0:  # a broken tether reads zero length
                continue
            ax, ay = float(obs[ax_i]), float(obs[ax_i + 1])
            ux, uy = tether_unit(phi, i)
            estimates.append((ax + length * ux, ay + length * uy))
        if not estimates:
            return (math.nan, math.nan)
        n = len(estimates)
        return (sum(p[0] for p in estimates) / n, sum(p[1] for p in estimates) / n)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """The normalised action (8 values in [-1, 1]) for one observation."""
        x, y = self.position(obs)
        wx, wy = float(obs[_WAYPOINT[0]]), float(obs[_WAYPOINT[1]])
        dx, dy = wx - x, wy - y
        d = math.hypot(dx, dy)
        action = np.zeros(N_ACTIONS, dtype=np.float32)
        if not math.isfinite(d) or d < 1e-6:
            return action
        speed = self.max_speed * min(1.0, max(0.3, d / self.slow_down))
        vx, vy = speed * dx / d, speed * dy / d
        # the velocity the wheels will deliver (rate-limited steering, cosine speed reduction)
        steer = math.atan2(float(obs[_STEER[1]]), float(obs[_STEER[0]]))
        err = math.remainder(math.atan2(vy, vx) - steer, math.tau)
        turned = max(-self.turn, min(self.turn, err))
        actual = speed * max(0.0, math.cos(err - turned))
        hx, hy = math.cos(steer + turned), math.sin(steer + turned)
        phi_l, phi_r = float(obs[_TETHERS[0][0]]), float(obs[_TETHERS[1][0]])
        s_l, s_r = tether_rates(phi_l, phi_r, actual * hx, actual * hy)
        action[_DRIVE[0]], action[_DRIVE[1]] = vx / self.max_speed, vy / self.max_speed
        action[_WINCH[0]], action[_WINCH[1]] = s_l / self.winch_speed, s_r / self.winch_speed
        return np.clip(action, -1.0, 1.0)

    def begin(self, slot: int, seed: int) -> None:
        """Stateless: nothing to reset."""

    def act(self, obs: np.ndarray, slots: Sequence[int]) -> np.ndarray:
        """One action per observation row."""
        return np.stack([self(o) for o in obs])
