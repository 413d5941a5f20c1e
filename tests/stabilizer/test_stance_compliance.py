"""Stance compliance: a box on four springs by hand, Spot's legs against finite differences."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from steadyarm import ConfigError, InfeasibleBaseError, load_robot
from steadyarm.robot import RobotConfig
from steadyarm.robot.robot import GRAVITY, Robot
from steadyarm.spatial import skew
from steadyarm.stabilizer.stance_compliance import (
    LegJointStiffness,
    StanceCompliance,
    compliance_from_joints,
    leg_joints,
)
from tests.fixtures import BOX_CONFIG, LIGHT, _link, box_robot_urdf

SPOT = load_robot("spot-arm")
G = -GRAVITY[2]


def _sprung_box(tmp: Path, a: float, b: float, axes: str = "xyz") -> Robot:
    """The fixture box with each foot on prismatic joints along ``axes`` (springs at q = 0)."""
    text = box_robot_urdf(a, b, 0.8)
    for name, sx, sy in (("fl", 1, 1), ("fr", 1, -1), ("hl", -1, 1), ("hr", -1, -1)):
        fixed = (
            f'<joint name="foot_{name}_fixed" type="fixed"><parent link="body"/>'
            f'<child link="foot_{name}"/><origin xyz="{sx * a} {sy * b} -0.1"/></joint>'
        )
        chain, parent = [], "body"
        for k, axis in enumerate(axes):
            link = f"leg_{name}_{k}"
            vec = {"x": "1 0 0", "y": "0 1 0", "z": "0 0 1"}[axis]
            origin = f"{sx * a} {sy * b} -0.1" if k == 0 else "0 0 0"
            chain.append(_link(link, LIGHT))
            chain.append(
                f'<joint name="{name}_{k}{axis}" type="prismatic"><parent link="{parent}"/>'
                f'<child link="{link}"/><origin xyz="{origin}"/><axis xyz="{vec}"/>'
                '<limit effort="1000" lower="-1" upper="1" velocity="1"/></joint>'
            )
            parent = link
        chain.append(
            f'<joint name="foot_{name}_fixed" type="fixed"><parent link="{parent}"/>'
            f'<child link="foot_{name}"/><origin xyz="0 0 0"/></joint>'
        )
        text = text.replace(fixed, "\n".join(chain))
    path = tmp / "sprung_box.urdf"
    path.write_text(text)
    return load_robot(path, RobotConfig.from_dict(BOX_CONFIG))


def _box_q(robot: Robot) -> np.ndarray:
    q = pin.neutral(robot.model)
    q[2] = 0.1
    return q


def _compliance(robot: Robot, q: np.ndarray, k: float | dict[str, float]) -> StanceCompliance:
    state = robot.evaluate(q)
    feet = state.foot_points
    o = np.array([*feet[:, :2].mean(axis=0), feet[:, 2].mean()])
    joints = LegJointStiffness.resolve(robot, k)
    return compliance_from_joints(robot, q, joints, o, state.mass, state.com)


def test_box_on_four_springs_by_hand(tmp_path: Path) -> None:
    """Translation stiffness 4 k per axis; tilt 4 k b^2 and 4 k a^2; yaw 4 k (a^2 + b^2)."""
    a, b, k = 0.3, 0.2, 2.0e4
    robot = _sprung_box(tmp_path, a, b)
    c = _compliance(robot, _box_q(robot), k)
    expected = np.diag([4 * k, 4 * k, 4 * k, 4 * k * b**2, 4 * k * a**2, 4 * k * (a**2 + b**2)])
    assert np.allclose(c.leg_stiffness, expected, rtol=1e-9, atol=1e-6)
    for i in range(4):
        assert np.allclose(c.foot_block(i), k * np.eye(3))


def test_gravity_takes_m_g_h_off_the_tilt_stiffness(tmp_path: Path) -> None:
    """A centre of gravity h above the feet lowers both tilt stiffnesses by m g h."""
    robot = _sprung_box(tmp_path, 0.3, 0.2)
    q = _box_q(robot)
    c = _compliance(robot, q, 2.0e4)
    h = robot.evaluate(q).com[2]
    mgh = robot.mass * G * h
    assert np.allclose(np.diag(c.gravity_stiffness), [0, 0, 0, mgh, mgh, 0])
    assert c.base_stiffness[3, 3] == pytest.approx(c.leg_stiffness[3, 3] - mgh)
    assert c.base_stiffness[4, 4] == pytest.approx(c.leg_stiffness[4, 4] - mgh)


def test_gravity_stiffness_is_the_moment_of_the_moved_weight() -> None:
    """K_g dx against the weight's moment about o with the centre of gravity moved by dx."""
    from steadyarm.stabilizer.stance_compliance import gravity_stiffness

    mass, r = 32.0, np.array([0.05, -0.02, 0.45])  # centre of gravity from the reference [m]
    weight = mass * GRAVITY
    Kg = gravity_stiffness(mass, r)
    rng = np.random.default_rng(3)
    for _ in range(5):
        dx = 1e-6 * rng.normal(size=6)
        moved = r + dx[:3] + pin.exp3(dx[3:]) @ r - r  # translated, then turned about o
        change = np.cross(moved, weight) - np.cross(r, weight)
        np.testing.assert_allclose(Kg @ dx, np.r_[0.0, 0.0, 0.0, change], rtol=1e-4, atol=1e-12)


