"""Arm limiter benchmark: one stream of in-contact ticks on spot-arm, everything in one run.

Prints arm_tick and base_tick times, the high-speed adjuster against exact QP solvers (daqp,
and clarabel/osqp/proxsuite when installed) and SciPy's SLSQP (the patent's SQP) projecting
the same requests onto the same model rows, their ratios, and the adjusted-vs-exact error.
Times are also given as ratios to a baseline measured in this process (a 6x6 np.linalg.solve).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from tqdm import tqdm

from steadyarm import load_robot
from steadyarm.controller import ArmController
from steadyarm.sets import Polytope
from steadyarm.stabilizer.torque_modeler import joint_torque_rows
from steadyarm.stabilizer.torque_optimizer import LowSpeedTorqueOptimizer

TICKS = 4000


def stats(t: np.ndarray) -> tuple[float, float]:
    return float(np.median(t) * 1e6), float(np.percentile(t, 99) * 1e6)


def timed(fn: Callable[[], object], n: int = 3000) -> np.ndarray:
    out = np.empty(n)
    for k in range(n):
        t0 = time.perf_counter()
        fn()
        out[k] = time.perf_counter() - t0
    return out


def row(name: str, med: float, p99: float, ratio: float, outside: int) -> None:
    print(f"{name:26s}{med:10.1f}{p99:10.1f}{ratio:13.2f}{outside:9d}")


def other_solvers() -> dict[str, Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]]:
    """Exact QP solvers at their default tolerances, where installed."""
    solvers: dict[str, Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]] = {}
    try:
        import clarabel
        import scipy.sparse as sp

        def clarabel_solve(A: np.ndarray, b: np.ndarray, r: np.ndarray) -> np.ndarray:
            n = A.shape[1]
            s = clarabel.DefaultSettings()
            s.verbose = False
            sol = clarabel.DefaultSolver(
                sp.csc_matrix(np.eye(n)),
                -r,
                sp.csc_matrix(A),
                b,
                [clarabel.NonnegativeConeT(len(b))],
                s,
            ).solve()
            return np.array(sol.x)

        solvers["clarabel"] = clarabel_solve
    except ImportError:
        pass
    try:
        import osqp
        import scipy.sparse as sp

        def osqp_solve(A: np.ndarray, b: np.ndarray, r: np.ndarray) -> np.ndarray:
            m = osqp.OSQP()
            m.setup(
                sp.csc_matrix(np.eye(A.shape[1])),
                -r,
                sp.csc_matrix(A),
                -np.inf * np.ones(len(b)),
                b,
                verbose=False,
            )
            return np.array(m.solve().x)

        solvers["osqp"] = osqp_solve
    except ImportError:
        pass
    try:
        import proxsuite

        def prox_solve(A: np.ndarray, b: np.ndarray, r: np.ndarray) -> np.ndarray:
            n = A.shape[1]
            qp = proxsuite.proxqp.dense.QP(n, 0, A.shape[0])
            qp.init(np.eye(n), -r, None, None, A, -1e20 * np.ones(len(b)), b)
            qp.solve()
            return np.array(qp.results.x)

        solvers["proxsuite"] = prox_solve
    except ImportError:
        pass
    return solvers


def main() -> None:
    robot = load_robot("spot-arm")
    q0 = robot.pose()
    dq = np.zeros(robot.model.nv)
    rng = np.random.default_rng(0)
    M = rng.normal(size=(6, 6)) + 6 * np.eye(6)
    v = rng.normal(size=6)
    base = timed(lambda: np.linalg.solve(M, v), 5000)
    baseline = float(np.median(base))
    print(f"baseline 6x6 np.linalg.solve: median {baseline * 1e6:.1f} us (ratios below are to it)")

    # The stream: arm pose drifting, requests around and beyond the boundary. Built first, so
    # the timed loops below hold nothing but the controller's own work.
    planner = ArmController(robot, friction=0.6, min_normal_force=15.0)
    planner.base_tick(q0, None, t=0.0)  # the stance's contact set is built once, here
    entry0 = planner.storage.latest()
    assert entry0 is not None
    direction = rng.normal(size=6)
    stream: list[tuple[np.ndarray, np.ndarray]] = []
    for k in range(TICKS):
        q = q0.copy()
        q[robot.arm_q_idx] += 0.05 * np.sin(2 * np.pi * 0.5 * k * 1e-3 + np.arange(6))
        terms = robot.arm_terms(q)
        g = terms.gravity_torques
        direction += 0.05 * rng.normal(size=6)
        d = direction / np.linalg.norm(direction)
        A, b, _ = joint_torque_rows(
            entry0.base_set,
            terms.ee_point,
            terms.com,
            terms.ee_jacobian,
            g,
            robot.torque_limits,
            planner.limit_fraction,
        )
        s_max = Polytope(A, b).ray_limit(g, d)
        stream.append((q, g + rng.uniform(0.5, 2.0) * s_max * d))

    results = {}
    split_times = {}
    handed_by: dict[str, list] = {}
    for projection in ("task", "euclidean"):
        # as deployed (steadyarm.realtime): base ticks run elsewhere and hand their results
        # over; here they are computed ahead, one per 5 arm ticks
        base_side = ArmController(robot, friction=0.6, min_normal_force=15.0, projection=projection)
        handed = []
        for k in tqdm(range(0, TICKS, 5), desc=f"base ticks ({projection})", unit="tick"):
            base_side.base_tick(stream[k][0], stream[k][1], t=k * 1e-3)
            handed.append(base_side.storage.latest())
        handed_by[projection] = handed
        arm_side = ArmController(robot, friction=0.6, min_normal_force=15.0, projection=projection)
        times = np.empty(TICKS)
        for k, (q, request) in enumerate(stream):
            if k % 5 == 0:
                arm_side.receive_base_update(handed[k // 5])
            t0 = time.perf_counter()
            arm_side.arm_tick(q, dq, request, request, contact=True, t=k * 1e-3)
            times[k] = time.perf_counter() - t0
        split_times[projection] = times

        # both loops interleaved in one thread: every 5th tick also runs base_tick
        ctrl = ArmController(robot, friction=0.6, min_normal_force=15.0, projection=projection)
        ctrl.base_tick(q0, None, t=0.0)
        records, arm_times, base_times = [], [], []
        for k, (q, request) in enumerate(tqdm(stream, desc=f"stream ({projection})", unit="tick")):
            if k % 5 == 0:
                t0 = time.perf_counter()
                ctrl.base_tick(q, request, t=k * 1e-3)
                base_times.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            cmd = ctrl.arm_tick(q, dq, request, request, contact=True, t=k * 1e-3)
            arm_times.append(time.perf_counter() - t0)
            records.append((q, request, cmd.tau, ctrl.storage.nearest_optimum(request)))
        results[projection] = (ctrl, records, np.array(arm_times), np.array(base_times))
    # free motion: the same poses with the arm moving, no contact, free-motion limiter on
    free_ctrl = ArmController(robot, friction=0.6, min_normal_force=15.0)
    free_ctrl.base_tick(q0, None, t=0.0)
    free_times = np.empty(TICKS)
    for k, (q, request) in enumerate(stream):
        vel = np.zeros(robot.model.nv)
        vel[robot.arm_v] = 0.3 * np.cos(2 * np.pi * 0.5 * k * 1e-3 + np.arange(6))
        t0 = time.perf_counter()
        free_ctrl.arm_tick(q, vel, request, request, contact=False, t=0.0)
        free_times[k] = time.perf_counter() - t0

    # The machine's own tail: a fixed NumPy job as long as the median arm tick, timed the same
    # way. On a shared VM its p99 is 2-4x its median; arm_tick's tail is to be read against it.
    one = float(np.median(timed(lambda: np.linalg.solve(M, v), 2000)))  # the machine now
    reps = max(1, round(float(np.median(split_times["task"])) / one))
    fixed = timed(lambda: [np.linalg.solve(M, v) for _ in range(reps)], TICKS)

    # The same ticks again, both projections and the fixed job interleaved tick by tick: a burst
    # of load on this shared machine then hits all three alike (each loop above ran alone). The
    # two share the robot's Pinocchio data, warm for the second: they take turns going first.
    sides = {
        p: ArmController(robot, friction=0.6, min_normal_force=15.0, projection=p)
        for p in ("task", "euclidean")
    }
    inter = {name: np.empty(TICKS) for name in ("task", "euclidean", "fixed")}
    for k, (q, request) in enumerate(stream):
        turn = list(sides.items())
        for projection, side in turn if k % 2 == 0 else turn[::-1]:
            if k % 5 == 0:
                side.receive_base_update(handed_by[projection][k // 5])
            t0 = time.perf_counter()
            side.arm_tick(q, dq, request, request, contact=True, t=k * 1e-3)
            inter[projection][k] = time.perf_counter() - t0
        t0 = time.perf_counter()
        for _ in range(reps):
            np.linalg.solve(M, v)
        inter["fixed"][k] = time.perf_counter() - t0

    # the model rows each tick was limited on, for the comparisons below
    cases = []
    for q_k, request_k, tau_k, stored_k in records:
        terms = robot.arm_terms(q_k)
        A, b, _ = joint_torque_rows(
            entry0.base_set,
            terms.ee_point,
            terms.com,
            terms.ee_jacobian,
            terms.gravity_torques,
            robot.torque_limits,
            planner.limit_fraction,
        )
        cases.append((A, b, terms.gravity_torques, request_k, tau_k, stored_k))

    print()
    print(f"{'':44s}{'median us':>10s}{'p99 us':>10s}{'median/baseline':>17s}")
    for projection, (_ctrl, _rec, at, bt) in results.items():
        for name, t in (
            (f"arm_tick ({projection}), base ticks elsewhere", split_times[projection]),
            (f"arm_tick ({projection}), base ticks interleaved", at),
            (f"base_tick ({projection})", bt),
        ):
            med, p99 = stats(t)
            print(f"{name:44s}{med:10.1f}{p99:10.1f}{np.median(t) / baseline:17.1f}")
    med, p99 = stats(free_times)
    name = "arm_tick (free motion, limiter on)"
    print(f"{name:44s}{med:10.1f}{p99:10.1f}{np.median(free_times) / baseline:17.1f}")
    med, p99 = stats(fixed)
    name = f"fixed job: {reps} x 6x6 solve (machine tail)"
    print(f"{name:44s}{med:10.1f}{p99:10.1f}{np.median(fixed) / baseline:17.1f}")
    task_p99 = float(np.percentile(split_times["task"], 99))
    fixed_p99 = float(np.percentile(fixed, 99))
    print(
        f"arm_tick (task) p99 / fixed job p99: {task_p99 / fixed_p99:.2f} "
        "(1.0: arm_tick's tail is the machine's)"
    )
    eu = split_times["euclidean"]
    eu_p99 = float(np.percentile(eu, 99))
    print(
        "arm_tick (euclidean), base ticks elsewhere, against the task tick and the fixed job: "
        f"median {np.median(eu) / np.median(split_times['task']):.2f}x / "
        f"{np.median(eu) / np.median(fixed):.2f}x, "
        f"p99 {eu_p99 / task_p99:.2f}x / {eu_p99 / fixed_p99:.2f}x"
    )

    (t_med, t_p99), (e_med, e_p99), (f_med, f_p99) = (stats(inter[k]) for k in inter)
    print(
        "interleaved tick by tick, median / p99 us: "
        f"task {t_med:.1f} / {t_p99:.1f}, euclidean {e_med:.1f} / {e_p99:.1f}, "
        f"fixed job {f_med:.1f} / {f_p99:.1f}; euclidean p99 / task p99 {e_p99 / t_p99:.2f}, "
        f"/ fixed job p99 {e_p99 / f_p99:.2f}"
    )

    # the adjuster alone against exact solvers on the same rows and requests
    ctrl, _records, _at, _bt = results["euclidean"]
    adjuster = ctrl.limiter.adjuster
    P_cache = [Polytope(A, b) for A, b, *_ in cases]
    t_adj, t_daqp, errs, exact_flags, outside = [], [], [], [], 0
    for (A, b, g, request, _tau, stored), P in zip(cases, P_cache, strict=True):
        t0 = time.perf_counter()
        adj = adjuster.project(A, b, g, request, stored)
        t_adj.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        ex = P.project(request).point
        t_daqp.append(time.perf_counter() - t0)
        outside += np.max(A @ adj.tau - b) > 1e-9
        scale = max(float(np.linalg.norm(request - ex)), 1e-12)
        errs.append(float(np.linalg.norm(adj.tau - ex)) / scale)
        exact_flags.append(adj.exact)
    errs_a, flags = np.array(errs), np.array(exact_flags)
    print()
    print(f"Euclidean projection onto the model ({len(cases)} requests, {A.shape[0]} rows):")
    print(f"{'':26s}{'median us':>10s}{'p99 us':>10s}{'vs adjuster':>13s}{'outside':>9s}")
    adj_med = float(np.median(t_adj))
    med, p99 = stats(np.array(t_adj))
    print(f"{'high-speed adjuster':26s}{med:10.1f}{p99:10.1f}{1.0:13.2f}{outside:9d}")
    med, p99 = stats(np.array(t_daqp))
    row("daqp (checked, polished)", med, p99, float(np.median(t_daqp)) / adj_med, 0)
    subset = cases[:: max(1, len(cases) // 300)]
    for name, solve in other_solvers().items():
        ts, out = [], 0
        for A, b, _g, request, *_ in subset:
            t0 = time.perf_counter()
            x = solve(A, b, request)
            ts.append(time.perf_counter() - t0)
            out += np.max(A @ x - b) > 1e-9
        med, p99 = stats(np.array(ts))
        row(name + " (default tol)", med, p99, float(np.median(ts)) / adj_med, out)
    opt = LowSpeedTorqueOptimizer("euclidean", "sqp")
    ts = []
    for (_A, _b, g, request, *_), P in list(zip(cases, P_cache, strict=True))[
        :: max(1, len(cases) // 100)
    ]:
        t0 = time.perf_counter()
        opt.optimize(P, request, g)
        ts.append(time.perf_counter() - t0)
    med, p99 = stats(np.array(ts))
    print(
        f"{'SciPy SLSQP (the SQP)':26s}{med:10.1f}{p99:10.1f}{np.median(ts) / adj_med:13.2f}{0:9d}"
    )
    print()
    print(
        "adjusted vs exact, relative to the size of the correction: "
        f"median {np.median(errs_a):.2e}, p99 {np.percentile(errs_a, 99):.2e}, "
        f"max {errs_a.max():.2e}; "
        f"certified exact on {flags.mean() * 100:.1f}% of ticks (max error there "
        f"{errs_a[flags].max() if flags.any() else float('nan'):.1e}); outputs outside: {outside}"
    )
    # what the Euclidean arm_tick itself sent (the interleaved run), against the exact answer
    tick_errs, tick_outside = [], 0
    for (A, b, _g, request, tau, _stored), P in zip(cases, P_cache, strict=True):
        if np.max(A @ request - b) <= 0.0:
            continue  # inside: the request is its own projection
        ex = P.project(request).point
        tick_outside += np.max(A @ tau - b) > 1e-9
        tick_errs.append(float(np.linalg.norm(tau - ex)) / float(np.linalg.norm(request - ex)))
    te = np.array(tick_errs)
    print(
        f"arm_tick (euclidean) output vs exact on its {len(te)} requests outside, relative to "
        f"the correction: median {np.median(te):.2e}, p99 {np.percentile(te, 99):.2e}, "
        f"max {te.max():.2e}, over 5 %: {int((te > 0.05).sum())}; outside: {tick_outside}"
    )
    for projection, (ctrl, *_rest) in results.items():
        print(
            f"diagnostics ({projection}): adjusted {ctrl.diagnostics.adjusted}, "
            f"inexact {ctrl.diagnostics.inexact}, faults {ctrl.diagnostics.faults}"
        )


if __name__ == "__main__":
    main()
