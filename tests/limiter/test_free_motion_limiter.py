"""Free-motion limiter [0054]: the arm's inertial reaction keeps the base in its set."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from steadyarm import load_robot, torque_limit_model
from steadyarm.limiter.free_motion_limiter import FreeMotionLimiter
from steadyarm.robot.robot import GRAVITY
from steadyarm.stabilizer.base_evaluator import shift_matrix

ROBOT = load_robot("spot-arm")
Q = ROBOT.pose()
MODEL = torque_limit_model(ROBOT, Q, friction=0.6, min_normal_force=15.0)


def contact_margin(q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> float:
    """Largest contact-row violation when the arm gets tau with base and legs held still.

    Independent of the limiter's algebra: the arm's accelerations come from ABA on a model with
    every joint but the arm's locked, and the momentum rate from Pinocchio's centroidal terms.
    """
    model = ROBOT.model
    data = model.createData()
    tau_full = pin.rnea(model, data, q, dq, np.zeros(model.nv))  # holds everything still
    v = ROBOT.arm_v_idx
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    a = np.zeros(model.nv)
    a[v] = np.linalg.solve(M[np.ix_(v, v)], tau - tau_full[v])
    pin.computeCentroidalMomentumTimeVariation(model, data, q, dq, a)
    c = pin.centerOfMass(model, data, q, False)
    wc = data.dhg.vector - np.concatenate([ROBOT.mass * GRAVITY, np.zeros(3)])
    base = MODEL.base_set
    rows = base.rows[base.gravity_weight > 0]
    return float(
        np.max(
            rows @ shift_matrix(c - base.reference) @ wc - base.row_offsets[base.gravity_weight > 0]
        )
    )


def test_small_requests_pass_unchanged() -> None:
    """A gentle request is not touched."""
    lim = FreeMotionLimiter(ROBOT)
    dq = np.zeros(ROBOT.model.nv)
    g = MODEL.gravity_torques
    out = lim.limit(Q, dq, g + 0.5, MODEL.base_set)
    assert not out.adjusted and np.array_equal(out.tau, g + 0.5)


def test_violent_requests_are_scaled_to_the_boundary() -> None:
    """A huge shoulder torque is scaled down until the reaction is exactly allowable."""
    lim = FreeMotionLimiter(ROBOT)
    rng = np.random.default_rng(0)
    for _ in range(20):
        dq = np.zeros(ROBOT.model.nv)
        dq[ROBOT.arm_v_idx] = rng.normal(size=6)
        request = MODEL.gravity_torques + rng.normal(size=6) * 300.0
        assert contact_margin(Q, dq, request) > 0  # unlimited, the base would fail
        out = lim.limit(Q, dq, request, MODEL.base_set)
        assert out.adjusted and 0 <= out.scale < 1
        assert abs(contact_margin(Q, dq, out.tau)) < 1e-6
