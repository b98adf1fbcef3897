"""The ``cliffbot`` command dispatches each subcommand to its own module's parser."""

from __future__ import annotations

import pytest

from eval.cli import main

# the subcommands the README and the Makefile use
COMMANDS = ("eval", "paper", "play", "bench", "train", "sweep")


@pytest.mark.parametrize("name", COMMANDS)
def test_each_subcommand_reaches_its_own_parser(
    name: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main([name, "--help"])
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: cliffbot {name}")


def test_help_lists_every_subcommand(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["-h"]) == 0
    listed = [line.split()[0] for line in capsys.readouterr().out.splitlines()[2:] if line]
    assert sorted(listed) == sorted(COMMANDS)


def test_unknown_subcommand_is_one_line_with_a_suggestion(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["paperr"]) == 2
    assert "unknown command 'paperr' (did you mean 'paper'?)" in capsys.readouterr().err
