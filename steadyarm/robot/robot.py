"""A legged robot with an arm: the Pinocchio model plus the frames and joints steadyarm uses.

Configurations ``q`` use Pinocchio's ordering for the loaded model: the free-flyer first
(position, then quaternion x, y, z, w), then the joints in model order.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from steadyarm.errors import ConfigError, InvalidFrame, InvalidJoint, RobotDescriptionError
from steadyarm.robot.config import RobotConfig
from steadyarm.robot.tick_dynamics import TickDynamics
from steadyarm.spatial import GRAVITY, sole_corners
from steadyarm.validation import finite_float

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
POSITION = pin.KinematicLevel.POSITION
"""Gravity in the world frame [m/s^2]; the model's own gravity is set to this."""

EE_POINT_FRAME = "steadyarm_ee_point"
"""Name of the frame :class:`Robot` adds at the end-effector point (the configured offset)."""


@dataclass(frozen=True)
class Foot:
    """A foot resolved against the model.

    Attributes:
        name: Frame name from the configuration.
        frame_id: Pinocchio frame index.
        offset: Foot point in the frame [m] (sphere centre for a sphere foot).
        radius: Sphere radius [m]; 0 for a point foot.
        sole: ``(length, width)`` of a rectangular sole centred at ``offset`` [m], None for a
            point or sphere foot.
    """

    name: str
    frame_id: int
    offset: np.ndarray
    radius: float
    sole: tuple[float, float] | None = None


@dataclass(frozen=True)
class RobotState:
    """What the base stabilizer needs from one configuration; all in world axes.

    Attributes:
        q: The configuration (Pinocchio ordering), read-only.
        foot_points: Contact points on flat ground, shape (n_feet, 3) [m].
        mass: Whole-robot mass, arm included [kg].
        com: Whole-robot centre of gravity, shape (3,) [m].
        ee_point: End-effector point, shape (3,) [m].
        ee_rotation: Orientation of the end-effector frame in the world, shape (3, 3) [-].
        ee_jacobian: Jacobian of the end-effector point, world-aligned, rows (linear; angular),
            arm columns only, shape (6, n_arm) [m/rad, -].
        gravity_torques: Arm joint torques that hold the robot still against gravity, g(q),
            shape (n_arm,) [N m].
        foot_rotations: Orientation of each foot's frame in the world, shape (n_feet, 3, 3)
            [-] (a sole lies along its frame's x and y); None when not computed.
    """

    q: np.ndarray
    foot_points: np.ndarray
    mass: float
    com: np.ndarray
    ee_point: np.ndarray
    ee_rotation: np.ndarray
    ee_jacobian: np.ndarray
    gravity_torques: np.ndarray
    foot_rotations: np.ndarray | None = None


