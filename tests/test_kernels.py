"""The compiled kernels against their NumPy references, on the same inputs."""

from __future__ import annotations

import dataclasses
import os

import numpy as np
import pinocchio as pin
import pytest

from steadyarm import kernels, load_robot
from steadyarm.controller import ArmController
from steadyarm.errors import ConfigError, SolverNotFound
from steadyarm.limiter import MomentumObserver
from steadyarm.limiter.free_motion_limiter import FreeMotionLimiter
from steadyarm.limiter.observers.contact_detector import ContactDetector, ContactThresholds
from steadyarm.limiter.torque_adjuster import EuclideanAdjuster, TaskAdjuster
from steadyarm.limiter.torque_rows import TorqueRows
from steadyarm.robot import Robot
from steadyarm.sets import HalfSpace, Polytope
from steadyarm.stabilizer.base_evaluator import AllowableBaseWrenchSet
from steadyarm.stabilizer.storage import StoredModel, TorqueStorage
from steadyarm.stabilizer.torque_optimizer import LowSpeedTorqueOptimizer

K = kernels.built
needs_kernels = pytest.mark.skipif(K is None, reason="kernels not built")


def test_kernels_are_built() -> None:
    # make test builds them (gcc is part of the machine): a silent build failure would leave
    # the 1 kHz path on the slow NumPy code
    if os.environ.get("STEADYARM_EXPECT_NO_KERNELS", "") in ("", "0"):
        assert K is not None, "steadyarm._kernels was not built: check the C compiler"


