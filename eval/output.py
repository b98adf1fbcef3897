"""The benchmark's output folder: ``run.json`` (what was run), partial and final JSON-lines.

:class:`Output` claims a folder for one configuration (a folder holding another run's results
is refused, one holding this run's is resumed); the helpers read JSON-lines files that a kill
may have torn and append to them safely.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any


def _first_difference(old: dict[str, Any], new: dict[str, Any]) -> str:
    for key in new:
        if old.get(key) != new[key]:
            return key
    return next((k for k in old if k not in new), "format")


class Output:
    """The output folder: run.json, the partial files and the final files."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self.run = self.root / "run.json"
        self.episodes = self.root / "episodes.jsonl"
        self.trajectories = self.root / "trajectories.jsonl"
        self.partial = self.root / "episodes.partial.jsonl"
        self.partial_tracks = self.root / "trajectories.partial.jsonl"
        self.summary = self.root / "summary.json"
        self.report = self.root / "report.md"
        self.plots = self.root / "plots"
        self.videos = self.root / "videos"

    def claim(self, config: dict[str, Any], command: str) -> bool:
        """Take the folder for ``config``; ``True`` if it already holds this run (resume).

        Raises:
            ValueError: the folder holds another run's results, or results without run.json.
        """
        if self.run.exists():
            try:
                old = json.loads(self.run.read_text())
                old_config, old_command = old["config"], old.get("command", "?")
            except (ValueError, KeyError, TypeError):
                raise ValueError(
                    f"{self.run} is not a cliffbot eval run file; use another --out"
                ) from None
            if old_config != config:
                key = _first_difference(old_config, config)
                why = " (the simulator, controller or runner code changed)" if key == "code" else ""
                raise ValueError(
                    f"--out {str(self.root)!r} holds another run's results (its {key!r} "
                    f"differs{why}; made by `{old_command}`): use another --out or delete "
                    "that folder"
                )
            return True
        ours = (self.episodes, self.partial, self.summary, self.report)
        if any(p.exists() for p in ours):
            raise ValueError(
                f"--out {str(self.root)!r} holds results without a run.json: "
                "use another --out or delete that folder"
            )
        self.root.mkdir(parents=True, exist_ok=True)
        atomic_write(self.run, json.dumps({"command": command, "config": config}, indent=1) + "\n")
        return False


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file (never a half-written file)."""
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def read_jsonl(paths: Iterable[Path]) -> list[dict[str, Any]]:
    """Rows of JSON-lines files; a torn last line (a killed write) is skipped."""
    rows = []
    for p in paths:
        if not p.exists():
            continue
        for line in p.read_text().splitlines():
            try:
                rows.append(json.loads(line))
            except ValueError:
                continue
    return rows


def append_to(path: Path) -> Any:
    """``path`` opened for appending, after ending a line torn by a kill, if any."""
    torn = False
    if path.exists() and path.stat().st_size:
        with path.open("rb") as fh:
            fh.seek(-1, os.SEEK_END)
            torn = fh.read(1) != b"\n"
    fh = path.open("a")
    if torn:
        fh.write("\n")
    return fh


def row_key(row: dict[str, Any]) -> tuple[str, str, int]:
    """``(policy, scenario, seed)``: what identifies an episode row."""
    return (row["policy"], row["scenario"], int(row["seed"]))


def dumps(rows: Iterable[dict[str, Any]]) -> str:
    """Rows as JSON-lines text."""
    return "".join(json.dumps(r) + "\n" for r in rows)