class Robot:
    """The robot: a floating-base Pinocchio model and its steadyarm configuration.

    Build it with :func:`steadyarm.load_robot`. Frame and joint names are checked here, so a wrong
    name fails at load time with the list of valid names.
    """

    def __init__(
        self,
        model: pin.Model,
        config: RobotConfig,
        name: str = "robot",
        description: str | Path | None = None,
    ) -> None:
        """Resolve ``config`` against ``model``.

        Args:
            model: Pinocchio model with a free-flyer root joint.
            config: The validated configuration.
            name: A label for messages and reports.
            description: The URDF/MJCF file ``model`` was built from, kept (absolute) in
                :attr:`description` for whoever reads it again (the MuJoCo scene); None when
                the model was built otherwise.

        Raises:
            InvalidFrame: A foot or end-effector frame does not exist, or several frames have
                its name and its ``frame_type`` does not pick one.
            InvalidJoint: An arm or locked joint does not exist or is not a 1-DOF joint, or an
                arm joint is a leg joint (on the chain from the base to a foot).
            InvalidFrame: A foot is on the arm's chain (an arm joint moves it).
        """
        model = _reduced_model(model, config, name)
        self.model = model
        self.config = config
        self.name = name
        self.description = None if description is None else Path(description).absolute()
        self.feet = tuple(
            Foot(
                name=f.frame,
                frame_id=_frame_id(model, f"feet[{i}]", f.frame, f.frame_type),
                offset=_readonly(np.array(f.offset, dtype=float)),
                radius=f.radius,
                sole=f.sole,
            )
            for i, f in enumerate(config.feet)
        )
        ee = config.end_effector
        self.ee_frame_id = _frame_id(model, "end_effector", ee.frame, ee.frame_type)
        self.ee_offset = _readonly(np.array(config.end_effector.offset, dtype=float))
        self.ee_point_frame_id = _add_point_frame(model, self.ee_frame_id, self.ee_offset)
        self.data = model.createData()
        idx_v, idx_q = _arm_indices(model, config.arm_joints)
        self.arm_joints = tuple(config.arm_joints)
        self.arm_v_idx = _readonly(np.array(idx_v, dtype=int))
        contiguous = idx_v == list(range(idx_v[0], idx_v[0] + len(idx_v)))
        self.arm_v: slice | np.ndarray = (
            slice(idx_v[0], idx_v[0] + len(idx_v)) if contiguous else self.arm_v_idx
        )
        """The arm's velocity indices, as a slice when contiguous (views, not copies)."""
        self.arm_q_idx = _readonly(np.array(idx_q, dtype=int))
        _check_chains(model, self.feet, self.arm_joints, self.ee_frame_id)
        self.torque_limits = _readonly(_torque_limits(model, config, self.arm_v_idx))
        self.mass = float(pin.computeTotalMass(model))
        self._poses = {k: self._pose_q(k) for k in config.poses}
        # the 1 kHz pass in one compiled call where the kernels take this model (else Pinocchio)
        self._tick = TickDynamics.build(model, self.arm_joints, self.ee_point_frame_id)

    @property
    def n_arm(self) -> int:
        """Number of arm joints [-]."""
        return len(self.arm_joints)

    @property
    def pose_names(self) -> list[str]:
        """Names of the configured poses."""
        return sorted(self._poses)

    def pose(self, name: str | None = None) -> np.ndarray:
        """Configuration of a named pose (the default pose when ``name`` is None).

        Raises:
            ConfigError: The pose does not exist.
        """
        if name is None:
            name = self.config.default_pose
            if name is None:
                return pin.neutral(self.model)
        if name not in self._poses:
            raise ConfigError("pose", name, f"one of {self.pose_names}")
        return self._poses[name].copy()

    def contact_points(self, q: np.ndarray) -> np.ndarray:
        """Every configured contact point at ``q``, world [m], shape (n_points, 3).

        A point foot's point, a sphere foot's lowest point, a sole's four corners (in the
        foot's orientation at ``q``), in foot order.

        Raises:
            ConfigError: ``q`` is not a valid configuration.
        """
        q = self.check_configuration(q)
        data = self.model.createData()  # its own: the caller's kinematics stay as they are
        pin.framesForwardKinematics(self.model, data, q)
        points = self.foot_points(data)
        out = []
        for foot, p in zip(self.feet, points, strict=True):
            if foot.sole is None:
                out.append(p[None, :])
                continue
            R = data.oMf[foot.frame_id].rotation
            out.append(sole_corners(p, R, *foot.sole))
        return np.vstack(out)

    def put_on_ground(self, q: np.ndarray, height: float = 0.0) -> np.ndarray:
        """``q`` with the base moved vertically so the lowest contact point is at ``height``.

        The configuration a standing model needs (see
        :class:`~steadyarm.params.FootGround`): a pose written with a guessed base height, or
        a robot's estimate whose height drifted, put on flat ground at ``height`` [m].

        Raises:
            ConfigError: ``q`` is not a valid configuration, or ``height`` is not finite.
        """
        height = finite_float("height", height)
        q = self.check_configuration(q).copy()
        q[2] += height - float(np.min(self.contact_points(q)[:, 2]))
        return q

    def _pose_q(self, key: str) -> np.ndarray:
        pose = self.config.poses[key]
        q = pin.neutral(self.model)
        if pose.base is not None:
            q[:7] = pose.base
        names = [str(n) for n in self.model.names]
        for j, v in pose.joints.items():
            if j in self.config.locked_joints:
                continue
            if j not in names:
                raise InvalidJoint(f"poses.{key}.joints", j, f"a joint of the model: {names[1:]}")
            jm = self.model.joints[self.model.getJointId(j)]
            if jm.nq != 1:
                raise InvalidJoint(f"poses.{key}.joints", j, "a 1-DOF joint")
            q[jm.idx_q] = v
        return q

    def check_configuration(self, q: np.ndarray, field: str = "q") -> np.ndarray:
        """Return ``q`` as a float array after checking its size, finiteness and quaternion.

        Raises:
            ConfigError: Wrong shape, non-finite values or a non-unit base quaternion.
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (self.model.nq,):
            raise ConfigError(field, q.shape, f"shape ({self.model.nq},) for {self.name}")
        if not np.all(np.isfinite(q)):
            raise ConfigError(field, q, "finite numbers")
        if abs(np.linalg.norm(q[3:7]) - 1.0) > 1e-6:
            raise ConfigError(field, q[3:7], "a unit quaternion (x, y, z, w) in q[3:7]")
        return q

    def arm_terms(self, q: np.ndarray) -> ArmTerms:
        """End-effector point, frame and Jacobian, centre of gravity and g(q): the 1 kHz pass.

        One compiled call (:class:`~steadyarm.robot.tick_dynamics.TickDynamics`, equal to
        Pinocchio's to roundoff) where the kernels are built and take the model's joints; else
        four Pinocchio calls. Either way the arrays are new ones (a value, not a view of a
        workspace); ``self.data`` is not left at ``q`` by the compiled call, so read what the
        tick needs from the returned terms, not from ``self.data``.

        Args:
            q: Configuration, shape (nq,), assumed valid.
        """
        tick = self._tick
        if tick is not None:
            n = tick.n_arm
            ee_point, com, J, g = np.empty(3), np.empty(3), np.empty((6, n)), np.empty(n)
            R = np.empty((3, 3))
            tick.arm_terms(q, ee_point, com, J, g, R)
            return ArmTerms(ee_point, com, J, g, R)
        model, data = self.model, self.data
        frame = self.ee_point_frame_id
        J = pin.computeFrameJacobian(model, data, q, frame, LWA)[:, self.arm_v]
        placement = pin.updateFramePlacement(model, data, frame)  # half data.oMf[i]
        # gravity's forward pass places every joint (the Jacobian only the end effector's
        # chain): the centre of gravity after it, else the legs would be a tick behind
        g = pin.computeGeneralizedGravity(model, data, q)[self.arm_v]
        com = pin.centerOfMass(model, data, POSITION, False)
        return ArmTerms(placement.translation, com, J, g, placement.rotation)

    def leg_joints(self) -> tuple[str, ...]:
        """The joints on the chains from the base to the foot frames, in the model's order."""
        model = self.model
        ids: set[int] = set()
        for foot in self.feet:
            jid = model.frames[foot.frame_id].parentJoint
            while jid > 1:  # joint 1 is the free-flyer
                ids.add(jid)
                jid = model.parents[jid]
        return tuple(str(model.names[j]) for j in sorted(ids))

    def foot_points(self, data: pin.Data) -> np.ndarray:
        """Each foot's contact point, world [m], shape (n_feet, 3).

        The foot point, or for a sphere foot its lowest point (it touches flat ground there).
        Reads ``data.oMf``: the frame placements must be up to date.
        """
        feet = np.empty((len(self.feet), 3))
        for i, foot in enumerate(self.feet):
            feet[i] = data.oMf[foot.frame_id].act(foot.offset)
            feet[i, 2] -= foot.radius
        return feet

    def foot_point_jacobians(self, data: pin.Data, points: np.ndarray) -> np.ndarray:
        """The Jacobian of each foot's material point at ``points`` (world [m]), world axes.

        Returns ``(n_feet, 3, nv)``: the point's velocity is ``J @ v``. Reads the joint
        Jacobians and frame placements of ``data`` (``computeJointJacobians`` and
        ``updateFramePlacements`` first).
        """
        out = np.empty((len(self.feet), 3, self.model.nv))
        for i, foot in enumerate(self.feet):
            J6 = pin.getFrameJacobian(
                self.model, data, foot.frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )
            r = points[i] - data.oMf[foot.frame_id].translation
            out[i] = J6[:3] - np.cross(r, J6[3:].T).T  # v_point = v_origin + omega x r
        return out

    def evaluate(self, q: np.ndarray) -> RobotState:
        """Kinematics, centre of gravity and gravity torques at ``q`` in one pass.

        Args:
            q: Configuration, shape (nq,), assumed valid (see :meth:`check_configuration`).
        """
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)  # also runs forward kinematics
        pin.updateFramePlacements(model, data)
        com = pin.centerOfMass(model, data, q, False).copy()
        gravity = pin.computeGeneralizedGravity(model, data, q)[self.arm_v_idx].copy()
        feet = self.foot_points(data)
        rotations = np.stack([data.oMf[f.frame_id].rotation for f in self.feet])
        oMe = data.oMf[self.ee_frame_id]
        J_frame = pin.getFrameJacobian(
            model, data, self.ee_frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )[:, self.arm_v_idx]
        r = oMe.rotation @ self.ee_offset  # frame origin -> EE point, world axes
        J = J_frame.copy()
        J[:3] -= np.cross(r, J_frame[3:].T).T  # v_point = v_origin + omega x r
        return RobotState(
            q=_readonly(np.array(q, dtype=float)),
            foot_points=_readonly(feet),
            mass=self.mass,
            com=_readonly(com),
            ee_point=_readonly(oMe.translation + r),
            ee_rotation=_readonly(oMe.rotation.copy()),
            ee_jacobian=_readonly(J),
            gravity_torques=_readonly(gravity),
            foot_rotations=_readonly(rotations),
        )


