r"""The state ``q``, ``dq`` in Pinocchio's conventions, from named joints and a stated base.

:meth:`~steadyarm.ArmController.base_tick` and :meth:`~steadyarm.ArmController.arm_tick` take the
robot's state as Pinocchio has it for the loaded model:

* ``q`` (nq,): base position (3) [m], world axes; base orientation as a unit quaternion in the
  order (x, y, z, w); then each joint's position in model order [rad or m];
* ``dq`` (nv,): linear velocity of the base frame's origin (3) [m/s] and angular velocity of the
  base (3) [rad/s], both in **base** axes; then each joint's velocity [rad/s or m/s].

A robot's driver or a simulator reports them otherwise (MuJoCo's free joint: quaternion
(w, x, y, z), linear velocity in world axes; a state estimator: a rotation matrix and a world
twist), and a wrong order gives a plausible-looking but wrong state. :func:`configuration`
and :func:`velocity` build ``q`` and ``dq`` from values whose conventions are stated in the
call: the orientation as a rotation matrix or a quaternion with its order named, the twist
with its frame named, the joints by name. For a MuJoCo model of the same description
:class:`~steadyarm.sim.mujoco_state.MujocoState` reads ``qpos``/``qvel`` directly.

Every call checks the names and values: 30 to 60 us on spot-arm (``configuration`` from a
rotation matrix is the slower), against about 12 us for ``MujocoState.q`` and ``dq`` together.

The base is the free-flyer's body (the description's root link); its "origin" is that body's
frame origin, not its centre of mass nor an IMU's position:
:math:`v_{base} = R^T \dot p` with :math:`p` the origin in the world and :math:`R` the base
orientation.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import pinocchio as pin

from steadyarm.errors import ConfigError
from steadyarm.robot import Robot
from steadyarm.validation import choice, finite_float, mapping

QuaternionOrder = Literal["xyzw", "wxyz"]
"""``"xyzw"``: Pinocchio, ROS messages, Eigen's ``coeffs()``, SciPy ``as_quat()``;
``"wxyz"``: MuJoCo, Eigen's four-scalar constructor, Drake, Isaac."""
Frame = Literal["world", "base"]
"""The axes a base velocity is given in."""

UNIT_TOLERANCE = 1e-6
"""How far from orthonormal a rotation matrix, or from unit norm a quaternion, may be [-]."""


@dataclass(frozen=True)
class _Layout:
    """Where the joints after the free-flyer sit in ``q`` and ``dq``, read once per robot."""

    names: tuple[str, ...]  # model order
    idx_q: np.ndarray  # first q index of each joint
    idx_v: np.ndarray  # v index of each joint
    unbounded: np.ndarray  # revolute without limits: q holds (cos, sin), nq 2, nv 1
    neutral: np.ndarray  # pin.neutral(model)


def configuration(
    robot: Robot,
    base_position: Any,
    base_orientation: Any,
    joint_positions: Mapping[str, float],
    *,
    quaternion_order: QuaternionOrder | None = None,
) -> np.ndarray:
    """Pinocchio configuration ``q`` of ``robot`` from the base pose and named joint positions.

    Args:
        robot: The robot; ``q`` follows its Pinocchio model (``robot.model``).
        base_position: Origin of the base frame in the world, shape (3,) [m].
        base_orientation: Orientation of the base in the world: a rotation matrix, shape (3, 3)
            (columns: the base's axes in world coordinates) [-], or a unit quaternion, shape (4,),
            with ``quaternion_order`` given.
        joint_positions: Position of every joint of the model by name [rad, m for a prismatic
            joint]. Every joint of ``robot.model`` is required (arm, legs, gripper); the
            configuration's locked joints may be given too and are ignored (the model holds
            them at their locked values).
        quaternion_order: ``"xyzw"`` or ``"wxyz"``, required with a quaternion (no default: a
            swapped order is still a unit quaternion, so it cannot be detected); None with a
            rotation matrix.

    Returns:
        ``q``, shape (nq,): position, quaternion (x, y, z, w), joints in model order.

    Raises:
        ConfigError: A joint is missing or unknown (both listed), a value is not finite, the
            matrix is not a rotation, the quaternion not unit, or its order not stated.
    """
    layout = _layout(robot)
    x = _joint_values(robot, layout, "joint_positions", joint_positions)
    q = layout.neutral.copy()
    q[:3] = _vector("base_position", base_position, 3)
    q[3:7] = _quaternion_xyzw(base_orientation, quaternion_order)
    u = layout.unbounded
    q[layout.idx_q[~u]] = x[~u]
    q[layout.idx_q[u]], q[layout.idx_q[u] + 1] = np.cos(x[u]), np.sin(x[u])
    return q


