"""A payload the robot model does not know: a point mass added to a body of the compiled scene.

Used by the ``lift-payload`` task (grasped at a set time) and by the ``payload`` fault (held from
the start). Its force on the hand, :math:`m (g + a)` with :math:`a` the acceleration of the point
it hangs at, goes to the metrics only: the controller never sees it.
"""

from __future__ import annotations

import mujoco
import numpy as np

PAYLOAD_DENSITY = 2000.0
"""Density of the cube a payload is modelled as (for its inertia) [kg/m^3]."""


def attach_point_mass(
    model: mujoco.MjModel, body: int, mass: float, point_in_body: np.ndarray
) -> None:
    """Add a payload to a body of the compiled model: a small cube of ``mass`` [kg] at a point.

    The body's mass, centre of mass and inertia become those of the body and the cube together
    (the cube of :data:`PAYLOAD_DENSITY` centred at ``point_in_body`` [m], body frame), and
    MuJoCo's derived constants are recomputed. Robot models built from the description never
    know it.
    """
    m0 = float(model.body_mass[body])
    c0 = model.body_ipos[body].copy()
    flat = np.empty(9)
    mujoco.mju_quat2Mat(flat, model.body_iquat[body])
    R0 = flat.reshape(3, 3)
    cp = np.asarray(point_in_body, dtype=float)
    m = m0 + mass
    c = (m0 * c0 + mass * cp) / m
    side = (mass / PAYLOAD_DENSITY) ** (1 / 3)
    Ip = np.eye(3) * mass * side**2 / 6.0

    def shift(mass: float, r: np.ndarray) -> np.ndarray:
        return mass * (float(r @ r) * np.eye(3) - np.outer(r, r))

    inertia = R0 @ np.diag(model.body_inertia[body]) @ R0.T + Ip
    inertia = inertia + shift(m0, c0 - c) + shift(mass, cp - c)
    w, V = np.linalg.eigh(inertia)
    if np.linalg.det(V) < 0:
        V[:, 0] *= -1
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, V.ravel())
    model.body_mass[body] = m
    model.body_ipos[body] = c
    model.body_iquat[body] = quat
    model.body_inertia[body] = w
    mujoco.mj_setConst(model, mujoco.MjData(model))  # it overwrites the data it is given


def point_velocity(
    model: mujoco.MjModel, data: mujoco.MjData, body: int, point_in_body: np.ndarray
) -> np.ndarray:
    """World velocity of a point fixed in a body [m/s], (3,)."""
    v6 = np.zeros(6)
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, body, v6, 0)
    # body origin velocity + omega x r, both in world axes
    r = data.xmat[body].reshape(3, 3) @ np.asarray(point_in_body, dtype=float)
    return v6[3:] + np.cross(v6[:3], r)


class PayloadForce:
    """The force a point-mass payload puts on the hand, :math:`m (g + a)`, world axes [N].

    :meth:`update` is called after every physics step; the acceleration is the finite difference
    of the point's velocity over one step, so the force is zero until two steps are seen.
    """

    def __init__(self, mass: float, body: int, point_in_body: np.ndarray) -> None:
        """Follow a payload of ``mass`` [kg] at ``point_in_body`` [m] of MuJoCo body ``body``."""
        self.mass = mass
        self.body = body
        self.point_in_body = np.asarray(point_in_body, dtype=float)
        self.force = np.zeros(3)
        self._v_prev: np.ndarray | None = None

    def update(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Differentiate the point's velocity over the step just taken; the force [N], (3,)."""
        v = point_velocity(model, data, self.body, self.point_in_body)
        if self._v_prev is not None:
            gravity = -np.asarray(model.opt.gravity, dtype=float)  # g points down: +9.81 z
            self.force = self.mass * ((v - self._v_prev) / model.opt.timestep + gravity)
        self._v_prev = v
        return self.force
