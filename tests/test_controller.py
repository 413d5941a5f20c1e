"""ArmController: methods 400 and 500 of the spec end to end, faults, and the model guarantee."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from steadyarm import ConfigError, load_robot
from steadyarm.controller import ArmController
from steadyarm.limiter.torque_transmitter import ArmState, RecordingArm, TorqueTransmitter
from steadyarm.sets import Polytope
from steadyarm.stabilizer.torque_modeler import joint_torque_rows
from tests.conftest import BACKENDS

ROBOT = load_robot("spot-arm")
Q0 = ROBOT.pose()
DQ0 = np.zeros(ROBOT.model.nv)


def controller(backend: str = "auto", **kw: object) -> ArmController:
    return ArmController(
        ROBOT,
        friction=0.6,
        min_normal_force=15.0,
        backend=backend,
        **kw,  # type: ignore[arg-type]
    )


def model_at(ctrl: ArmController, q: np.ndarray) -> tuple[Polytope, np.ndarray]:
    """The (scaled) model at q from the controller's newest stance: the independent check."""
    entry = ctrl.storage.latest()
    assert entry is not None
    s = ROBOT.evaluate(q)
    A, b, _ = joint_torque_rows(
        entry.base_set,
        s.ee_point,
        s.com,
        s.ee_jacobian,
        s.gravity_torques,
        ROBOT.torque_limits,
        ctrl.limit_fraction,
    )
    return Polytope(A, b), s.gravity_torques


def test_method_400_adjusts_a_second_request_with_the_stored_optimum(backend: str) -> None:
    """FIG. 4: model, first request optimized, second request at a second pose adjusted, sent."""
    ctrl = controller(backend, projection="euclidean")
    g = ROBOT.evaluate(Q0).gravity_torques
    first = g + np.array([60.0, -30.0, 20.0, 5.0, 5.0, 2.0])
    update = ctrl.base_tick(Q0, first, t=0.0)  # 402-406
    assert update.fault is None and update.optimized is not None and not update.optimized.inside
    q2 = Q0.copy()
    q2[ROBOT.arm_q_idx] += 0.02  # 408: a second arm pose
    second = first + 1.0
    arm = RecordingArm(ArmState(q2, DQ0, g, 0.001))
    cmd = ctrl.arm_tick(q2, DQ0, second, g, contact=True, t=0.001)  # 410
    TorqueTransmitter(arm).transmit(cmd.tau)  # 412
    P, _ = model_at(ctrl, q2)
    assert cmd.adjusted and P.margin(cmd.tau) <= 1e-9
    np.testing.assert_allclose(cmd.tau, P.project(second).point, atol=1e-7)
    assert np.array_equal(arm.sent[-1], cmd.tau)


def test_method_500_passes_free_motion_and_limits_contact(backend: str) -> None:
    """FIG. 5: without contact the request is executed; with contact it is adjusted."""
    ctrl = controller(backend, free_motion_limit=False)
    g = ROBOT.evaluate(Q0).gravity_torques
    ctrl.base_tick(Q0, None, t=0.0)
    big = g + np.array([60.0, -30.0, 20.0, 5.0, 5.0, 2.0])
    free = ctrl.arm_tick(Q0, DQ0, big, g, contact=False, t=0.001)
    assert not free.adjusted and np.array_equal(free.tau, big)
    touch = ctrl.arm_tick(Q0, DQ0, big, g, contact=True, t=0.002)
    P, _ = model_at(ctrl, Q0)
    assert touch.adjusted and P.margin(touch.tau) <= 1e-9 and P.margin(big) > 0


def test_observer_detects_contact_and_the_request_is_limited(backend: str) -> None:
    """With no contact stated, a persistent external torque switches the selector to adjust."""
    ctrl = controller(backend)
    g = ROBOT.evaluate(Q0).gravity_torques
    ctrl.base_tick(Q0, None, t=0.0)
    request = g + np.array([60.0, -30.0, 20.0, 5.0, 5.0, 2.0])
    # the arm does not move although 60 N m more than gravity acts: something pushes back
    modes = []
    for k in range(1, 200):
        if k % 5 == 0:
            ctrl.base_tick(Q0, request, t=0.001 * k)
        modes.append(ctrl.arm_tick(Q0, DQ0, request, request, t=0.001 * k).mode)
    assert modes[0] == "free" and modes[-1] == "contact"


