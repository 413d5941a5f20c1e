"""Pictures of a simulated robot from MuJoCo's offscreen renderer.

Headless machines need a software GL: ``MUJOCO_GL=osmesa`` with Debian's ``libosmesa6`` (or
``MUJOCO_GL=egl``). MuJoCo reads the variable when it is first imported: this module sets
``osmesa`` if it is imported first on a machine with no display; otherwise, with no display
and no variable, :func:`render_pixels` does not try (GLFW would fail) and says why. Rendering
failures never raise: :func:`render_pixels` returns no pictures and the reason, and the report
says why.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY") and "mujoco" not in sys.modules:
    os.environ["MUJOCO_GL"] = "osmesa"  # MuJoCo picks its GL backend when first imported


SHADOW_MAP = 1024
"""Largest shadow map size rendered [px]."""


@dataclass(frozen=True)
class Camera:
    """A free camera of MuJoCo's.

    Attributes:
        look_at: Target in the world [m]; the first frame's root position when None.
        distance: Distance from the target [m].
        azimuth: Azimuth [deg].
        elevation: Elevation [deg].
    """

    look_at: np.ndarray | None = None
    distance: float = 2.8
    azimuth: float = 135.0
    elevation: float = -20.0


def render_pixels(
    model: Any, qpos_frames: Sequence[np.ndarray], width: int, height: int, camera: Camera
) -> tuple[list[np.ndarray], str | None]:
    """Render one RGB image (height, width, 3) uint8 per ``qpos``, or say why not.

    Args:
        model: The ``mujoco.MjModel`` (with the task geometry).
        qpos_frames: MuJoCo configurations, each shape (nq,).
        width: Image width [px].
        height: Image height [px].
        camera: Where the camera is.

    Returns:
        The images, and None; or no images and why rendering did not work here.
    """
    if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
        return [], (
            "no display and MUJOCO_GL was not set before MuJoCo was imported (run with "
            "MUJOCO_GL=osmesa or MUJOCO_GL=egl)"
        )
    try:
        import mujoco

        data = mujoco.MjData(model)
        if model.nlight == 0:  # URDF scenes come without lights: a brighter headlight
            model.vis.headlight.active = 1
            model.vis.headlight.ambient[:] = 0.45
            model.vis.headlight.diffuse[:] = 0.7
        # software GL spends most of a frame on the 4096 px shadow map; 1024 px looks the
        # same at report sizes and renders about 3 times faster
        model.vis.quality.shadowsize = min(int(model.vis.quality.shadowsize), SHADOW_MAP)
        with mujoco.Renderer(model, height=height, width=width) as renderer:
            cam = mujoco.MjvCamera()
            cam.distance, cam.azimuth = camera.distance, camera.azimuth
            cam.elevation = camera.elevation
            images = []
            for qpos in qpos_frames:
                data.qpos[:] = qpos
                mujoco.mj_forward(model, data)
                cam.lookat[:] = data.xpos[1] if camera.look_at is None else camera.look_at
                renderer.update_scene(data, camera=cam)
                images.append(renderer.render().copy())
        return images, None
    except Exception as e:  # any GL or driver failure: report it, never fail the report
        gl = os.environ.get("MUJOCO_GL", "(unset)")
        return [], f"MuJoCo offscreen rendering failed (MUJOCO_GL={gl}): {e}"
