"""``python -m train``: the ``cliffbot train`` command."""

from train.cli import main

raise SystemExit(main())
