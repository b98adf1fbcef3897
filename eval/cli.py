"""The ``cliffbot`` command: ``cliffbot bench``, ``cliffbot play`` (later: train, eval, paper)."""

from __future__ import annotations

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="cliffbot", description="Cooperative cliff-descent robots: environments and benchmark."
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    bench = sub.add_parser("bench", help="environment steps per second against a peer env")
    bench.add_argument("--seconds", type=float, default=3.0, help="time per measurement")
    bench.add_argument("--json", metavar="FILE", help="also write the rows as JSON")

    play = sub.add_parser("play", help="render one episode of a simple policy to a GIF")
    play.add_argument("--scenario", default="lab_triangle_60", help="preset name or YAML file")
    play.add_argument("--out", default="episode.gif", help="output .gif (or .mp4)")
    play.add_argument("--policy", choices=("scripted", "random"), default="scripted")
    play.add_argument("--seed", type=int, default=0)
    play.add_argument("--max-steps", type=int, default=None)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``cliffbot`` console script."""
    from cliffbot_env.scenario import ScenarioError

    args = build_parser().parse_args(argv)
    try:
        if args.command == "bench":
            from eval import bench

            return bench.main(args)
        if args.command == "play":
            from eval import play

            play.play(args.scenario, args.out, policy=args.policy, seed=args.seed,
                      max_steps=args.max_steps)  # fmt: skip
            return 0
    except (ScenarioError, OSError, ValueError) as e:
        print(f"cliffbot {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"cliffbot {args.command}: interrupted", file=sys.stderr)
        return 130
    return 1


if __name__ == "__main__":
    raise SystemExit(main())
