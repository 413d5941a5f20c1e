"""The Euclidean adjuster's fine step: compiled dual active set, daqp warm-started, daqp cold.

Two sets of cases, the same rows, stored optima and requests for every method:

- ``near``: rows at poses drifting 0.05 rad, the stored optimum of a nearby request at the same
  pose, a request 20-200 N m from g (outside);
- ``hard``: a stream of in-contact requests around and beyond the boundary (0.5-8 times the
  distance to it along a wandering direction) at a pose swinging by 0.3 rad, the stored optimum
  that of the request 50 ticks earlier at its own pose (a base tick every 50 arm ticks).

Times as medians and p99 and as ratios to a fixed job (five 6x6 solves) timed in this process;
answers checked against the exact projection (Polytope.project: daqp cold, polished), the error
relative to the exact answer's step (|tau - p| / |r - p|): its p99, its worst and how many
cases are more than 5 % off. The NumPy backend's fine step (also the compiled one's beyond six
joints) is daqp warm-started from the stored optimum's active rows.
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
from steadyarm.robot import Robot
from steadyarm.sets import Polytope
from steadyarm.stabilizer.base_stabilizer import BaseStabilizer
from steadyarm.stabilizer.torque_optimizer import LowSpeedTorqueOptimizer, OptimizedTorque

CASES = 3000
Case = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, OptimizedTorque | None]


def spot_arm() -> tuple[Robot, TorqueRows]:
    """spot-arm and its default stance's rows."""
    robot = load_robot("spot-arm")
    stabilizer = BaseStabilizer(robot, StanceParams(0.6, 15.0), LimiterParams())
    _, entry = stabilizer.tick(robot.pose(), None, 0.0)
    assert entry is not None
    return robot, TorqueRows(entry.base_set, robot.torque_limits, backend="numpy")


def make_cases(rng: np.random.Generator) -> list[Case]:
    """Rows at drifting poses, a stored optimum of a nearby request, a request outside."""
    robot, rows = spot_arm()
    optimizer = LowSpeedTorqueOptimizer("euclidean")
    cases: list[Case] = []
    q0 = robot.pose()
    for _ in tqdm(range(CASES), desc="near cases", unit="case"):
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


def make_stream(rng: np.random.Generator, lag: int = 50) -> list[Case]:
    """A swinging pose, requests 0.5-8x the boundary, the optimum of ``lag`` ticks ago."""
    robot, rows = spot_arm()
    optimizer = LowSpeedTorqueOptimizer("euclidean")
    q0, n = robot.pose(), robot.n_arm
    phase = rng.uniform(0.0, 6.0, size=n)
    direction = rng.normal(size=n)
    cases: list[Case] = []
    stored: OptimizedTorque | None = None
    for k in tqdm(range(CASES), desc="hard stream", unit="tick"):
        q = q0.copy()
        q[robot.arm_q_idx] += 0.3 * np.sin(2 * np.pi * 2.5e-3 * k + phase)
        t = robot.arm_terms(q)
        g = t.gravity_torques
        A, b = (x.copy() for x in rows.update(t.ee_point, t.com, t.ee_jacobian, g, 0.85))
        direction += 0.3 * rng.normal(size=n)
        d = direction / np.linalg.norm(direction)
        P = Polytope(A, b)
        request = g + rng.uniform(0.5, 8.0) * P.ray_limit(g, d) * d
        if k % lag == 0:  # the base tick: its optimum serves the next `lag` arm ticks
            opt = optimizer.optimize(P, request + rng.normal(size=n) * 2.0, g)
            stored = None if opt.inside else opt
        if P.margin(request) > 0.0:
            cases.append((A, b, g, request, stored))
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


def report(name: str, cases: list[Case], methods: dict[str, Callable[[Case], np.ndarray]]) -> None:
    """Times, ratios to the fixed job and errors of every method on ``cases``."""
    M = np.random.default_rng(1).normal(size=(6, 6)) + 6 * np.eye(6)
    v = np.ones(6)
    fixed = np.array([timed(lambda: [np.linalg.solve(M, v) for _ in range(5)]) for _ in cases])
    base = float(np.median(fixed))
    exact = [Polytope(A, b).project(r).point for A, b, _g, r, _s in cases]
    print(
        f"\n{name}: {len(cases)} cases; fixed job (five 6x6 solves): median {base * 1e6:.1f} us, "
        f"p99 {np.percentile(fixed, 99) * 1e6:.1f} us"
    )
    print(
        f"{'':22s}{'median us':>10s}{'p99 us':>9s}{'/ fixed':>9s}{'outside':>9s}"
        f"{'err p99':>10s}{'err max':>10s}{'> 5 %':>7s}"
    )
    for method, fn in methods.items():
        times, errors, outside = np.empty(len(cases)), np.empty(len(cases)), 0
        for k, c in enumerate(cases):
            t0 = time.perf_counter()
            x = fn(c)
            times[k] = time.perf_counter() - t0
            A, b, _g, request, _s = c
            outside += float(np.max(A @ x - b)) > 1e-9
            gap = max(float(np.linalg.norm(request - exact[k])), 1e-12)
            errors[k] = float(np.linalg.norm(x - exact[k])) / gap
        med, p99 = np.median(times) * 1e6, np.percentile(times, 99) * 1e6
        print(
            f"{method:22s}{med:10.1f}{p99:9.1f}{np.median(times) / base:9.2f}{outside:9d}"
            f"{np.percentile(errors, 99):10.2e}{errors.max():10.2e}{int(np.sum(errors > 0.05)):7d}"
        )


def main() -> None:
    rng = np.random.default_rng(0)
    sets = {"near": make_cases(rng), "hard": make_stream(rng)}
    numpy_adj = EuclideanAdjuster(backend="numpy")
    methods: dict[str, Callable[[Case], np.ndarray]] = {
        "numpy (daqp warm)": lambda c: numpy_adj.project(*c).tau,
        "daqp cold": lambda c: daqp_warm(c[0], c[1], c[3], ()),
    }
    if kernels.built is not None:
        compiled = EuclideanAdjuster(backend="compiled")
        methods["compiled dual active set"] = lambda c: compiled.project(*c).tau
    for name, cases in sets.items():
        report(name, cases, methods)


if __name__ == "__main__":
    main()