class ArmTerms(NamedTuple):
    """The per-tick subset of :class:`RobotState` the arm limiter needs; world axes.

    A NamedTuple because it is built every tick (cheaper than a frozen dataclass).

    Attributes:
        ee_point: End-effector point (3,) [m].
        com: Whole-robot centre of gravity (3,) [m].
        ee_jacobian: End-effector point Jacobian, arm columns (6, n_arm).
        gravity_torques: g(q) for the arm joints (n_arm,) [N m].
        ee_rotation: Orientation of the end-effector point's frame (3, 3), world from frame
            [-] (it turns with the end-effector frame).
    """

    ee_point: np.ndarray
    com: np.ndarray
    ee_jacobian: np.ndarray
    gravity_torques: np.ndarray
    ee_rotation: np.ndarray


def _reduced_model(model: pin.Model, config: RobotConfig, name: str) -> pin.Model:
    """The model with a free-flyer checked, the locked joints removed and our gravity."""
    if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
        raise RobotDescriptionError(
            f"{name}: the first joint must be a free-flyer (floating base); "
            f"got {model.joints[1].shortname() if model.njoints > 1 else 'none'}"
        )
    joint_names = [str(n) for n in model.names]
    for j in config.locked_joints:
        if j not in joint_names:
            raise InvalidJoint("locked_joints", j, f"a joint of the model: {joint_names[1:]}")
    if config.locked_joints:
        q_ref = pin.neutral(model)
        for j, v in config.locked_joints.items():
            jm = model.joints[model.getJointId(j)]
            if jm.nq != 1:
                raise InvalidJoint("locked_joints", j, "a 1-DOF joint")
            q_ref[jm.idx_q] = v
        ids = [model.getJointId(j) for j in config.locked_joints]
        model = pin.buildReducedModel(model, ids, q_ref)
    model.gravity.linear = GRAVITY.copy()
    return model


