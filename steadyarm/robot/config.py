"""Robot configuration: which frames are feet, which joints form the arm, where the end effector is.

A configuration is read from YAML (see the README for the schema) and validated here, before any
model is built, so that a wrong key or value fails with the field's name.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from steadyarm.errors import ConfigError
from steadyarm.validation import check_keys, finite_float, joint_numbers, vector, vector3
from steadyarm.yaml_file import read_yaml

TOP_LEVEL_KEYS = (
    "feet",
    "arm_joints",
    "end_effector",
    "torque_limits",
    "locked_joints",
    "poses",
    "default_pose",
    "leg_stiffness",
    "leg_joint_stiffness",
    "max_base_displacement",
    "contact_levels",
    "observer_noise",
    "anchors",
)
FOOT_KEYS = ("frame", "frame_type", "offset", "radius", "sole")
SOLE_KEYS = ("length", "width")
END_EFFECTOR_KEYS = ("frame", "frame_type", "offset")
POSE_KEYS = ("base", "joints")
FRAME_TYPES = ("body", "joint", "fixed_joint", "op_frame", "sensor")
"""Values of ``frame_type``: Pinocchio's frame types, to pick one of several frames of one name."""


@dataclass(frozen=True)
class FootConfig:
    """One foot.

    Attributes:
        frame: Frame or body name the foot is fixed to.
        offset: Foot point in that frame [m]; the centre of the sphere for a sphere foot.
        radius: Sphere radius [m]; 0 for a point foot. A sphere foot touches flat ground at its
            lowest point in the world, not at a point fixed in the leg.
        frame_type: One of :data:`FRAME_TYPES`, needed only when several frames share the name
            (a URDF link and the joint above it, say); None accepts a name that is unique.
        sole: ``(length, width)`` [m] of a flat rectangular sole, None for a point or sphere
            foot. The sole is centred at ``offset``, its length along the frame's x axis and its
            width along y; it stands flat on its ground plane (the frame's z along the ground
            normal), and its minimum normal force holds for the whole sole.
    """

    frame: str
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 0.0
    frame_type: str | None = None
    sole: tuple[float, float] | None = None


@dataclass(frozen=True)
class EndEffectorConfig:
    """The end-effector point.

    Attributes:
        frame: Frame or body name.
        offset: The point in that frame [m] where the end-effector wrench is taken.
        frame_type: As for :class:`FootConfig`.
    """

    frame: str
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    frame_type: str | None = None


