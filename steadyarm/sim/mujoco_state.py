"""Pinocchio's ``q``, ``dq`` of a robot read from a MuJoCo model of the same description.

MuJoCo and Pinocchio order a floating robot's state differently (see :mod:`steadyarm.state`):

* quaternion: Pinocchio (x, y, z, w), MuJoCo's free joint (w, x, y, z);
* base linear velocity: Pinocchio in base axes, MuJoCo in world axes (``v_pin = R^T v_mj``);
  the angular velocity is in base axes in both;
* joints: Pinocchio in model order, MuJoCo in its own; matched here by name.

:class:`JointMap` is the one conversion in the package (the simulation's scenes use it too);
:class:`MujocoState` builds one for a user's own ``mujoco.MjModel``, checks that the two models
move alike, and reads ``data``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin

from steadyarm.errors import ConfigError
from steadyarm.limiter.torque_transmitter import ArmState
from steadyarm.robot import Robot

_FREE = int(mujoco.mjtJoint.mjJNT_FREE)
_ONE_DOF = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
KINEMATICS_TOLERANCE = 1e-6
"""Largest position [m] and rotation-matrix entry [-] difference of a body between the two models
at the test configuration of :class:`MujocoState`."""


@dataclass(frozen=True)
class JointMap:
    """Index maps between MuJoCo ``qpos``/``qvel`` and Pinocchio ``q``/``v`` for one robot.

    Attributes:
        free_qpos_adr: First ``qpos`` index of MuJoCo's free joint [-].
        free_dof_adr: First ``qvel`` index of MuJoCo's free joint [-].
        pin_q_idx: Pinocchio ``q`` index of each 1-DOF joint, in Pinocchio order, shape (n_j,).
        pin_v_idx: Pinocchio ``v`` index of each 1-DOF joint, shape (n_j,).
        mj_qpos_idx: MuJoCo ``qpos`` index of the same joints, shape (n_j,).
        mj_dof_idx: MuJoCo ``qvel`` index of the same joints, shape (n_j,).
        names: Joint names in Pinocchio order.
        nq_pin: Size of Pinocchio's ``q`` [-].
        nv_pin: Size of Pinocchio's ``v`` [-].
        nq_mj: Size of MuJoCo's ``qpos`` [-].
        nv_mj: Size of MuJoCo's ``qvel`` [-].
    """

    free_qpos_adr: int
    free_dof_adr: int
    pin_q_idx: np.ndarray
    pin_v_idx: np.ndarray
    mj_qpos_idx: np.ndarray
    mj_dof_idx: np.ndarray
    names: tuple[str, ...]
    nq_pin: int
    nv_pin: int
    nq_mj: int
    nv_mj: int

    def to_pin_q(self, qpos: np.ndarray) -> np.ndarray:
        """Pinocchio configuration from MuJoCo's ``qpos`` (quaternion reordered)."""
        a = self.free_qpos_adr
        q = np.empty(self.nq_pin)
        q[:3] = qpos[a : a + 3]
        q[3:6] = qpos[a + 4 : a + 7]  # x, y, z
        q[6] = qpos[a + 3]  # w
        q[self.pin_q_idx] = qpos[self.mj_qpos_idx]
        return q

    def to_mj_q(self, q: np.ndarray) -> np.ndarray:
        """MuJoCo ``qpos`` from a Pinocchio configuration (quaternion reordered)."""
        a = self.free_qpos_adr
        qpos = np.zeros(self.nq_mj)
        qpos[a : a + 3] = q[:3]
        qpos[a + 3] = q[6]  # w
        qpos[a + 4 : a + 7] = q[3:6]
        qpos[self.mj_qpos_idx] = q[self.pin_q_idx]
        return qpos

    def to_pin_v(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """Pinocchio velocity from MuJoCo's state.

        The free-flyer linear velocity goes from world axes (MuJoCo) to base axes (Pinocchio):
        ``v_lin = R^T v_world`` with ``R`` the base orientation in ``qpos``.
        """
        a, d = self.free_qpos_adr, self.free_dof_adr
        R = quat_wxyz_to_matrix(qpos[a + 3 : a + 7])
        v = np.empty(self.nv_pin)
        v[:3] = R.T @ qvel[d : d + 3]
        v[3:6] = qvel[d + 3 : d + 6]  # body-frame angular velocity in both
        v[self.pin_v_idx] = qvel[self.mj_dof_idx]
        return v

    def to_mj_v(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """MuJoCo ``qvel`` from a Pinocchio state (``v_world = R v_lin``)."""
        d = self.free_dof_adr
        R = quat_wxyz_to_matrix(np.array([q[6], q[3], q[4], q[5]]))
        qvel = np.zeros(self.nv_mj)
        qvel[d : d + 3] = R @ v[:3]
        qvel[d + 3 : d + 6] = v[3:6]
        qvel[self.mj_dof_idx] = v[self.pin_v_idx]
        return qvel

    @property
    def robot_qpos_idx(self) -> np.ndarray:
        """The ``qpos`` entries of the robot: its free joint, then its joints, shape (7 + n_j,)."""
        a = self.free_qpos_adr
        return np.concatenate([np.arange(a, a + 7), self.mj_qpos_idx])

    @property
    def robot_dof_idx(self) -> np.ndarray:
        """The ``qvel`` entries of the robot: its free joint, then its joints, (6 + n_j,)."""
        d = self.free_dof_adr
        return np.concatenate([np.arange(d, d + 6), self.mj_dof_idx])


def joint_map(robot: Robot, m: mujoco.MjModel, *, exact: bool = False) -> JointMap:
    """Match the joints of ``robot`` to those of a MuJoCo model by name; the free joint by type.

    Args:
        robot: The robot (its Pinocchio model's joints after the free-flyer).
        m: A MuJoCo model holding the same robot, possibly among other bodies.
        exact: Refuse MuJoCo joints the Pinocchio model does not have (the simulation's own
            scenes); otherwise they are left out (objects in the scene, a gripper the robot's
            configuration locks).

    Returns:
        The index maps.

    Raises:
        ConfigError: A joint of ``robot`` has no MuJoCo joint of its name (both sides listed),
            is not a 1-DOF hinge or slide in both, or the robot's joints are not in one MuJoCo
            tree whose root body has a free joint.
    """
    model = robot.model
    names = tuple(str(model.names[i]) for i in range(2, model.njoints))
    mj_names = {m.joint(i).name: i for i in range(m.njnt) if m.jnt_type[i] != _FREE}
    missing = [n for n in names if n not in mj_names]
    extra = sorted(set(mj_names) - set(names)) if exact else []
    if missing or extra:
        raise ConfigError(
            "mujoco_model.joints",
            {"only in Pinocchio": missing, "only in MuJoCo": extra},
            f"a MuJoCo joint of the same name for each joint of {robot.name}; Pinocchio joints: "
            f"{list(names)}; MuJoCo joints: {sorted(mj_names)}",
        )
    pin_q, pin_v, mj_q, mj_v = [], [], [], []
    for name in names:
        jm = model.joints[model.getJointId(name)]
        i = mj_names[name]
        if jm.nq != 1 or jm.nv != 1 or int(m.jnt_type[i]) not in _ONE_DOF:
            raise ConfigError(
                f"mujoco_model.joints.{name}",
                f"Pinocchio {jm.shortname()} (nq {jm.nq}), MuJoCo type {int(m.jnt_type[i])}",
                "a 1-DOF hinge or slide in both models",
            )
        pin_q.append(jm.idx_q)
        pin_v.append(jm.idx_v)
        mj_q.append(int(m.jnt_qposadr[i]))
        mj_v.append(int(m.jnt_dofadr[i]))
    free = _free_joint(robot, m, [mj_names[n] for n in names])
    arrays = [np.array(a, dtype=int) for a in (pin_q, pin_v, mj_q, mj_v)]
    for a in arrays:
        a.setflags(write=False)
    return JointMap(
        free_qpos_adr=int(m.jnt_qposadr[free]),
        free_dof_adr=int(m.jnt_dofadr[free]),
        pin_q_idx=arrays[0],
        pin_v_idx=arrays[1],
        mj_qpos_idx=arrays[2],
        mj_dof_idx=arrays[3],
        names=names,
        nq_pin=model.nq,
        nv_pin=model.nv,
        nq_mj=m.nq,
        nv_mj=m.nv,
    )


def _free_joint(robot: Robot, m: mujoco.MjModel, joint_ids: list[int]) -> int:
    """The free joint of the MuJoCo tree that holds the robot's joints."""
    roots = sorted({int(m.body_rootid[m.jnt_bodyid[i]]) for i in joint_ids})
    free = [i for i in range(m.njnt) if m.jnt_type[i] == _FREE and m.jnt_bodyid[i] in roots]
    if len(roots) != 1 or len(free) != 1:
        raise ConfigError(
            "mujoco_model",
            f"{robot.name}'s joints under root bodies {[m.body(r).name for r in roots]}, "
            f"{len(free)} free joint(s) there",
            "the robot's joints in one tree whose root body has a free joint (a floating base)",
        )
    return free[0]


class MujocoState:
    """Read ``robot``'s Pinocchio state from a MuJoCo model of the same description.

    Built once from the user's ``mujoco.MjModel``; each call reads a ``mujoco.MjData`` of it::

        state = MujocoState(robot, mj_model)
        cmd = ctrl.arm_tick(state.q(data), state.dq(data), tau_request, tau_measured, t=data.time)

    MuJoCo joints the Pinocchio model does not have (other objects, a locked gripper) are left
    out. At construction the two models are posed alike at a test configuration and every body
    both name (Pinocchio's body frames) must agree to :data:`KINEMATICS_TOLERANCE`: a joint with
    another axis, sign or zero, or another description, is refused.

    Attributes:
        robot: The robot.
        joints: The index maps (:class:`JointMap`).
        arm_dof_idx: MuJoCo ``qvel`` index of each arm joint, ``robot.arm_joints`` order (n_arm,).
    """

    def __init__(self, robot: Robot, model: mujoco.MjModel, *, check_kinematics: bool = True):
        """Match the joints by name and, with ``check_kinematics``, compare the two models.

        Raises:
            ConfigError: A joint of ``robot`` has no MuJoCo joint of its name (both listed), the
                free joint is missing, or a body is elsewhere in the two models.
        """
        self.robot = robot
        self.joints = joint_map(robot, model)
        arm = [self.joints.names.index(n) for n in robot.arm_joints]
        self.arm_dof_idx = self.joints.mj_dof_idx[arm]
        self.arm_dof_idx.setflags(write=False)
        if check_kinematics:
            _check_kinematics(robot, model, self.joints)

    def q(self, data: mujoco.MjData) -> np.ndarray:
        """Configuration (nq,): base position [m], quaternion (x, y, z, w), joints [rad, m]."""
        self._check_data(data)
        return self.joints.to_pin_q(data.qpos)

    def dq(self, data: mujoco.MjData) -> np.ndarray:
        """Velocity (nv,): base linear [m/s] and angular [rad/s] in base axes, joints."""
        self._check_data(data)
        return self.joints.to_pin_v(data.qpos, data.qvel)

    def state(self, data: mujoco.MjData, tau_measured: np.ndarray | None = None) -> ArmState:
        """The :class:`~steadyarm.limiter.torque_transmitter.ArmState` of ``data``.

        Args:
            data: The simulation's data.
            tau_measured: Arm joint torques that acted in the last step (n_arm,) [N m]; None
                reads MuJoCo's actuator torques at the arm joints (``qfrc_actuator``, after the
                actuators' force limits: what a joint torque sensor behind the motor reads,
                without joint friction or damping).
        """
        if tau_measured is None:
            tau = data.qfrc_actuator[self.arm_dof_idx].copy()
        else:
            tau = np.array(tau_measured, dtype=float)
        return ArmState(self.q(data), self.dq(data), tau, float(data.time))

    def write(self, data: mujoco.MjData, q: np.ndarray, dq: np.ndarray | None = None) -> None:
        """Set the robot's entries of ``data.qpos`` (and ``qvel``) from a Pinocchio state.

        Other entries (other bodies, joints the Pinocchio model does not have) are kept; call
        ``mujoco.mj_forward`` afterwards.

        Args:
            data: The simulation's data.
            q: Configuration (nq,), Pinocchio order.
            dq: Velocity (nv,), Pinocchio order; None leaves ``qvel`` as it is.
        """
        self._check_data(data)
        q = self.robot.check_configuration(q)
        jm = self.joints
        idx = jm.robot_qpos_idx
        data.qpos[idx] = jm.to_mj_q(q)[idx]
        if dq is not None:
            dof = jm.robot_dof_idx
            data.qvel[dof] = jm.to_mj_v(q, np.asarray(dq, dtype=float))[dof]

    def _check_data(self, data: mujoco.MjData) -> None:
        if data.qpos.shape != (self.joints.nq_mj,) or data.qvel.shape != (self.joints.nv_mj,):
            raise ConfigError(
                "data",
                (data.qpos.shape, data.qvel.shape),
                f"the MjData of the model this state was built for (nq {self.joints.nq_mj}, "
                f"nv {self.joints.nv_mj})",
            )


def _check_kinematics(robot: Robot, m: mujoco.MjModel, joints: JointMap) -> None:
    """Every body both models name is at the same pose at a test configuration."""
    rng = np.random.default_rng(0)
    q = pin.neutral(robot.model)
    q[:3] = (0.3, -0.2, 0.5)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    q[joints.pin_q_idx] = rng.uniform(-1.0, 1.0, size=len(joints.names))
    d = mujoco.MjData(m)
    idx = joints.robot_qpos_idx
    d.qpos[idx] = joints.to_mj_q(q)[idx]
    for name, value in robot.config.locked_joints.items():
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        if j >= 0:
            d.qpos[m.jnt_qposadr[j]] = value
    mujoco.mj_kinematics(m, d)
    pin.framesForwardKinematics(robot.model, robot.data, q)
    for b in _posed_bodies(robot, m, joints):
        fid = robot.model.getFrameId(m.body(b).name, pin.FrameType.BODY)
        if fid >= robot.model.nframes:
            continue
        oMf = robot.data.oMf[fid]
        dp = float(np.abs(oMf.translation - d.xpos[b]).max())
        dR = float(np.abs(oMf.rotation - d.xmat[b].reshape(3, 3)).max())
        if max(dp, dR) > KINEMATICS_TOLERANCE:
            raise ConfigError(
                "mujoco_model",
                f"body {m.body(b).name!r} {dp:.3g} m, {dR:.3g} apart",
                f"the kinematics of {robot.name}'s Pinocchio model at a test configuration (is "
                "a joint's axis, sign or zero different, or the description another?)",
            )


def _posed_bodies(robot: Robot, m: mujoco.MjModel, joints: JointMap) -> list[int]:
    """Bodies of the robot's tree moved only by joints the test configuration sets."""
    known = set(joints.names) | set(robot.config.locked_joints)
    free_body = next(
        int(m.jnt_bodyid[j]) for j in range(m.njnt) if m.jnt_qposadr[j] == joints.free_qpos_adr
    )
    out = []
    for b in range(1, m.nbody):
        if int(m.body_rootid[b]) != free_body:
            continue
        a, path_ok = b, True
        while a != 0 and path_ok:
            for j in range(m.body_jntadr[a], m.body_jntadr[a] + m.body_jntnum[a]):
                path_ok &= int(m.jnt_type[j]) == _FREE or m.joint(j).name in known
            a = int(m.body_parentid[a])
        if path_ok:
            out.append(b)
    return out


def quat_wxyz_to_matrix(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of a quaternion in MuJoCo's (w, x, y, z) order, normalised first."""
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, np.asarray(quat, dtype=float) / np.linalg.norm(quat))
    return R.reshape(3, 3)
