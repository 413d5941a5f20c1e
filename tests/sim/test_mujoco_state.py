"""Pinocchio's state read from a user's MuJoCo model: checked against MuJoCo's own kinematics."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from steadyarm import ConfigError, load_robot
from steadyarm.robot import Robot
from steadyarm.robot.builtin import builtin_paths
from steadyarm.sim import build_scene
from steadyarm.sim.mujoco_state import MujocoState
from tests.test_state import ORIENTATIONS

SPOT = load_robot("spot-arm")
SPOT_XML = builtin_paths("spot-arm")[0]
OBJECTS_FIRST = f"""<mujoco>
  <worldbody>
    <body name="crate" pos="1 0 0.2"><freejoint/><geom type="box" size=".1 .1 .1"/></body>
    <body name="door" pos="2 0 0"><joint name="hinge"/><geom type="box" size=".1 .1 .1"/></body>
  </worldbody>
  <include file="{SPOT_XML}"/>
</mujoco>"""
"""The Spot MJCF as it is, after a free crate and a hinged door: the robot's qpos starts at 8."""


def _models() -> dict[str, tuple[Robot, mujoco.MjModel]]:
    b1 = load_robot("b1-z1")
    return {
        "spot MJCF among objects": (SPOT, mujoco.MjModel.from_xml_string(OBJECTS_FIRST)),
        "b1-z1 URDF scene": (b1, build_scene(b1).model),
    }


MODELS = _models()


def _moving(
    robot: Robot, m: mujoco.MjModel, case: str, seed: int
) -> tuple[MujocoState, mujoco.MjData]:
    """Data with the base turned as ``case`` says, random joints and random ``qvel``."""
    axis, angle = ORIENTATIONS[case]
    state = MujocoState(robot, m)
    rng = np.random.default_rng(seed)
    d = mujoco.MjData(m)
    d.qpos[:] = m.qpos0 + rng.uniform(-1.0, 1.0, m.nq)
    a = state.joints.free_qpos_adr
    d.qpos[a : a + 3] = (0.2, -0.1, 0.6)
    mujoco.mju_axisAngle2Quat(d.qpos[a + 3 : a + 7], np.array(axis) / np.linalg.norm(axis), angle)
    d.qvel[:] = rng.normal(size=m.nv)
    mujoco.mj_forward(m, d)  # normalises the other free joint's quaternion
    return state, d


def _robot_bodies(robot: Robot, m: mujoco.MjModel, state: MujocoState) -> list[tuple[int, int]]:
    """(MuJoCo body, Pinocchio body frame) of every robot body both models name."""
    root = int(m.jnt_bodyid[m.dof_jntid[state.joints.free_dof_adr]])
    out = []
    for b in range(1, m.nbody):
        f = robot.model.getFrameId(m.body(b).name, pin.FrameType.BODY)
        if int(m.body_rootid[b]) == root and f < robot.model.nframes:
            out.append((b, f))
    return out


