"""Bounded YAML (issue 13, item 2): no alias expansion, capped echoes, the file in every error."""

from __future__ import annotations

import tracemalloc

import pytest

from cliffbot_env import ScenarioError, make_scenario
from cliffbot_env.safe_yaml import ECHO, YamlError, load_text, read_file
from train.config import ConfigError, load_route_config, parse_value

#: nine levels of nine aliases: 9**9 (387 million) strings once expanded, ~400 bytes on disk
LAUGHS = "a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + "".join(
    f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]\n" for i in range(1, 9)
)


def _write(tmp_path, name: str, data: str | bytes):
    p = tmp_path / name
    p.write_bytes(data.encode() if isinstance(data, str) else data)
    return p


def test_laughs_are_small():
    assert len(LAUGHS) < 500


@pytest.mark.parametrize(
    "load",
    [
        lambda p: make_scenario(str(p)),
        lambda p: load_route_config("ppo", p, [], []),
        lambda p: read_file(p),
    ],
    ids=["scenario", "train-config", "helper"],
)
def test_billion_laughs_refused_quickly_and_in_one_short_line(tmp_path, load):
    p = _write(tmp_path, "laughs.yaml", LAUGHS)
    tracemalloc.start()
    with pytest.raises((ScenarioError, ConfigError, YamlError)) as e:
        load(p)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    msg = str(e.value)
    assert peak < 5_000_000
    assert "\n" not in msg and len(msg) < 2 * ECHO + len(str(p))
    assert "alias" in msg and str(p) in msg


def test_anchor_without_alias_is_fine():
    assert load_text("a: &x 1\nb: 2\n") == {"a": 1, "b": 2}


def test_merge_key_uses_an_alias_and_is_refused():
    with pytest.raises(YamlError, match="alias"):
        load_text("base: &b {x: 1}\nother:\n  <<: *b\n")


@pytest.mark.parametrize("what", ["scenario", "config"])
def test_non_utf8_names_the_file(tmp_path, what):
    p = _write(tmp_path, "latin.yaml", "name: caf\xe9\n".encode("latin-1"))
    load = (
        (lambda: make_scenario(str(p)))
        if what == "scenario"
        else (lambda: load_route_config("ppo", p, [], []))
    )
    with pytest.raises((ScenarioError, ConfigError)) as e:
        load()
    assert str(p) in str(e.value) and "UTF-8" in str(e.value)


def test_long_error_echo_is_capped(tmp_path):
    # an unterminated flow sequence whose error quotes the line: 5,000 characters of it
    p = _write(tmp_path, "long.yaml", "key: [" + "x" * 5000 + "\n")
    with pytest.raises(YamlError) as e:
        read_file(p)
    assert len(str(e.value)) <= ECHO + len(str(p)) + 60


def test_oversized_file_refused(tmp_path):
    p = _write(tmp_path, "big.yaml", "# " + "x" * 1_100_000 + "\n")
    with pytest.raises(YamlError, match="larger than"):
        read_file(p)


def test_command_line_values_refuse_aliases():
    assert parse_value("[128, 128]") == [128, 128]
    with pytest.raises(ValueError, match="alias"):
        parse_value("[&a 1, *a]")
