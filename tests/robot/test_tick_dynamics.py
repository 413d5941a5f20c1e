"""The compiled arm-tick terms equal Pinocchio's on every built-in robot and a hand-built model."""

from __future__ import annotations

from functools import cache

import numpy as np
import pinocchio as pin
import pytest

from steadyarm import kernels, load_robot
from steadyarm.errors import InvalidJoint
from steadyarm.robot.arm_branch import arm_branch
from steadyarm.robot.robot import Robot
from steadyarm.robot.tick_dynamics import TickDynamics

ROBOTS = ["spot-arm", "b1-z1", "anymal-kinova", "g1"]
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
State = tuple[np.ndarray, np.ndarray]
"""A configuration (nq,) and a velocity (nv,)."""

pytestmark = pytest.mark.skipif(kernels.built is None, reason="steadyarm._kernels not built")


@cache
def _robot(name: str) -> Robot:
    return load_robot(name)


def _states(model: pin.Model, rng: np.random.Generator, count: int) -> list[State]:
    """Random (q, dq): base anywhere within 3 m, any orientation, joints within their limits."""
    lo = np.maximum(model.lowerPositionLimit, -np.pi)
    hi = np.minimum(model.upperPositionLimit, np.pi)
    out = []
    for _ in range(count):
        q = rng.uniform(lo, hi)
        q[:3] = rng.uniform(-3.0, 3.0, 3)
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
        out.append((q, rng.uniform(-3.0, 3.0, model.nv)))
    return out


def _check_terms(
    model: pin.Model, arm_joints: tuple[str, ...], frame: int, states: list[State]
) -> None:
    """arm_terms against Pinocchio's four calls, to 1e-10 of each term's magnitude."""
    tick = TickDynamics.build(model, arm_joints, frame, backend="compiled")
    assert tick is not None
    data = model.createData()
    arm = [model.joints[model.getJointId(j)].idx_v for j in arm_joints]
    ee, com = np.full(3, np.nan), np.full(3, np.nan)
    J, g = np.full((6, len(arm)), np.nan), np.full(len(arm), np.nan)
    R = np.full((3, 3), np.nan)
    for q, _ in states:
        tick.arm_terms(q, ee, com, J, g, R)
        J_ref = pin.computeFrameJacobian(model, data, q, frame, LWA)[:, arm]
        placement = pin.updateFramePlacement(model, data, frame)
        ee_ref, R_ref = placement.translation, placement.rotation
        g_ref = pin.computeGeneralizedGravity(model, data, q)[arm]
        com_ref = pin.centerOfMass(model, data, q, False)
        for got, ref in ((ee, ee_ref), (com, com_ref), (J, J_ref), (g, g_ref), (R, R_ref)):
            np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10 * (1 + np.abs(ref).max()))


def _carried(model: pin.Model, arm_joints: tuple[str, ...]) -> list[int]:
    """The arm joints and every joint they carry (ids)."""
    arm = {model.getJointId(j) for j in arm_joints}
    out = []
    for j in range(1, model.njoints):
        k = j
        while k > 0 and k not in arm:
            k = model.parents[k]
        if k > 0:
            out.append(j)
    return out


def _is_branch(model: pin.Model, arm_joints: tuple[str, ...]) -> bool:
    """Every joint is carried by the arm or carries an arm joint."""
    joints = set(_carried(model, arm_joints))
    for j in list(joints):
        while j > 0:
            joints.add(j)
            j = model.parents[j]
    return len(joints) == model.njoints - 1


