"""Arm limiter modes that the end-to-end controller tests do not cover: limiter off."""

from __future__ import annotations

import numpy as np

from steadyarm import ArmController, LimiterParams, StanceParams, load_robot

ROBOT = load_robot("spot-arm")
Q0 = ROBOT.pose()
DQ0 = np.zeros(ROBOT.model.nv)
STANCE = StanceParams(friction=0.6, min_normal_force=15.0)


def test_limiter_off_sends_the_request_clipped_and_says_so() -> None:
    """enabled=False: the request clipped to the actuators, mode off, the model still built."""
    ctrl = ArmController(ROBOT, STANCE, LimiterParams(enabled=False))
    update = ctrl.base_tick(Q0, None, t=0.0)
    assert update.model is not None  # for comparisons with the limiter on
    g = update.model.gravity_torques
    request = g + np.array([500.0, -30.0, 20.0, 5.0, 5.0, 2.0])
    cmd = ctrl.arm_tick(Q0, DQ0, request, g, contact=True, t=0.001)
    lim = ROBOT.torque_limits
    np.testing.assert_array_equal(cmd.tau, np.clip(request, -lim, lim))
    assert cmd.mode == "off" and not cmd.adjusted and cmd.fault is None and cmd.contact
    assert update.model.margin(request) > 0  # the limiter on would have cut it


def test_limiter_off_never_sends_non_finite_torques() -> None:
    """A NaN request with the limiter off sends zero on that joint and flags input_invalid."""
    ctrl = ArmController(ROBOT, STANCE, LimiterParams(enabled=False))
    request = np.array([np.nan, 1.0, 2.0, 3.0, 4.0, 5.0])
    cmd = ctrl.arm_tick(Q0, DQ0, request, np.zeros(6), t=0.0)
    assert cmd.fault == "input_invalid" and cmd.tau[0] == 0.0 and np.all(np.isfinite(cmd.tau))
    wrong = ctrl.arm_tick(Q0, DQ0, np.zeros(3), np.zeros(6), t=0.001)
    assert wrong.fault == "input_invalid" and wrong.tau.shape == (6,)


def test_params_objects_and_fields_build_the_same_controller() -> None:
    """ArmController(robot, stance, limiter) equals the keyword-field spelling."""
    a = ArmController(ROBOT, STANCE, LimiterParams(projection="euclidean"))
    b = ArmController(ROBOT, friction=0.6, min_normal_force=15.0, projection="euclidean")
    assert a.stance == b.stance and a.limiter_params == b.limiter_params