def test_a_redundant_leg_puts_its_springs_in_series(tmp_path: Path) -> None:
    """Two prismatic joints along z in one leg: k / 2 vertically, k sideways."""
    k = 1.0e4
    robot = _sprung_box(tmp_path, 0.3, 0.2, axes="xyzz")
    c = _compliance(robot, _box_q(robot), k)
    assert np.allclose(c.foot_block(0), np.diag([k, k, k / 2]))


def test_push_on_the_box_twists_it_and_shares_by_stiffness(tmp_path: Path) -> None:
    """A push F x at height h: dx = F / 4k, pitch (F h + m g dx) / K_ry; F / 4 on each foot.

    The base moved forward by dx carries its weight with it: m g dx more moment to tilt it.
    """
    a, b, k, F, h = 0.3, 0.2, 2.0e4, 40.0, 0.5
    robot = _sprung_box(tmp_path, a, b)
    c = _compliance(robot, _box_q(robot), k)
    w = np.array([F, 0, 0, 0, F * h, 0])  # a force F along x, h above the reference
    dx = c.twist(w)
    assert dx[0] == pytest.approx(F / (4 * k))
    assert dx[4] == pytest.approx((F * h + robot.mass * G * dx[0]) / c.base_stiffness[4, 4])
    df = c.foot_force_change(w)
    assert np.allclose(df[:, 0], -F / 4)
    assert np.allclose(df.sum(axis=0), -w[:3])  # the legs push back what the push brings
    # the legs carry the push and the moment gravity adds as the base tilts
    assert np.allclose(c.grasp @ df.ravel(), -w - c.gravity_stiffness @ dx)


def _foot_points(robot: Robot, data: pin.Data, q: np.ndarray, material: np.ndarray) -> np.ndarray:
    pin.framesForwardKinematics(robot.model, data, q)
    return np.array(
        [data.oMf[f.frame_id].act(p) for f, p in zip(robot.feet, material, strict=True)]
    )