def test_auto_honours_the_opt_out(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("STEADYARM_NO_KERNELS", "1")
    assert kernels.resolve("auto") is None
    monkeypatch.setenv("STEADYARM_NO_KERNELS", "0")
    assert kernels.resolve("auto") is K


@pytest.fixture(scope="module", params=["spot-arm", "b1-z1", "anymal-kinova"])
def robot(request: pytest.FixtureRequest) -> Robot:
    return load_robot(request.param)


@pytest.fixture(scope="module")
def base_set(robot: Robot) -> AllowableBaseWrenchSet:
    ctrl = ArmController(robot, friction=0.6, min_normal_force=15.0)
    ctrl.base_tick(robot.pose(), None, t=0.0)
    entry = ctrl.storage.latest()
    assert entry is not None
    return entry.base_set


def test_backends_are_chosen_by_name() -> None:
    assert kernels.resolve("numpy") is None
    assert kernels.resolve("compiled") is K or K is None
    assert "numpy" in kernels.available()
    with pytest.raises(ConfigError, match="backend"):
        kernels.resolve("fortran")
    if K is None:
        with pytest.raises(SolverNotFound, match="not built"):
            kernels.resolve("compiled")


@needs_kernels
def test_torque_rows_and_task_limit_match_numpy(
    robot: Robot, base_set: AllowableBaseWrenchSet
) -> None:
    rng = np.random.default_rng(0)
    fast = TorqueRows(base_set, robot.torque_limits, backend="compiled")
    ref = TorqueRows(base_set, robot.torque_limits, backend="numpy")
    q0 = robot.pose()
    n_limited = 0
    for _ in range(300):
        q = q0.copy()
        q[robot.arm_q_idx] += rng.normal(size=robot.n_arm) * 0.3
        t = robot.arm_terms(q)
        g = t.gravity_torques
        request = g + rng.normal(size=robot.n_arm) * rng.choice([1.0, 30.0, 300.0])
        frac = float(rng.uniform(0.3, 1.0))
        tau, s, margin, inside = fast.task_limit(t.ee_point, t.com, t.ee_jacobian, g, request, frac)
        tau_r, s_r, margin_r, inside_r = ref.task_limit(
            t.ee_point, t.com, t.ee_jacobian, g, request, frac
        )
        scale = 1.0 + np.abs(tau_r).max()
        assert np.abs(tau - tau_r).max() <= 1e-11 * scale
        assert s == pytest.approx(s_r, abs=1e-12)
        assert margin == pytest.approx(margin_r, abs=1e-9 * scale)
        assert inside == inside_r
        n_limited += s < 1.0
        A, b = (x.copy() for x in fast.update(t.ee_point, t.com, t.ee_jacobian, g, frac))
        A_r, b_r = ref.update(t.ee_point, t.com, t.ee_jacobian, g, frac)
        assert np.abs(A - A_r).max() <= 1e-12
        assert np.abs(b - b_r).max() <= 1e-10 * (1.0 + np.abs(b_r).max())
        assert np.abs(fast.N - ref.N).max() <= 1e-9 * (1.0 + np.abs(ref.N).max())
        assert fast.g_margin == pytest.approx(ref.g_margin, abs=1e-9)
        assert fast.g_margin == pytest.approx(float(np.max(A_r @ g - b_r)), abs=1e-9)
    assert 30 <= n_limited <= 270  # both the limited and the unlimited branch were compared


@needs_kernels
def test_singular_jacobian_falls_back_to_the_pseudo_inverse(
    robot: Robot, base_set: AllowableBaseWrenchSet
) -> None:
    fast = TorqueRows(base_set, robot.torque_limits, backend="compiled")
    ref = TorqueRows(base_set, robot.torque_limits, backend="numpy")
    t = robot.arm_terms(robot.pose())
    J = t.ee_jacobian.copy()
    J[:, 2] = 0.0  # a joint with no effect on the end effector: J^T has a zero row
    assert K is not None
    out = K.task_limit(
        fast._Ht, fast._h, fast._sign, J, t.ee_point, t.com, fast._ref, fast._mg,
        t.gravity_torques, t.gravity_torques + 1.0, robot.torque_limits, 0.8, np.empty(6),
    )  # fmt: skip
    assert out is None
    request = t.gravity_torques + 5.0
    a = fast.task_limit(t.ee_point, t.com, J, t.gravity_torques, request, 0.8)
    b = ref.task_limit(t.ee_point, t.com, J, t.gravity_torques, request, 0.8)
    assert np.allclose(a[0], b[0], atol=1e-12) and a[1:] == pytest.approx(b[1:])
    A, _ = fast.update(t.ee_point, t.com, J, t.gravity_torques, 0.8)
    A_r, _ = ref.update(t.ee_point, t.com, J, t.gravity_torques, 0.8)
    assert np.abs(A - A_r).max() <= 1e-12


@needs_kernels
def test_momentum_step_matches_numpy_on_a_moving_base() -> None:
    robot = load_robot("spot-arm")
    fast = MomentumObserver(robot, gain=40.0, backend="compiled")
    ref = MomentumObserver(robot, gain=40.0, backend="numpy")
    rng = np.random.default_rng(1)
    q = robot.pose()
    dq = rng.normal(size=robot.model.nv) * 0.5
    fast.reset(q, dq)
    ref.reset(q, dq)
    for _ in range(200):
        dq = dq + rng.normal(size=robot.model.nv) * 0.05
        q = pin.integrate(robot.model, q, dq * 1e-3)
        tau = rng.normal(size=robot.n_arm) * 10.0
        r = fast.update(q, dq, tau, 1e-3)
        r_ref = ref.update(q, dq, tau, 1e-3)
        assert np.abs(r - r_ref).max() <= 1e-9 * (1.0 + np.abs(r_ref).max())


@needs_kernels
def test_latches_match_numpy_with_nan_and_collision() -> None:
    th = ContactThresholds(
        contact_on=np.array([2.0, 3.0, 1.0]),
        contact_off=np.array([1.0, 1.5, 0.5]),
        collision=np.array([8.0, 9.0, 4.0]),
        on_ticks=2,
        off_ticks=4,
    )
    fast, ref = ContactDetector(th, "compiled"), ContactDetector(th, "numpy")
    rng = np.random.default_rng(2)
    for k in range(3000):
        r = rng.normal(size=3) * rng.choice([0.5, 2.0, 6.0])
        if k % 97 == 0:
            r[rng.integers(3)] = rng.choice([np.nan, np.inf, -np.inf])
        assert fast.update(r) == ref.update(r)
        assert np.array_equal(fast.exceeded, ref.exceeded)
        assert fast.in_collision == ref.in_collision
        assert fast.last_input_ok == ref.last_input_ok
        if k % 500 == 499:
            fast.reset()
            ref.reset()


@needs_kernels
def test_tick_input_check_matches_numpy(robot: Robot) -> None:
    fast = ArmController(robot, friction=0.6, min_normal_force=15.0, backend="compiled").limiter
    ref = ArmController(robot, friction=0.6, min_normal_force=15.0, backend="numpy").limiter
    rng = np.random.default_rng(3)
    nq, nv, n = robot.model.nq, robot.model.nv, robot.n_arm
    codes = {0: 0, 1: 0, 2: 0}
    for _ in range(2000):
        q = robot.pose() + np.concatenate([np.zeros(7), rng.normal(size=nq - 7) * 0.1])
        quat = rng.normal(size=4) if rng.uniform() < 0.5 else np.array([0, 0, 0, 1.0])
        q[3:7] = quat / np.linalg.norm(quat) * rng.choice([1.0, 1.0, 1.0004, 1.01])
        dq, req, meas = rng.normal(size=nv), rng.normal(size=n), rng.normal(size=n)
        arrays = [q, dq, req, meas]
        if rng.uniform() < 0.3:
            a = arrays[rng.integers(4)]
            a[rng.integers(a.size)] = rng.choice([np.nan, np.inf, -np.inf, 2e3, -2e6])
        code = fast._input_check(q, dq, req, meas)
        assert code == ref._input_check(q, dq, req, meas)
        codes[code] += 1
    assert min(codes.values()) >= 100, codes  # every answer was compared


@needs_kernels
def test_bad_arguments_raise_clear_errors() -> None:
    assert K is not None
    x = np.zeros(6)
    with pytest.raises(TypeError, match="tau_fil: expected float64"):
        K.latch_update(np.zeros(6, dtype=np.float32), x, x, None, np.zeros(6, dtype=bool))
    with pytest.raises(ValueError, match="contact_on: wrong shape"):
        K.latch_update(x, np.zeros(5), x, None, np.zeros(6, dtype=bool))
    with pytest.raises(TypeError, match="latched: expected a writable array"):
        ro = np.zeros(6, dtype=bool)
        ro.setflags(write=False)
        K.latch_update(x, x, x, None, ro)
    with pytest.raises(TypeError, match="takes 5 arguments"):
        K.latch_update(x, x, x)
    with pytest.raises(ValueError, match="Ht: expected a C-contiguous"):
        H = np.zeros((6, 10), order="F")
        v3 = np.zeros(3)
        K.task_limit(H, np.zeros(10), np.zeros(10), np.eye(6), v3, v3, v3, v3, x, x, x, 1.0, x)


@needs_kernels
def test_free_motion_limit_matches_numpy(robot: Robot, base_set: AllowableBaseWrenchSet) -> None:
    fast, ref = FreeMotionLimiter(robot, "compiled"), FreeMotionLimiter(robot, "numpy")
    rng = np.random.default_rng(4)
    q0 = robot.pose()
    observer = MomentumObserver(robot)
    scaled = infeasible = 0
    for k in range(200):
        q = q0.copy()
        q[robot.arm_q_idx] += rng.normal(size=robot.n_arm) * 0.2
        dq = np.zeros(robot.model.nv)
        dq[robot.arm_v] = rng.normal(size=robot.n_arm) * 2.0
        g = robot.arm_terms(q).gravity_torques
        request = g + rng.normal(size=robot.n_arm) * rng.choice([1.0, 30.0, 300.0])
        frac = float(rng.uniform(0.5, 1.0))
        observer.reset(q, dq)  # its (M, n) at this sample, as the controller hands them over
        dynamics = observer.last_dynamics if k % 2 else None
        # the base and legs measured moving: none, rocking, or beyond what the set allows
        a_other = rng.normal(size=fast.base_acceleration.shape) * [0.0, 1.0, 30.0][k % 3]
        fast.base_acceleration = ref.base_acceleration = a_other
        a = fast.limit(q, dq, request, base_set, frac, dynamics)
        b = ref.limit(q, dq, request, base_set, frac)
        assert np.abs(a.tau - b.tau).max() <= 1e-9 * (1.0 + np.abs(b.tau).max())
        assert a.scale == pytest.approx(b.scale, abs=1e-9)
        assert (a.adjusted, a.feasible) == (b.adjusted, b.feasible)
        scaled += a.adjusted
        infeasible += not a.feasible
    assert 20 <= scaled <= 180 and infeasible >= 10


@needs_kernels
def test_euclidean_adjuster_matches_numpy(robot: Robot, base_set: AllowableBaseWrenchSet) -> None:
    fast, ref = EuclideanAdjuster(backend="compiled"), EuclideanAdjuster(backend="numpy")
    optimizer = LowSpeedTorqueOptimizer("euclidean")
    rows = TorqueRows(base_set, robot.torque_limits)
    rng = np.random.default_rng(5)
    q0 = robot.pose()
    kinds = {"inside": 0, "exact": 0, "inexact": 0}
    for _ in range(150):
        q = q0.copy()
        q[robot.arm_q_idx] += rng.normal(size=robot.n_arm) * 0.1
        t = robot.arm_terms(q)
        g = t.gravity_torques
        A, b = (x.copy() for x in rows.update(t.ee_point, t.com, t.ee_jacobian, g, 0.85))
        stored = None
        if rng.uniform() < 0.7:  # an optimum from a nearby request, as the storage gives
            near = g + rng.normal(size=robot.n_arm) * 50.0
            stored = optimizer.optimize(Polytope(A, b), near, g)
        request = g + rng.normal(size=robot.n_arm) * rng.choice([5.0, 50.0, 500.0])
        a = fast.project(A, b, g, request, stored)
        r = ref.project(A, b, g, request, stored)  # daqp from the stored face: exact
        scale = 1.0 + np.abs(r.tau).max()
        assert a.adjusted == r.adjusted and a.margin <= 1e-9 and r.margin <= 1e-9
        if stored is None or len(stored.active) <= 1:  # the one-row face: both compute it
            assert np.abs(a.coarse - r.coarse).max() <= 1e-9 * scale
        if a.exact:
            assert np.abs(a.tau - r.tau).max() <= 1e-8 * scale
        else:  # the bounded active set stopped early: inside, and no nearer than the optimum
            assert r.exact
            assert np.linalg.norm(a.tau - request) >= np.linalg.norm(r.tau - request) - 1e-9
        kinds["inside" if not a.adjusted else "exact" if a.exact else "inexact"] += 1
    assert kinds["inside"] >= 10 and kinds["exact"] >= 50


@needs_kernels
def test_euclidean_tick_matches_numpy(robot: Robot, base_set: AllowableBaseWrenchSet) -> None:
    """The one-call Euclidean tick against the NumPy path: rows, stored optimum, answer.

    The NumPy path: the storage's lookup, TorqueRows.update, then daqp (or the separate
    compiled step, for the same stored optimum and iterations).
    """
    optimizer = LowSpeedTorqueOptimizer("euclidean")
    rng = np.random.default_rng(7)
    q0 = robot.pose()
    t0 = robot.arm_terms(q0)
    rows0 = TorqueRows(base_set, robot.torque_limits, backend="numpy")
    A0, b0 = rows0.update(t0.ee_point, t0.com, t0.ee_jacobian, t0.gravity_torques, 0.85)
    storage = TorqueStorage()
    for k in range(6):  # optima of several requests, one stance; one a request inside
        size = 0.0 if k == 2 else 60.0
        request = t0.gravity_torques + rng.normal(size=robot.n_arm) * size
        opt = optimizer.optimize(Polytope(A0, b0), request, t0.gravity_torques)
        storage.put(StoredModel(k * 0.01, q0, None, base_set, opt))
    entry = storage.latest()
    assert entry is not None
    fast_rows = TorqueRows(base_set, robot.torque_limits, backend="compiled")
    ref_rows = TorqueRows(base_set, robot.torque_limits, backend="numpy")
    fast, ref = EuclideanAdjuster(backend="compiled"), EuclideanAdjuster(backend="numpy")
    kinds = {"inside": 0, "exact": 0, "inexact": 0}
    for _ in range(150):
        q = q0.copy()
        q[robot.arm_q_idx] += rng.normal(size=robot.n_arm) * 0.1
        t = robot.arm_terms(q)
        g = t.gravity_torques
        request = g + rng.normal(size=robot.n_arm) * rng.choice([5.0, 50.0, 500.0])
        frac = float(rng.uniform(0.5, 1.0))
        a = fast.adjust(fast_rows, t, request, frac, entry, storage)
        r = ref.adjust(ref_rows, t, request, frac, entry, storage)
        assert a is not None and r is not None
        A, b = ref_rows.update(t.ee_point, t.com, t.ee_jacobian, g, frac)
        assert np.abs(fast_rows.A - A).max() <= 1e-12
        assert np.abs(fast_rows.b - b).max() <= 1e-10 * (1.0 + np.abs(b).max())
        assert np.abs(fast_rows.N - ref_rows.N).max() <= 1e-9 * (1.0 + np.abs(ref_rows.N).max())
        assert fast_rows.g_margin == pytest.approx(ref_rows.g_margin, abs=1e-9)
        assert a.adjusted == r.adjusted and a.margin <= 1e-9 and r.margin <= 1e-9
        scale = 1.0 + np.abs(r.tau).max()
        if not a.adjusted:
            assert a.tau is request and a.margin == pytest.approx(r.margin, abs=1e-9 * scale)
            kinds["inside"] += 1
            continue
        # the same stored optimum and step as the storage's lookup and the separate kernel
        stored = storage.nearest_optimum(request, base_set=base_set)
        assert stored is not None
        alone = fast.project(A.copy(), b.copy(), g, request, stored)
        assert np.abs(a.tau - alone.tau).max() <= 1e-9 * scale
        assert np.abs(a.coarse - alone.coarse).max() <= 1e-9 * scale
        assert (a.exact, a.iterations) == (alone.exact, alone.iterations)
        assert np.max(A @ a.tau - b) <= 1e-9
        d = request - g  # the kernel's scale: the limiter's formula for it
        assert a.scale == pytest.approx(min(max(float((a.tau - g) @ d / (d @ d)), 0.0), 1.0))
        if a.exact:
            assert np.abs(a.tau - r.tau).max() <= 1e-8 * scale
        else:  # cut short: no nearer than the exact answer
            assert np.linalg.norm(a.tau - request) >= np.linalg.norm(r.tau - request) - 1e-9
        kinds["exact" if a.exact else "inexact"] += 1
    assert kinds["inside"] >= 10 and kinds["exact"] >= 50


@needs_kernels
def test_euclidean_tick_without_optima_or_with_g_outside(
    robot: Robot, base_set: AllowableBaseWrenchSet
) -> None:
    """No stored optimum: the step starts from the most violated row. g(q) outside: None."""
    t = robot.arm_terms(robot.pose())
    g = t.gravity_torques
    storage = TorqueStorage()
    storage.put(StoredModel(0.0, robot.pose(), None, base_set, None))
    entry = storage.latest()
    assert entry is not None
    rows = TorqueRows(base_set, robot.torque_limits, backend="compiled")
    ref_rows = TorqueRows(base_set, robot.torque_limits, backend="numpy")
    fast, ref = EuclideanAdjuster(backend="compiled"), EuclideanAdjuster(backend="numpy")
    request = g + 400.0
    a = fast.adjust(rows, t, request, 0.8, entry, storage)
    r = ref.adjust(ref_rows, t, request, 0.8, entry, storage)
    assert a is not None and r is not None and a.adjusted and r.adjusted and r.exact
    A, b = ref_rows.update(t.ee_point, t.com, t.ee_jacobian, g, 0.8)
    alone = fast.project(A.copy(), b.copy(), g, request, None)
    assert np.abs(a.tau - alone.tau).max() <= 1e-9 * (1.0 + np.abs(r.tau).max())
    assert np.max(A @ a.tau - b) <= 1e-9
    if a.exact:
        assert np.abs(a.tau - r.tau).max() <= 1e-8 * (1.0 + np.abs(r.tau).max())
    else:  # a far request can need more rows than max_iterations: no nearer than exact
        assert np.linalg.norm(a.tau - request) >= np.linalg.norm(r.tau - request) - 1e-9
    # a zero row (it constrains nothing) stays zero, as the reference leaves it
    H, h = base_set.rows.copy(), base_set.row_offsets.copy()
    H[3], h[3] = 0.0, 1.0
    zero = dataclasses.replace(base_set, rows=H, row_offsets=h)
    z_fast = TorqueRows(zero, robot.torque_limits, backend="compiled")
    z_ref = TorqueRows(zero, robot.torque_limits, backend="numpy")
    a = fast.adjust(z_fast, t, request, 0.8, entry, storage)
    r = ref.adjust(z_ref, t, request, 0.8, entry, storage)
    assert a is not None and r is not None
    A, b = z_ref.update(t.ee_point, t.com, t.ee_jacobian, g, 0.8)
    assert not A[3].any() and np.abs(z_fast.A - A).max() <= 1e-12
    assert np.abs(z_fast.b - b).max() <= 1e-10 * (1.0 + np.abs(b).max())
    # g(q) beyond an actuator limit: outside the model, nothing adjusted
    limits = np.abs(g) * 0.5 + 1e-3
    low = TorqueRows(base_set, limits, backend="compiled")
    low_ref = TorqueRows(base_set, limits, backend="numpy")
    assert fast.adjust(low, t, request, 0.8, entry, storage) is None
    assert ref.adjust(low_ref, t, request, 0.8, entry, storage) is None
    assert low.g_margin > 0.0 and low.g_margin == pytest.approx(low_ref.g_margin, abs=1e-9)


@needs_kernels
def test_coarse_step_matches_numpy() -> None:
    fast, ref = TaskAdjuster("compiled"), TaskAdjuster("numpy")
    rng = np.random.default_rng(6)
    hits = 0
    for _ in range(2000):
        normal = rng.normal(size=6)
        plane = HalfSpace(normal / np.linalg.norm(normal), float(rng.normal()))
        g, request = rng.normal(size=6), rng.normal(size=6) * 3.0
        a = fast._coarse_step(plane, g, request)
        r = ref._coarse_step(plane, g, request)
        assert (a is None) == (r is None)
        if a is not None and r is not None:
            hits += 1
            assert np.abs(a - r).max() <= 1e-12 * (1.0 + np.abs(r).max())
    assert 500 <= hits <= 1500


@needs_kernels
def test_joint_stop_filter_matches_numpy(robot: Robot) -> None:
    fast = ArmController(robot, friction=0.6, min_normal_force=15.0, backend="compiled").limiter
    ref = ArmController(robot, friction=0.6, min_normal_force=15.0, backend="numpy").limiter
    lo = robot.model.lowerPositionLimit[robot.arm_q_idx]
    hi = robot.model.upperPositionLimit[robot.arm_q_idx]
    rng = np.random.default_rng(8)
    dropped = 0
    for _ in range(1000):
        q = robot.pose()
        # each joint at random: inside its range, near a stop, or past it
        where = rng.integers(3, size=robot.n_arm)
        near = np.where(rng.uniform(size=robot.n_arm) < 0.5, lo, hi)
        q_arm = np.where(where == 0, (lo + hi) / 2, near + rng.normal(size=robot.n_arm) * 0.01)
        q[robot.arm_q_idx] = q_arm
        residual = rng.normal(size=robot.n_arm)
        if rng.uniform() < 0.1:
            residual[rng.integers(robot.n_arm)] = np.nan
        a = fast._without_joint_stops(q, residual)
        r = ref._without_joint_stops(q, residual)
        np.testing.assert_array_equal(a, r)
        dropped += int(np.sum((a == 0.0) & (residual != 0.0)))
    assert dropped >= 500  # the stops were exercised


@needs_kernels
def test_rate_filter_matches_numpy(robot: Robot) -> None:
    fast, ref = FreeMotionLimiter(robot, "compiled"), FreeMotionLimiter(robot, "numpy")
    rng = np.random.default_rng(9)
    for k in range(500):
        dq = rng.normal(size=robot.model.nv)
        dt = 1e-3 if k % 50 else float(rng.uniform(5e-4, 2e-3))  # a new dt refreshes the gains
        fast.observe(dq, dt)
        ref.observe(dq, dt)
        np.testing.assert_array_equal(fast.base_acceleration, ref.base_acceleration)
    assert np.abs(ref.base_acceleration).max() > 1.0


@needs_kernels
def test_coplanar_facets_match_numpy_on_spot_arms_stance() -> None:
    """The base-rate kernel: spot-arm's standing feet, flat and with one foot in swing."""
    from steadyarm.stabilizer import coplanar_points
    from steadyarm.stabilizer.contact_surfaces import ContactSurface, PointContact
    from tests.stabilizer.test_coplanar_points import assert_same_rows

    robot = load_robot("spot-arm")
    feet = np.array(robot.evaluate(robot.pose()).foot_points, dtype=float)
    feet[:, 2] = feet[:, 2].mean()
    contacts: list[ContactSurface] = [
        PointContact(position=p, friction=0.6, min_normal_force=15.0) for p in feet
    ]
    for stance, sides in ((contacts, 8), (contacts[:3], 8), (contacts, 4)):
        fast = coplanar_points.facets(stance, sides, backend="compiled")
        ref = coplanar_points.facets(stance, sides, backend="numpy")
        assert fast is not None and ref is not None and len(ref) > 20
        assert_same_rows(fast, ref)


@needs_kernels
def test_coplanar_facets_bad_arguments_raise_clear_errors() -> None:
    assert K is not None
    R, P, mu, G = np.eye(3), np.zeros((4, 3)), np.full(4, 0.6), np.zeros((32, 6))
    with pytest.raises(ValueError, match="points: 1 to 4 feet"):
        K.coplanar_facets(R, np.zeros((5, 3)), np.full(5, 0.6), np.zeros((40, 6)), 8)
    with pytest.raises(ValueError, match="sides: 3 to 64"):
        K.coplanar_facets(R, P, mu, np.zeros((8, 6)), 2)
    with pytest.raises(ValueError, match="sides: 3 to 64"):
        K.coplanar_facets(R, P, mu, np.zeros((260, 6)), 65)
    with pytest.raises(ValueError, match="G: wrong shape"):
        K.coplanar_facets(R, P, mu, G, 4)
    with pytest.raises(ValueError, match="friction: wrong shape"):
        K.coplanar_facets(R, P, np.full(3, 0.6), G, 8)
    with pytest.raises(TypeError, match="R: expected float64"):
        K.coplanar_facets(np.eye(3, dtype=np.float32), P, mu, G, 8)
    with pytest.raises(TypeError, match="sides: expected an int"):
        K.coplanar_facets(R, P, mu, G, "8")
    with pytest.raises(TypeError, match="takes 5 arguments"):
        K.coplanar_facets(R, P, mu, G)
