"""The ``cliffbot`` command: one subcommand per module, each parsing its own flags.

``pyproject.toml`` points the ``cliffbot`` console script at :func:`main` here. It lives in
``eval`` because ``eval`` is the top layer: it may import ``train``, ``baselines`` and
``cliffbot_env``, and nothing below imports it. Each subcommand is a plain function that
imports its module when it runs, so ``cliffbot play`` never loads torch and ``cliffbot -h``
loads nothing:

=============== ======================= ==================================================
command         module                  what it does
=============== ======================= ==================================================
cliffbot eval   :mod:`eval.benchmark`   benchmark policies against the behavior controller
cliffbot paper  :mod:`eval.paper`       the paper's figures; exits 1 on a failed check
cliffbot train  :mod:`train.cli`        PPO training, single- and multi-agent
cliffbot play   :mod:`eval.play`        render one episode of a simple policy to a GIF
cliffbot bench  :mod:`eval.bench`       environment steps per second against a peer env
cliffbot sweep  :mod:`train.sweep`      a grid of training runs, local or on Ray, then eval
=============== ======================= ==================================================

To add a command: a module with ``main(argv) -> int``, a function below, a row in
:data:`COMMANDS`. Its parser uses :class:`HelpFormatter` (every default shown) and
:func:`plain` for text taken from a docstring (no reStructuredText markup in ``--help``).
``cliffbot --version`` prints the package version.
"""

from __future__ import annotations

import argparse
import difflib
import re
import sys
from collections.abc import Callable, Sequence

_ROLE = re.compile(r":[a-z]+:`~?([^`]+)`")  # :mod:`eval.bench` -> eval.bench


def plain(text: str) -> str:
    """``text`` without reStructuredText markup: roles, double backticks, ``::``."""
    text = _ROLE.sub(
        lambda m: m.group(1).rsplit(".", 1)[-1] if "~" in m.group(0) else m.group(1), text
    )
    text = text.replace("``", "")
    return re.sub(r"::$", ":", text, flags=re.MULTILINE)


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """The description as written; every option's default appended to its help.

    A help text that already says "default" keeps its own wording; options whose default is
    ``None`` or ``False`` (flags, or resolved later) are left as they are.
    """

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        default = action.default
        unset = default is None or default is False or default is argparse.SUPPRESS
        if unset or "default" in text or not action.option_strings:
            return action.help
        shown = " ".join(map(str, default)) if isinstance(default, (list, tuple)) else default
        return f"{text} (default: {shown})" if text else f"default: {shown}"


def _bench(argv: Sequence[str]) -> int | None:
    from eval import bench

    return bench.main(list(argv))


def _play(argv: Sequence[str]) -> int | None:
    from eval import play

    return play.main(list(argv))


def _train(argv: Sequence[str]) -> int | None:
    from train import cli

    return cli.main(list(argv))


def _eval(argv: Sequence[str]) -> int | None:
    from eval import benchmark

    return benchmark.main(list(argv))


def _sweep(argv: Sequence[str]) -> int | None:
    from eval import benchmark
    from train import sweep

    return sweep.main(list(argv), evaluate=benchmark.main)


def _paper(argv: Sequence[str]) -> int | None:
    import eval.paper

    return eval.paper.main(list(argv))


Command = Callable[[Sequence[str]], "int | None"]
#: subcommand -> (its entry point, one line of help)
COMMANDS: dict[str, tuple[Command, str]] = {
    "bench": (_bench, "environment steps per second against a peer env"),
    "play": (_play, "render one episode of a simple policy to a GIF"),
    "train": (_train, "train PPO policies (single- and multi-agent)"),
    "eval": (_eval, "benchmark policies against the behavior controller"),
    "paper": (_paper, "reproduce the paper's figures side by side"),
    "sweep": (_sweep, "train a grid of runs (YAML) locally or on a Ray cluster"),
}


def usage() -> str:
    """The command list printed by ``cliffbot -h``."""
    lines = ["usage: cliffbot COMMAND [options]   (cliffbot COMMAND -h for its options)"]
    lines += ["       cliffbot --version", ""]
    lines += [f"  {name:8s} {text}" for name, (_, text) in COMMANDS.items()]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``cliffbot`` console script."""
    from cliffbot_env.scenario import ScenarioError

    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] in ("-V", "--version"):
        from cliffbot_env import __version__

        print(f"cliffbot {__version__}")
        return 0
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
        run, _ = COMMANDS[name]
        return int(run(rest) or 0)
    except (ScenarioError, OSError, ValueError) as e:
        print(f"cliffbot {name}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"cliffbot {name}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
