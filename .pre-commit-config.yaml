# pre-commit install: ruff (lint with fixes, then format) on every commit, as `make lint` checks.
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.7
    hooks:
      - id: ruff-check
        args: [--fix]
      - id: ruff-format
