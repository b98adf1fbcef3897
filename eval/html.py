"""``report.html``: the benchmark's ``report.md`` as one HTML file, its images inline.

Renders the markdown that :func:`eval.report.markdown` writes (headings, paragraphs, pipe
tables, bullet lists, images, links, inline code, bold and italics); every image is embedded
as a ``data:`` URI so the file opens alone in a browser. Links (the videos) stay relative to
the output folder. Text is HTML-escaped; nothing in the markdown becomes markup except the
constructs listed here.
"""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path

_IMAGE = re.compile(r"!\[([^\]]*)\]\(([^)\s]+)\)")
_LINK = re.compile(r"\[([^\]]+)\]\(([^)\s]+)\)")
_CODE = re.compile(r"`([^`]+)`")
_BOLD = re.compile(r"\*\*(.+?)\*\*")
_ITALIC = re.compile(r"(?<![*\w])\*(?!\s)(.+?)(?<!\s)\*(?![*\w])")
MIME = {".png": "image/png", ".gif": "image/gif", ".jpg": "image/jpeg", ".svg": "image/svg+xml"}
STYLE = """
body { font-family: system-ui, sans-serif; max-width: 70rem; margin: 2rem auto; padding: 0 1rem;
       line-height: 1.45; color: #222; }
table { border-collapse: collapse; margin: 0.5rem 0 1rem; font-size: 0.9rem; }
th, td { border: 1px solid #ccc; padding: 0.25rem 0.5rem; text-align: left; }
th { background: #f3f3f3; }
code { background: #f3f3f3; padding: 0 0.2rem; border-radius: 3px; }
img { max-width: 100%; }
"""


def _data_uri(path: Path) -> str | None:
    mime = MIME.get(path.suffix.lower())
    if mime is None or not path.is_file():
        return None
    return f"data:{mime};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


def _inline(text: str, folder: Path) -> str:
    """One line of markdown as HTML (escaped first; code spans are left untouched)."""
    parts = _CODE.split(text)  # odd indices: the contents of `code` spans
    out = []
    for i, part in enumerate(parts):
        if i % 2:
            out.append(f"<code>{html.escape(part)}</code>")
            continue
        out.append(_spans(part, folder))
    return "".join(out)


def _spans(text: str, folder: Path) -> str:
    pieces: list[str] = []
    pos = 0
    for m in _IMAGE.finditer(text):
        pieces.append(_emphasis(text[pos : m.start()], folder))
        alt, src = m.group(1), m.group(2)
        uri = _data_uri(folder / src) or src
        pieces.append(f'<img alt="{html.escape(alt)}" src="{html.escape(uri)}">')
        pos = m.end()
    pieces.append(_emphasis(text[pos:], folder))
    return "".join(pieces)


def _emphasis(text: str, folder: Path) -> str:
    pieces: list[str] = []
    pos = 0
    for m in _LINK.finditer(text):
        pieces.append(_bold(text[pos : m.start()]))
        label, href = m.group(1), m.group(2)
        pieces.append(f'<a href="{html.escape(href)}">{_bold(label)}</a>')
        pos = m.end()
    pieces.append(_bold(text[pos:]))
    return "".join(pieces)


def _bold(text: str) -> str:
    text = html.escape(text, quote=False)
    text = _BOLD.sub(r"<strong>\1</strong>", text)
    return _ITALIC.sub(r"<em>\1</em>", text)


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def _is_rule(line: str) -> bool:
    return bool(re.fullmatch(r"\|?\s*:?-{3,}:?\s*(\|\s*:?-{3,}:?\s*)*\|?", line.strip()))


def to_html(markdown: str, folder: Path, title: str = "cliffbot benchmark") -> str:
    """The HTML page of ``markdown``; relative image paths are read from ``folder``."""
    lines = markdown.splitlines()
    body: list[str] = []
    para: list[str] = []

    def flush() -> None:
        if para:
            body.append(f"<p>{_inline(' '.join(para), folder)}</p>")
            para.clear()

    i = 0
    while i < len(lines):
        line = lines[i]
        heading = re.match(r"(#{1,6})\s+(.*)", line)
        if heading:
            flush()
            level = len(heading.group(1))
            body.append(f"<h{level}>{_inline(heading.group(2), folder)}</h{level}>")
        elif line.startswith("|") and i + 1 < len(lines) and _is_rule(lines[i + 1]):
            flush()
            head = "".join(f"<th>{_inline(c, folder)}</th>" for c in _cells(line))
            rows = []
            i += 2
            while i < len(lines) and lines[i].startswith("|"):
                cells = "".join(f"<td>{_inline(c, folder)}</td>" for c in _cells(lines[i]))
                rows.append(f"<tr>{cells}</tr>")
                i += 1
            body.append(
                f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(rows)}</tbody></table>"
            )
            continue
        elif re.match(r"[-*]\s+", line):
            flush()
            items = []
            while i < len(lines) and re.match(r"[-*]\s+", lines[i]):
                item = [re.sub(r"^[-*]\s+", "", lines[i])]
                i += 1
                while i < len(lines) and lines[i].startswith("  ") and lines[i].strip():
                    item.append(lines[i].strip())
                    i += 1
                items.append(f"<li>{_inline(' '.join(item), folder)}</li>")
            body.append(f"<ul>{''.join(items)}</ul>")
            continue
        elif not line.strip():
            flush()
        else:
            para.append(line.strip())
        i += 1
    flush()
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>{html.escape(title)}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n"
        + "\n".join(body)
        + "\n</body>\n</html>\n"
    )
