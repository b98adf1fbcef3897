"""Play one episode, record it as a GIF (or MP4) and print its metrics.

``cliffbot play --scenario lab_triangle_60 --out runs/triangle.gif`` (wired by ``eval.cli``), or
``python -m eval.play ...``; from Python::

    from eval.play import play
    metrics = play("lab_triangle_60", "triangle.gif", policy="scripted", seed=0)

Policies: ``"random"`` samples the action space (seeded); ``"scripted"`` is the simple
:class:`ScriptedPolicy` below (waypoint navigation plus Velocity Sync, from observations only).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from cliffbot_env.envs import CliffDescentEnv
from cliffbot_env.scenario import Scenario
from cliffbot_env.sim import CONTROL_DT

POLICIES = ("scripted", "random")
BULKY = ("reward_terms",)  # info keys left out of the printed metrics


class OutputError(ValueError):
    """The output path cannot be written (unknown extension, no MP4 plugin)."""


class ScriptedPolicy:
    """Drive to the current waypoint; pay the winches out at the rappeller's speed along them.

    Everything comes from the observation (index layout in the env docstring) plus the
    scenario's published limits (top speeds, steering rate):

    * Position from each tether (Appendix eq. 15): ``x = x_a + L cos(phi)`` and
      ``y = y_a + L sin(phi)`` for the left tether, ``y = y_a - L sin(phi)`` for the right one
      (``phi_R`` is measured toward ``-y``), averaged over the tethers that are not broken.
    * Desired velocity: toward the waypoint at the top speed, slowing down within ``slow_down``
      metres of it (never below 30% of the top speed, so it always arrives).
    * Velocity Sync (Appendix eq. 18): ``S_L = cos(phi_L) xdot + sin(phi_L) ydot`` and
      ``S_R = cos(phi_R) xdot - sin(phi_R) ydot``. The velocity synced is the one the wheels will
      actually deliver this step: the drive steers at a limited rate and drives at the commanded
      speed times the cosine of the remaining steering error, so a winch never pays out for
      motion that does not happen (which would drop the rappeller into a slack tether).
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
        for phi_i, len_i, ax_i, sign in ((0, 4, 18, 1.0), (7, 11, 20, -1.0)):
            phi, length = float(obs[phi_i]), float(obs[len_i])
            if length <= 0.0:  # a broken tether reads zero length
                continue
            ax, ay = float(obs[ax_i]), float(obs[ax_i + 1])
            estimates.append((ax + length * math.cos(phi), ay + sign * length * math.sin(phi)))
        if not estimates:
            return (math.nan, math.nan)
        n = len(estimates)
        return (sum(p[0] for p in estimates) / n, sum(p[1] for p in estimates) / n)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """The normalised action (8 values in [-1, 1]) for one observation."""
        x, y = self.position(obs)
        wx, wy = float(obs[22]), float(obs[23])
        dx, dy = wx - x, wy - y
        d = math.hypot(dx, dy)
        action = np.zeros(8, dtype=np.float32)
        if not math.isfinite(d) or d < 1e-6:
            return action
        speed = self.max_speed * min(1.0, max(0.3, d / self.slow_down))
        vx, vy = speed * dx / d, speed * dy / d
        # the velocity the wheels will deliver (rate-limited steering, cosine speed reduction)
        steer = math.atan2(float(obs[16]), float(obs[15]))
        err = math.remainder(math.atan2(vy, vx) - steer, math.tau)
        turned = max(-self.turn, min(self.turn, err))
        actual = speed * max(0.0, math.cos(err - turned))
        hx, hy = math.cos(steer + turned), math.sin(steer + turned)
        ax_, ay_ = actual * hx, actual * hy
        phi_l, phi_r = float(obs[0]), float(obs[7])
        s_l = math.cos(phi_l) * ax_ + math.sin(phi_l) * ay_
        s_r = math.cos(phi_r) * ax_ - math.sin(phi_r) * ay_
        action[0], action[1] = vx / self.max_speed, vy / self.max_speed
        action[2], action[3] = s_l / self.winch_speed, s_r / self.winch_speed
        return np.clip(action, -1.0, 1.0)


def _writer_check(out: str) -> str:
    """The output kind ('gif' or 'mp4'); a one-line error for anything else."""
    ext = os.path.splitext(out)[1].lower()
    if ext == ".gif":
        return "gif"
    if ext == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            try:
                import av  # noqa: F401
            except ImportError:
                raise OutputError(
                    f"cannot write {out!r}: MP4 needs an ffmpeg plugin for imageio "
                    "(pip install imageio-ffmpeg); use a .gif path instead"
                ) from None
        return "mp4"
    raise OutputError(f"cannot write {out!r}: the output must end in .gif or .mp4")