@dataclass(frozen=True)
class PoseConfig:
    """A named configuration.

    Attributes:
        base: Free-flyer placement ``(x, y, z, qx, qy, qz, qw)`` [m, -]; ``None`` keeps the model's.
        joints: Joint values by name [rad or m]; joints not named keep the model's neutral value.
    """

    base: tuple[float, ...] | None = None
    joints: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class RobotConfig:
    """Everything steadyarm needs to know about a robot beyond its description file.

    Attributes:
        feet: The feet in contact with flat ground, in order.
        arm_joints: The arm's joints, in the order torques are given [-].
        end_effector: The end-effector point.
        torque_limits: Per arm joint actuator limit [N m]; ``None`` uses the description's effort
            limits.
        locked_joints: Joints fixed at a value [rad or m] (removed from the model).
        poses: Named configurations.
        default_pose: Name of the pose used when none is given.
        leg_stiffness: Explicit override: stiffness of each leg at its foot along world x, y, z
            [N/m], for the base-displacement metric (claim 2); None when unknown.
        leg_joint_stiffness: Stiffness of the leg joints (their position gains), one number for
            all or one per leg joint name [N m/rad]; the stance compliance is derived from it
            (:mod:`steadyarm.stabilizer.stance_compliance`). None when unknown.
        max_base_displacement: Claim 2's metric for this robot: largest base translation [m]
            and rotation [rad] an external wrench may cause; None for none.
        contact_levels: Contact detector levels of some arm joints by name [N m], replacing
            the derived ones (:mod:`steadyarm.limiter.observers.contact_levels`); empty for none.
        observer_noise: Largest external-torque estimate the observer gives in free motion,
            one number for every arm joint or one per arm joint name [N m]; no derived contact
            level is below 3 times it. None when unknown (no floor).

    The YAML key ``anchors`` is read and ignored: it holds YAML anchors for merge keys
    (``<<: *legs``) elsewhere in the file.
    """

    feet: tuple[FootConfig, ...]
    arm_joints: tuple[str, ...]
    end_effector: EndEffectorConfig
    torque_limits: Mapping[str, float] | None = None
    locked_joints: Mapping[str, float] = field(default_factory=dict)
    poses: Mapping[str, PoseConfig] = field(default_factory=dict)
    default_pose: str | None = None
    leg_stiffness: tuple[float, float, float] | None = None
    leg_joint_stiffness: float | Mapping[str, float] | str | None = None
    max_base_displacement: tuple[float, float] | None = None
    contact_levels: Mapping[str, float] = field(default_factory=dict)
    observer_noise: float | Mapping[str, float] | None = None

    @classmethod
    def from_yaml(cls, path: str | Path) -> RobotConfig:
        """Read and validate a YAML configuration file.

        Raises:
            ConfigError: The file is missing or not YAML, or a key or value is wrong.
        """
        if not isinstance(path, str | Path):
            raise ConfigError("config", path, "a YAML file path or a RobotConfig")
        data = read_yaml(path, "config")
        return cls.from_dict(data)

    @classmethod
    def from_dict(cls, data: Any) -> RobotConfig:
        """Validate a configuration given as a mapping (the parsed YAML).

        Raises:
            ConfigError: A key or value is wrong; the message names it.
        """
        if not isinstance(data, Mapping):
            raise ConfigError("config", data, "a mapping with keys " + ", ".join(TOP_LEVEL_KEYS))
        check_keys("config", data, TOP_LEVEL_KEYS, required=("feet", "arm_joints", "end_effector"))
        feet_raw = data["feet"]
        if not isinstance(feet_raw, Sequence) or isinstance(feet_raw, str) or len(feet_raw) < 1:
            raise ConfigError("feet", feet_raw, "a non-empty list of feet")
        feet = tuple(_foot(f"feet[{i}]", f) for i, f in enumerate(feet_raw))
        arm = data["arm_joints"]
        if (
            not isinstance(arm, Sequence)
            or isinstance(arm, str)
            or not arm
            or not all(isinstance(j, str) for j in arm)
        ):
            raise ConfigError("arm_joints", arm, "a non-empty list of joint names")
        if len(set(arm)) != len(arm):
            raise ConfigError("arm_joints", arm, "each joint once")
        ee = _end_effector(data["end_effector"])
        limits_raw = data.get("torque_limits")
        limits: dict[str, float] | None = None
        if limits_raw is not None:
            limits = joint_numbers("torque_limits", limits_raw, positive=True)
            unknown = sorted(set(limits) - set(arm))
            if unknown:
                raise ConfigError("torque_limits", unknown, f"names from arm_joints {list(arm)}")
            missing = [j for j in arm if j not in limits]
            if missing:
                raise ConfigError("torque_limits", limits_raw, f"a limit for every arm joint {arm}")
        locked = joint_numbers("locked_joints", data.get("locked_joints") or {})
        clash = sorted(set(locked) & set(arm))
        if clash:
            raise ConfigError("locked_joints", clash, "joints that are not arm_joints")
        poses_raw = data.get("poses") or {}
        if not isinstance(poses_raw, Mapping):
            raise ConfigError("poses", poses_raw, "a mapping from pose name to {base, joints}")
        poses = {str(k): _pose(f"poses.{k}", v) for k, v in poses_raw.items()}
        default_pose = data.get("default_pose")
        if default_pose is not None and not isinstance(default_pose, str):
            raise ConfigError("default_pose", default_pose, f"a pose name, one of {sorted(poses)}")
        if default_pose is not None and default_pose not in poses:
            raise ConfigError("default_pose", default_pose, f"one of poses {sorted(poses)}")
        stiffness_raw = data.get("leg_stiffness")
        stiffness = (
            None
            if stiffness_raw is None
            else vector3("leg_stiffness", stiffness_raw, positive=True)
        )
        joint_raw = data.get("leg_joint_stiffness")
        joints = None if joint_raw is None else joint_stiffness(joint_raw)
        displacement_raw = data.get("max_base_displacement")
        displacement = (
            None
            if displacement_raw is None
            else vector("max_base_displacement", displacement_raw, 2, positive=True)
        )
        contact_levels, observer_noise = _contact_keys(data, tuple(arm))
        return cls(
            contact_levels=contact_levels,
            observer_noise=observer_noise,
            leg_stiffness=stiffness,
            leg_joint_stiffness=joints,
            max_base_displacement=displacement,  # type: ignore[arg-type]
            feet=feet,
            arm_joints=tuple(arm),
            end_effector=ee,
            torque_limits=limits,
            locked_joints=locked,
            poses=poses,
            default_pose=default_pose,
        )


ACTUATORS = "actuators"
"""``leg_joint_stiffness`` value that reads the gains of the description's position actuators."""


def joint_stiffness(
    value: Any, where: str = "leg_joint_stiffness"
) -> float | Mapping[str, float] | str:
    """A leg joint stiffness [N m/rad]: a number > 0, a mapping name -> number, or ``"actuators"``.

    ``"actuators"`` reads the position gains of the description's own actuators (an MJCF's).
    The names are checked against the robot's leg joints when a model is built.

    Raises:
        ConfigError: Not a positive finite number, or a mapping with a non-string key or a bad
            value (the message names ``where.joint``).
    """
    if value == ACTUATORS:
        return ACTUATORS
    if isinstance(value, Mapping):
        if not value:
            raise ConfigError(where, value, "a number or a non-empty mapping joint -> [N m/rad]")
        return MappingProxyType(joint_numbers(where, value, positive=True, what="leg joint"))
    return finite_float(where, value, positive=True)


