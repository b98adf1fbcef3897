"""``python -m eval COMMAND``: the ``cliffbot`` command line (``python -m eval benchmark`` is
``cliffbot eval``)."""

import sys

from eval.cli import main

argv = sys.argv[1:]
if argv[:1] == ["benchmark"]:
    argv[0] = "eval"
raise SystemExit(main(argv))
