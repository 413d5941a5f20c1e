"""Torque instructor: the impedance law's request at rest and its sign conventions."""

from __future__ import annotations

import numpy as np
import pytest

from steadyarm import ConfigError, load_robot
from steadyarm.limiter.torque_instructor import EndEffectorTarget, ImpedanceInstructor

ROBOT = load_robot("spot-arm")


def test_request_at_target_holds_gravity_and_feed_forward() -> None:
    """At the target at rest the request is g(q) + J^T [f_ff; 0]."""
    q = ROBOT.pose()
    s = ROBOT.evaluate(q)
    instr = ImpedanceInstructor(ROBOT)
    f = np.array([30.0, -5.0, 2.0])
    tau = instr.request(
        q, np.zeros(ROBOT.model.nv), EndEffectorTarget(s.ee_point.copy(), s.ee_rotation, f)
    )
    expected = s.gravity_torques + s.ee_jacobian.T @ np.concatenate([f, np.zeros(3)])
    np.testing.assert_allclose(tau, expected, atol=1e-9)


def test_target_ahead_pushes_toward_it() -> None:
    """A target 5 cm ahead in +x gives an end-effector force of Kp * 0.05 along +x."""
    q = ROBOT.pose()
    s = ROBOT.evaluate(q)
    instr = ImpedanceInstructor(ROBOT, stiffness=(1000.0, 1000.0, 1000.0), rot_stiffness=(0, 0, 0))
    tau = instr.request(
        q, np.zeros(ROBOT.model.nv), EndEffectorTarget(s.ee_point + np.array([0.05, 0, 0]))
    )
    F = np.linalg.lstsq(s.ee_jacobian.T, tau - s.gravity_torques, rcond=None)[0]
    np.testing.assert_allclose(F[:3], [50.0, 0.0, 0.0], atol=1e-6)


def test_negative_gain_is_rejected() -> None:
    """A negative stiffness names the field."""
    with pytest.raises(ConfigError, match=r"stiffness\[1\]"):
        ImpedanceInstructor(ROBOT, stiffness=(1.0, -1.0, 1.0))


@pytest.mark.parametrize("name", ["spot-arm", "g1"])
def test_the_orientation_term_is_the_request_s_pose_s_not_the_workspace_s(name: str) -> None:
    """A target turned 0.1 rad about world z: J^T [0; Kr (0, 0, 0.1)] about g(q).

    Even with the robot's Pinocchio workspace left at another pose (the compiled arm terms do
    not place it; the orientation once came from it and was the other pose's).
    """
    robot = load_robot(name)
    q = robot.pose()
    s = robot.evaluate(q)
    c, sn = np.cos(0.1), np.sin(0.1)
    Rz = np.array([[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]])
    other = q.copy()
    other[robot.arm_q_idx] += 0.4  # every arm joint turned
    robot.evaluate(other)  # the workspace now at another pose
    instr = ImpedanceInstructor(robot, stiffness=(0.0, 0.0, 0.0), damping=(0.0, 0.0, 0.0))
    target = EndEffectorTarget(s.ee_point.copy(), Rz @ robot.arm_terms(q).ee_rotation)
    tau = instr.request(q, np.zeros(robot.model.nv), target)
    N = instr.Kr * np.array([0.0, 0.0, 0.1])
    np.testing.assert_allclose(
        tau, s.gravity_torques + s.ee_jacobian.T @ np.r_[np.zeros(3), N], atol=1e-9
    )
