"""The clips: limiter on and off side by side, animated WebP, a poster; none without GL."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from steadyarm.report.clips import CLIP_FPS, CLIP_SIZE, write_clip
from steadyarm.report.sim_report import write_sim_report
from steadyarm.sim.runner import RunResult


def test_clip_has_a_frame_per_tick_of_its_clock(
    wall_runs: tuple[RunResult, RunResult], tmp_path: Path
) -> None:
    """Frames at CLIP_FPS from the task's start, both runs side by side, the poster its end."""
    if not os.environ.get("MUJOCO_GL"):
        pytest.fail("run with MUJOCO_GL=osmesa (Debian libosmesa6; `make pytest` sets it)")
    on, off = wall_runs
    clip = write_clip([on, off], tmp_path, "c")
    assert clip.error is None and clip.webp is not None and clip.poster is not None
    assert clip.wall_s > 0
    t = on.snapshot_t
    n = len(np.arange(0.0, t[-1] + 1e-9, 1.0 / CLIP_FPS))
    with Image.open(clip.webp) as webp:
        assert webp.format == "WEBP" and getattr(webp, "n_frames", 1) == n
        assert webp.size == (2 * CLIP_SIZE[0], CLIP_SIZE[1])
        webp.seek(n - 1)
        webp.load()  # the timing is read with the frame
        assert webp.info["timestamp"] == (n - 1) * round(1000 / CLIP_FPS)
        last = np.asarray(webp.convert("RGB"), dtype=float)
    poster = np.asarray(Image.open(clip.poster).convert("RGB"), dtype=float)
    assert poster.shape == last.shape
    assert np.abs(poster - last).mean() < 8.0  # the lossy WebP's last frame is the poster
    left, right = poster[:, : CLIP_SIZE[0]], poster[:, CLIP_SIZE[0] :]
    assert left.std() > 10 and right.std() > 10  # a scene, not an empty frame


def test_without_gl_the_report_says_why_and_has_no_clip(
    wall_runs: tuple[RunResult, RunResult], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """No display and no MUJOCO_GL: the page is written, without clips, and says why."""
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("DISPLAY", raising=False)
    clip = write_clip(list(wall_runs), tmp_path, "c")
    assert clip.webp is None and clip.poster is None and "MUJOCO_GL" in str(clip.error)
    page = write_sim_report(list(wall_runs), tmp_path).read_text()
    assert "<b>Pictures are missing:</b> no display and MUJOCO_GL was not set" in page
    assert not list(tmp_path.glob("*.webp")) and "rendering and encoding" not in page