def _write(out: str, kind: str, frames: list[np.ndarray], fps: int) -> None:
    import imageio.v3 as iio

    folder = os.path.dirname(out)
    if folder:
        os.makedirs(folder, exist_ok=True)
    if kind == "gif":
        iio.imwrite(out, np.stack(frames), extension=".gif", duration=1000.0 / fps, loop=0)
    else:
        iio.imwrite(out, np.stack(frames), fps=fps)


def _progress(total: int) -> Any:
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, unit="step", leave=False, disable=not sys.stderr.isatty())


def play(
    scenario: str,
    out: str,
    policy: str = "scripted",
    seed: int = 0,
    max_steps: int | None = None,
    fps: int = 10,
    every: int = 1,
) -> dict[str, Any]:
    """Run one episode of ``scenario`` with ``policy``, write its frames to ``out``, return metrics.

    Args:
        scenario: a preset name (or a YAML path); bad names raise
            :class:`cliffbot_env.ScenarioError`.
        out: ``.gif`` (imageio + Pillow) or ``.mp4`` (needs an ffmpeg plugin for imageio).
        policy: ``"scripted"`` (:class:`ScriptedPolicy`) or ``"random"`` (seeded samples).
        seed: the episode's seed (reset and the random policy).
        max_steps: stop after this many steps (default: the episode's own end).
        fps: frame rate of the video.
        every: record every ``every``-th step (the first and last frames are always kept).

    Returns:
        The final ``info`` without its bulky keys, plus ``return``, ``steps``, ``success``,
        ``failure_reason``, ``terminated``, ``truncated``, ``frames`` and ``out``.
    """
    if policy not in POLICIES:
        raise ValueError(f"unknown policy {policy!r}; choose one of {', '.join(POLICIES)}")
    if every < 1 or fps < 1:
        raise ValueError("fps and every must be at least 1")
    kind = _writer_check(out)
    env = CliffDescentEnv(scenario=scenario, render_mode="rgb_array")
    try:
        obs, info = env.reset(seed=seed)
        if policy == "random":
            env.action_space.seed(seed)
            act = lambda _obs: env.action_space.sample()  # noqa: E731
        else:
            act = ScriptedPolicy(env.scenario)
        budget = round(env.scenario.time_limit_s / CONTROL_DT)
        total = min(budget, max_steps) if max_steps is not None else budget
        frames = [env.render()]
        ret, steps = 0.0, 0
        terminated = truncated = False
        bar = _progress(total)
        while not (terminated or truncated) and (max_steps is None or steps < max_steps):
            obs, reward, terminated, truncated, info = env.step(act(obs))
            ret += reward
            steps += 1
            if steps % every == 0:
                frames.append(env.render())
            if bar is not None:
                bar.update(1)
        if bar is not None:
            bar.close()
        if steps % every:
            frames.append(env.render())
    finally:
        env.close()
    _write(out, kind, frames, fps)
    metrics = {k: v for k, v in info.items() if k not in BULKY}
    metrics.update(
        {
            "return": ret,
            "steps": steps,
            "success": bool(info["is_success"]),
            "failure_reason": info["failure_reason"],
            "terminated": terminated,
            "truncated": truncated,
            "frames": len(frames),
            "out": out,
        }
    )
    _print(metrics)
    return metrics


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, (tuple, list)):
        return "(" + ", ".join(_fmt(x) for x in v) + ")"
    return str(v)


def _print(metrics: dict[str, Any]) -> None:
    width = max(len(k) for k in metrics)
    for key, value in metrics.items():
        print(f"{key:<{width}}  {_fmt(value)}")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``cliffbot play``."""
    p = argparse.ArgumentParser(prog="cliffbot play", description=__doc__.split("\n")[0])
    p.add_argument("--scenario", default="lab_triangle_60", help="preset name or YAML path")
    p.add_argument("--out", default="runs/play.gif", help="output video (.gif or .mp4)")
    p.add_argument("--policy", choices=POLICIES, default="scripted")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--max-steps", type=int, default=None, help="stop after this many steps")
    p.add_argument("--fps", type=int, default=10, help="video frame rate")
    p.add_argument("--every", type=int, default=1, help="record every n-th step")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``cliffbot play``; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        _writer_check(args.out)
    except OutputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    play(
        args.scenario,
        args.out,
        policy=args.policy,
        seed=args.seed,
        max_steps=args.max_steps,
        fps=args.fps,
        every=args.every,
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
