"""``press-table``: push down on a table in front of the robot."""

from __future__ import annotations

import mujoco
import numpy as np

from steadyarm.limiter.torque_instructor import EndEffectorTarget
from steadyarm.sim.tasks.task import GRIPPER_SPHERE_RADIUS, Task, TaskContext


class PressTable(Task):
    """Push down on a table in front of the robot, impedance target below its top."""

    @property
    def direction(self) -> np.ndarray:  # noqa: D102
        return np.array([0.0, 0.0, -1.0])

    def _add(self, spec: mujoco.MjSpec, ctx: TaskContext) -> None:
        half = self.p["table_size"]
        top = ctx.ee_start[2] - GRIPPER_SPHERE_RADIUS - self.p["table_distance"]
        centre = np.array([ctx.ee_start[0], ctx.ee_start[1], top - half[2]])
        self._world_box(spec, "table", centre, half)

    def target(self, t: float) -> EndEffectorTarget:  # noqa: D102
        travel = self.p["table_distance"] + self.p["target_depth"]
        return self._ramped_push(t, travel, self.p["press_force"])
