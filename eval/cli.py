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
:data:`COMMANDS`.
"""

from __future__ import annotations

import difflib
import sys
from collections.abc import Callable, Sequence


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