def _frame_id(model: pin.Model, where: str, name: str, frame_type: str | None) -> int:
    """The one frame called ``name`` (of ``frame_type`` when given); every lookup comes here.

    Args:
        model: The model whose frames are searched.
        where: The configuration entry, e.g. ``"end_effector"``; errors name ``<where>.frame``
            or ``<where>.frame_type``.
        name: The frame name from the configuration.
        frame_type: One of :data:`~steadyarm.robot.config.FRAME_TYPES`, or None.

    Raises:
        InvalidFrame: No frame has the name (the message lists the frames), or several do and
            ``frame_type`` does not single one out (the message lists them with their types).
    """
    matches = [i for i, f in enumerate(model.frames) if f.name == name]
    if not matches:
        frames = [f.name for f in model.frames]
        raise InvalidFrame(f"{where}.frame", name, f"a frame of the model: {frames}")
    typed = [i for i in matches if frame_type is None or _type_name(model, i) == frame_type]
    if len(typed) == 1:
        return typed[0]
    found = ", ".join(
        f"{_type_name(model, i)} (frame {i}, on joint {model.names[model.frames[i].parentJoint]!r})"
        for i in matches
    )
    types = " or ".join(sorted({_type_name(model, i) for i in matches}))
    if frame_type is None:
        raise InvalidFrame(
            f"{where}.frame",
            name,
            f"a name that picks one frame; {len(matches)} frames match: {found}; "
            f"choose one with {where}.frame_type: {types}",
        )
    raise InvalidFrame(
        f"{where}.frame_type", frame_type, f"the type of one frame named {name!r}: {found}"
    )


def _type_name(model: pin.Model, frame_id: int) -> str:
    """``"body"``, ``"fixed_joint"``, ...: the frame's Pinocchio type as the YAML writes it."""
    return str(model.frames[frame_id].type.name).lower()


