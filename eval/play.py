"""Play one episode, record it as a GIF (or MP4) or show it in a window, print its metrics.

``cliffbot play --scenario lab_triangle_60 --out runs/triangle.gif`` (wired by ``eval.cli``), or
``python -m eval.play ...``; ``--render human`` opens a window instead of writing a file. From
Python::

    from eval.play import play
    metrics = play("lab_triangle_60", "triangle.gif", policy="scripted", seed=0)

Policies: ``"random"`` samples the action space (seeded); ``"scripted"`` is the simple
:class:`baselines.reference.VelocitySyncPolicy` (waypoint navigation plus Velocity Sync, from
observations only); any policy spec of ``cliffbot eval`` also plays (``behavior``,
``velocity-sync``, ``ppo:PATH``, ``mappo:PATH``, ... for a trained run, as RL Zoo's
``enjoy``), through :func:`eval.policies.make_policy`.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from baselines.reference import VelocitySyncPolicy
from cliffbot_env.envs import CliffDescentEnv
from cliffbot_env.runner import BatchPolicy, FunctionPolicy, run_episodes

POLICIES = ("scripted", "random")  # play's own; every spec of eval.policies plays too
RENDERS = ("file", "human")
BULKY = ("reward_terms",)  # info keys left out of the printed metrics


class OutputError(ValueError):
    """The output path cannot be written (unknown extension, no MP4 plugin)."""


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


def _policy(policy: str, env: CliffDescentEnv, seed: int) -> BatchPolicy:
    """The runner's policy for a play name or a ``cliffbot eval`` spec (checked first)."""
    if policy == "random":
        env.action_space.seed(seed)
        return FunctionPolicy(lambda obs: env.action_space.sample()[None])
    if policy == "scripted":
        return VelocitySyncPolicy(env.base_scenario)
    from eval import policies

    kind, arg = policies.split_spec(policy)  # ValueError naming the known policies
    if kind == "pretrained" or (kind in policies.LEARNED and "," in arg):
        raise ValueError(f"play runs one policy: give one path ({kind}:PATH), not {policy!r}")
    if kind in policies.LEARNED or kind == policies.SB3:
        policies.check_learned(policy)  # one-line errors for a missing or wrong-route model
    elif kind == "behavior":
        policies.check_behavior(policy, policies.parse_options(policy, arg))
    return policies.make_policy(policy, env.base_scenario)