@pytest.mark.parametrize("case", ORIENTATIONS)
@pytest.mark.parametrize("name", MODELS)
def test_q_and_dq_move_every_body_as_mujoco_does(name: str, case: str) -> None:
    """At (q(data), dq(data)) Pinocchio's bodies have MuJoCo's poses and velocities, to 1e-9."""
    robot, m = MODELS[name]
    state, d = _moving(robot, m, case, seed=len(case))
    model, data = robot.model, robot.data
    pin.forwardKinematics(model, data, state.q(d), state.dq(d))
    pin.updateFramePlacements(model, data)
    v6 = np.zeros(6)  # MuJoCo: [angular; linear] of the body frame's origin, world axes
    pairs = _robot_bodies(robot, m, state)
    assert len(pairs) >= 20  # base, legs, feet, arm, hand
    for b, f in pairs:
        assert np.allclose(data.oMf[f].translation, d.xpos[b], atol=1e-9), m.body(b).name
        assert np.allclose(data.oMf[f].rotation, d.xmat[b].reshape(3, 3), atol=1e-9)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, b, v6, 0)
        v = pin.getFrameVelocity(model, data, f, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        assert np.allclose(v.linear, v6[3:], atol=1e-9), m.body(b).name
        assert np.allclose(v.angular, v6[:3], atol=1e-9), m.body(b).name


def test_spot_hand_site_matches() -> None:
    """The end-effector site of the Spot MJCF is where Pinocchio puts the ``ee`` frame."""
    robot, m = MODELS["spot MJCF among objects"]
    state, d = _moving(robot, m, "upside down", seed=3)
    q = state.q(d)
    assert np.allclose(robot.evaluate(q).ee_point, d.site_xpos[m.site("ee").id], atol=1e-9)
    assert state.joints.free_qpos_adr == 8 and state.joints.free_dof_adr == 7


def test_write_sets_the_robot_and_keeps_the_rest() -> None:
    """write() then q(), dq() returns the state given; the crate and the door keep theirs."""
    robot, m = MODELS["spot MJCF among objects"]
    state, d = _moving(robot, m, "roll +90", seed=5)
    others_q, others_v = d.qpos[:8].copy(), d.qvel[:7].copy()
    rng = np.random.default_rng(6)
    q = robot.pose("reach")
    q[7:] += rng.uniform(-0.3, 0.3, robot.model.nq - 7)
    dq = rng.normal(size=robot.model.nv)
    state.write(d, q, dq)
    assert np.array_equal(d.qpos[:8], others_q) and np.array_equal(d.qvel[:7], others_v)
    assert np.allclose(state.q(d), q, atol=1e-15)
    assert np.allclose(state.dq(d), dq, atol=1e-14)


def _spot_spec() -> mujoco.MjSpec:
    """The Spot MJCF to edit, without its keyframe (it fixes the size of qpos)."""
    spec = mujoco.MjSpec.from_file(str(SPOT_XML))
    for key in list(spec.keys):
        spec.delete(key)
    return spec


def test_renamed_joint_lists_both_sides() -> None:
    """A Pinocchio joint with no MuJoCo joint of its name: both models' joints are listed."""
    spec = _spot_spec()
    spec.joint("arm_wr1").name = "wrist_roll"
    for a in spec.actuators:
        if a.target == "arm_wr1":
            a.target = "wrist_roll"
    with pytest.raises(ConfigError) as e:
        MujocoState(SPOT, spec.compile())
    assert e.value.field == "mujoco_model.joints"
    assert e.value.value == {"only in Pinocchio": ["arm_wr1"], "only in MuJoCo": []}
    assert "'wrist_roll'" in str(e.value) and "'arm_wr1'" in str(e.value)


def test_flipped_joint_axis_is_refused() -> None:
    """Same names, one axis reversed: the bodies part at the test configuration."""
    spec = _spot_spec()
    j = spec.joint("arm_el0")
    j.axis = -np.asarray(j.axis)
    with pytest.raises(ConfigError) as e:
        MujocoState(SPOT, spec.compile())
    assert e.value.field == "mujoco_model" and "arm_link_el0" in str(e.value)


def test_fixed_base_is_refused() -> None:
    """Without a free joint on the robot's root body there is no floating base to read."""
    spec = _spot_spec()
    spec.delete(spec.joint("freejoint"))
    with pytest.raises(ConfigError) as e:
        MujocoState(SPOT, spec.compile())
    assert e.value.field == "mujoco_model" and "free joint" in str(e.value)


def test_state_reads_the_actuator_torques() -> None:
    """state(data): the arm's actuator torques of the last step, and the time, by default."""
    scene = build_scene(SPOT)
    m, d = scene.model, scene.data
    state = MujocoState(SPOT, m)
    d.qpos[:] = scene.joints.to_mj_q(SPOT.pose("reach"))
    d.ctrl[:] = np.linspace(-5.0, 5.0, m.nu)  # the scene's motors: torque = ctrl
    mujoco.mj_step(m, d)
    arm = state.state(d)
    assert np.allclose(arm.tau_measured, d.ctrl[scene.arm_joint_idx], atol=1e-12)
    assert arm.time == pytest.approx(m.opt.timestep)
    assert np.array_equal(arm.q, state.q(d)) and np.array_equal(arm.dq, state.dq(d))
    assert np.array_equal(state.state(d, np.ones(6)).tau_measured, np.ones(6))


def test_data_of_another_model_is_refused() -> None:
    """q(data) of an MjData from a model of another size is a ConfigError, not garbage."""
    robot, m = MODELS["spot MJCF among objects"]
    state = MujocoState(robot, m)
    with pytest.raises(ConfigError) as e:
        state.q(mujoco.MjData(mujoco.MjModel.from_xml_path(str(SPOT_XML))))
    assert e.value.field == "data"
