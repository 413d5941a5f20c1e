"""``pull-handle``: hold a fixed handle (a weld between the hand and the world) and pull."""

from __future__ import annotations

import mujoco
import numpy as np

from steadyarm.limiter.torque_instructor import EndEffectorTarget
from steadyarm.sim.tasks.task import TASK_GEOM_PREFIX, Task, TaskContext

WELD_SOLREF = (0.002, 1.0)
"""Weld time constant [s] and damping ratio [-]; MuJoCo's default is soft on a light wrist."""


class PullHandle(Task):
    """Hold a fixed handle (a weld between the hand and the world) and pull on it."""

    contact_task = False

    @property
    def direction(self) -> np.ndarray:  # noqa: D102
        return np.asarray(self.p["direction"])

    def _add(self, spec: mujoco.MjSpec, ctx: TaskContext) -> None:
        if spec.geom(TASK_GEOM_PREFIX + "handle") is None:
            g = spec.worldbody.add_geom()
            g.name = TASK_GEOM_PREFIX + "handle"
            g.type = mujoco.mjtGeom.mjGEOM_CAPSULE
            g.size = [0.015, 0.1, 0]
            g.pos = ctx.ee_start
            g.contype, g.conaffinity = 0, 0
            g.rgba = [0.8, 0.7, 0.1, 1.0]
        if not any(e.name == TASK_GEOM_PREFIX + "weld" for e in spec.equalities):
            e = spec.add_equality()
            e.name = TASK_GEOM_PREFIX + "weld"
            e.type = mujoco.mjtEq.mjEQ_WELD
            e.objtype = mujoco.mjtObj.mjOBJ_BODY
            e.name1 = ctx.ee_body
            e.name2 = "world"
            e.solref = list(WELD_SOLREF)
            e.active = False  # welded where the hand is at the end of settling

    def bind(self, model: mujoco.MjModel, robot_root_body: int, ee_body_id: int) -> None:
        """Also find the weld."""
        super().bind(model, robot_root_body, ee_body_id)
        self._eq = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, TASK_GEOM_PREFIX + "weld")
        self._welded = False

    def initialize(self, model: mujoco.MjModel, data: mujoco.MjData, ee_start: np.ndarray) -> None:
        """Weld the hand to the world where it stands now (anchor at the end-effector point)."""
        super().initialize(model, data, ee_start)
        eq = self._eq
        self._welded = True
        assert self.ctx is not None
        # MuJoCo's weld data: the anchor in body2's frame (0:3; body2 is the world here), the
        # same point in body1's frame (3:6), the relative orientation (6:10), torque scale (10)
        quat = np.empty(4)
        mujoco.mju_negQuat(quat, data.xquat[self._ee_body_id])
        model.eq_data[eq, 0:3] = ee_start
        model.eq_data[eq, 3:6] = self.ctx.ee_point_in_body
        model.eq_data[eq, 6:10] = quat
        model.eq_data[eq, 10] = 1.0
        data.eq_active[eq] = 1

    def target(self, t: float) -> EndEffectorTarget:  # noqa: D102
        return self._ramped_push(t, self.p["pull_distance"], self.p["pull_force"])

    def ee_force_on_world(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Minus the weld's constraint force on the hand (world axes, the first 3 rows) [N]."""
        if not self._welded:
            return np.zeros(3)
        rows = np.flatnonzero(
            (data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY) & (data.efc_id == self._eq)
        )
        if rows.size < 3:
            return np.zeros(3)
        return -np.asarray(data.efc_force[rows[:3]], dtype=float)
