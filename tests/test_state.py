"""State from named joints and a stated base: checked against MuJoCo's own kinematics."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from steadyarm import ConfigError, load_robot
from steadyarm.robot import Robot, RobotConfig
from steadyarm.robot.builtin import builtin_paths
from steadyarm.state import configuration, velocity

ROBOT = load_robot("spot-arm")
MJ_MODEL = mujoco.MjModel.from_xml_path(str(builtin_paths("spot-arm")[0]))  # the user's model
JOINTS = [str(ROBOT.model.names[i]) for i in range(2, ROBOT.model.njoints)]
BODIES = ("body", "fl_lleg", "fr_lleg", "hl_lleg", "hr_lleg", "arm_link_wr1")  # base, feet, hand
ORIENTATIONS = {  # axis, angle [rad] of the base in the world
    "level": ((0.0, 0.0, 1.0), 0.0),
    "upside down": ((1.0, 0.0, 0.0), math.pi),
    "roll +90": ((1.0, 0.0, 0.0), math.pi / 2),
    "roll -90": ((1.0, 0.0, 0.0), -math.pi / 2),
    "pitch +90": ((0.0, 1.0, 0.0), math.pi / 2),
    "yaw 90, tilted": ((0.3, -0.2, 1.0), 1.9),
}


def _moving_data(axis: tuple[float, ...], angle: float, seed: int) -> mujoco.MjData:
    """MuJoCo data with the base turned by ``angle`` about ``axis``, random joints and qvel."""
    rng = np.random.default_rng(seed)
    d = mujoco.MjData(MJ_MODEL)
    d.qpos[:3] = (0.2, -0.1, 0.6)
    mujoco.mju_axisAngle2Quat(d.qpos[3:7], np.array(axis) / np.linalg.norm(axis), angle)
    d.qpos[7:] = rng.uniform(-1.0, 1.0, MJ_MODEL.nq - 7)
    d.qvel[:] = rng.normal(size=MJ_MODEL.nv)
    mujoco.mj_forward(MJ_MODEL, d)
    return d


def _joint_values(d: mujoco.MjData) -> tuple[dict[str, float], dict[str, float]]:
    """Joint positions and velocities by name, as a robot's driver would report them."""
    pos = {n: float(d.qpos[MJ_MODEL.joint(n).qposadr[0]]) for n in JOINTS}
    vel = {n: float(d.qvel[MJ_MODEL.joint(n).dofadr[0]]) for n in JOINTS}
    return pos, vel


def _base_twist(d: mujoco.MjData, local: bool) -> tuple[np.ndarray, np.ndarray]:
    """Linear and angular velocity of the base frame's origin, world (or base) axes."""
    v6 = np.zeros(6)  # [angular; linear]
    root = MJ_MODEL.body("body").id
    mujoco.mj_objectVelocity(MJ_MODEL, d, mujoco.mjtObj.mjOBJ_XBODY, root, v6, int(local))
    return v6[3:], v6[:3]