def _contact_keys(
    data: Mapping[str, Any], arm: tuple[str, ...]
) -> tuple[Mapping[str, float], float | Mapping[str, float] | None]:
    """``contact_levels`` ({arm joint: N m > 0}) and ``observer_noise`` (N m >= 0, or per joint).

    Raises:
        ConfigError: A name that is not an arm joint, or a bad number (the field is named).
    """
    levels: dict[str, float] = {}
    raw = data.get("contact_levels")
    if raw is not None:
        levels = joint_numbers("contact_levels", raw, positive=True)
        unknown = sorted(set(levels) - set(arm))
        if unknown:
            raise ConfigError("contact_levels", unknown, f"names from arm_joints {list(arm)}")
    raw = data.get("observer_noise")
    noise: float | Mapping[str, float] | None = None
    if isinstance(raw, Mapping):
        per_joint = joint_numbers("observer_noise", raw)
        unknown = sorted(set(per_joint) - set(arm))
        if unknown:
            raise ConfigError("observer_noise", unknown, f"names from arm_joints {list(arm)}")
        for k, v in per_joint.items():
            finite_float(f"observer_noise.{k}", v, nonneg=True)
        noise = MappingProxyType(per_joint)
    elif raw is not None:
        noise = finite_float("observer_noise", raw, nonneg=True)
    return MappingProxyType(levels), noise


def _foot(where: str, raw: Any) -> FootConfig:
    if isinstance(raw, str):
        return FootConfig(frame=raw)
    frame, frame_type, offset = _frame_point(where, raw, FOOT_KEYS)
    radius = finite_float(f"{where}.radius", raw.get("radius", 0.0), nonneg=True)
    sole = None if raw.get("sole") is None else _sole(f"{where}.sole", raw["sole"])
    if sole is not None and radius > 0.0:
        raise ConfigError(f"{where}.radius", radius, "0 for a sole foot (a sole is flat)")
    return FootConfig(frame=frame, offset=offset, radius=radius, frame_type=frame_type, sole=sole)


def _sole(where: str, raw: Any) -> tuple[float, float]:
    """``{length, width}`` [m], both > 0."""
    if not isinstance(raw, Mapping):
        raise ConfigError(where, raw, "a mapping {length: [m], width: [m]}")
    check_keys(where, raw, SOLE_KEYS, required=SOLE_KEYS)
    length = finite_float(f"{where}.length", raw["length"], positive=True)
    width = finite_float(f"{where}.width", raw["width"], positive=True)
    return length, width


def _end_effector(raw: Any) -> EndEffectorConfig:
    if isinstance(raw, str):
        return EndEffectorConfig(frame=raw)
    frame, frame_type, offset = _frame_point("end_effector", raw, END_EFFECTOR_KEYS)
    return EndEffectorConfig(frame=frame, offset=offset, frame_type=frame_type)


def _frame_point(
    where: str, raw: Any, keys: Sequence[str]
) -> tuple[str, str | None, tuple[float, float, float]]:
    """Frame name, frame type and offset [m] of a foot or end-effector mapping."""
    if not isinstance(raw, Mapping):
        raise ConfigError(where, raw, f"a frame name or a mapping with keys {', '.join(keys)}")
    check_keys(where, raw, keys, required=("frame",))
    if not isinstance(raw["frame"], str):
        raise ConfigError(f"{where}.frame", raw["frame"], "a frame or body name")
    frame_type = raw.get("frame_type")
    if frame_type is not None and frame_type not in FRAME_TYPES:
        raise ConfigError(f"{where}.frame_type", frame_type, f"one of {', '.join(FRAME_TYPES)}")
    offset = vector3(f"{where}.offset", raw.get("offset", [0.0, 0.0, 0.0]))
    return raw["frame"], frame_type, offset


def _pose(where: str, raw: Any) -> PoseConfig:
    if not isinstance(raw, Mapping):
        raise ConfigError(where, raw, "a mapping with keys base, joints")
    check_keys(where, raw, POSE_KEYS)
    base_raw = raw.get("base")
    base: tuple[float, ...] | None = None
    if base_raw is not None:
        if not isinstance(base_raw, Sequence) or isinstance(base_raw, str) or len(base_raw) != 7:
            raise ConfigError(f"{where}.base", base_raw, "7 numbers x y z qx qy qz qw")
        base = tuple(finite_float(f"{where}.base[{i}]", v) for i, v in enumerate(base_raw))
        norm = math.sqrt(sum(v * v for v in base[3:]))
        if abs(norm - 1.0) > 1e-3:
            raise ConfigError(f"{where}.base", base_raw, "a unit quaternion in the last 4 numbers")
    joints = joint_numbers(f"{where}.joints", raw.get("joints") or {})
    return PoseConfig(base=base, joints=joints)