def _add_point_frame(model: pin.Model, frame_id: int, offset: np.ndarray) -> int:
    """A frame at the end-effector point itself: its Jacobian is the point's, no offset per tick."""
    ee = model.frames[frame_id]
    frame = pin.Frame(
        EE_POINT_FRAME,
        ee.parentJoint,
        frame_id,
        ee.placement * pin.SE3(np.eye(3), offset.copy()),
        pin.FrameType.OP_FRAME,
    )
    return int(model.addFrame(frame))


def _arm_indices(model: pin.Model, arm_joints: Sequence[str]) -> tuple[list[int], list[int]]:
    """Velocity and configuration indices of the arm joints, each checked to be 1-DOF."""
    joint_names = [str(n) for n in model.names]
    idx_v, idx_q = [], []
    for j in arm_joints:
        if j not in joint_names:
            raise InvalidJoint("arm_joints", j, f"a joint of the model: {joint_names[1:]}")
        jm = model.joints[model.getJointId(j)]
        if jm.nv != 1:
            raise InvalidJoint("arm_joints", j, "a 1-DOF joint")
        idx_v.append(jm.idx_v)
        idx_q.append(jm.idx_q)
    return idx_v, idx_q


def _chain(model: pin.Model, joint_id: int) -> list[int]:
    """The joints from ``joint_id`` up to the base, the free-flyer (joint 1) excluded."""
    ids = []
    while joint_id > 1:
        ids.append(joint_id)
        joint_id = model.parents[joint_id]
    return ids


def _check_chains(
    model: pin.Model, feet: Sequence[Foot], arm_joints: Sequence[str], ee_frame_id: int
) -> None:
    """No arm joint moves a foot: the legs and the arm are separate chains from the base.

    An arm joint on the chain from the base to a foot is either a leg joint listed in
    ``arm_joints`` (it is not on the end effector's chain) or the sign of a foot on the arm
    (it is): the message says which.

    Raises:
        InvalidJoint: ``arm_joints`` holds a leg joint.
        InvalidFrame: A foot's frame is moved by the arm's joints.
    """
    arm_ids = {model.getJointId(j) for j in arm_joints}
    ee_chain = set(_chain(model, model.frames[ee_frame_id].parentJoint))
    for i, foot in enumerate(feet):
        movers = [j for j in _chain(model, model.frames[foot.frame_id].parentJoint) if j in arm_ids]
        if not movers:
            continue
        names = [str(model.names[j]) for j in reversed(movers)]  # from the base outwards
        if all(j in ee_chain for j in movers):
            raise InvalidFrame(
                f"feet[{i}].frame",
                foot.name,
                f"a frame the arm does not move; it is on the arm's chain, after arm joints "
                f"{names}",
            )
        leg = next(str(model.names[j]) for j in reversed(movers) if j not in ee_chain)
        raise InvalidJoint(
            "arm_joints",
            leg,
            f"arm joints only; {leg!r} is a leg joint, on the chain from the base to "
            f"feet[{i}] ({foot.name!r})",
        )


def _torque_limits(model: pin.Model, config: RobotConfig, arm_v_idx: np.ndarray) -> np.ndarray:
    """The configured torque limits [N m], else the description's effort limits."""
    if config.torque_limits is not None:
        return np.array([config.torque_limits[j] for j in config.arm_joints], dtype=float)
    limits = np.array(model.effortLimit)[arm_v_idx].astype(float)
    bad = [j for j, x in zip(config.arm_joints, limits, strict=True) if not 0 < x < np.inf]
    if bad:
        raise ConfigError("torque_limits", None, f"limits for {bad}: the description gives none")
    return limits


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def build_model(description: str | Path) -> pin.Model:
    """Parse a URDF or MJCF file into a floating-base Pinocchio model.

    Raises:
        RobotDescriptionError: The file does not exist or Pinocchio cannot parse it.
    """
    path = Path(description)
    if not path.is_file():
        raise RobotDescriptionError(f"description {str(path)!r}: no such file")
    suffix = path.suffix.lower()
    try:
        if suffix == ".urdf":
            return pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
        if suffix in (".xml", ".mjcf"):
            model = pin.buildModelFromMJCF(str(path))
            if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
                model = pin.buildModelFromMJCF(str(path), pin.JointModelFreeFlyer())
            return model
    except (RuntimeError, ValueError) as e:
        raise RobotDescriptionError(f"description {str(path)!r}: {e}") from e
    raise RobotDescriptionError(
        f"description {str(path)!r}: expected a .urdf, .xml or .mjcf file, got {suffix!r}"
    )
