"""High-speed torque adjuster: inside always, unchanged inside, close to the exact answer."""

from __future__ import annotations

import dataclasses

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from steadyarm import load_robot
from steadyarm.limiter.torque_adjuster import EuclideanAdjuster, TorqueAdjuster, make_adjuster
from steadyarm.params import LimiterParams
from steadyarm.sets import Polytope
from steadyarm.stabilizer import BaseEvaluator, TorqueModeler
from steadyarm.stabilizer.torque_modeler import joint_torque_rows
from steadyarm.stabilizer.torque_optimizer import LowSpeedTorqueOptimizer

ROBOT = load_robot("spot-arm")
EVALUATOR = BaseEvaluator(ROBOT, friction=0.6, min_normal_force=15.0)
MODEL = TorqueModeler(ROBOT, EVALUATOR).build(ROBOT.evaluate(ROBOT.pose()))


def adjuster(projection: str) -> TorqueAdjuster:
    """The high-speed adjuster of the polytope model for ``projection``."""
    return make_adjuster(LimiterParams(projection=projection))


vectors = st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6).map(np.array)


def rows_at(arm_offset: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Model rows at the default pose with the arm moved by ``arm_offset`` [rad]."""
    q = ROBOT.pose()
    q[ROBOT.arm_q_idx] += arm_offset
    t = ROBOT.arm_terms(q)
    A, b, _ = joint_torque_rows(
        MODEL.base_set,
        t.ee_point,
        t.com,
        t.ee_jacobian,
        t.gravity_torques,
        ROBOT.torque_limits,
        0.85,
    )
    return A, b, t.gravity_torques


@settings(max_examples=150, deadline=None)
@given(direction=vectors, size=st.floats(0.0, 200.0), drift=vectors)
def test_output_is_inside_for_both_projections(
    direction: np.ndarray, size: float, drift: np.ndarray
) -> None:
    """Whatever the request and however far the arm drifted, the output is in the model."""
    A, b, g = rows_at(0.05 * drift)
    stored = LowSpeedTorqueOptimizer("euclidean").optimize(
        MODEL.polytope, MODEL.gravity_torques + size * direction, MODEL.gravity_torques
    )
    for projection in ("task", "euclidean"):
        adj = adjuster(projection).project(A, b, g, g + size * direction, stored)
        assert np.max(A @ adj.tau - b) <= 1e-9


@settings(max_examples=100, deadline=None)
@given(direction=vectors, size=st.floats(0.0, 1.0))
def test_request_inside_is_unchanged(direction: np.ndarray, size: float) -> None:
    """A request inside the model is returned as it is."""
    assume(np.linalg.norm(direction) > 1e-3)
    A, b, g = rows_at(np.zeros(6))
    r = g + 0.999 * size * Polytope(A, b).ray_limit(g, direction) * direction
    for projection in ("task", "euclidean"):
        adj = adjuster(projection).project(A, b, g, r, None)
        assert not adj.adjusted and np.array_equal(adj.tau, r)


@settings(max_examples=150, deadline=None)
@given(direction=vectors, size=st.floats(20.0, 200.0), jitter=vectors, drift=vectors)
def test_euclidean_adjustment_matches_exact_projection(
    direction: np.ndarray, size: float, jitter: np.ndarray, drift: np.ndarray
) -> None:
    """Exact (1e-9) when certified, and within 1% of the exact distance when not."""
    A, b, g = rows_at(0.02 * drift)
    P = Polytope(A, b)
    request = g + size * direction
    stored = LowSpeedTorqueOptimizer("euclidean").optimize(P, request + 3.0 * jitter, g)
    adj = adjuster("euclidean").project(A, b, g, request, stored)
    exact = P.project(request)
    if not exact.moved:
        return
    if adj.exact:
        np.testing.assert_allclose(adj.tau, exact.point, atol=1e-7)
    else:
        assert np.linalg.norm(adj.tau - request) <= 1.01 * exact.distance + 1e-9


def test_task_adjustment_keeps_direction_and_reaches_the_boundary() -> None:
    """The task adjustment is g + s (r - g) on the boundary."""
    A, b, g = rows_at(np.zeros(6))
    r = g + np.array([80.0, -40.0, 30.0, 10.0, -5.0, 8.0])
    adj = adjuster("task").project(A, b, g, r, None)
    s = (adj.tau - g) / (r - g)
    assert np.allclose(s, s[0]) and 0 < s[0] < 1
    assert abs(np.max(A @ adj.tau - b)) < 1e-9


def hard_stream(seed: int, ticks: int) -> list[tuple[np.ndarray, ...]]:
    """In-contact requests around and beyond the boundary at a drifting pose, ``(A, b, g, r)``.

    The arm swings by up to 0.3 rad per joint, the request's direction wanders and its size is
    0.5-8 times the distance to the boundary along it; only requests outside are kept.
    """
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0.0, 6.0, size=6)
    direction = rng.normal(size=6)
    cases: list[tuple[np.ndarray, ...]] = []
    for k in range(ticks):
        A, b, g = rows_at(0.3 * np.sin(2 * np.pi * 2.5e-3 * k + phase))
        direction += 0.3 * rng.normal(size=6)
        d = direction / np.linalg.norm(direction)
        request = g + rng.uniform(0.5, 8.0) * Polytope(A, b).ray_limit(g, d) * d
        if np.max(A @ request - b) > 0.0:
            cases.append((A, b, g, request))
    return cases


STREAM = hard_stream(3, 600)


def relative_error(tau: np.ndarray, exact: np.ndarray, request: np.ndarray) -> float:
    """Distance to the exact projection over the exact answer's step [-]."""
    return float(np.linalg.norm(tau - exact) / np.linalg.norm(request - exact))


def test_euclidean_stream_with_lagging_optima_stays_near_exact(backend: str) -> None:
    """On a hard stream, stored optima 50 ticks old: inside, and within 5 % of daqp's answer."""
    adj = EuclideanAdjuster(LimiterParams().max_iterations, backend)
    optimizer = LowSpeedTorqueOptimizer("euclidean")
    errors, stored = [], None
    for k, (A, b, g, request) in enumerate(STREAM):
        if k % 50 == 0:  # the base tick's optimum, kept for the next 50 requests
            opt = optimizer.optimize(Polytope(A, b), request, g)
            stored = None if opt.inside else opt
        a = adj.project(A, b, g, request, stored)
        assert a.adjusted and np.max(A @ a.tau - b) <= 1e-9 and a.margin <= 1e-9
        errors.append(relative_error(a.tau, Polytope(A, b).project(request).point, request))
    worst = int(np.argmax(errors))
    assert errors[worst] <= 0.05, f"request {worst}: {errors[worst]:.3f} of the step off"


def test_euclidean_is_exact_when_the_active_set_is_unchanged(backend: str) -> None:
    """Stored face = the answer's face (as returned, a vertex's extra rows too): exact."""
    adj = EuclideanAdjuster(LimiterParams().max_iterations, backend)
    optimizer = LowSpeedTorqueOptimizer("euclidean")
    for A, b, g, request in STREAM[::4]:
        stored = optimizer.optimize(Polytope(A, b), request, g)
        a = adj.project(A, b, g, request, stored)
        exact = Polytope(A, b).project(request).point
        assert a.exact and relative_error(a.tau, exact, request) <= 1e-9
        if backend == "compiled":  # the start face is the answer: no row to add
            assert a.iterations == 0


def test_euclidean_start_face_may_be_degenerate(backend: str) -> None:
    """Repeated, dependent and more than n stored rows are a start like any other: exact."""
    adj = EuclideanAdjuster(LimiterParams().max_iterations, backend)
    optimizer = LowSpeedTorqueOptimizer("euclidean")
    for A, b, g, request in STREAM[1::6]:
        opt = optimizer.optimize(Polytope(A, b), request, g)
        nearest = tuple(int(i) for i in np.argsort(b - A @ opt.optimum)[:9])  # a vertex's rows
        stored = dataclasses.replace(opt, active=(*opt.active, *nearest, *opt.active))
        a = adj.project(A, b, g, request, stored)
        assert a.exact
        assert relative_error(a.tau, Polytope(A, b).project(request).point, request) <= 1e-9


def test_euclidean_cut_short_is_inside_and_flagged(backend: str) -> None:
    """With one iteration allowed the answer is still in the model, never nearer than exact."""
    adj = EuclideanAdjuster(1, backend)
    cut = 0
    for A, b, g, request in STREAM[::3]:
        a = adj.project(A, b, g, request, None)
        exact = Polytope(A, b).project(request)
        assert np.max(A @ a.tau - b) <= 1e-9
        assert np.linalg.norm(a.tau - request) >= exact.distance - 1e-9
        if not a.exact:
            cut += 1
        else:
            assert relative_error(a.tau, exact.point, request) <= 1e-9
    if backend == "compiled":
        assert cut > 0  # the stream needs more than one row added somewhere
