"""The Euclidean adjuster's fine step: compiled active set, daqp warm-started, daqp cold.

The NumPy backend's fine step (also the fallback of the compiled one on the faces it leaves:
nearly dependent rows, more than six joints) is daqp warm-started from the stored optimum's
active rows. It replaced a NumPy active set that, on these cases, took 60 us median and 353 us
p99 (2.0x the fixed job) and stopped inexact with an error p99 of 1e-3; the daqp path takes
51 / 80 us (1.7x), exact to 2e-15 (a run on a 2-core VM shared with other jobs).

Same rows, stored optima and requests for every method; times as medians and p99 and as ratios
to a fixed job (five 6x6 solves) timed in this process; answers checked against the exact
projection (Polytope.project: daqp cold, polished).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import daqp
import numpy as np
from tqdm import tqdm

from steadyarm import LimiterParams, StanceParams, kernels, load_robot
from steadyarm.limiter.torque_adjuster import EuclideanAdjuster
from steadyarm.limiter.torque_rows import TorqueRows
from steadyarm.sets import Polytope
from steadyarm.stabilizer.base_stabilizer import BaseStabilizer
from steadyarm.stabilizer.torque_optimizer import LowSpeedTorqueOptimizer, OptimizedTorque

CASES = 3000
Case = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, OptimizedTorque | None]


def make_cases(rng: np.random.Generator) -> list[Case]:
    """Rows at drifting poses, a stored optimum of a nearby request, a request outside."""
    robot = load_robot("spot-arm")
    stabilizer = BaseStabilizer(robot, StanceParams(0.6, 15.0), LimiterParams())
    _, entry = stabilizer.tick(robot.pose(), None, 0.0)
    assert entry is not None
    rows = TorqueRows(entry.base_set, robot.torque_limits, backend="numpy")
    optimizer = LowSpeedTorqueOptimizer("euclidean")
    cases: list[Case] = []
    q0 = robot.pose()
    for _ in tqdm(range(CASES), desc="cases", unit="case"):
        q = q0.copy()
        q[robot.arm_q_idx] += rng.normal(size=robot.n_arm) * 0.05
        t = robot.arm_terms(q)
        g = t.gravity_torques
        A, b = (x.copy() for x in rows.update(t.ee_point, t.com, t.ee_jacobian, g, 0.85))
        direction = rng.normal(size=robot.n_arm)
        request = g + direction * rng.choice([20.0, 60.0, 200.0])
        if Polytope(A, b).margin(request) <= 0.0:
            continue
        near = request + rng.normal(size=robot.n_arm) * 5.0
        stored = optimizer.optimize(Polytope(A, b), near, g)
        cases.append((A, b, g, request, stored if not stored.inside else None))
    return cases


def daqp_warm(
    A: np.ndarray, b: np.ndarray, request: np.ndarray, active: tuple[int, ...]
) -> np.ndarray:
    """Daqp on min |x - r|^2, A x <= b, the stored optimum's rows marked active (sense 1)."""
    sense = np.zeros(len(b), dtype=np.int32)
    sense[list(active)] = 1
    x, _f, flag, _info = daqp.solve(
        np.eye(A.shape[1]), -request, A, b, np.full(len(b), -1e30), sense, primal_tol=1e-12
    )
    if flag < 1:
        raise RuntimeError(f"daqp exit flag {flag}")
    return np.asarray(x)


def timed(fn: Callable[[], object]) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main() -> None:
    rng = np.random.default_rng(0)
    cases = make_cases(rng)
    M = rng.normal(size=(6, 6)) + 6 * np.eye(6)
    v = rng.normal(size=6)
    fixed = np.array([timed(lambda: [np.linalg.solve(M, v) for _ in range(5)]) for _ in cases])
    numpy_adj = EuclideanAdjuster(backend="numpy")
    methods: dict[str, Callable[[Case], np.ndarray]] = {
        "numpy (daqp warm)": lambda c: numpy_adj.project(*c).tau,
        "daqp cold": lambda c: daqp_warm(c[0], c[1], c[3], ()),
    }
    if kernels.built is not None:
        compiled = EuclideanAdjuster(backend="compiled")
        methods["compiled active set"] = lambda c: compiled.project(*c).tau
    base = float(np.median(fixed))
    print(
        f"{len(cases)} cases; fixed job (five 6x6 solves): median {base * 1e6:.1f} us, "
        f"p99 {np.percentile(fixed, 99) * 1e6:.1f} us"
    )
    print(f"{'':20s}{'median us':>10s}{'p99 us':>9s}{'/ fixed':>9s}{'outside':>9s}{'err p99':>10s}")
    for name, fn in methods.items():
        times, errors, outside = np.empty(len(cases)), np.empty(len(cases)), 0
        for k, c in enumerate(cases):
            t0 = time.perf_counter()
            x = fn(c)
            times[k] = time.perf_counter() - t0
            A, b, _g, request, _s = c
            outside += float(np.max(A @ x - b)) > 1e-9
            exact = Polytope(A, b).project(request).point
            gap = max(float(np.linalg.norm(request - exact)), 1e-12)
            errors[k] = float(np.linalg.norm(x - exact)) / gap
        med, p99 = np.median(times) * 1e6, np.percentile(times, 99) * 1e6
        print(
            f"{name:20s}{med:10.1f}{p99:9.1f}{np.median(times) / base:9.2f}{outside:9d}"
            f"{np.percentile(errors, 99):10.2e}"
        )


if __name__ == "__main__":
    main()
