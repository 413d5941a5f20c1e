"""Clips of a scenario's runs side by side (limiter on, limiter off) as animated WebP.

The frames come from MuJoCo's offscreen renderer (:func:`steadyarm.report.render.render_pixels`)
at the recorded ``qpos`` snapshots; Pillow (MIT-CMU licence, with libwebp, BSD) encodes them:
no GPL encoder. Every browser of the last years plays animated WebP in an ``<img>``; the poster
(a PNG of the last frame) stands in where it does not (``<picture>``).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from steadyarm.report.render import Camera, render_pixels
from steadyarm.sim.runner import RunResult

CLIP_FPS = 10.0
"""Frames per second of the clips [Hz] (played at the simulated time's pace)."""

CLIP_SIZE = (320, 240)
"""Width and height of each run's half of a clip [px]."""

LABEL_COLOURS = {True: (0, 128, 0), False: (200, 0, 0)}
"""Label colour of the limiter-on (green) and limiter-off (red) half, RGB."""


@dataclass(frozen=True)
class Clip:
    """A clip written, or why it was not.

    Attributes:
        webp: The animated WebP, or None.
        poster: The PNG of its last frame, or None.
        error: None, or why there is no clip.
        wall_s: Wall-clock time spent rendering and encoding it [s].
    """

    webp: Path | None
    poster: Path | None
    error: str | None = None
    wall_s: float = 0.0


def write_clip(runs: Sequence[RunResult], folder: Path, stem: str) -> Clip:
    """Render ``runs`` (same scenario) side by side from the task's start to the end.

    Args:
        runs: One or two runs of one scenario on one robot (limiter on first).
        folder: Output folder.
        stem: File name stem: writes ``{stem}.webp`` and ``{stem}.png``.

    Returns:
        The files, or why there are none (rendering failed or no states were kept).
    """
    clock = time.perf_counter()
    clip = _write(runs, folder, stem)
    return dataclasses.replace(clip, wall_s=time.perf_counter() - clock)


def _write(runs: Sequence[RunResult], folder: Path, stem: str) -> Clip:
    """The clip of :func:`write_clip`, or why there is none."""
    if any(r.snapshot_qpos.shape[0] == 0 for r in runs):
        return Clip(None, None, "no states were kept")
    first = runs[0]
    ee = first.trace.ee_xyz[0] if len(first.trace.ee_xyz) else first.snapshot_qpos[0][:3]
    camera = Camera(0.5 * (first.snapshot_qpos[0][:3] + ee), azimuth=60.0)
    halves = []
    for r in runs:
        pixels, error = render_pixels(r.scene.model, _frames(r), *CLIP_SIZE, camera)
        if error is not None:
            return Clip(None, None, error)
        halves.append([_labelled(p, r.scenario.limiter.enabled) for p in pixels])
    n = min(len(h) for h in halves)
    frames = [np.hstack([h[k] for h in halves]) for k in range(n)]
    return _encode(frames, folder, stem)


def _frames(r: RunResult) -> list[np.ndarray]:
    """The snapshots nearest to a clock at :data:`CLIP_FPS` from the task's start (t = 0)."""
    t = r.snapshot_t
    clock = np.arange(max(0.0, float(t[0])), float(t[-1]) + 1e-9, 1.0 / CLIP_FPS)
    ks = np.searchsorted(t, clock).clip(0, len(t) - 1)
    return [r.snapshot_qpos[k] for k in ks]


def _labelled(pixels: np.ndarray, limiter: bool) -> np.ndarray:
    """The frame with ``limiter on``/``off`` written in its top-left corner."""
    from PIL import Image, ImageDraw

    image = Image.fromarray(pixels)
    draw = ImageDraw.Draw(image)
    text = f"limiter {'on' if limiter else 'off'}"
    *_, x1, y1 = draw.textbbox((4, 3), text)
    draw.rectangle((0, 0, x1 + 4, y1 + 3), fill=(255, 255, 255))
    draw.text((4, 3), text, fill=LABEL_COLOURS[limiter])
    return np.asarray(image)


def _encode(frames: Sequence[np.ndarray], folder: Path, stem: str) -> Clip:
    """Write the frames as an animated WebP (lossy) and the last one as the poster PNG."""
    from PIL import Image, features

    folder.mkdir(parents=True, exist_ok=True)
    poster = folder / f"{stem}.png"
    images = [Image.fromarray(f) for f in frames]
    images[-1].save(poster, optimize=True)
    if not features.check("webp"):
        return Clip(None, poster, "this Pillow has no WebP support (only the last frame is shown)")
    webp = folder / f"{stem}.webp"
    images[0].save(
        webp,
        save_all=True,
        append_images=images[1:],
        duration=round(1000 / CLIP_FPS),
        loop=0,
        quality=60,
        method=4,
    )
    return Clip(webp, poster)