@settings(max_examples=200, deadline=None)
@given(
    direction=st.lists(st.floats(-1, 1), min_size=6, max_size=6).map(np.array),
    size=st.floats(0, 300),
    drift=st.lists(st.floats(-0.05, 0.05), min_size=6, max_size=6).map(np.array),
    projection=st.sampled_from(["task", "euclidean"]),
    backend=st.sampled_from(BACKENDS),
)
def test_every_contact_output_is_inside_the_model(
    direction: np.ndarray, size: float, drift: np.ndarray, projection: str, backend: str
) -> None:
    """In contact, arm_tick's torque is inside the model of the current pose."""
    ctrl = CONTROLLERS[projection, backend]
    q = Q0.copy()
    q[ROBOT.arm_q_idx] += drift
    P, g = model_at(ctrl, q)
    request = g + size * direction
    cmd = ctrl.arm_tick(q, DQ0, request, g, contact=True, t=0.001)
    assert cmd.fault is None
    assert P.margin(cmd.tau) <= 1e-9
    if P.margin(request) < -1e-9:
        assert np.array_equal(cmd.tau, request)


CONTROLLERS = {(p, b): controller(b, projection=p) for p in ("task", "euclidean") for b in BACKENDS}
for _c in CONTROLLERS.values():
    _c.base_tick(Q0, ROBOT.evaluate(Q0).gravity_torques + 50.0, t=0.0)


@pytest.mark.parametrize(
    "bad",
    [
        {"q": np.full(ROBOT.model.nq, np.nan)},
        {"q": np.zeros(3)},
        {"tau_request": np.array([np.inf, 0, 0, 0, 0, 0])},
        {"tau_request": np.zeros(4)},
        {"dq": np.full(ROBOT.model.nv, np.nan)},
        {"tau_measured": np.full(6, np.nan)},
        {"dt": -1.0},
    ],
)
def test_bad_tick_input_gives_safe_torque_and_fault(bad: dict[str, object], backend: str) -> None:
    """NaN/Inf/wrong-sized input never raises: finite safe torque, fault flagged and counted."""
    ctrl = controller(backend)
    g = ROBOT.evaluate(Q0).gravity_torques
    ctrl.base_tick(Q0, None, t=0.0)
    ctrl.arm_tick(Q0, DQ0, g, g, contact=True, t=0.001)
    args: dict[str, object] = {"q": Q0, "dq": DQ0, "tau_request": g, "tau_measured": g}
    args.update(bad)
    dt = args.pop("dt", 0.001)
    cmd = ctrl.arm_tick(contact=True, t=0.002, dt=dt, **args)  # type: ignore[arg-type]
    assert cmd.fault == "input_invalid" and np.all(np.isfinite(cmd.tau))
    assert np.all(np.abs(cmd.tau) <= ROBOT.torque_limits)
    assert ctrl.diagnostics.faults["input_invalid"] == 1


@pytest.mark.parametrize("case", ["not numbers", "a bug inside"])
def test_anything_raised_in_a_tick_gives_safe_torque_and_fault(case: str, backend: str) -> None:
    """An input that is not numbers, or an exception deep in the tick, never escapes it."""
    ctrl = controller(backend)
    g = ROBOT.evaluate(Q0).gravity_torques
    ctrl.base_tick(Q0, None, t=0.0)
    good = ctrl.arm_tick(Q0, DQ0, g, g, contact=True, t=0.001)
    assert good.fault is None
    if case == "not numbers":
        cmd = ctrl.arm_tick("q", DQ0, g, g, contact=True, t=0.002)  # type: ignore[arg-type]
    else:

        def broken(residual: np.ndarray) -> bool:
            raise RuntimeError("detector failure")

        ctrl.detector.update = broken  # type: ignore[method-assign, assignment]
        cmd = ctrl.arm_tick(Q0, DQ0, g + 5.0, g, contact=True, t=0.002)
    assert cmd.fault == "internal_error" and cmd.mode == "safe"
    np.testing.assert_allclose(
        cmd.tau, np.clip(g, -ROBOT.torque_limits, ROBOT.torque_limits), atol=1e-12
    )
    assert ctrl.diagnostics.faults["internal_error"] == 1


