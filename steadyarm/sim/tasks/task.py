"""All scenario tasks derive from :class:`Task`.

A task (dm_control's Task) adds its geometry to the MuJoCo spec before the scene is compiled,
gives the end-effector target before each control tick, has hooks before and after each physics
step, and tells the metrics what force the end effector exerts on the world (read from MuJoCo's
contacts and constraints: the controller never sees it).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from steadyarm.limiter.torque_instructor import EndEffectorTarget
from steadyarm.sim.scenario import TaskSpec

GRIPPER_SPHERE_RADIUS = 0.03
"""Collision sphere added at the end-effector point for contact tasks [m]."""
TASK_GEOM_PREFIX = "task_"
"""Name prefix of every geom and equality a task adds."""


@dataclass(frozen=True)
class TaskContext:
    """What a task knows about the scene when it adds its geometry.

    Attributes:
        ee_body: Name of the MuJoCo body carrying the end-effector point.
        ee_point_in_body: End-effector point in that body's frame [m], shape (3,).
        ee_start: End-effector point in the world at the start pose, on the floor [m], (3,).
        ee_rotation: End-effector frame orientation in the world at the start [-], (3, 3).
        robot_mass: Robot mass [kg].
    """

    ee_body: str
    ee_point_in_body: np.ndarray
    ee_start: np.ndarray
    ee_rotation: np.ndarray
    robot_mass: float


def smooth_ramp(t: float, duration: float) -> float:
    """Smooth 0 -> 1 over ``duration`` [s] (cosine), 0 before t = 0."""
    if t <= 0:
        return 0.0
    if t >= duration:
        return 1.0
    return 0.5 - 0.5 * math.cos(math.pi * t / duration)


class Task:
    """Base of the scenario tasks: geometry, target, hooks before/after each step, force.

    Times given to the hooks are task times: 0 at the end of settling [s]; negative while
    settling, when the target is the start pose.
    """

    contact_task = True
    """The task touches something; a collision sphere is added at the end effector."""

    def __init__(self, spec: TaskSpec, seed: int = 0) -> None:
        """Keep the parameters and a seeded random generator."""
        self.spec = spec
        self.p = spec.params
        self.rng = np.random.default_rng(seed)
        self.ctx: TaskContext | None = None
        self._geoms: set[int] = set()
        self._robot_geoms: np.ndarray = np.zeros(0, dtype=int)
        self._ee_body_id = -1
        self.ee0 = np.zeros(3)

    @property
    def direction(self) -> np.ndarray:
        """Nominal direction of the force the end effector exerts on the world [-], (3,)."""
        return np.array([1.0, 0.0, 0.0])

    def add_geometry(self, spec: mujoco.MjSpec, ctx: TaskContext) -> None:
        """Add the task's bodies and geoms to the MuJoCo spec (idempotent: by name)."""
        self.ctx = ctx
        if self.contact_task and spec.geom(TASK_GEOM_PREFIX + "gripper_sphere") is None:
            g = spec.body(ctx.ee_body).add_geom()
            g.name = TASK_GEOM_PREFIX + "gripper_sphere"
            g.type = mujoco.mjtGeom.mjGEOM_SPHERE
            g.size = [GRIPPER_SPHERE_RADIUS, 0, 0]
            g.pos = ctx.ee_point_in_body
            g.mass = 0.0
            _touching(g, [0.2, 0.8, 0.2, 0.6])
        self._add(spec, ctx)

    def _add(self, spec: mujoco.MjSpec, ctx: TaskContext) -> None:
        """Task-specific geometry; nothing by default."""

    def _world_box(
        self, spec: mujoco.MjSpec, name: str, pos: np.ndarray, half: Sequence[float]
    ) -> None:
        """A fixed box of half sizes ``half`` [m] centred at world ``pos`` [m] (once by name)."""
        if spec.geom(TASK_GEOM_PREFIX + name) is not None:
            return
        g = spec.worldbody.add_geom()
        g.name = TASK_GEOM_PREFIX + name
        g.type = mujoco.mjtGeom.mjGEOM_BOX
        g.size = list(half)
        g.pos = pos
        _touching(g, [0.7, 0.6, 0.5, 0.5])

    def bind(self, model: mujoco.MjModel, robot_root_body: int, ee_body_id: int) -> None:
        """Look up the compiled ids the task reads at run time."""
        self._geoms = {
            i for i in range(model.ngeom) if model.geom(i).name.startswith(TASK_GEOM_PREFIX)
        }
        self._geoms.discard(
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, TASK_GEOM_PREFIX + "gripper_sphere")
        )
        roots = model.body_rootid[model.geom_bodyid]
        self._robot_geoms = np.flatnonzero(roots == robot_root_body)
        self._ee_body_id = ee_body_id

    def initialize(self, model: mujoco.MjModel, data: mujoco.MjData, ee_start: np.ndarray) -> None:
        """Called once after the robot is put on the floor; ``ee_start`` world [m]."""
        self.ee0 = np.asarray(ee_start, dtype=float).copy()

    def target(self, t: float) -> EndEffectorTarget:
        """End-effector request at task time ``t`` [s]."""
        return EndEffectorTarget(position=self.ee0.copy())

    def _ramped_push(self, t: float, travel: float, force: float) -> EndEffectorTarget:
        """Target ``travel`` [m] along :attr:`direction` with a feed-forward ``force`` [N] on it.

        Both ramp in over the ``ramp_time`` parameter (:func:`smooth_ramp`); the impedance pulls
        the hand towards a target beyond the surface it touches.
        """
        s = smooth_ramp(t, self.p["ramp_time"])
        d = self.direction
        return EndEffectorTarget(position=self.ee0 + s * travel * d, force=s * force * d)

    def before_step(self, model: mujoco.MjModel, data: mujoco.MjData, t: float) -> None:
        """Hook before each physics step (task time ``t`` [s])."""

    def after_step(self, model: mujoco.MjModel, data: mujoco.MjData, t: float) -> None:
        """Hook after each physics step (task time ``t`` [s])."""

    def ee_force_on_world(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Force the robot exerts on the task's objects, world axes [N], (3,).

        From MuJoCo's contacts between robot geoms and task geoms (metrics only).
        """
        total = np.zeros(3)
        if not self._geoms:
            return total
        f6 = np.zeros(6)
        for i in range(data.ncon):
            c = data.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            if g1 in self._geoms:
                sign = -1.0  # force on geom2 (robot) from geom1; the robot exerts the opposite
            elif g2 in self._geoms:
                sign = 1.0
            else:
                continue
            mujoco.mj_contactForce(model, data, i, f6)
            frame = c.frame.reshape(3, 3)
            total += sign * (frame.T @ f6[:3])
        return total


def _touching(g: mujoco.MjsGeom, rgba: list[float]) -> None:
    """Contact settings shared by the gripper sphere and the task's objects (bit 4, condim 3)."""
    g.contype, g.conaffinity = 4, 4
    g.condim = 3
    g.friction = [0.5, 0.005, 0.0001]
    g.rgba = rgba