def play(
    scenario: str,
    out: str | None,
    policy: str = "scripted",
    seed: int = 0,
    max_steps: int | None = None,
    fps: int = 10,
    every: int = 1,
    render: str = "file",
) -> dict[str, Any]:
    """Run one episode of ``scenario`` with ``policy``, write its frames to ``out``, return metrics.

    Args:
        scenario: a preset name (or a YAML path); bad names raise
            :class:`cliffbot_env.ScenarioError`.
        out: ``.gif`` (imageio + Pillow) or ``.mp4`` (needs an ffmpeg plugin for imageio);
            ignored with ``render="human"``.
        policy: ``"scripted"`` (:class:`~baselines.reference.VelocitySyncPolicy`),
            ``"random"`` (seeded samples) or a ``cliffbot eval`` spec (``behavior``,
            ``ppo:RUN``, ``mappo:RUN``, ...).
        seed: the episode's seed (reset and the random policy).
        max_steps: stop after this many steps (default: the episode's own end).
        fps: frame rate of the video.
        every: record every ``every``-th step (the first and last frames are always kept).
        render: ``"file"`` writes ``out``; ``"human"`` shows the episode in a window at
            ``fps`` (the env's ``render_mode="human"``) and writes nothing.

    Returns:
        The final ``info`` without its bulky keys, plus ``return``, ``steps``, ``success``,
        ``failure_reason``, ``terminated``, ``truncated``, ``frames`` and ``out``.
    """
    if every < 1 or fps < 1:
        raise ValueError("fps and every must be at least 1")
    if render not in RENDERS:
        raise ValueError(f"render must be one of {', '.join(RENDERS)}, got {render!r}")
    human = render == "human"
    kind = None if human else _writer_check(out or "")
    env = CliffDescentEnv(scenario=scenario, render_mode="human" if human else "rgb_array")
    env.metadata = {**env.metadata, "render_fps": fps}
    frames: list[np.ndarray] = []
    bar: Any = None
    try:
        act = _policy(policy, env, seed)
    except BaseException:
        env.close()
        raise

    def on_reset(slot: int, index: int, env: CliffDescentEnv, info: dict) -> None:
        nonlocal bar
        if not human:
            frames.append(env.render())
        total = env.scenario.max_steps
        bar = _progress(min(total, max_steps) if max_steps is not None else total)

    def on_step(slot: int, env: CliffDescentEnv, info: dict, steps: int, end: bool) -> None:
        if not human and (steps % every == 0 or end):
            frames.append(env.render())
        if bar is not None:
            bar.update(1)

    try:
        (ep,) = run_episodes(
            lambda: env, act, [seed], max_steps=max_steps, on_reset=on_reset, on_step=on_step
        )
    finally:
        if bar is not None:
            bar.close()
        env.close()
    info, ret, steps = ep.info, ep.ret, ep.steps
    terminated, truncated = ep.terminated, ep.truncated
    if kind is not None and out is not None:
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
            "out": None if human else out,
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
    from eval.cli import HelpFormatter, plain

    p = argparse.ArgumentParser(
        prog="cliffbot play",
        description=plain(__doc__.split("\n")[0]),
        formatter_class=HelpFormatter,
        epilog="policies: scripted, random, or any cliffbot eval spec: behavior[:key=value,...], "
        "velocity-sync, ppo:PATH, ppo-shared:PATH, mappo:PATH, ppo-roles:PATH, residual:PATH, "
        "residual-roles:PATH (PATH: run folder, policy folder or model.zip)",
    )
    p.add_argument("--scenario", default="lab_triangle_60", help="preset name or YAML path")
    p.add_argument("--out", default="runs/play.gif", help="output video (.gif or .mp4)")
    p.add_argument("--policy", default="scripted", metavar="SPEC", help="policy to play")
    p.add_argument(
        "--render", choices=RENDERS, default="file", help="file: write --out; human: a window"
    )
    p.add_argument("--seed", type=int, default=0, help="the episode's seed")
    p.add_argument("--max-steps", type=int, default=None, help="stop after this many steps")
    p.add_argument("--fps", type=int, default=10, help="video frame rate")
    p.add_argument("--every", type=int, default=1, help="record every n-th step")
    return p


def _check_options(args: Any) -> None:
    """Every option, before anything is written (OutputError/ValueError, one line)."""
    if args.seed < 0:
        raise ValueError(f"--seed must be 0 or more, got {args.seed}")
    if args.max_steps is not None and args.max_steps < 1:
        raise ValueError(f"--max-steps must be at least 1, got {args.max_steps}")
    if args.fps < 1 or args.every < 1:
        raise ValueError("--fps and --every must be at least 1")
    if args.render != "file":
        return
    _writer_check(args.out)
    folder = os.path.abspath(os.path.dirname(args.out) or ".")
    existing = folder
    while not os.path.exists(existing):
        existing = os.path.dirname(existing)
    if not os.path.isdir(existing) or not os.access(existing, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write {args.out!r}: {existing!r} is not a writable folder")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``cliffbot play``; returns the exit status."""
    from cliffbot_env.scenario import ScenarioError

    args = build_parser().parse_args(argv)
    try:
        _check_options(args)
        play(
            args.scenario,
            args.out,
            policy=args.policy,
            seed=args.seed,
            max_steps=args.max_steps,
            fps=args.fps,
            every=args.every,
            render=args.render,
        )
    except (OutputError, ScenarioError, ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
