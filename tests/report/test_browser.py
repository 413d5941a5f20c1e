"""The simulation report in a real browser: headless Chromium loads a small report.

It must load without console errors, every picture must decode, every relative link resolve,
the two sentences and the summary figure sit in the first screen, and the screenshot is not
blank. Without Chromium the test fails and says how to install it.
"""

from __future__ import annotations

import io
import os
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from steadyarm.report.figures import plt
from steadyarm.report.sim_report import write_sim_report
from steadyarm.sim.runner import RunResult
from tests.report.browser import INSTALL, WINDOW, chromium, load_page

MEASURE = """(() => {
  const box = id => { const e = document.getElementById(id);
    if (!e) return null; const b = e.getBoundingClientRect(); return [b.top, b.bottom]; };
  return {answer: box('answer'), summary: box('summary'),
    images: [...document.images].map(i => [i.currentSrc, i.complete && i.naturalWidth > 0])};
})()"""
"""Where the answer and the summary figure are [px], and each picture: source, decoded."""


class _Refs(HTMLParser):
    """Every src, srcset and href of a page, and every id."""

    def __init__(self) -> None:
        super().__init__()
        self.refs: list[str] = []
        self.ids: set[str] = set()

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        for k, v in attrs:
            if k in ("src", "srcset", "href") and v:
                self.refs.append(v)
            if k == "id" and v:
                self.ids.add(v)


def _check_references(page: Path) -> list[str]:
    """The references of ``page`` that do not resolve (files beside it, anchors in it)."""
    parser = _Refs()
    parser.feed(page.read_text())
    assert parser.refs, "the page references nothing"
    broken = []
    for ref in parser.refs:
        if ref.startswith("#"):
            ok = ref[1:] in parser.ids
        else:
            ok = "://" in ref or (page.parent / ref.split("#")[0]).is_file()
        if not ok:
            broken.append(ref)
    return broken


def test_report_loads_in_chromium(
    wall_runs: tuple[RunResult, RunResult], model_report_dir: Path
) -> None:
    """The demo's two pages load clean; the simulation page opens with its answer and figure.

    Clean: no console errors, every picture decodes, every reference resolves. The answer and
    the summary figure lie in the first screen, and neither it nor the figure is blank.
    """
    if chromium() is None:
        pytest.fail(INSTALL)
    index = write_sim_report(list(wall_runs), model_report_dir / "sim", title="browser test")
    models = model_report_dir / "index.html"
    for page in (models, index):
        assert _check_references(page) == [], page
    assert "sim/index.html" in models.read_text()
    model_load = load_page(models, MEASURE, timeout=10.0)
    assert model_load.errors == () and all(ok for _, ok in model_load.measured["images"])
    load = load_page(index, MEASURE, timeout=10.0)
    assert load.errors == ()
    images = load.measured["images"]
    assert len(images) >= 7 and all(ok for _, ok in images), images
    if os.environ.get("MUJOCO_GL"):  # with a GL the clip is there and the browser plays it
        assert any(src.endswith("_clip.webp") for src, _ in images), images
    width, height = WINDOW
    top, bottom = load.measured["summary"]
    assert load.measured["answer"][1] <= top and 0 < top < bottom <= height
    shot = plt.imread(io.BytesIO(load.screenshot))[..., :3]
    assert shot.shape[:2] == (height, width)
    assert shot.std() > 0.05, "the screenshot is blank"
    figure = shot[int(top) : int(bottom)]
    assert figure.std() > 0.05 and (figure < 0.5).mean() > 0.005, "the summary figure is blank"
    assert np.isfinite(shot).all()
