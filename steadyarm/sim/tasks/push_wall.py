"""``push-wall``: drive the end effector into a wall, the impedance target behind it."""

from __future__ import annotations

import mujoco
import numpy as np

from steadyarm.limiter.torque_instructor import EndEffectorTarget
from steadyarm.sim.tasks.task import (
    GRIPPER_SPHERE_RADIUS,
    TASK_GEOM_PREFIX,
    Task,
    TaskContext,
)

WALL_THICKNESS = 0.05
"""Half thickness of the wall slab [m]."""
WALL_HALF_SIZE = 0.75
"""Half width and half height of the wall about the start height [m]."""


class PushWall(Task):
    """Drive the end effector into a wall, impedance target behind it, plus a feed-forward."""

    @property
    def direction(self) -> np.ndarray:  # noqa: D102
        return np.asarray(self.p["direction"])

    def _add(self, spec: mujoco.MjSpec, ctx: TaskContext) -> None:
        d = self.direction
        surface = ctx.ee_start + d * (self.p["wall_distance"] + GRIPPER_SPHERE_RADIUS)
        centre = surface + d * WALL_THICKNESS
        # a slab perpendicular to d
        self._world_box(spec, "wall", centre, [WALL_THICKNESS, WALL_HALF_SIZE, WALL_HALF_SIZE])
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, frame_with_x(d).ravel())
        spec.geom(TASK_GEOM_PREFIX + "wall").quat = quat

    def target(self, t: float) -> EndEffectorTarget:  # noqa: D102
        travel = self.p["wall_distance"] + self.p["target_depth"]
        return self._ramped_push(t, travel, self.p["push_force"])


def frame_with_x(d: np.ndarray) -> np.ndarray:
    """A rotation whose x axis is ``d`` (unit) [-], (3, 3)."""
    x = d / np.linalg.norm(d)
    helper = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    y = np.cross(helper, x)
    y /= np.linalg.norm(y)
    z = np.cross(x, y)
    return np.column_stack([x, y, z])
