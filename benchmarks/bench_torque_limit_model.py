"""Time to build the joint-torque-limit model for spot-arm, against the 5 ms budget of 200 Hz.

Prints median and p99 for: a cold build (the stance's contact wrench set rebuilt) and
a warm build (same stance, arm moved: the set reused), with ratios to the budget and to a
baseline measured in the same run (one 6x6 ``np.linalg.solve``).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from steadyarm import load_robot
from steadyarm.stabilizer import BaseEvaluator, TorqueModeler

BUDGET_S = 0.005


def timed(fn: Callable[[int], object], n: int) -> np.ndarray:
    out = np.empty(n)
    for k in range(n):
        t0 = time.perf_counter()
        fn(k)
        out[k] = time.perf_counter() - t0
    return out


def main() -> None:
    robot = load_robot("spot-arm")
    q0 = robot.pose()
    rng = np.random.default_rng(0)
    arm_q = q0[robot.arm_q_idx] + 0.05 * rng.normal(size=(2000, robot.n_arm))
    leg = robot.model.joints[robot.model.getJointId("fl_hx")].idx_q

    def warm_setup() -> TorqueModeler:
        ev = BaseEvaluator(robot, friction=0.6, min_normal_force=15.0, foot_tolerance=1e-3)
        return TorqueModeler(robot, ev)

    warm = warm_setup()

    def warm_build(k: int) -> None:
        q = q0.copy()
        q[robot.arm_q_idx] = arm_q[k]
        warm.build(robot.evaluate(q))

    cold = TorqueModeler(
        robot, BaseEvaluator(robot, friction=0.6, min_normal_force=15.0, foot_tolerance=0.0)
    )

    def cold_build(k: int) -> None:
        q = q0.copy()
        q[leg] += 1e-4 * (k % 50)  # the stance changes every call
        cold.build(robot.evaluate(q))

    M = rng.normal(size=(6, 6)) + 6 * np.eye(6)
    v = rng.normal(size=6)
    base = timed(lambda k: np.linalg.solve(M, v), 5000)
    evaluate_only = timed(lambda k: robot.evaluate(q0), 2000)
    warm_build(0)
    w = timed(warm_build, 2000)
    c = timed(cold_build, 200)
    print(f"baseline np.linalg.solve 6x6: median {np.median(base) * 1e6:.1f} us")
    rows = [
        ("robot.evaluate (kinematics)", evaluate_only),
        ("model build, warm", w),
        ("model build, cold", c),
    ]
    print(f"{'':32s} {'median':>10s} {'p99':>10s} {'median/budget':>14s} {'median/baseline':>16s}")
    for name, t in rows:
        med, p99 = np.median(t), np.percentile(t, 99)
        print(
            f"{name:32s} {med * 1e3:8.3f}ms {p99 * 1e3:8.3f}ms {med / BUDGET_S:14.3f}"
            f" {med / np.median(base):16.1f}"
        )
    print(
        f"contact-set builds in the warm run: {warm.base_evaluator.contact_set_builds} "
        f"(rows in the torque polytope: {warm.build(robot.evaluate(q0)).polytope.n_rows})"
    )


if __name__ == "__main__":
    main()
