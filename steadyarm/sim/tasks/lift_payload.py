"""``lift-payload``: grasp a payload at reach (its mass appears on the hand) and lift it."""

from __future__ import annotations

import mujoco
import numpy as np

from steadyarm.limiter.torque_instructor import EndEffectorTarget
from steadyarm.sim.payload import PAYLOAD_DENSITY, PayloadForce, attach_point_mass
from steadyarm.sim.tasks.task import TASK_GEOM_PREFIX, Task, TaskContext, smooth_ramp


class LiftPayload(Task):
    """Grasp a payload at reach (its mass appears on the hand) and lift it.

    The payload is a box geom on the end-effector body; its mass is added to that body in the
    compiled model at the grasp time (the robot model the controller uses never knows it). The
    force on the world is the payload's weight plus its inertia, ``m (g + a)`` upward.
    """

    contact_task = False

    @property
    def direction(self) -> np.ndarray:  # noqa: D102
        return np.array([0.0, 0.0, 1.0])

    def _add(self, spec: mujoco.MjSpec, ctx: TaskContext) -> None:
        if spec.geom(TASK_GEOM_PREFIX + "payload_visual") is None:
            g = spec.body(ctx.ee_body).add_geom()
            g.name = TASK_GEOM_PREFIX + "payload_visual"
            g.type = mujoco.mjtGeom.mjGEOM_BOX
            side = 0.5 * (self.p["payload_mass"] / PAYLOAD_DENSITY) ** (1 / 3)
            g.size = [side, side, side]
            g.pos = ctx.ee_point_in_body
            g.mass = 0.0
            g.contype, g.conaffinity = 0, 0
            g.rgba = [0.2, 0.3, 0.9, 1.0]

    def bind(self, model: mujoco.MjModel, robot_root_body: int, ee_body_id: int) -> None:
        """Also clear the grasp state."""
        super().bind(model, robot_root_body, ee_body_id)
        assert self.ctx is not None
        self._attached = False
        self._initialized = False
        self._force = PayloadForce(self.p["payload_mass"], ee_body_id, self.ctx.ee_point_in_body)

    def initialize(self, model: mujoco.MjModel, data: mujoco.MjData, ee_start: np.ndarray) -> None:
        """Start the task; the payload comes at the grasp time."""
        super().initialize(model, data, ee_start)
        self._initialized = True

    def before_step(self, model: mujoco.MjModel, data: mujoco.MjData, t: float) -> None:
        """Attach the payload at the grasp time."""
        if not self._attached and self._initialized and t >= self.p["grasp_time"]:
            assert self.ctx is not None
            attach_point_mass(
                model, self._ee_body_id, self.p["payload_mass"], self.ctx.ee_point_in_body
            )
            self._attached = True

    def after_step(self, model: mujoco.MjModel, data: mujoco.MjData, t: float) -> None:
        """Estimate the payload's acceleration for the force metric."""
        self._force.update(model, data)

    def target(self, t: float) -> EndEffectorTarget:  # noqa: D102
        s = smooth_ramp(t - self.p["grasp_time"], self.p["ramp_time"])
        return EndEffectorTarget(
            position=self.ee0 + np.array([0.0, 0.0, s * self.p["lift_height"]])
        )

    def ee_force_on_world(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Force the hand exerts on the payload, ``m (a + g)`` [N] (zero before the grasp)."""
        return self._force.force.copy() if self._attached else np.zeros(3)
