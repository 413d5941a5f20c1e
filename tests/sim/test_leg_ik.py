"""Leg IK: feet moved, the base and the other feet fixed; a sole kept level."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from steadyarm.errors import ConfigError
from steadyarm.robot import load_robot
from steadyarm.sim.leg_ik import leg_velocity_indices, move_feet


def test_spot_front_feet_up_a_step() -> None:
    """Front feet 15 cm up (to 0.1 mm), hind feet and base where they were."""
    robot = load_robot("spot-arm")
    q0 = robot.put_on_ground(robot.pose())
    q = move_feet(robot, q0, {0: np.array([0, 0, 0.15]), 1: np.array([0, 0, 0.15])})
    before, after = robot.contact_points(q0), robot.contact_points(q)
    assert np.allclose(after[:2] - before[:2], [0, 0, 0.15], atol=1e-4)
    assert np.allclose(after[2:], before[2:], atol=1e-12)
    assert np.array_equal(q[:7], q0[:7])
    moved = np.flatnonzero(q[7:] != q0[7:])
    legs = np.concatenate([leg_velocity_indices(robot, 0), leg_velocity_indices(robot, 1)]) - 6
    assert set(moved) <= set(legs)


def test_g1_sole_up_a_step_stays_level() -> None:
    """A sole raised 15 cm by a 6-D target: its 4 corners at 0.15 m, its orientation kept."""
    robot = load_robot("g1")
    q0 = robot.put_on_ground(robot.pose())
    q = move_feet(robot, q0, {1: np.array([0, 0, 0.15])})
    corners = robot.contact_points(q)
    assert np.allclose(corners[4:, 2], 0.15, atol=1e-4)
    assert np.allclose(corners[:4], robot.contact_points(q0)[:4], atol=1e-12)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    R = data.oMf[robot.feet[1].frame_id].rotation
    pin.framesForwardKinematics(robot.model, data, q0)
    assert np.allclose(R, data.oMf[robot.feet[1].frame_id].rotation, atol=1e-5)


def test_out_of_reach_is_refused() -> None:
    """A foot 1 m down cannot be reached: a ConfigError naming the foot."""
    robot = load_robot("spot-arm")
    with pytest.raises(ConfigError, match=r"feet\[2\]"):
        move_feet(robot, robot.pose(), {2: np.array([0, 0, -1.0])})
