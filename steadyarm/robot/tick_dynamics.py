"""The arm tick's rigid-body terms in two compiled calls, from a Pinocchio model read once.

Each 1 kHz tick needs, of the whole robot at ``q``, the end-effector point and its Jacobian, the
centre of gravity and the arm's gravity torques (:meth:`Robot.arm_terms
<steadyarm.robot.robot.Robot.arm_terms>`), and, of the arm's branch at ``(q, dq)``, the arm rows
of the joint-space inertia ``M`` and of ``n = C dq + g`` (the momentum observer). Pinocchio
computes them in six Python calls; :class:`TickDynamics` computes the same numbers (to
roundoff) in one compiled call each, from a description of the model (placements, bodies,
joint kinds) it copies once. Pinocchio stays the reference: the tests compare on every built-in
robot.

Supported: a free-flyer root (Pinocchio's convention: ``q`` position [m] then quaternion
``x y z w``; ``dq`` linear [m/s] and angular [rad/s] velocity in the base frame) and revolute
joints (``JointModelRX``/``RY``/``RZ``, ``JointModelRevoluteUnaligned``), gravity without an
angular part. Anything else (prismatic, spherical, planar, composite, mimic, unbounded
revolute joints, another root) makes :meth:`TickDynamics.build` return None: the caller keeps
Pinocchio.
"""

from __future__ import annotations

from collections.abc import Sequence
from types import ModuleType
from typing import Any

import numpy as np
import pinocchio as pin

from steadyarm.errors import InvalidFrame, InvalidJoint
from steadyarm.kernels import resolve

KINDS = {
    "JointModelFreeFlyer": 0,
    "JointModelRX": 1,
    "JointModelRY": 2,
    "JointModelRZ": 3,
    "JointModelRevoluteUnaligned": 4,
}
"""The joint types the kernels take, with the kernels' code for each (csrc/rigid_body.h)."""


class TickDynamics:
    """A Pinocchio model's arm-tick terms, computed by the compiled kernels.

    Build it with :meth:`build`. The outputs are written into arrays the caller owns (float64,
    any strides, allocated once), so a tick allocates nothing. The model is copied when built:
    a later change to the ``pin.Model`` is not seen.

    Attributes:
        nq: Configuration size of the model [-].
        nv: Velocity size of the model [-].
        n_arm: Number of arm joints (the arm columns of ``J``, the entries of ``g``) [-].
        arm_v: The arm joints' velocity indices in the model, in ``arm_joints`` order.
    """

    def __init__(
        self, kernels: ModuleType, handle: object, nq: int, nv: int, arm_v: np.ndarray
    ) -> None:
        """Use :meth:`build`."""
        self._terms = kernels.rigid_body_arm_terms
        self._dynamics = kernels.rigid_body_arm_dynamics
        self._handle = handle
        self.nq = nq
        self.nv = nv
        self.n_arm = len(arm_v)
        self.arm_v = arm_v

    @classmethod
    def build(
        cls,
        model: pin.Model,
        arm_joints: Sequence[str],
        ee_frame_id: int | None = None,
        backend: str = "auto",
    ) -> TickDynamics | None:
        """The compiled terms of ``model``, or None where the kernels do not apply.

        Args:
            model: The robot's model (for :meth:`arm_terms`) or its arm branch's
                (:func:`~steadyarm.robot.arm_branch.arm_branch`, for :meth:`arm_dynamics`).
            arm_joints: The arm's joint names, in the order of the outputs' arm columns.
            ee_frame_id: The frame whose origin and Jacobian :meth:`arm_terms` gives (the
                robot's ``ee_point_frame_id``); None: no :meth:`arm_terms`.
            backend: ``"auto"``, ``"compiled"`` or ``"numpy"`` (:func:`steadyarm.kernels.resolve`);
                None where it resolves to the NumPy code.

        Returns:
            None when the backend has no kernels, the root is not a free-flyer, a joint is not
            a revolute one of :data:`KINDS` or gravity has an angular part.

        Raises:
            InvalidJoint: An arm joint is not a joint of ``model``.
            InvalidFrame: ``ee_frame_id`` is not a frame of ``model``.
            ConfigError, SolverNotFound: From :func:`~steadyarm.kernels.resolve`.
        """
        kernels = resolve(backend)
        ids = []
        for name in arm_joints:
            jid = model.getJointId(name)
            if jid >= model.njoints:
                names = [str(n) for n in model.names][1:]
                raise InvalidJoint("arm_joints", name, f"a joint of the model: {names}")
            ids.append(int(jid))
        if ee_frame_id is not None and not 0 <= ee_frame_id < model.nframes:
            raise InvalidFrame("ee_frame_id", ee_frame_id, f"a frame index below {model.nframes}")
        description = _describe(model, ids, ee_frame_id)
        if kernels is None or description is None:
            return None
        handle = kernels.rigid_body_model(*description)
        arm_v = np.array([model.joints[j].idx_v for j in ids], dtype=int)
        arm_v.setflags(write=False)
        return cls(kernels, handle, model.nq, model.nv, arm_v)

    def arm_terms(
        self,
        q: np.ndarray,
        ee_point: np.ndarray,
        com: np.ndarray,
        J: np.ndarray,
        g: np.ndarray,
        R: np.ndarray,
    ) -> None:
        """The whole robot's arm terms at ``q``, written in place; world axes throughout.

        Equal to roundoff to ``data.oMf[ee_frame_id]`` (translation and rotation),
        ``pin.centerOfMass``,
        ``pin.computeFrameJacobian(..., LOCAL_WORLD_ALIGNED)[:, arm_v]`` and
        ``pin.computeGeneralizedGravity(...)[arm_v]``.

        Args:
            q: Configuration (nq,), assumed valid (unit quaternion).
            ee_point: Out: the end-effector frame's origin (3,) [m].
            com: Out: the centre of gravity (3,) [m].
            J: Out: the frame's Jacobian (6, n_arm), rows linear velocity of its origin [m/rad]
                then angular velocity [-], arm columns (0 for a joint that does not move it).
            g: Out: the arm's gravity torques (n_arm,) [N m], what holds the robot still.
            R: Out: the frame's orientation (3, 3), world from frame [-].

        Raises:
            ValueError: Built without an end-effector frame, or a wrong shape.
        """
        self._terms(self._handle, q, ee_point, com, J, g, R)

    def arm_dynamics(self, q: np.ndarray, dq: np.ndarray, M: np.ndarray, n: np.ndarray) -> None:
        """The arm rows and columns of ``M`` and ``n = C dq + g`` at ``(q, dq)``, in place.

        Equal to roundoff to ``pin.crba`` (armature included, both triangles) on every entry
        ``M[i, k]`` and ``M[k, i]`` with ``i`` an arm velocity index (0 where the joints do not
        couple), and to ``pin.nonLinearEffects``: on an arm's branch
        (:func:`~steadyarm.robot.arm_branch.arm_branch`) every entry of ``n``; on a model with
        other branches (the legs) the entries of the arm and of the joints it carries (a
        gripper's), the joints that carry no arm joint skipped (they enter none of these). The
        rows and columns of ``M`` of the joints the arm carries are written too; every other
        entry of ``M`` and ``n`` is left as it was (allocate ``M`` with zeros).

        Args:
            q: Configuration (nq,), assumed valid (unit quaternion).
            dq: Velocity (nv,), the free-flyer's in the base frame [m/s, rad/s].
            M: Out: joint-space inertia (nv, nv) [kg m^2 for the arm's entries].
            n: Out: Coriolis, centrifugal and gravity terms (nv,) [N m for the arm's entries].

        Raises:
            ValueError: A wrong shape.
        """
        self._dynamics(self._handle, q, dq, M, n)


