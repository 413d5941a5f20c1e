"""Robot: built-in loading, Jacobians and gravity torques against finite differences."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from steadyarm import load_robot
from steadyarm.robot.builtin import builtin_paths
from steadyarm.robot.robot import Robot

ROBOTS = ["spot-arm", "b1-z1", "anymal-kinova", "g1"]


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request: pytest.FixtureRequest) -> Robot:
    return load_robot(request.param)


def test_ee_jacobian_matches_finite_differences(robot: Robot) -> None:
    """Linear rows of J are d(ee_point)/dq; angular rows match the frame's rotation rate."""
    q = robot.pose()
    s = robot.evaluate(q)
    R0 = robot.data.oMf[robot.ee_frame_id].rotation.copy()
    eps = 1e-6
    for k, iq in enumerate(robot.arm_q_idx):
        qp = q.copy()
        qp[iq] += eps
        sp = robot.evaluate(qp)
        R1 = robot.data.oMf[robot.ee_frame_id].rotation.copy()
        np.testing.assert_allclose(
            (sp.ee_point - s.ee_point) / eps, s.ee_jacobian[:3, k], atol=1e-5
        )
        omega = pin.log3(R1 @ R0.T) / eps
        np.testing.assert_allclose(omega, s.ee_jacobian[3:, k], atol=1e-5)


def test_gravity_torques_are_the_potential_gradient(robot: Robot) -> None:
    """g(q) for the arm joints equals dV/dq of the potential energy."""
    q = robot.pose()
    g = robot.evaluate(q).gravity_torques
    eps = 1e-6
    for k, iq in enumerate(robot.arm_q_idx):
        qp, qm = q.copy(), q.copy()
        qp[iq] += eps
        qm[iq] -= eps
        dV = (
            pin.computePotentialEnergy(robot.model, robot.data, qp)
            - pin.computePotentialEnergy(robot.model, robot.data, qm)
        ) / (2 * eps)
        assert g[k] == pytest.approx(dV, abs=1e-5)


def test_arm_terms_match_a_fresh_evaluation_after_the_legs_moved(robot: Robot) -> None:
    """The 1 kHz pass places every joint: legs moved since the last pass count at once."""
    q = robot.pose()
    robot.evaluate(q)
    moved = q.copy()
    legs = [i for i in range(7, robot.model.nq) if i not in set(robot.arm_q_idx)]
    moved[legs] += 0.2
    moved[robot.arm_q_idx] -= 0.1
    terms = robot.arm_terms(moved)
    fresh = robot.model.createData()
    np.testing.assert_allclose(terms.com, pin.centerOfMass(robot.model, fresh, moved), atol=1e-12)
    g = pin.computeGeneralizedGravity(robot.model, fresh, moved)[robot.arm_v]
    np.testing.assert_allclose(terms.gravity_torques, g, atol=1e-12)
    pin.framesForwardKinematics(robot.model, fresh, moved)
    ee = fresh.oMf[robot.ee_point_frame_id].translation
    np.testing.assert_allclose(terms.ee_point, ee, atol=1e-12)


def test_sphere_feet_touch_at_their_lowest_point() -> None:
    """A tilted base moves the contact point with the sphere centre, not with the leg."""
    robot = load_robot("spot-arm")
    q = robot.pose()
    q[3:7] = pin.Quaternion(pin.utils.rpyToMatrix(0.2, 0.0, 0.0)).coeffs()
    s = robot.evaluate(q)
    for i, foot in enumerate(robot.feet):
        centre = robot.data.oMf[foot.frame_id].act(foot.offset)
        np.testing.assert_allclose(s.foot_points[i], centre - [0, 0, foot.radius], atol=1e-12)


def test_com_includes_the_arm() -> None:
    """Reaching forward moves the whole-robot centre of gravity forward."""
    robot = load_robot("spot-arm")
    assert robot.evaluate(robot.pose("reach")).com[0] > robot.evaluate(robot.pose("home")).com[0]


def test_locked_joint_removes_it_from_the_model() -> None:
    """locked_joints builds a reduced model: a 5-axis arm from a 6-axis one [0030]."""
    from steadyarm.robot import RobotConfig
    from steadyarm.robot.builtin import builtin_paths

    path, cfg_path = builtin_paths("spot-arm")
    import yaml

    data = yaml.safe_load(cfg_path.read_text())
    data["arm_joints"] = [j for j in data["arm_joints"] if j != "arm_el1"]
    data["torque_limits"].pop("arm_el1")
    data["locked_joints"] = {"arm_el1": 0.0}
    robot5 = load_robot(path, RobotConfig.from_dict(data))
    assert robot5.n_arm == 5
    assert robot5.model.nq == load_robot("spot-arm").model.nq - 1
    from steadyarm import torque_limit_model

    model = torque_limit_model(robot5, robot5.pose(), friction=0.6, min_normal_force=10.0)
    assert model.polytope.dim == 5 and model.contains(model.gravity_torques)


def test_robot_remembers_its_description(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A robot loaded from a file keeps that file (absolute); a built-in keeps the shipped file."""
    xml, cfg = builtin_paths("spot-arm")
    copy = tmp_path / "my_spot.xml"
    shutil.copy(xml, copy)
    monkeypatch.chdir(tmp_path)
    robot = load_robot("my_spot.xml", cfg)
    monkeypatch.undo()  # the path stays valid from elsewhere
    assert robot.description == copy and robot.description.is_file()
    assert load_robot("spot-arm").description == xml


@pytest.mark.parametrize("name", ["spot-arm", "g1"])
def test_put_on_ground_puts_the_lowest_contact_at_the_height(name: str) -> None:
    """Point and sphere feet by their lowest point, soles by their lowest corner."""
    robot = load_robot(name)
    q = robot.pose()
    q[2] += 0.3
    for height in (0.0, 0.15):
        on = robot.put_on_ground(q, height)
        assert np.array_equal(np.delete(on, 2), np.delete(q, 2))  # only the base height moves
        points = robot.contact_points(on)
        assert float(points[:, 2].min()) == pytest.approx(height, abs=1e-12)
    assert len(points) == sum(4 if f.sole else 1 for f in robot.feet)


def test_builtin_poses_stand_on_the_ground() -> None:
    """Every built-in robot's named poses have their lowest contact within 0.1 mm of z = 0."""
    from steadyarm.robot import BUILTIN_ROBOTS

    for name in BUILTIN_ROBOTS:
        robot = load_robot(name)
        for pose in robot.pose_names:
            z = float(robot.contact_points(robot.pose(pose))[:, 2].min())
            assert abs(z) < 1e-4, (name, pose, z)
