"""The arm tick's rigid-body terms: TickDynamics' two compiled calls against Pinocchio's six.

For each built-in robot: the arm terms (``computeFrameJacobian``, ``updateFramePlacement``,
``computeGeneralizedGravity``, ``centerOfMass`` on the whole model) and the arm dynamics
(``crba``, ``nonLinearEffects`` on the arm's branch), per call [us] (best of 7 repeats of 2000
calls), and as ratios to a 6x6 ``np.linalg.solve`` timed in this process, before and after.

    .venv/bin/python benchmarks/bench_tick_dynamics.py
"""

from __future__ import annotations

import sys
import timeit
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # this checkout's package

from steadyarm import load_robot
from steadyarm.robot.arm_branch import arm_branch
from steadyarm.robot.tick_dynamics import TickDynamics

ROBOTS = ["spot-arm", "b1-z1", "anymal-kinova", "g1"]
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
POSITION = pin.KinematicLevel.POSITION


def per_call(fn: Callable[[], object], number: int = 2000) -> float:
    """Best per-call time of 7 repeats [us]."""
    return min(timeit.repeat(fn, number=number, repeat=7)) / number * 1e6


def bench_robot(name: str, rng: np.random.Generator, base: float) -> None:
    """One robot's line: per-call times [us] and their ratios to ``base``."""
    robot = load_robot(name)
    model, data, frame, arm = robot.model, robot.data, robot.ee_point_frame_id, robot.arm_v
    branch = arm_branch(model, robot.arm_joints)
    assert branch is not None
    bmodel = branch.model
    bdata = bmodel.createData()
    terms = TickDynamics.build(model, robot.arm_joints, frame, backend="compiled")
    dynamics = TickDynamics.build(bmodel, robot.arm_joints, backend="compiled")
    assert terms is not None and dynamics is not None
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    dq = rng.normal(size=model.nv)
    qb, dqb = q[branch.q_index], dq[branch.v_index]
    ee, com = np.empty(3), np.empty(3)
    J, g = np.empty((6, terms.n_arm)), np.empty(terms.n_arm)
    R = np.empty((3, 3))
    M, n = np.zeros((bmodel.nv, bmodel.nv)), np.empty(bmodel.nv)

    def pin_terms() -> None:
        pin.computeFrameJacobian(model, data, q, frame, LWA)[:, arm]
        pin.updateFramePlacement(model, data, frame)
        pin.computeGeneralizedGravity(model, data, q)[arm]
        pin.centerOfMass(model, data, POSITION, False)

    def pin_dynamics() -> None:
        pin.crba(bmodel, bdata, qb)
        pin.nonLinearEffects(bmodel, bdata, qb, dqb)

    t = [
        per_call(pin_terms),
        per_call(lambda: terms.arm_terms(q, ee, com, J, g, R)),
        per_call(pin_dynamics),
        per_call(lambda: dynamics.arm_dynamics(qb, dqb, M, n)),
    ]
    ratios = " ".join(f"{x / base:.2f}" for x in t)
    print(f"{name:15s}{t[0]:10.2f}{t[1]:7.2f}{t[2]:9.2f}{t[3]:7.2f}   {ratios}")


def main() -> None:
    rng = np.random.default_rng(0)
    A, b = rng.normal(size=(6, 6)) + 6 * np.eye(6), np.ones(6)
    base = per_call(lambda: np.linalg.solve(A, b))
    print(f"baseline 6x6 np.linalg.solve: {base:.2f} us")
    print(f"{'robot':15s}{'terms pin':>10s}{'ours':>7s}{'dyn pin':>9s}{'ours':>7s}   [us]; ratios")
    for name in ROBOTS:
        bench_robot(name, rng, base)
    print(f"baseline 6x6 np.linalg.solve: {per_call(lambda: np.linalg.solve(A, b)):.2f} us")


if __name__ == "__main__":
    main()