def _spring_wrench(robot: Robot, q0: np.ndarray, twist: np.ndarray, k: float) -> np.ndarray:
    """The legs' wrench on the base about o after moving the base by ``twist``, feet held.

    The leg joints are solved (Newton) so that each foot's material contact point stays where
    it was; the joint springs then give foot forces f_i with J_i^T f_i = k dq_i.
    """
    model, data = robot.model, robot.model.createData()
    state = robot.evaluate(q0)
    feet = state.foot_points
    o = np.array([*feet[:, :2].mean(axis=0), feet[:, 2].mean()])
    pin.framesForwardKinematics(model, data, q0)
    # each contact point in its foot frame (the sphere's lowest point at q0)
    material = np.array(
        [data.oMf[f.frame_id].actInv(p) for f, p in zip(robot.feet, feet, strict=True)]
    )
    R = pin.exp3(twist[3:])
    q = q0.copy()
    q[:3] = o + twist[:3] + R @ (q0[:3] - o)
    q[3:7] = pin.Quaternion(R @ pin.Quaternion(q0[3:7]).matrix()).coeffs()
    joints = LegJointStiffness.resolve(robot, k)
    names = [str(n) for n in model.names]
    for _ in range(20):
        err = (_foot_points(robot, data, q, material) - feet).ravel()
        if np.abs(err).max() < 1e-13:
            break
        pin.computeJointJacobians(model, data, q)
        J = np.vstack([_point_jacobian(robot, data, i, material[i]) for i in range(len(feet))])
        dv = np.zeros(model.nv)
        dv[joints.v_idx] = -np.linalg.lstsq(J[:, joints.v_idx], err, rcond=None)[0]
        q = pin.integrate(model, q, dv)
    dq = np.array(
        [
            q[model.joints[names.index(j)].idx_q] - q0[model.joints[names.index(j)].idx_q]
            for j in joints.joints
        ]
    )
    pin.computeJointJacobians(model, data, q)
    J = np.vstack([_point_jacobian(robot, data, i, material[i]) for i in range(len(feet))])
    f = np.linalg.solve(J[:, joints.v_idx].T, k * dq)  # J^T f = K_q dq
    points = _foot_points(robot, data, q, material) - o
    wrench = np.zeros(6)
    for p, fi in zip(points, f.reshape(-1, 3), strict=True):
        wrench += np.concatenate([fi, np.cross(p, fi)])
    return wrench


def _point_jacobian(robot: Robot, data: pin.Data, i: int, local: np.ndarray) -> np.ndarray:
    foot = robot.feet[i]
    J6 = pin.getFrameJacobian(
        robot.model, data, foot.frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    )
    r = data.oMf[foot.frame_id].rotation @ local
    return J6[:3] - skew(r) @ J6[3:]


