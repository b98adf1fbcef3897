"""The ``cliffbot`` command: one subcommand per module, each parsing its own flags.

cliffbot bench   environment steps per second against a peer env
cliffbot play    render one episode of a simple policy to a GIF
cliffbot train   PPO training, single- and multi-agent (``train.cli``)
cliffbot eval    benchmark policies against the behavior controller
cliffbot paper   reproduce the paper's figures; exits 1 when one of the report's checks fails
                 (``--allow-failures`` exits 0 and still writes the report)

A subcommand's ``main`` returns the exit status.
"""

from __future__ import annotations

import difflib
import importlib
import sys

COMMANDS = {
    "bench": ("eval.bench", "environment steps per second against a peer env"),
    "play": ("eval.play", "render one episode of a simple policy to a GIF"),
    "train": ("train.cli", "train PPO policies (single- and multi-agent)"),
    "eval": ("eval.benchmark", "benchmark policies against the behavior controller"),
    "paper": ("eval.paper", "reproduce the paper's figures side by side"),
}


def usage() -> str:
    lines = ["usage: cliffbot COMMAND [options]   (cliffbot COMMAND -h for its options)", ""]
    lines += [f"  {name:8s} {text}" for name, (_, text) in COMMANDS.items()]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``cliffbot`` console script."""
    from cliffbot_env.scenario import ScenarioError

    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(usage())
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        close = difflib.get_close_matches(name, COMMANDS, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        print(f"cliffbot: unknown command {name!r}{hint}\n\n{usage()}", file=sys.stderr)
        return 2
    try:
        module = importlib.import_module(COMMANDS[name][0])
        return int(module.main(rest) or 0)
    except (ScenarioError, OSError, ValueError) as e:
        print(f"cliffbot {name}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"cliffbot {name}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
