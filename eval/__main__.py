"""``python -m eval``: the ``cliffbot`` command line."""

from eval.cli import main

raise SystemExit(main())