def _check_dynamics(model: pin.Model, arm_joints: tuple[str, ...], states: list[State]) -> None:
    """arm_dynamics against pin.crba's arm rows and columns and pin.nonLinearEffects, 1e-9.

    On an arm's branch every entry of n; on a model with other branches (legs) the entries of
    the joints the arm carries, the others left as they were.
    """
    tick = TickDynamics.build(model, arm_joints, backend="compiled")
    assert tick is not None
    data = model.createData()
    arm = tick.arm_v
    whole = _is_branch(model, arm_joints)
    carried = [model.joints[j].idx_v for j in _carried(model, arm_joints)]
    M, n = np.zeros((model.nv, model.nv)), np.full(model.nv, np.nan)
    for q, dq in states:
        tick.arm_dynamics(q, dq, M, n)
        M_ref = pin.crba(model, data, q)
        M_ref = np.triu(M_ref) + np.triu(M_ref, 1).T
        n_ref = pin.nonLinearEffects(model, data, q, dq)
        atol = 1e-9 * np.abs(M_ref).max()
        np.testing.assert_allclose(M[arm], M_ref[arm], rtol=0, atol=atol)
        np.testing.assert_allclose(M[:, arm], M_ref[:, arm], rtol=0, atol=atol)
        atol = 1e-9 * (1 + np.abs(n_ref).max())
        if whole:
            np.testing.assert_allclose(n, n_ref, rtol=0, atol=atol)
        else:
            np.testing.assert_allclose(n[carried], n_ref[carried], rtol=0, atol=atol)
            assert np.isnan(np.delete(n, carried)).all()


@pytest.mark.parametrize("name", ROBOTS)
def test_arm_terms_equal_pinocchios(name: str) -> None:
    robot = _robot(name)
    states = _states(robot.model, np.random.default_rng(1), 100)
    _check_terms(robot.model, robot.arm_joints, robot.ee_point_frame_id, states)


@pytest.mark.parametrize("name", ROBOTS)
def test_arm_dynamics_on_the_branch_equal_pinocchios(name: str) -> None:
    robot = _robot(name)
    branch = arm_branch(robot.model, robot.arm_joints)
    assert branch is not None
    states = _states(robot.model, np.random.default_rng(2), 100)
    branch_states = [(q[branch.q_index], dq[branch.v_index]) for q, dq in states]
    _check_dynamics(branch.model, robot.arm_joints, branch_states)


@pytest.mark.parametrize("name", ROBOTS)
def test_arm_dynamics_on_the_whole_model_equal_pinocchios(name: str) -> None:
    robot = _robot(name)  # legs and all: M's arm rows with the legs' zeros, n's arm entries
    _check_dynamics(
        robot.model, robot.arm_joints, _states(robot.model, np.random.default_rng(3), 20)
    )


def _placement(rng: np.random.Generator) -> pin.SE3:
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    return pin.SE3(pin.Quaternion(*quat).matrix(), rng.uniform(-0.3, 0.3, 3))


def _unit(rng: np.random.Generator) -> np.ndarray:
    u = rng.normal(size=3)
    return u / np.linalg.norm(u)


def _hand_built(rng: np.random.Generator, extra: pin.JointModel | None = None) -> pin.Model:
    """A free-flyer with a 3-joint arm (RX, unaligned, RZ), a gripper and a 2-joint leg.

    Random placements (the base's too), bodies, armature and a tilted gravity; ``extra``, when
    given, is appended to the leg.
    """
    model = pin.Model()
    model.gravity.linear = 9.81 * _unit(rng)
    joints: list[tuple[str, str, pin.JointModel]] = [
        ("base", "universe", pin.JointModelFreeFlyer()),
        ("a1", "base", pin.JointModelRX()),
        ("a2", "a1", pin.JointModelRevoluteUnaligned(_unit(rng))),
        ("a3", "a2", pin.JointModelRZ()),
        ("grip", "a3", pin.JointModelRevoluteUnaligned(_unit(rng))),
        ("leg1", "base", pin.JointModelRY()),
        ("leg2", "leg1", pin.JointModelRevoluteUnaligned(_unit(rng))),
    ]
    if extra is not None:
        joints.append(("extra", "leg2", extra))
    for name, parent, joint in joints:
        jid = model.addJoint(model.getJointId(parent), joint, _placement(rng), name)
        A = rng.normal(size=(3, 3))
        inertia = pin.Inertia(rng.uniform(0.5, 3.0), rng.uniform(-0.2, 0.2, 3), A @ A.T + np.eye(3))
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
    ee = pin.Frame("ee", model.getJointId("a3"), _placement(rng), pin.FrameType.OP_FRAME)
    model.addFrame(ee)
    model.armature = rng.uniform(0.0, 0.1, model.nv)
    return model


