"""One physics step of a scene, and what it did to the base: tilt, foot gap, foot slip, foot forces.

:class:`PhysicsStep` is the one place MuJoCo is stepped with the robot on its legs: the stance
controller (:class:`~steadyarm.sim.stance.StanceController`) holds the legs and the other
non-leg joints, the arm gets the torques it is given, then ``mj_step``. The simulation runner,
the force ramp and the real-time MuJoCo backend all step through it.

Measured from MuJoCo's state, never shown to the controller:

* tilt: the angle between the base's z axis now and at the reference (:meth:`mark_reference`);
* foot gap: the distance of the lowest point of each foot geom above its ground, along the
  ground's normal (negative while it sinks into the soft floor); the ground is the floor at z = 0
  unless ``ground`` gives each foot a plane (a slope, a step: :mod:`steadyarm.sim.terrain`);
* foot slip: the travel along its ground, since the reference, of the material point at the
  bottom of each foot geom (its velocity integrated every step: the sphere's centre also moves
  when the foot rolls as the base tilts, the contact point does not); a foot in swing
  (:meth:`PhysicsStep.set_swing`) does not add to it;
* foot forces: normal and tangential (friction) contact force on each foot.
"""

from __future__ import annotations

import math
from types import TracebackType

import mujoco
import numpy as np

from steadyarm.sim.balance_stance import BalanceGains, BalanceStance
from steadyarm.sim.scene import Scene, foot_depths
from steadyarm.sim.stance import StanceController, StanceGains