def test_spot_stiffness_matches_finite_differences() -> None:
    """Move the base with the feet held: the joint springs push back with -K dx (central FD)."""
    q0, k, eps = SPOT.pose("reach"), 500.0, 1e-5
    c = _compliance(SPOT, q0, k)
    K_fd = np.zeros((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = eps
        K_fd[:, j] = -(_spring_wrench(SPOT, q0, e, k) - _spring_wrench(SPOT, q0, -e, k)) / (2 * eps)
    scale = np.sqrt(np.outer(np.diag(c.leg_stiffness), np.diag(c.leg_stiffness)))
    assert np.abs(K_fd - c.leg_stiffness).max() / scale.max() < 1e-4
    assert np.allclose(K_fd / scale, c.leg_stiffness / scale, atol=1e-4)


def test_spot_foot_force_change_matches_finite_differences() -> None:
    """The ground's force change under a wrench, from the twist it causes, matches FD."""
    q0, k = SPOT.pose("reach"), 800.0
    c = _compliance(SPOT, q0, k)
    w = np.array([30.0, -10.0, 5.0, 2.0, 15.0, -3.0])
    dx = np.linalg.solve(c.leg_stiffness, w)  # the legs alone, as the springs see it
    wrench = _spring_wrench(SPOT, q0, 1e-4 * dx / np.abs(dx).max(), k) * np.abs(dx).max() / 1e-4
    assert np.allclose(wrench, -w, rtol=2e-3, atol=2e-3 * np.abs(w).max())


def test_leg_joints_are_the_chains_to_the_feet() -> None:
    """Spot's legs are its 12 hip and knee joints; the arm is not a leg."""
    joints = leg_joints(SPOT)
    assert len(joints) == 12 and not set(joints) & set(SPOT.arm_joints)


def test_per_joint_mapping_equals_one_number() -> None:
    """One number for every leg joint is the mapping that gives each the same."""
    q = SPOT.pose("reach")
    one = _compliance(SPOT, q, 500.0)
    each = _compliance(SPOT, q, dict.fromkeys(leg_joints(SPOT), 500.0))
    assert np.allclose(one.base_stiffness, each.base_stiffness)


def test_a_stiffer_knee_stiffens_the_stance() -> None:
    """Raising only the knees' stiffness raises the vertical stiffness."""
    q = SPOT.pose("reach")
    base = dict.fromkeys(leg_joints(SPOT), 500.0)
    knees = {j: (5000.0 if j.endswith("_kn") else v) for j, v in base.items()}
    assert (
        _compliance(SPOT, q, knees).leg_stiffness[2, 2]
        > _compliance(SPOT, q, base).leg_stiffness[2, 2]
    )


@pytest.mark.parametrize(
    ("spec", "field"),
    [
        (-5.0, "leg_joint_stiffness"),
        (0.0, "leg_joint_stiffness"),
        ({"fl_hx": 500.0, "nope": 1.0}, "leg_joint_stiffness"),
        ({"fl_hx": 500.0}, "leg_joint_stiffness"),
        ({**dict.fromkeys(leg_joints(SPOT), 500.0), "fl_kn": -1.0}, "leg_joint_stiffness.fl_kn"),
    ],
)
def test_bad_joint_stiffness_names_the_field(spec: object, field: str) -> None:
    """Negative or zero stiffness, an unknown or a missing joint: a ConfigError naming it."""
    with pytest.raises(ConfigError) as e:
        LegJointStiffness.resolve(SPOT, spec)  # type: ignore[arg-type]
    assert e.value.field == field


def test_a_leg_that_cannot_give_way_vertically_is_a_clear_error(tmp_path: Path) -> None:
    """Legs with only x and y joints are rigid along z: the stiffness cannot be formed."""
    robot = _sprung_box(tmp_path, 0.3, 0.2, axes="xy")
    with pytest.raises(InfeasibleBaseError, match="singular") as e:
        _compliance(robot, _box_q(robot), 1.0e4)
    assert e.value.reason == "singular_leg" and e.value.details["foot"] == 0


def test_leg_gains_read_from_the_mjcf_position_actuators() -> None:
    """spot-arm's MJCF holds its legs by position actuators of kp 500: "actuators" reads them."""
    from dataclasses import replace

    from steadyarm import StanceParams, torque_limit_model
    from steadyarm.stabilizer.stance_compliance import actuator_stiffness, leg_joints

    spot = load_robot("spot-arm")
    gains = actuator_stiffness(spot, leg_joints(spot))
    assert set(gains) == set(leg_joints(spot)) and set(gains.values()) == {500.0}
    q = spot.pose()
    bound = StanceParams(friction=0.6, min_normal_force=15.0, max_base_displacement=(0.02, 0.087))
    read = torque_limit_model(spot, q, replace(bound, leg_joint_stiffness="actuators"))
    given = torque_limit_model(spot, q, replace(bound, leg_joint_stiffness=500.0))
    np.testing.assert_array_equal(read.polytope.A, given.polytope.A)
    np.testing.assert_array_equal(read.polytope.b, given.polytope.b)
    with pytest.raises(ConfigError, match="MJCF"):
        b1 = load_robot("b1-z1")  # a URDF: no actuators to read
        torque_limit_model(b1, b1.pose(), replace(bound, leg_joint_stiffness="actuators"))


def test_a_slip_sets_shedding_is_the_sum_of_its_feet() -> None:
    """set_slip_stiffness(S) = sum over i in S of slip_stiffness(i, S - i), Spot at kp 500."""
    q = SPOT.pose("reach")
    state = SPOT.evaluate(q)
    o = np.array([*state.foot_points[:, :2].mean(axis=0), state.foot_points[:, 2].mean()])
    joints = LegJointStiffness.resolve(SPOT, 500.0)
    c = compliance_from_joints(SPOT, q, joints, o, state.mass, state.com)
    for feet in ((0,), (0, 1), (2, 3), (0, 1, 3), (0, 1, 2, 3)):
        each = sum(c.slip_stiffness(i, tuple(j for j in feet if j != i)) for i in feet)
        np.testing.assert_allclose(c.set_slip_stiffness(feet), each, rtol=1e-9, atol=1e-6)
    # sliding together, the front pair sheds less along x than the two feet alone
    alone = c.slip_stiffness(0)[0, 0] + c.slip_stiffness(1)[0, 0]
    assert c.set_slip_stiffness((0, 1))[0, 0] < alone
