"""The benchmark report: one computation for one scenario, log-axis ticks that do not
overlap, and ``report.html`` (structure, inline images, and a headless-browser render)."""

from __future__ import annotations

import base64
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from test_stats import GROUPS, _row

from eval.html import to_html
from eval.report import aggregate_table, scenario_table
from eval.summary import summarize


# ----------------------------------------------------------------------------- one scenario
def test_one_scenario_all_and_per_scenario_tables_print_the_same_intervals() -> None:
    rng = np.random.default_rng(7)
    rows = []
    for seed in range(12):
        rows.append(_row("behavior", "a", seed, 10 + rng.normal(), 0.1 + 0.01 * rng.random()))
        rows.append(_row("random", "a", seed, rng.normal(), 1.0 + rng.random()))
        rows.append(_row("mine", "a", seed, 5 + 3 * rng.normal(), 0.5 + rng.random()))
    summary = summarize(rows, GROUPS, ["a"], seed=3)
    for p in ("behavior", "random", "mine"):
        assert summary["aggregate"][p] == summary["per_scenario"][p]["a"]
    table_all = aggregate_table(summary).splitlines()[2:]
    table_per = scenario_table(summary).splitlines()[2:]
    for a, b in zip(table_all, table_per, strict=True):  # the same cells after the scenario
        assert a.split("|")[1:] == b.split("|")[2:]


# ----------------------------------------------------------------------------- log ticks
@pytest.mark.parametrize(
    ("lo", "hi"), [(1.79, 2.88), (1.5, 3.1), (2.2, 2.9), (0.5, 40.0), (0.01, 300.0), (3e-3, 9e3)]
)
def test_final_error_ticks_are_plain_and_do_not_overlap(lo: float, hi: float) -> None:
    import matplotlib.pyplot as plt

    from eval.plots import MAX_LOG_TICKS, intervals_figure

    def cell(v: float, a: float, b: float) -> dict:
        return {"success_rate": 0.5, "success_ci95": [0.3, 0.7],
                "final_error_pct": {"iqm": v, "ci95": [a, b]}}  # fmt: skip

    mid = float(np.sqrt(lo * hi))
    summary = {
        "policies": ["a", "b"],
        "references": {"random": None, "behavior": None},
        "aggregate": {"a": cell(mid, lo, mid * 1.01), "b": cell(mid, mid / 1.01, hi)},
    }
    fig = intervals_figure(summary)
    fig.canvas.draw()
    ax = fig.axes[1]
    labels = [t for t in ax.get_xticklabels() if t.get_visible() and t.get_text()]
    x0, x1 = ax.get_xlim()
    labels = [t for t in labels if x0 <= t.get_position()[0] <= x1]
    assert 1 <= len(labels) <= MAX_LOG_TICKS
    for t in labels:  # plain numbers, no mathtext such as 2x10^0
        assert re.fullmatch(r"[0-9.e+-]+", t.get_text()), t.get_text()
        assert float(t.get_text()) == pytest.approx(t.get_position()[0])
    boxes = sorted((b.x0, b.x1) for b in (t.get_window_extent() for t in labels))
    for (_, right), (left, _) in zip(boxes, boxes[1:]):
        assert right < left, boxes
    minor = [t for t in ax.xaxis.get_minorticklabels() if t.get_text()]
    assert not minor
    plt.close(fig)


# ----------------------------------------------------------------------------- report.html
class _Collect(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict]] = []
        self.text: list[str] = []

    def handle_starttag(self, tag: str, attrs: list) -> None:
        self.tags.append((tag, dict(attrs)))

    def handle_data(self, data: str) -> None:
        self.text.append(data)


def _png(path: Path, rgb: tuple[int, int, int], size: tuple[int, int] = (40, 60)) -> bytes:
    import imageio.v3 as iio

    iio.imwrite(path, np.full((*size, 3), rgb, np.uint8))
    return path.read_bytes()


MARKDOWN = """# cliffbot benchmark

`cliffbot eval --out x` ran **3 episodes** <script>alert(1)</script> & more.

| policy | success |
|---|---|
| `behavior` | 100% [61, 100] |
| `random` | 0% [0, 39] |

### Interval estimates

![Interval estimates](plots/solid.png)

- `behavior` on `default`, seed 1: [videos/a.gif](videos/a.gif)
"""


def test_html_structure_tables_inline_images_and_escaping(tmp_path: Path) -> None:
    (tmp_path / "plots").mkdir()
    data = _png(tmp_path / "plots" / "solid.png", (255, 0, 255))
    page = to_html(MARKDOWN, tmp_path)
    parsed = _Collect()
    parsed.feed(page)
    tags = [t for t, _ in parsed.tags]
    assert "script" not in tags and "&lt;script&gt;" in page  # text, never markup
    assert tags.count("table") == 1 and tags.count("tr") == 3 and tags.count("th") == 2
    assert tags.count("h1") == 1 and tags.count("h3") == 1 and tags.count("li") == 1
    (img,) = [a for t, a in parsed.tags if t == "img"]
    prefix = "data:image/png;base64,"
    assert img["src"].startswith(prefix) and img["alt"] == "Interval estimates"
    assert base64.b64decode(img["src"][len(prefix) :]) == data  # the file itself, inline
    (link,) = [a for t, a in parsed.tags if t == "a"]
    assert link["href"] == "videos/a.gif"  # videos stay relative links
    text = "".join(parsed.text)
    assert "cliffbot eval --out x" in text and "100% [61, 100]" in text
    assert "<strong>3 episodes</strong>" in page


BROWSER = next(
    (b for b in ("chromium-headless-shell", "chromium", "google-chrome") if shutil.which(b)), None
)


@pytest.mark.skipif(BROWSER is None, reason="no headless Chromium installed")
def test_html_renders_alone_in_a_headless_browser(tmp_path: Path) -> None:
    """The page, copied to a folder of its own, shows its image: magenta pixels appear."""
    import imageio.v3 as iio

    src = tmp_path / "run"
    (src / "plots").mkdir(parents=True)
    _png(src / "plots" / "solid.png", (255, 0, 255), size=(120, 200))
    alone = tmp_path / "alone"
    alone.mkdir()
    page = alone / "report.html"
    page.write_text(to_html(MARKDOWN, src))
    shot = alone / "shot.png"
    subprocess.run(
        [BROWSER, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
         "--window-size=800,900", f"--screenshot={shot}", page.as_uri()],
        check=True, capture_output=True, timeout=60, cwd=alone,
    )  # fmt: skip
    pixels = iio.imread(shot)[..., :3].astype(int)
    magenta = (pixels[..., 0] > 230) & (pixels[..., 1] < 30) & (pixels[..., 2] > 230)
    assert magenta.sum() >= 0.9 * 120 * 200  # the whole image drawn (device scale 1)
    without = alone / "bare.html"
    without.write_text(to_html(MARKDOWN.replace("![Interval", "[Interval"), src))
    bare = alone / "bare.png"
    subprocess.run(
        [BROWSER, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
         "--window-size=800,900", f"--screenshot={bare}", without.as_uri()],
        check=True, capture_output=True, timeout=60, cwd=alone,
    )  # fmt: skip
    pixels = iio.imread(bare)[..., :3].astype(int)
    assert ((pixels[..., 0] > 230) & (pixels[..., 1] < 30) & (pixels[..., 2] > 230)).sum() == 0
