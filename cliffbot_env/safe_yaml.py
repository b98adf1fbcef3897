"""Bounded YAML: the one reader of every YAML file cliffbot reads (scenarios, configs, sweeps).

``yaml.safe_load`` builds no objects, but it expands aliases: a few hundred bytes of nested
``&a [*b, *b, ...]`` ("billion laughs") expand to gigabytes. :func:`load_text` refuses every
alias (and therefore merge keys ``<<: *x``), refuses documents over :data:`MAX_BYTES`, and
:func:`read_file` names the file in every error, decoding errors included. Error messages
echo at most :data:`ECHO` characters of what they quote.
"""

from __future__ import annotations

import os
from typing import Any

import yaml

#: the largest YAML document read (bytes); ours are a few kilobytes
MAX_BYTES = 1_000_000
#: at most this many characters of an underlying error are echoed
ECHO = 200


class YamlError(ValueError):
    """A YAML file or text that cannot be read (one line)."""


def clip(text: object, limit: int = ECHO) -> str:
    """``text`` on one line, cut to ``limit`` characters (``...`` marks a cut)."""
    s = " ".join(str(text).split())
    return s if len(s) <= limit else s[: limit - 3] + "..."


class _NoAliasLoader(yaml.SafeLoader):
    """``SafeLoader`` that refuses aliases instead of expanding them."""

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            mark = self.peek_event().start_mark
            raise yaml.composer.ComposerError(
                None, None, "aliases (*name) are not allowed in cliffbot YAML", mark
            )
        return super().compose_node(parent, index)


def load_text(text: str, where: str = "YAML text") -> Any:
    """The data of one YAML document, without aliases; :class:`YamlError` names ``where``."""
    if len(text) > MAX_BYTES:
        raise YamlError(f"{where} is larger than {MAX_BYTES:,} characters")
    try:
        return yaml.load(text, Loader=_NoAliasLoader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as e:
        raise YamlError(f"{where} is not valid YAML: {clip(e)}") from None


def read_file(path: str | os.PathLike, what: str = "YAML file") -> Any:
    """The data of the YAML file ``path``; missing, unreadable, too large, not UTF-8 or not
    valid YAML: one-line :class:`YamlError` naming ``what`` and the file."""
    p = os.fspath(path)
    where = f"{what} {clip(p)!r}"
    try:
        size = os.path.getsize(p)
        if size > MAX_BYTES:
            raise YamlError(f"{where} is larger than {MAX_BYTES:,} bytes ({size:,})")
        with open(p, "rb") as fh:
            raw = fh.read(MAX_BYTES + 1)
    except FileNotFoundError:
        raise YamlError(f"{where} does not exist") from None
    except IsADirectoryError:
        raise YamlError(f"{where} is a folder, not a file") from None
    except OSError as e:
        raise YamlError(f"{where} cannot be read: {clip(e.strerror or e)}") from None
    if os.path.isdir(p):
        raise YamlError(f"{where} is a folder, not a file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise YamlError(f"{where} is not UTF-8 text (byte {e.start}: {clip(e.reason)})") from None
    return load_text(text, where)
