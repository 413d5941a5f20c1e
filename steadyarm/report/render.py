"""Pictures of a simulated robot from MuJoCo's offscreen renderer.

Headless machines need a software GL: ``MUJOCO_GL=osmesa`` with Debian's ``libosmesa6`` (or
``MUJOCO_GL=egl``). MuJoCo reads the variable when it is first imported: this module sets
``osmesa`` if it is imported first on a machine with no display; otherwise, with no display
and no variable, :func:`render_frames` does not try (GLFW would fail) and says why. Rendering
failures never raise: :func:`render_frames` returns no pictures and the reason, and the report
says why.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY") and "mujoco" not in sys.modules:
    os.environ["MUJOCO_GL"] = "osmesa"  # MuJoCo picks its GL backend when first imported


@dataclass(frozen=True)
class RenderResult:
    """PNG files written, or why none were.

    Attributes:
        paths: The pictures written.
        error: None, or why rendering failed.
    """

    paths: tuple[Path, ...]
    error: str | None = None


def render_frames(
    model: Any,
    qpos_frames: Sequence[np.ndarray],
    paths: Sequence[Path],
    *,
    width: int = 480,
    height: int = 360,
    look_at: np.ndarray | None = None,
    distance: float = 2.8,
    azimuth: float = 135.0,
    elevation: float = -20.0,
) -> RenderResult:
    """Render one picture per ``qpos`` into ``paths`` (PNG).

    Args:
        model: The ``mujoco.MjModel`` (with the task geometry).
        qpos_frames: MuJoCo configurations, each shape (nq,).
        paths: Output files, one per frame.
        width: Image width [px].
        height: Image height [px].
        look_at: Camera target in the world [m]; the first frame's root position when None.
        distance: Camera distance [m].
        azimuth: Camera azimuth [deg].
        elevation: Camera elevation [deg].

    Returns:
        The files written, or the reason why rendering did not work here.
    """
    if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
        return RenderResult(
            (),
            "no display and MUJOCO_GL was not set before MuJoCo was imported (run with "
            "MUJOCO_GL=osmesa or MUJOCO_GL=egl)",
        )
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import mujoco

        data = mujoco.MjData(model)
        if model.nlight == 0:  # URDF scenes come without lights: a brighter headlight
            model.vis.headlight.active = 1
            model.vis.headlight.ambient[:] = 0.45
            model.vis.headlight.diffuse[:] = 0.7
        with mujoco.Renderer(model, height=height, width=width) as renderer:
            cam = mujoco.MjvCamera()
            cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
            written = []
            for qpos, path in zip(qpos_frames, paths, strict=True):
                data.qpos[:] = qpos
                mujoco.mj_forward(model, data)
                target = data.xpos[1] if look_at is None else look_at
                cam.lookat[:] = target
                renderer.update_scene(data, camera=cam)
                pixels = renderer.render()
                path = Path(path)
                path.parent.mkdir(parents=True, exist_ok=True)
                plt.imsave(path, pixels)
                written.append(path)
        return RenderResult(tuple(written))
    except Exception as e:  # any GL or driver failure: report it, never fail the report
        gl = os.environ.get("MUJOCO_GL", "(unset)")
        return RenderResult((), f"MuJoCo offscreen rendering failed (MUJOCO_GL={gl}): {e}")
