"""Arm limiter cases the end-to-end controller tests do not cover: limiter off, plausibility."""

from __future__ import annotations

import numpy as np
import pytest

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


def quaternion_xyzw(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Pinocchio's (x, y, z, w) of a roll-pitch-yaw rotation [rad]."""
    import pinocchio as pin

    return np.asarray(pin.Quaternion(pin.rpy.rpyToMatrix(roll, pitch, yaw)).coeffs())


@pytest.mark.parametrize("yaw_deg", [0.0, 45.0, -90.0])
def test_a_quaternion_in_mujoco_order_is_flagged_on_the_first_tick(
    yaw_deg: float, backend: str
) -> None:
    """(w, x, y, z) read as (x, y, z, w) turns the robot over: input_implausible, safe torque."""
    ctrl = ArmController(ROBOT, STANCE, LimiterParams(backend=backend))
    q = Q0.copy()
    xyzw = quaternion_xyzw(0.0, 0.0, np.radians(yaw_deg))
    q[3:7] = [xyzw[3], xyzw[0], xyzw[1], xyzw[2]]  # MuJoCo's order
    cmd = ctrl.arm_tick(q, DQ0, np.zeros(6), np.zeros(6), t=0.0)
    assert cmd.fault == "input_implausible" and cmd.mode == "safe"
    assert np.all(np.isfinite(cmd.tau)) and ctrl.diagnostics.faults == {"input_implausible": 1}
    q[3:7] = xyzw
    ctrl.base_tick(q, None, t=0.0)
    assert ctrl.arm_tick(q, DQ0, np.zeros(6), np.zeros(6), t=0.001).fault is None


@pytest.mark.parametrize(("roll", "pitch"), [(0.5, 0.0), (0.0, 0.5), (-0.6, 0.3)])
def test_a_tilted_base_is_plausible(roll: float, pitch: float, backend: str) -> None:
    """A base tilted by up to 30-35 deg (a slope, a stumble) is not flagged."""
    ctrl = ArmController(ROBOT, STANCE, LimiterParams(backend=backend))
    q = Q0.copy()
    q[3:7] = quaternion_xyzw(roll, pitch, 1.0)
    assert ctrl.arm_tick(q, DQ0, np.zeros(6), np.zeros(6), t=0.0).fault != "input_implausible"


def test_hold_at_gives_a_safe_torque_before_any_good_tick() -> None:
    """Without hold_at a first invalid tick sends zero; with it, g(q0) clipped."""
    bad_q = np.full(ROBOT.model.nq, np.nan)
    limp = ArmController(ROBOT, STANCE).arm_tick(bad_q, DQ0, np.zeros(6), np.zeros(6), t=0.0)
    assert limp.fault == "input_invalid" and np.array_equal(limp.tau, np.zeros(6))
    ctrl = ArmController(ROBOT, STANCE)
    ctrl.hold_at(Q0)
    held = ctrl.arm_tick(bad_q, DQ0, np.zeros(6), np.zeros(6), t=0.0)
    g = ROBOT.evaluate(Q0).gravity_torques
    lim = ROBOT.torque_limits
    assert held.fault == "input_invalid" and np.allclose(held.tau, np.clip(g, -lim, lim))
    assert np.abs(held.tau).max() > 1.0  # the arm is held, not limp


def _pushing(ctrl: ArmController, q: np.ndarray, extra: np.ndarray, ticks: int = 200) -> list[str]:
    """Modes over ``ticks`` ticks in which the arm stands still while ``extra`` more than g acts."""
    g = ROBOT.evaluate(q).gravity_torques
    ctrl.base_tick(q, None, t=0.0)
    modes = []
    for k in range(1, ticks):
        if k % 5 == 0:
            ctrl.base_tick(q, None, t=0.001 * k)
        cmd = ctrl.arm_tick(q, DQ0, g + extra, g + extra, t=0.001 * k)
        modes.append(cmd.mode)
    return modes


def test_a_joint_stop_reaction_is_not_a_contact(backend: str) -> None:
    """Held at its lower limit, a joint's stop pushes back: no contact; elsewhere it is one."""
    j = 4  # the wrist pitch: a stop the arm meets in fast swings
    q_stop = Q0.copy()
    q_stop[ROBOT.arm_q_idx[j]] = ROBOT.model.lowerPositionLimit[ROBOT.arm_q_idx[j]] + 0.005
    into_stop = np.zeros(ROBOT.n_arm)
    into_stop[j] = -20.0  # driven into the stop, which holds it: the residual reads +20 N m
    params = LimiterParams(backend=backend)
    assert set(_pushing(ArmController(ROBOT, STANCE, params), q_stop, into_stop)) == {"free"}
    # the same torque away from the stop, or the same push away from any stop, is a contact
    away = ArmController(ROBOT, STANCE, params)
    assert _pushing(away, q_stop, -into_stop)[-1] == "contact"
    assert _pushing(ArmController(ROBOT, STANCE, params), Q0, into_stop)[-1] == "contact"


def test_the_command_says_how_much_it_kept_and_what_bound(backend: str) -> None:
    """The scale and bound: 1 / None untouched; model in contact (the task ray's s); actuators."""
    ctrl = ArmController(ROBOT, STANCE, LimiterParams(backend=backend))
    update = ctrl.base_tick(Q0, None, t=0.0)
    assert update.model is not None
    g = update.model.gravity_torques
    calm = ctrl.arm_tick(Q0, DQ0, g + 0.5, g, contact=False, t=0.001)
    assert (calm.scale, calm.bound) == (1.0, None)
    push = g + np.array([60.0, -30.0, 20.0, 5.0, 5.0, 2.0])
    touch = ctrl.arm_tick(Q0, DQ0, push, g, contact=True, t=0.002)
    assert touch.bound == "model" and 0.0 < touch.scale < 1.0
    np.testing.assert_allclose(touch.tau, g + touch.scale * (push - g), atol=1e-9)
    lim = ROBOT.torque_limits
    huge = g + 2.0 * lim
    clipped = ctrl.arm_tick(Q0, DQ0, huge, g, contact=False, t=0.003)
    assert clipped.bound in {"actuators", "base"} and 0.0 <= clipped.scale < 1.0
    off = ArmController(ROBOT, STANCE, LimiterParams(enabled=False, backend=backend))
    sent = off.arm_tick(Q0, DQ0, huge, g, t=0.0)
    assert sent.bound == "actuators"
    assert sent.scale == pytest.approx(float(np.min(lim / np.abs(huge))))


def test_a_fast_free_request_is_scaled_by_the_base_and_says_so(backend: str) -> None:
    """A violent free-motion request: bound "base", the scale the free-motion limiter used."""
    ctrl = ArmController(ROBOT, STANCE, LimiterParams(backend=backend))
    ctrl.base_tick(Q0, None, t=0.0)
    g = ROBOT.evaluate(Q0).gravity_torques
    request = g + np.array([40.0, 40.0, 0.0, 0.0, 0.0, 0.0])
    cmd = ctrl.arm_tick(Q0, DQ0, request, g, contact=False, t=0.001)
    assert cmd.mode == "free" and cmd.bound == "base" and 0.0 <= cmd.scale < 1.0


def test_the_description_joint_damping_and_friction_are_not_contacts() -> None:
    """B1-Z1's URDF damping and friction: the observer sees what a frictionless arm would."""
    robot = load_robot("b1-z1")
    assert np.any(robot.model.damping[robot.arm_v_idx] > 0)
    bare = load_robot("b1-z1")
    bare.model.damping[:] = 0.0
    bare.model.friction[:] = 0.0
    q = robot.pose()
    dq = np.zeros(robot.model.nv)
    dq[robot.arm_v_idx] = [5.0, -2.0, 1.0, 0.0, 3.0, -0.001]
    arm = robot.arm_v_idx
    g = robot.arm_terms(q).gravity_torques
    lost = robot.model.damping[arm] * dq[arm] + robot.model.friction[arm] * np.tanh(dq[arm] / 0.01)
    residuals = []
    for r, measured in ((robot, g + lost), (bare, g)):
        ctrl = ArmController(r, STANCE, LimiterParams())
        ctrl.base_tick(q, None, t=0.0)
        for k in range(1, 30):
            cmd = ctrl.arm_tick(q, dq, measured, measured, t=0.001 * k)
        residuals.append(cmd.residual)
    np.testing.assert_allclose(residuals[0], residuals[1], atol=1e-9)
    assert np.max(np.abs(lost)) > 5.0  # what the observer would have read as external


def test_a_base_update_prepares_the_rows_between_ticks() -> None:
    """Rows are re-pointed when an update is handed over; the tick after uses them as they are.

    A handover whose rows cannot be prepared leaves them to the tick, which reports a fault
    instead of raising out of ``receive_base_update``.
    """
    base = ArmController(ROBOT, STANCE)
    arm = ArmController(ROBOT, STANCE)
    base.base_tick(Q0, None, t=0.0)
    entry = base.storage.latest()
    assert entry is not None
    arm.receive_base_update(entry)
    rows = arm.limiter._rows
    assert rows is not None and rows.base is entry.base_set and entry.model is not None
    g = entry.model.gravity_torques
    cmd = arm.arm_tick(Q0, DQ0, g + np.array([60.0, -30.0, 20.0, 5.0, 5.0, 2.0]), g, True, 0.001)
    assert cmd.adjusted and cmd.fault is None and arm.limiter._rows is rows
    broken = type(entry)(entry.time, entry.q, entry.model, None, entry.optimized)  # type: ignore[arg-type]
    arm.receive_base_update(broken)  # must not raise
    assert arm.limiter._rows is None
    bad = arm.arm_tick(Q0, DQ0, g, g, True, 0.002)
    assert bad.fault == "internal_error" and np.all(np.isfinite(bad.tau))