class PhysicsStep:
    """Step a scene: legs held by the stance controller, the arm by given torques.

    Side effect while it lives: the stance controller adds its damping to
    ``scene.model.dof_damping`` (implicit damping, see :mod:`steadyarm.sim.stance`);
    :meth:`release` (or leaving a ``with`` block) restores it.
    """

    def __init__(
        self,
        scene: Scene,
        q_stand: np.ndarray | None = None,
        gains: StanceGains | None = None,
        *,
        hold_arm: bool = False,
        track_slip: bool = True,
        balance: BalanceGains | None = None,
        ground: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        """Hold the stance at ``q_stand``; take the current state as the reference.

        Args:
            scene: The scene, settled (:func:`~steadyarm.sim.settle`).
            q_stand: Standing configuration (Pinocchio order); the current state when None.
            gains: Stance gains; :class:`~steadyarm.sim.stance.StanceGains` defaults when None.
            hold_arm: Hold the arm by PD + gravity compensation too (the torques given to
                :meth:`step` are then added on top); False: the arm gets only those torques.
            track_slip: Integrate the foot slip every step (a few microseconds; the real-time
                backend does without).
            balance: Stand on the torque-controlled balance stance with these gains
                (:mod:`steadyarm.sim.balance_stance`; ``gains`` is then not used); None: the
                joint PD stance.
            ground: Each foot's ground plane: unit normals, world axes (n_feet, 3) [-], and
                offsets ``n . x`` [m] (n_feet,) (:meth:`Terrain.foot_planes`); None: the floor
                z = 0 under every foot.
        """
        self.scene = scene
        self.stance = (
            StanceController(scene, q_stand, gains, hold_arm=hold_arm)
            if balance is None
            else BalanceStance(scene, q_stand, balance, hold_arm=hold_arm)
        )
        m = scene.model
        self.track_slip = track_slip
        self._feet = np.asarray(scene.foot_geom_ids)
        self._foot_index = {int(g): i for i, g in enumerate(self._feet)}
        n = len(self._feet)
        self._box = bool(np.any(m.geom_type[self._feet] == mujoco.mjtGeom.mjGEOM_BOX))
        self._is_box = m.geom_type[self._feet] == mujoco.mjtGeom.mjGEOM_BOX
        self._radius = m.geom_size[self._feet, 0].copy()
        if ground is None:
            self._normal = np.tile([0.0, 0.0, 1.0], (n, 1))
            self._offset = np.zeros(n)
        else:
            self._normal = np.asarray(ground[0], dtype=float).reshape(n, 3)
            self._offset = np.asarray(ground[1], dtype=float).reshape(n)
        self._flat = ground is None or bool(
            np.all(self._normal[:, 2] == 1.0) and not np.any(self._offset)
        )
        self._down = -self._normal * self._radius[:, None]  # centre -> lowest point, world
        self._foot_bodies = m.geom_bodyid[self._feet]
        self._foot_roots = m.body_rootid[self._foot_bodies]
        self._f6 = np.zeros(6)
        self._z0 = np.zeros(3)
        self._slip = np.zeros((n, 3))
        self._stance = np.ones(n)  # 0 for a foot in swing
        self.mark_reference()

    @property
    def n_feet(self) -> int:
        """Number of feet [-]."""
        return len(self._feet)

    def step(self, arm_torque: np.ndarray | None = None) -> np.ndarray:
        """Write the actuator torques, step MuJoCo once and integrate the foot slip.

        Args:
            arm_torque: Arm joint torques, ``robot.arm_joints`` order (n_arm,) [N m], added to
                the stance controller's (zero on the arm unless ``hold_arm``); None for none.

        Returns:
            The actuator torques written to ``data.ctrl`` (n_actuators,) [N m].
        """
        m, d = self.scene.model, self.scene.data
        tau = self.stance.apply(arm_torque)
        mujoco.mj_step(m, d)
        if self.track_slip:
            if self._box:  # a sole's lowest point moves with the foot's tilt
                self._down = -self._normal * self._depths()[:, None]
            # cvel is [angular; linear] at the subtree centre of mass of the body's root
            cvel = d.cvel[self._foot_bodies]
            r = d.geom_xpos[self._feet] + self._down - d.subtree_com[self._foot_roots]
            v = cvel[:, 3:] + np.cross(cvel[:, :3], r)
            v -= self._normal * np.einsum("ij,ij->i", v, self._normal)[:, None]  # along ground
            self._slip += v * (self._stance * m.opt.timestep)[:, None]
        return tau

    def _depths(self) -> np.ndarray:
        """How far each foot geom reaches below its centre along its ground's normal [m]."""
        m, d = self.scene.model, self.scene.data
        if self._flat:
            return foot_depths(m, d, self._feet)
        depth = self._radius.copy()
        if self._box:
            box = self._feet[self._is_box]
            R = d.geom_xmat[box].reshape(-1, 3, 3)
            local = np.abs(np.einsum("kji,kj->ki", R, self._normal[self._is_box]))
            depth[self._is_box] = np.einsum("ki,ki->k", local, m.geom_size[box])
        return depth

    def set_swing(self, swing: np.ndarray) -> None:
        """Feet in swing (True) do not add to the slip from now on, (n_feet,) [-]."""
        self._stance = np.where(np.asarray(swing, dtype=bool), 0.0, 1.0)

    def mark_reference(self) -> None:
        """Measure tilt and slip from now on (the base's z axis now; slip zero)."""
        self._z0 = self.scene.base_rotation()[:, 2].copy()
        self._slip[:] = 0.0

    @property
    def unstable(self) -> bool:
        """MuJoCo reported a bad acceleration (the simulation blew up)."""
        return bool(self.scene.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0)

    def tilt_cos(self) -> float:
        """Cosine of the base's tilt since the reference [-], in [-1, 1]."""
        z = self.scene.data.xmat[self.scene.root_body_id].reshape(3, 3)[:, 2]
        return float(np.clip(z @ self._z0, -1.0, 1.0))

    def tilt_deg(self) -> float:
        """Base tilt since the reference [deg]."""
        return math.degrees(math.acos(self.tilt_cos()))

    def foot_gap(self) -> np.ndarray:
        """Gap under the lowest point of each foot geom, along its ground's normal [m], (n_feet,).

        NaN for a foot in swing (:meth:`set_swing`): it is meant to be off the ground.
        """
        d = self.scene.data
        if self._flat:
            if self._box:
                gap = d.geom_xpos[self._feet, 2] - foot_depths(self.scene.model, d, self._feet)
            else:
                gap = d.geom_xpos[self._feet, 2] - self._radius
        else:
            c = np.einsum("ij,ij->i", d.geom_xpos[self._feet], self._normal)
            gap = c - self._depths() - self._offset
        return np.asarray(np.where(self._stance > 0, gap, np.nan))

    def foot_slip(self) -> np.ndarray:
        """Slip of each foot's contact point along its ground since the reference [m], (n_feet,).

        On the flat floor: horizontal.
        """
        return np.linalg.norm(self._slip, axis=1)

    def foot_forces(self) -> tuple[np.ndarray, np.ndarray]:
        """Normal and tangential contact force on each foot [N], two (n_feet,) arrays."""
        m, d = self.scene.model, self.scene.data
        normal = np.zeros(self.n_feet)
        tangential = np.zeros(self.n_feet)
        f6 = self._f6
        for i in range(d.ncon):
            c = d.contact[i]
            foot = self._foot_index.get(int(c.geom1), self._foot_index.get(int(c.geom2)))
            if foot is None:
                continue
            mujoco.mj_contactForce(m, d, i, f6)  # contact frame: normal first
            normal[foot] += f6[0]
            tangential[foot] += math.hypot(f6[1], f6[2])
        return normal, tangential

    def release(self) -> None:
        """Restore the joint damping the stance controller added."""
        self.stance.release()

    def __enter__(self) -> PhysicsStep:
        """Use as a context manager: :meth:`release` on exit."""
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """Restore the damping."""
        self.release()