def test_no_base_tick_gives_gravity_hold(backend: str) -> None:
    """Before any base tick the arm is held against gravity, flagged no_model."""
    ctrl = controller(backend)
    g = ROBOT.evaluate(Q0).gravity_torques
    cmd = ctrl.arm_tick(Q0, DQ0, g + 50, g, contact=True, t=0.0)
    assert cmd.fault == "no_model"
    np.testing.assert_allclose(
        cmd.tau, np.clip(g, -ROBOT.torque_limits, ROBOT.torque_limits), atol=1e-12
    )


def test_stale_model_is_conservative_and_recovers(backend: str) -> None:
    """Past stale_after every request is limited harder; a new base tick clears it."""
    ctrl = controller(backend, stale_after=0.025)
    g = ROBOT.evaluate(Q0).gravity_torques
    ctrl.base_tick(Q0, None, t=0.0)
    big = g + np.array([60.0, -30.0, 20.0, 5.0, 5.0, 2.0])
    fresh = ctrl.arm_tick(Q0, DQ0, big, g, contact=True, t=0.01)
    stale = ctrl.arm_tick(Q0, DQ0, big, g, contact=False, t=0.05)
    assert stale.fault == "stale_model" and stale.adjusted
    assert np.linalg.norm(stale.tau - g) < np.linalg.norm(fresh.tau - g)
    ctrl.base_tick(Q0, None, t=0.06)
    again = ctrl.arm_tick(Q0, DQ0, big, g, contact=True, t=0.061)
    assert again.fault is None
    np.testing.assert_allclose(again.tau, fresh.tau, atol=1e-9)


def test_infeasible_base_falls_back_and_flags() -> None:
    """When no min normal force can be kept, base_tick flags it and arm_tick holds gravity."""
    ctrl = ArmController(ROBOT, friction=0.6, min_normal_force=400.0)
    g = ROBOT.evaluate(Q0).gravity_torques
    update = ctrl.base_tick(Q0, None, t=0.0)
    assert update.fault == "no_allowable_set" and update.model is None
    cmd = ctrl.arm_tick(Q0, DQ0, g + 50, g, contact=True, t=0.001)
    assert cmd.fault == "no_allowable_set"
    assert np.all(np.isfinite(cmd.tau))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"limit_fraction": 1.5}, "limit_fraction"),
        ({"limit_fraction": 0.0}, "limit_fraction"),
        ({"projection": "nearest"}, "projection"),
        ({"stale_after": -1.0}, "stale_after"),
        ({"kind": "sphere"}, "kind"),
    ],
)
def test_bad_configuration_names_the_field(kwargs: dict[str, object], field: str) -> None:
    """Constructor arguments are checked once, with the field named."""
    with pytest.raises(ConfigError, match=field):
        controller("auto", **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "rest"),
    [
        ({}, None),  # the rigid set: no rest fraction
        ({"leg_joint_stiffness": 500.0}, None),  # a stiffness without claim 2's bound
        ({"leg_joint_stiffness": 500.0, "max_base_displacement": (0.02, 0.087)}, 1.0),
        (
            {"leg_stiffness": (4e3, 4e3, 8e3), "max_base_displacement": (0.01, 0.03)},
            1.0,
        ),
        (  # a lower limit_fraction keeps its extra margin at rest
            {"leg_joint_stiffness": 500.0, "max_base_displacement": (0.02, 0.087),
             "limit_fraction": 0.5},
            0.5 / 0.85,
        ),
        (  # given: used as given, the share kept always
            {"leg_joint_stiffness": 500.0, "max_base_displacement": (0.02, 0.087),
             "rest_limit_fraction": 0.85},
            0.85,
        ),
    ],
)  # fmt: skip
def test_claim_2s_limit_rises_at_rest_by_default(kwargs: dict[str, object], rest: float) -> None:
    """Under claim 2's bound the rest fraction defaults to the whole limit.

    (The README's stock-gain measurements.) The limiter uses what the controller's params say.
    """
    ctrl = controller("auto", **kwargs)
    if rest is None:
        assert ctrl.limiter_params.rest_limit_fraction is None
    else:
        assert ctrl.limiter_params.rest_limit_fraction == pytest.approx(rest)
    assert ctrl.limiter.rest.rest_fraction == ctrl.limiter_params.rest_limit_fraction
