"""Free-motion limiter [0054]: the arm's inertial reaction keeps the base in its set."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from steadyarm import load_robot, torque_limit_model
from steadyarm.limiter.free_motion_limiter import FreeMotionLimiter
from steadyarm.robot.robot import GRAVITY
from steadyarm.stabilizer.base_evaluator import shift_matrix

ROBOT = load_robot("spot-arm")
Q = ROBOT.pose()
MODEL = torque_limit_model(ROBOT, Q, friction=0.6, min_normal_force=15.0)


OTHER = np.setdiff1d(np.arange(ROBOT.model.nv), ROBOT.arm_v_idx)


def contact_margin(
    q: np.ndarray, dq: np.ndarray, tau: np.ndarray, a_other: np.ndarray | None = None
) -> float:
    """Largest contact-row violation when the arm gets tau, the base and legs accelerating so.

    Independent of the limiter's algebra: the arm's accelerations come from the arm block of
    the mass matrix with every other joint locked, the momentum rate (with the base and legs
    at ``a_other``, zero by default) from Pinocchio's centroidal terms.
    """
    model = ROBOT.model
    data = model.createData()
    tau_full = pin.rnea(model, data, q, dq, np.zeros(model.nv))  # holds everything still
    v = ROBOT.arm_v_idx
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    a = np.zeros(model.nv)
    a[v] = np.linalg.solve(M[np.ix_(v, v)], tau - tau_full[v])
    if a_other is not None:
        a[OTHER] = a_other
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


def _observed(a_other: np.ndarray, dq: np.ndarray) -> tuple[FreeMotionLimiter, np.ndarray]:
    """A limiter that saw the base and legs accelerate at ``a_other`` for one tick; that dq."""
    lim = FreeMotionLimiter(ROBOT, base_motion_cutoff=math.inf)
    lim.observe(dq, 1e-3)
    later = dq.copy()
    later[OTHER] += a_other * 1e-3
    lim.observe(later, 1e-3)
    return lim, later


def test_the_base_own_motion_takes_its_share_of_the_set() -> None:
    """A rocking base (measured accelerations) leaves the arm less: scaled to the boundary."""
    rng = np.random.default_rng(1)
    scaled = 0
    for _ in range(20):
        dq = np.zeros(ROBOT.model.nv)
        dq[ROBOT.arm_v_idx] = rng.normal(size=6)
        a_other = rng.normal(size=len(OTHER)) * 0.5
        lim, later = _observed(a_other, dq)
        np.testing.assert_allclose(lim.base_acceleration, a_other, rtol=1e-6, atol=1e-6)
        request = MODEL.gravity_torques + rng.normal(size=6) * 300.0
        out = lim.limit(Q, later, request, MODEL.base_set)
        if not (out.adjusted and out.feasible):
            continue
        scaled += 1
        assert abs(contact_margin(Q, later, out.tau, a_other)) < 1e-6
        # a rigid-base limiter would have sent a torque the rocking base cannot carry
        rigid = FreeMotionLimiter(ROBOT).limit(Q, later, request, MODEL.base_set)
        assert rigid.scale != out.scale
    assert scaled >= 10


def test_when_the_base_already_fails_the_least_violating_scale_is_taken() -> None:
    """Even b_a leaves the set: of the scales on the grid, the one that leaves it least."""
    rng = np.random.default_rng(2)
    dq = np.zeros(ROBOT.model.nv)
    arm = ROBOT.arm_v_idx
    infeasible = 0
    for _ in range(30):
        a_other = rng.normal(size=len(OTHER)) * 20.0
        lim, moving = _observed(a_other, dq)
        request = MODEL.gravity_torques + rng.normal(size=6) * 100.0
        out = lim.limit(Q, moving, request, MODEL.base_set)
        if out.feasible:
            continue
        infeasible += 1
        assert out.adjusted and 0.0 <= out.scale <= 1.0
        b_a = pin.nonLinearEffects(ROBOT.model, ROBOT.model.createData(), Q, moving)[arm]
        np.testing.assert_allclose(out.tau, b_a + out.scale * (request - b_a), atol=1e-9)
        here = contact_margin(Q, moving, out.tau, a_other)
        assert here > 0.0
        for s in np.linspace(0.0, 1.0, 21):
            other = contact_margin(Q, moving, b_a + s * (request - b_a), a_other)
            assert here <= other + 1e-9
    assert infeasible >= 5
