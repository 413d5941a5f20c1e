r"""A torque-controlled balance stance for the simulated legs, as real legged robots stand.

Spot, ANYmal and Unitree robots do not hold their legs with stiff joint PDs: a body-pose
controller asks for a body wrench, a small QP shares it over the stance feet inside their
friction cones, and the leg joints get :math:`J^T f` plus gravity compensation. This module is
that controller, for the simulator (it stands in for the robot's own, which steadyarm does not
replace). It sees only the body's state, never the arm's contact force.

Per physics step, with :math:`p, R` the base position and orientation, :math:`c` the centre of
gravity, :math:`m` the mass and :math:`I_G` the centroidal inertia (at the standing pose):

.. math::
    F^\star = m g\,\hat z + m\omega^2 (p_0 - p) - 2\zeta m\omega\,\dot p, \qquad
    N^\star = I_G(\omega_r^2 \log(R_0 R^\top) - 2\zeta\omega_r\,\Omega)

(body-pose PD at natural frequencies :math:`\omega` in translation and :math:`\omega_r` in
rotation, damping ratio :math:`\zeta`, about the centre of gravity), then

.. math::
    \min_f \| A f - [F^\star; N^\star] \|^2_S + \lambda \|f\|^2 \quad\text{s.t.}\quad
    f_k \in K_\mu, \; f_{min} \le \textstyle\sum_{k \in i} f_{k,z} \le f_{max}

over the contact points :math:`k`: a point foot's one, a sole's four corners (a sole's wrench
is that of its corner forces, each in the pyramid, so its centre of pressure stays in the sole;
the normal-force bounds hold per foot, on the sum of its corners). :math:`A` maps the point
forces to the wrench about :math:`c`; :math:`K_\mu` is an 8-sided pyramid inscribed in the
friction cone the stance assumes; daqp solves it. The leg torques

.. math:: \tau_{leg} = n_{leg}(q, \dot q) - \sum_k J_{k,leg}^\top f_k

(:math:`n` the Coriolis and gravity terms: each leg carries its own weight, the feet push with
:math:`f`; :math:`J_k` the Jacobian of the foot's material point at :math:`k`). A little joint
damping on the legs (MuJoCo's implicit ``dof_damping``) keeps the swing-free legs quiet. The
arm and the other joints are held as by the PD stance.

A static stance needs a support polygon: 3 point feet, or a sole (a biped on two soles, as the
G1 stands). Standing and pushing within the limit with the limiter on, the G1's 35 N m ankles
are not what binds (at most 18 N m in push-wall and pull-handle), so the QP does not bound the
joint torques; MuJoCo clips what its actuator ranges do not allow.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import daqp
import numpy as np
import pinocchio as pin

from steadyarm.errors import ConfigError
from steadyarm.robot.robot import GRAVITY
from steadyarm.sim.scene import Scene
from steadyarm.sim.stance import StanceController, StanceGains
from steadyarm.spatial import skew, sole_corners
from steadyarm.validation import finite_float


@dataclass(frozen=True)
class BalanceGains:
    """Gains of the balance stance.

    Attributes:
        frequency: Natural frequency of the body-pose PD [Hz], > 0. At 2 Hz Spot's body tilts
            3 deg under a push long before its feet slide; at 4 Hz (the default) the base
            fails at the model's limit (``benchmarks/physics_vs_model.py --balance``).
        rotation_frequency: Natural frequency of the body-orientation PD [Hz], > 0 (about the
            centroidal inertia at the standing pose).
        damping_ratio: Its damping ratio [-], > 0.
        friction: Friction coefficient the stance QP assumes [-], > 0 (less than the floor's).
        min_force: Least normal force per foot [N], >= 0 (a sole: its corners' sum).
        max_force: Largest normal force per foot (a sole: its corners' sum), as a multiple
            of the robot's weight [-].
        leg_damping: Joint damping on the legs [N m s/rad], >= 0.
        regularization: Weight of ``|f|^2`` against the wrench error [-], > 0.
    """

    frequency: float = 4.0
    rotation_frequency: float = 4.0
    damping_ratio: float = 1.0
    friction: float = 0.5
    min_force: float = 5.0
    max_force: float = 1.0
    leg_damping: float = 2.0
    regularization: float = 1e-4

    def __post_init__(self) -> None:
        for name in (
            "frequency", "rotation_frequency", "damping_ratio", "friction", "max_force",
            "regularization",
        ):  # fmt: skip
            finite_float(name, getattr(self, name), positive=True)
        for name in ("min_force", "leg_damping"):
            finite_float(name, getattr(self, name), nonneg=True)


PYRAMID_SIDES = 8
"""Sides of the friction pyramid the stance QP keeps each contact point's force in [-]."""
CONTROLLER_KINDS = ("pd", "balance")
"""The simulated stance controllers: the joint PD of :mod:`steadyarm.sim.stance`, or this one."""


def stance_controller(raw: Any, where: str = "stance_controller") -> BalanceGains | None:
    """The stance controller of a scenario (YAML ``stance_controller``): None for the PD.

    ``pd`` (the default), ``balance``, or ``{kind: balance, frequency: 2.5, ...}`` with the
    fields of :class:`BalanceGains`.

    Raises:
        ConfigError: Unknown kind or field, or a bad value (named ``where.field``).
    """
    if isinstance(raw, str):
        raw = {"kind": raw}
    if not isinstance(raw, Mapping):
        raise ConfigError(where, raw, f"one of {CONTROLLER_KINDS} or {{kind: balance, ...}}")
    kind = raw.get("kind", "pd")
    if kind not in CONTROLLER_KINDS:
        raise ConfigError(f"{where}.kind", kind, f"one of {CONTROLLER_KINDS}")
    fields = {f.name for f in dataclasses.fields(BalanceGains)}
    extra = set(raw) - fields - {"kind"}
    if extra or (kind == "pd" and len(raw) > 1):
        allowed = sorted(fields) if kind == "balance" else []
        raise ConfigError(where, sorted(extra or set(raw) - {"kind"}), f"keys among {allowed}")
    if kind == "pd":
        return None
    try:
        return BalanceGains(**{k: v for k, v in raw.items() if k != "kind"})
    except ConfigError as e:
        raise ConfigError(f"{where}.{e.field}", e.value, e.expected) from e


class BalanceStance(StanceController):
    """Body-pose PD -> foot-force QP -> J^T f + gravity compensation on the legs."""

    def __init__(
        self,
        scene: Scene,
        q_stand: np.ndarray | None = None,
        gains: BalanceGains | None = None,
        hold_arm: bool = True,
    ) -> None:
        """Take the standing pose as the body-pose target.

        Args:
            scene: The scene to control (settled).
            q_stand: Standing configuration (Pinocchio ordering); the current state when None.
            gains: :class:`BalanceGains`; the defaults when None.
            hold_arm: Hold the arm by PD + gravity compensation too (as the PD stance).

        Raises:
            ConfigError: Not enough support for a static stance (fewer than 3 point feet
                and no sole).
        """
        robot = scene.robot
        if len(robot.feet) < 3 and all(f.sole is None for f in robot.feet):
            # a single sole spans a support polygon, two points only a line
            raise ConfigError(
                "feet",
                len(robot.feet),
                "enough support for a static balance stance: at least 3 point feet or a sole",
            )
        self.balance = gains or BalanceGains()
        b = self.balance
        # the PD stance's arm handling, the legs' PD gains zero (their damping is leg_damping)
        super().__init__(scene, q_stand, StanceGains(leg_kp=0.0, leg_kv=b.leg_damping), hold_arm)
        self._pin = robot.model.createData()
        q0 = self.q_stand
        self._p0 = q0[:3].copy()
        self._R0 = pin.Quaternion(q0[6], q0[3], q0[4], q0[5]).toRotationMatrix()
        pin.ccrba(robot.model, self._pin, q0, np.zeros(robot.model.nv))
        self._I = np.array(self._pin.Ig.inertia)  # centroidal rotational inertia [kg m^2]
        self._m = robot.mass
        w = 2.0 * math.pi * b.frequency
        self._kp, self._kd = w * w, 2.0 * b.damping_ratio * w
        w = 2.0 * math.pi * b.rotation_frequency
        self._kr, self._kw = w * w, 2.0 * b.damping_ratio * w
        n_f = len(robot.feet)
        self._n_f = n_f
        # the contact points: one per point foot, a sole's four corners
        self._foot_of_point = np.concatenate(
            [np.full(1 if f.sole is None else 4, i) for i, f in enumerate(robot.feet)]
        )
        n_p = len(self._foot_of_point)
        self._n_p = n_p
        mu = b.friction
        # per point an 8-sided pyramid inscribed in the cone: its faces' apothem mu cos(pi / 8)
        phi = (2 * np.arange(PYRAMID_SIDES) + 1) * np.pi / PYRAMID_SIDES
        face = np.column_stack(
            [np.cos(phi), np.sin(phi), np.full(PYRAMID_SIDES, -mu * np.cos(np.pi / PYRAMID_SIDES))]
        )
        cone = np.zeros((PYRAMID_SIDES * n_p, 3 * n_p))
        for k in range(n_p):
            cone[PYRAMID_SIDES * k : PYRAMID_SIDES * (k + 1), 3 * k : 3 * k + 3] = face
        # per foot the sum of its points' normal forces (a sole's corners together; the
        # pyramids already keep each corner's >= 0, so its centre of pressure in the sole)
        fz = np.zeros((n_f, 3 * n_p))
        fz[self._foot_of_point, 3 * np.arange(n_p) + 2] = 1.0
        self._C = np.vstack([cone, fz])
        weight = self._m * float(np.linalg.norm(GRAVITY))
        self._upper = np.concatenate([np.zeros(len(cone)), np.full(n_f, b.max_force * weight)])
        self._lower = np.concatenate([np.full(len(cone), -1e30), np.full(n_f, b.min_force)])
        self._sense = np.zeros(len(self._upper), dtype=np.int32)
        self._S = np.diag([1.0, 1.0, 1.0, 10.0, 10.0, 10.0])
        self.last_point_forces = np.zeros((n_p, 3))
        """The force on each contact point of the last step (a point foot's, a sole's four
        corners in :func:`~steadyarm.spatial.sole_corners` order, feet in order), world axes
        [N], (n_points, 3)."""
        self.last_forces = np.zeros((n_f, 3))
        """Each foot's resultant force of the last step, world axes [N], (n_feet, 3)."""
        self.failures = 0
        """Steps on which the QP found no answer (the last forces were kept)."""

    def torques(self, arm_torque_offset: np.ndarray | None = None) -> np.ndarray:
        """Actuator torques for the current state of ``scene.data`` [N m]."""
        tau = super().torques(arm_torque_offset)  # arm and other joints; legs: 0 (kp 0)
        scene, robot = self.scene, self.scene.robot
        jm, d = scene.joints, scene.data
        q = jm.to_pin_q(d.qpos)
        v = jm.to_pin_v(d.qpos, d.qvel)
        model, data = robot.model, self._pin
        pin.computeJointJacobians(model, data, q)  # also the placements
        pin.updateFramePlacements(model, data)
        c = pin.centerOfMass(model, data, q, False)
        R = data.oMi[1].rotation  # joint 1: the free flyer (the base)
        p = data.oMi[1].translation
        v_world = R @ v[:3]  # Pinocchio's free-flyer velocity is in the base frame
        omega = R @ v[3:6]
        kp, kd = self._kp, self._kd
        F = self._m * (-GRAVITY + kp * (self._p0 - p) - kd * v_world)
        N = self._I @ (self._kr * pin.log3(self._R0 @ R.T) - self._kw * omega)
        W = np.concatenate([F, N])
        points = self.contact_points(data)
        A = np.zeros((6, 3 * self._n_p))
        for i, r in enumerate(points - c):
            A[:3, 3 * i : 3 * i + 3] = np.eye(3)
            A[3:, 3 * i : 3 * i + 3] = skew(r)
        H = A.T @ self._S @ A + self.balance.regularization * np.eye(3 * self._n_p)
        g = -A.T @ self._S @ W
        f, _val, flag, _info = daqp.solve(H, g, self._C, self._upper, self._lower, self._sense)
        if flag < 1:
            self.failures += 1
            forces = self.last_point_forces
        else:
            forces = np.asarray(f).reshape(self._n_p, 3)
            self.last_point_forces = forces
            self.last_forces = np.zeros((self._n_f, 3))
            np.add.at(self.last_forces, self._foot_of_point, forces)
        nle = pin.nonLinearEffects(model, data, q, v)
        J = self.contact_point_jacobians(data, points)
        nle -= np.einsum("ikv,ik->v", J, forces)  # the floor pushes each point with its f
        leg = scene.leg_joint_idx
        tau[leg] = nle[jm.pin_v_idx[leg]]
        return tau

    def contact_points(self, data: pin.Data) -> np.ndarray:
        """The stance's contact points, world [m], (n_points, 3).

        A point (or sphere) foot's point as :meth:`Robot.foot_points`, a sole's four corners
        (:func:`~steadyarm.spatial.sole_corners`, in the foot frame's orientation). Reads
        ``data.oMf``: the frame placements must be up to date.
        """
        robot = self.scene.robot
        centres = robot.foot_points(data)
        out = []
        for foot, p in zip(robot.feet, centres, strict=True):
            if foot.sole is None:
                out.append(p[None, :])
            else:
                out.append(sole_corners(p, data.oMf[foot.frame_id].rotation, *foot.sole))
        return np.vstack(out)

    def contact_point_jacobians(self, data: pin.Data, points: np.ndarray) -> np.ndarray:
        r"""The Jacobian of each contact point (world [m], :meth:`contact_points`), world axes.

        Returns ``(n_points, 3, nv)``: a point's velocity is ``J @ v``, from its foot frame's
        :math:`J_{lin} - [r]_\times J_{ang}` with :math:`r` from the frame's origin to the
        point (each sole corner its own :math:`r`; :meth:`Robot.foot_point_jacobians` for one
        point per foot). Reads the joint Jacobians and frame placements of ``data``.
        """
        robot = self.scene.robot
        out = np.empty((self._n_p, 3, robot.model.nv))
        k = 0
        for foot in robot.feet:
            J6 = pin.getFrameJacobian(
                robot.model, data, foot.frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )
            origin = data.oMf[foot.frame_id].translation
            for _ in range(1 if foot.sole is None else 4):
                r = points[k] - origin
                out[k] = J6[:3] - np.cross(r, J6[3:].T).T  # v_point = v_origin + omega x r
                k += 1
        return out