def velocity(
    robot: Robot,
    q: np.ndarray,
    base_linear_velocity: Any,
    base_angular_velocity: Any,
    joint_velocities: Mapping[str, float],
    *,
    frame: Frame,
) -> np.ndarray:
    """Pinocchio velocity ``dq`` of ``robot`` from the base twist and named joint velocities.

    Args:
        robot: The robot; ``dq`` follows its Pinocchio model.
        q: The configuration at the same instant (Pinocchio order, e.g. from
            :func:`configuration`); its base orientation turns world axes into base axes.
        base_linear_velocity: Velocity of the base frame's origin, shape (3,) [m/s], in the axes
            of ``frame``.
        base_angular_velocity: Angular velocity of the base, shape (3,) [rad/s], in the axes of
            ``frame``.
        joint_velocities: Velocity of every joint of the model by name [rad/s, m/s]; the same
            names as :func:`configuration` takes.
        frame: ``"world"`` (e.g. a motion-capture or state-estimator twist) or ``"base"``
            (e.g. a body-frame odometry twist, a gyroscope's rates); no default.

    Returns:
        ``dq``, shape (nv,): base linear and angular velocity in base axes, joints in model
        order.

    Raises:
        ConfigError: ``q`` is not a configuration of ``robot``, ``frame`` is neither, a joint is
            missing or unknown, or a value is not finite.
    """
    q = robot.check_configuration(q, "q")
    choice("frame", frame, ("world", "base"))
    linear = _vector("base_linear_velocity", base_linear_velocity, 3)
    angular = _vector("base_angular_velocity", base_angular_velocity, 3)
    layout = _layout(robot)
    x = _joint_values(robot, layout, "joint_velocities", joint_velocities)
    if frame == "world":
        R = pin.XYZQUATToSE3(q[:7]).rotation  # base -> world
        linear, angular = R.T @ linear, R.T @ angular
    dq = np.zeros(robot.model.nv)
    dq[:3], dq[3:6] = linear, angular
    dq[layout.idx_v] = x
    return dq


_LAYOUTS: weakref.WeakKeyDictionary[Robot, _Layout] = weakref.WeakKeyDictionary()
"""Each robot's layout, read once (Pinocchio's joint accessors cost about 10 us a joint)."""


def _layout(robot: Robot) -> _Layout:
    """The model's joints after the free-flyer, in model order."""
    layout = _LAYOUTS.get(robot)
    if layout is None:
        model = robot.model
        names, idx_q, idx_v, unbounded = [], [], [], []
        for i in range(2, model.njoints):
            jm, name = model.joints[i], str(model.names[i])
            if jm.nv != 1 or jm.nq not in (1, 2):
                raise ConfigError(f"robot.joints.{name}", jm.shortname(), "a 1-DOF joint")
            names.append(name)
            idx_q.append(jm.idx_q)
            idx_v.append(jm.idx_v)
            unbounded.append(jm.nq == 2)
        layout = _Layout(
            tuple(names),
            np.array(idx_q),
            np.array(idx_v),
            np.array(unbounded, dtype=bool),
            pin.neutral(model),
        )
        for arr in (layout.idx_q, layout.idx_v, layout.unbounded, layout.neutral):
            arr.setflags(write=False)
        _LAYOUTS[robot] = layout
    return layout


def _joint_values(robot: Robot, layout: _Layout, where: str, values: Any) -> np.ndarray:
    """The value of each joint in model order, from a mapping that names every one of them.

    Names of the configuration's locked joints are accepted and their values ignored.
    """
    values = mapping(where, values)
    required = layout.names
    if len(values) != len(required) or not all(n in values for n in required):
        missing = [n for n in required if n not in values]
        unknown = sorted(set(values) - set(required) - set(robot.config.locked_joints))
        if missing or unknown:
            raise ConfigError(
                where,
                {"missing": missing, "unknown": unknown},
                f"a value for each joint of {robot.name}: {list(required)} (locked joints may "
                "be given and are ignored)",
            )
    try:
        x = np.array([values[n] for n in required], dtype=float)
    except (TypeError, ValueError):
        x = np.full(len(required), np.nan)
    if not np.all(np.isfinite(x)):
        for n in required:
            finite_float(f"{where}.{n}", values[n])  # raises, naming the joint
    return x


def _vector(where: str, value: Any, size: int) -> np.ndarray:
    x = _floats(value)
    if x.shape != (size,) or not np.all(np.isfinite(x)):
        raise ConfigError(where, value, f"{size} finite numbers")
    return x


def _floats(value: Any) -> np.ndarray:
    """``value`` as a float array; NaN when it is not numbers (the caller's check refuses it)."""
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return np.full(1, np.nan)


def _quaternion_xyzw(orientation: Any, order: QuaternionOrder | None) -> np.ndarray:
    """Unit quaternion (x, y, z, w) of a rotation matrix, or of a quaternion in ``order``."""
    x = _floats(orientation)
    if not np.all(np.isfinite(x)) or x.shape not in ((3, 3), (4,)):
        raise ConfigError(
            "base_orientation", orientation, "a rotation matrix (3, 3) or a quaternion (4,)"
        )
    if x.shape == (3, 3):
        if order is not None:
            raise ConfigError("quaternion_order", order, "None with a rotation matrix")
        error = np.abs(x.T @ x - np.eye(3)).max()
        if error > UNIT_TOLERANCE or np.linalg.det(x) < 0:
            raise ConfigError(
                "base_orientation", x.tolist(), "a rotation matrix (orthonormal, det +1)"
            )
        xyzw = pin.Quaternion(x).coeffs()
    else:
        if order is None:
            raise ConfigError(
                "quaternion_order", None, "'xyzw' or 'wxyz' with a quaternion (no default)"
            )
        choice("quaternion_order", order, ("xyzw", "wxyz"))
        if abs(math.sqrt(x @ x) - 1.0) > UNIT_TOLERANCE:
            raise ConfigError("base_orientation", x.tolist(), "a unit quaternion")
        xyzw = x if order == "xyzw" else x[[1, 2, 3, 0]]
    xyzw = np.asarray(xyzw, dtype=float)
    return xyzw / math.sqrt(xyzw @ xyzw)