def _hand_states(model: pin.Model, rng: np.random.Generator) -> list[State]:
    states = []
    for _ in range(50):
        q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        q[:3] = rng.uniform(-3.0, 3.0, 3)
        states.append((q, rng.uniform(-3.0, 3.0, model.nv)))
    return states


def test_revolute_unaligned_joints_tilted_gravity_and_armature() -> None:
    rng = np.random.default_rng(4)
    model = _hand_built(rng)
    states = _hand_states(model, rng)
    arm = ("a3", "a1", "a2")  # columns in this order, not the model's
    _check_terms(model, arm, model.getFrameId("ee"), states)
    _check_dynamics(model, arm, states)
    branch = arm_branch(model, ("a1", "a2", "a3"))
    assert branch is not None
    branch_states = [(q[branch.q_index], dq[branch.v_index]) for q, dq in states]
    _check_dynamics(branch.model, arm, branch_states)


def test_a_joint_off_the_end_effector_chain_has_a_zero_column() -> None:
    rng = np.random.default_rng(5)
    model = _hand_built(rng)
    tick = TickDynamics.build(model, ("a1", "leg1"), model.getFrameId("ee"), backend="compiled")
    assert tick is not None
    J = np.full((6, 2), np.nan)
    q, _ = _hand_states(model, rng)[0]
    tick.arm_terms(q, np.empty(3), np.empty(3), J, np.empty(2), np.empty((3, 3)))
    assert np.all(J[:, 1] == 0.0) and np.all(J[3:, 0] != 0.0)
    _check_terms(model, ("a1", "leg1"), model.getFrameId("ee"), [(q, np.zeros(model.nv))])


@pytest.mark.parametrize(
    "joint",
    [pin.JointModelPZ(), pin.JointModelSpherical(), pin.JointModelRUBX(), pin.JointModelPlanar()],
    ids=["prismatic", "spherical", "unbounded", "planar"],
)
def test_other_joint_types_are_refused(joint: pin.JointModel) -> None:
    model = _hand_built(np.random.default_rng(6), extra=joint)
    assert TickDynamics.build(model, ("a1",), model.getFrameId("ee"), backend="compiled") is None
    assert TickDynamics.build(model, ("a1",), backend="compiled") is None


def test_a_root_that_is_not_a_free_flyer_is_refused() -> None:
    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "yaw")
    model.appendBodyToJoint(jid, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    assert TickDynamics.build(model, ("yaw",), backend="compiled") is None


def test_the_numpy_backend_and_an_unknown_joint() -> None:
    model = _hand_built(np.random.default_rng(7))
    assert TickDynamics.build(model, ("a1",), backend="numpy") is None
    with pytest.raises(InvalidJoint):
        TickDynamics.build(model, ("a1", "elbow"), backend="compiled")


def test_wrong_arguments_raise_instead_of_writing() -> None:
    model = _hand_built(np.random.default_rng(8))
    tick = TickDynamics.build(model, ("a1", "a2"), backend="compiled")
    assert tick is not None
    q, dq = _hand_states(model, np.random.default_rng(9))[0]
    with pytest.raises(ValueError, match="end-effector"):
        tick.arm_terms(q, np.empty(3), np.empty(3), np.empty((6, 2)), np.empty(2), np.empty((3, 3)))
    with pytest.raises(ValueError, match="M"):
        tick.arm_dynamics(q, dq, np.empty((model.nv, model.nv - 1)), np.empty(model.nv))
    with pytest.raises(ValueError, match="q"):
        tick.arm_dynamics(q[:-1], dq, np.empty((model.nv, model.nv)), np.empty(model.nv))
    with pytest.raises(TypeError):
        tick.arm_dynamics(
            q, dq, np.empty((model.nv, model.nv), dtype=np.float32), np.empty(model.nv)
        )
