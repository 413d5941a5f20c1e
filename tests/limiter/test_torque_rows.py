"""The model's rows at the arm's pose: reused per stance, the same as a fresh build."""

from __future__ import annotations

import pickle

import numpy as np

from steadyarm import load_robot
from steadyarm.controller import ArmController
from steadyarm.limiter.torque_rows import TorqueRows


def test_torque_rows_are_reused_for_an_unchanged_stance() -> None:
    """A base tick on the same stance, even through pickling, keeps the rows' buffers."""
    robot = load_robot("spot-arm")
    ctrl = ArmController(robot, friction=0.6, min_normal_force=15.0)
    q = robot.pose()
    ctrl.base_tick(q, None, t=0.0)
    first = ctrl.storage.latest()
    q2 = q.copy()
    q2[robot.arm_q_idx] += 0.2  # the arm moves, the feet stay
    ctrl.base_tick(q2, None, t=0.005)
    second = ctrl.storage.latest()
    assert first is not None and second is not None
    rows = TorqueRows(first.base_set, robot.torque_limits)
    copied = pickle.loads(pickle.dumps(second.base_set))
    assert copied.rows is not first.base_set.rows
    assert rows.rebase(copied) is rows and rows.base is copied
    t = robot.arm_terms(q2)
    A, b = (x.copy() for x in rows.update(t.ee_point, t.com, t.ee_jacobian, t.gravity_torques, 0.9))
    fresh = TorqueRows(second.base_set, robot.torque_limits)
    A2, b2 = fresh.update(t.ee_point, t.com, t.ee_jacobian, t.gravity_torques, 0.9)
    assert np.array_equal(A, A2) and np.array_equal(b, b2)
    moved = pickle.loads(pickle.dumps(second.base_set))
    object.__setattr__(moved, "rows", moved.rows * 1.0000001)  # another stance
    assert rows.rebase(moved) is not rows