def _describe(model: pin.Model, arm: list[int], ee_frame_id: int | None) -> tuple[Any, ...] | None:
    """The arguments of ``rigid_body_model`` for ``model``, or None when it has other joints."""
    if model.njoints < 2 or np.any(model.gravity.angular != 0.0):
        return None
    joints: list[int] = []
    values = np.empty((model.njoints - 1, 25))
    for j in range(1, model.njoints):
        jm = model.joints[j]
        kind = KINDS.get(jm.shortname())
        if kind is None or (kind == 0) != (j == 1) or (model.parents[j] == 0) != (j == 1):
            return None  # the root is the one free-flyer, everything else revolute
        axis = np.asarray(jm.extract().axis, dtype=float) if kind == 4 else np.zeros(3)
        placement, body = model.jointPlacements[j], model.inertias[j]
        inertia = body.inertia
        values[j - 1] = np.concatenate(
            [
                placement.rotation.ravel(),
                placement.translation,
                axis,
                [body.mass],
                body.lever,
                inertia[[0, 0, 0, 1, 1, 2], [0, 1, 2, 1, 2, 2]],
            ]
        )
        joints += [int(model.parents[j]), kind, int(jm.idx_q), int(jm.idx_v)]
    if any(j < 2 for j in arm):
        return None  # the kernels' arm joints are revolute
    ee_joint, ee_placement = 0, np.zeros(12)
    if ee_frame_id is not None:
        frame = model.frames[ee_frame_id]
        ee_joint = int(frame.parentJoint)
        if ee_joint == 0:
            return None  # a frame on the world: the kernels' frames move with a joint
        ee_placement = np.concatenate(
            [frame.placement.rotation.ravel(), frame.placement.translation]
        )
    gravity = np.array(model.gravity.linear, dtype=float)
    armature = np.array(model.armature, dtype=float)
    return tuple(joints), values, gravity, armature, tuple(arm), ee_joint, ee_placement