def _assert_same_motion(robot: Robot, q: np.ndarray, dq: np.ndarray, d: mujoco.MjData) -> None:
    """Pinocchio at (q, dq) puts and moves the base, feet and hand as MuJoCo does, to 1e-9."""
    model, data = robot.model, robot.data
    pin.forwardKinematics(model, data, q, dq)
    pin.updateFramePlacements(model, data)
    v6 = np.zeros(6)
    for name in BODIES:
        b, f = MJ_MODEL.body(name).id, model.getFrameId(name, pin.FrameType.BODY)
        assert np.allclose(data.oMf[f].translation, d.xpos[b], atol=1e-9), name
        mujoco.mj_objectVelocity(MJ_MODEL, d, mujoco.mjtObj.mjOBJ_XBODY, b, v6, 0)
        v = pin.getFrameVelocity(model, data, f, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        assert np.allclose(v.linear, v6[3:], atol=1e-9), name
        assert np.allclose(v.angular, v6[:3], atol=1e-9), name
    ee = model.getFrameId("ee")
    assert np.allclose(data.oMf[ee].translation, d.site_xpos[MJ_MODEL.site("ee").id], atol=1e-9)


@pytest.mark.parametrize("case", ORIENTATIONS)
def test_matrix_and_world_twist_give_mujocos_motion(case: str) -> None:
    """Rotation matrix and world twist from MuJoCo: the same foot and hand poses and velocities."""
    d = _moving_data(*ORIENTATIONS[case], seed=len(case))
    pos, vel = _joint_values(d)
    root = MJ_MODEL.body("body").id
    q = configuration(ROBOT, d.xpos[root], d.xmat[root].reshape(3, 3), pos)
    linear, angular = _base_twist(d, local=False)
    dq = velocity(ROBOT, q, linear, angular, vel, frame="world")
    _assert_same_motion(ROBOT, q, dq, d)


@pytest.mark.parametrize("case", ORIENTATIONS)
def test_wxyz_quaternion_and_base_twist_give_mujocos_motion(case: str) -> None:
    """MuJoCo's quaternion stated as wxyz and the base-frame twist: the same motion."""
    d = _moving_data(*ORIENTATIONS[case], seed=100 + len(case))
    pos, vel = _joint_values(d)
    q = configuration(ROBOT, d.qpos[:3], d.qpos[3:7], pos, quaternion_order="wxyz")
    linear, angular = _base_twist(d, local=True)
    dq = velocity(ROBOT, q, linear, angular, vel, frame="base")
    _assert_same_motion(ROBOT, q, dq, d)
    xyzw = d.qpos[[4, 5, 6, 3]]
    assert np.array_equal(configuration(ROBOT, d.qpos[:3], xyzw, pos, quaternion_order="xyzw"), q)


def test_a_swapped_quaternion_is_another_pose() -> None:
    """MuJoCo's (w, x, y, z) read as (x, y, z, w) is a valid quaternion and a wrong pose."""
    d = _moving_data((1.0, 0.0, 0.0), 0.0, seed=7)  # level: wxyz (1, 0, 0, 0)
    pos, _ = _joint_values(d)
    q = configuration(ROBOT, d.qpos[:3], d.qpos[3:7], pos, quaternion_order="xyzw")
    foot = ROBOT.evaluate(q).foot_points[0]
    assert foot[2] > d.qpos[2]  # upside down: the foot above the base
    with pytest.raises(ConfigError) as e:
        configuration(ROBOT, d.qpos[:3], d.qpos[3:7], pos)
    assert e.value.field == "quaternion_order"


def test_missing_and_unknown_joints_are_listed() -> None:
    """Every joint is required by name; missing and unknown names are listed together."""
    d = _moving_data((0.0, 0.0, 1.0), 0.0, seed=3)
    pos, _ = _joint_values(d)
    del pos["arm_wr1"], pos["hl_kn"]
    pos["wrist_roll"] = 0.0
    with pytest.raises(ConfigError) as e:
        configuration(ROBOT, d.qpos[:3], np.eye(3), pos)
    assert e.value.field == "joint_positions"
    assert e.value.value == {"missing": ["hl_kn", "arm_wr1"], "unknown": ["wrist_roll"]}
    assert "arm_f1x" in str(e.value)  # the valid names are listed, the gripper among them


def test_locked_joints_may_be_given_and_are_ignored() -> None:
    """A locked gripper's reading is accepted; the model keeps its locked value."""
    config = RobotConfig.from_yaml(builtin_paths("spot-arm")[1])
    robot = load_robot("spot-arm", dataclasses.replace(config, locked_joints={"arm_f1x": -0.5}))
    pos = dict.fromkeys(JOINTS, 0.1)
    q = configuration(robot, np.zeros(3), np.eye(3), pos)
    assert q.shape == (robot.model.nq,) == (ROBOT.model.nq - 1,)
    dq = velocity(robot, q, np.zeros(3), np.zeros(3), dict.fromkeys(JOINTS, 0.2), frame="base")
    assert dq.shape == (robot.model.nv,) and np.all(dq[6:] == 0.2)


@pytest.mark.parametrize(
    ("orientation", "order"),
    [
        (2.0 * np.eye(3), None),  # not orthonormal
        (np.diag([1.0, 1.0, -1.0]), None),  # a reflection
        (np.eye(3), "wxyz"),  # an order with a matrix
        (np.array([1.0, 0.0, 0.0, 0.1]), "wxyz"),  # not unit
        (np.array([1.0, 0.0, 0.0, 0.0]), "zyxw"),
        (np.array([1.0, 0.0, np.nan, 0.0]), "wxyz"),
        (np.zeros(3), None),
        ("level", None),
    ],
)
def test_bad_orientations_are_refused(orientation: np.ndarray, order: Any) -> None:
    """Only a rotation matrix, or a unit quaternion with a known order, is a base orientation."""
    pos = dict.fromkeys(JOINTS, 0.0)
    with pytest.raises(ConfigError) as e:
        configuration(ROBOT, np.zeros(3), orientation, pos, quaternion_order=order)
    assert e.value.field in ("base_orientation", "quaternion_order")


def test_bad_values_name_the_field() -> None:
    """A non-finite joint value names the joint; a frame must be stated and known."""
    pos = dict.fromkeys(JOINTS, 0.0)
    pos["fl_kn"] = math.nan
    with pytest.raises(ConfigError) as e:
        configuration(ROBOT, np.zeros(3), np.eye(3), pos)
    assert e.value.field == "joint_positions.fl_kn"
    q, vel = ROBOT.pose(), dict.fromkeys(JOINTS, 0.0)
    with pytest.raises(ConfigError) as e:
        velocity(ROBOT, q, np.zeros(3), np.zeros(3), vel, frame="body")  # type: ignore[arg-type]
    assert e.value.field == "frame"
    with pytest.raises(ConfigError) as e:
        velocity(ROBOT, q, np.zeros(2), np.zeros(3), vel, frame="world")
    assert e.value.field == "base_linear_velocity"
    with pytest.raises(ConfigError) as e:
        velocity(ROBOT, q, np.zeros(3), ["a", 0, 0], vel, frame="world")
    assert e.value.field == "base_angular_velocity"
    vel["arm_sh0"] = "fast"  # type: ignore[assignment]
    with pytest.raises(ConfigError) as e:
        velocity(ROBOT, q, np.zeros(3), np.zeros(3), vel, frame="world")
    assert e.value.field == "joint_velocities.arm_sh0"


CONTINUOUS_URDF = """<robot name="wheeled">
  <link name="base"><inertial><mass value="10"/><inertia ixx="0.1" iyy="0.1" izz="0.1"
    ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="wheel"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01"
    ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="arm"><inertial><origin xyz="0.2 0 0"/><mass value="1"/><inertia ixx="0.01"
    iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="wheel_spin" type="continuous"><parent link="base"/><child link="wheel"/>
    <origin xyz="0 0.2 0"/><axis xyz="0 1 0"/></joint>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0.2 0 0.1"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="50"
    velocity="1"/></joint>
</robot>"""


def test_continuous_joint_is_cos_sin(tmp_path: Path) -> None:
    """An unbounded revolute joint (nq 2) gets (cos, sin), as Pinocchio integrates the angle."""
    urdf = tmp_path / "wheeled.urdf"
    urdf.write_text(CONTINUOUS_URDF)
    config = tmp_path / "wheeled.yaml"
    config.write_text(
        "feet: [{frame: base, offset: [1, 1, -0.3]}, {frame: base, offset: [1, -1, -0.3]},\n"
        "       {frame: base, offset: [-1, 0, -0.3]}]\n"
        "arm_joints: [shoulder]\n"
        "end_effector: {frame: arm, offset: [0.4, 0, 0]}\n"
    )
    robot = load_robot(urdf, config)
    wheel = robot.model.joints[robot.model.getJointId("wheel_spin")]
    assert wheel.nq == 2
    q = configuration(robot, np.zeros(3), np.eye(3), {"wheel_spin": 2.5, "shoulder": -0.4})
    v = np.zeros(robot.model.nv)
    v[wheel.idx_v] = 2.5
    v[robot.model.joints[robot.model.getJointId("shoulder")].idx_v] = -0.4
    assert np.allclose(q, pin.integrate(robot.model, pin.neutral(robot.model), v), atol=1e-12)
