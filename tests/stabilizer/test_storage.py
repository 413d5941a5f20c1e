"""Storage: immutable snapshots, bounded capacity, nearest stored optimum."""

from __future__ import annotations

import numpy as np

from steadyarm import load_robot, torque_limit_model
from steadyarm.stabilizer.storage import StoredModel, TorqueStorage
from steadyarm.stabilizer.torque_optimizer import LowSpeedTorqueOptimizer

ROBOT = load_robot("spot-arm")
MODEL = torque_limit_model(ROBOT, ROBOT.pose(), friction=0.6, min_normal_force=15.0)


def entry(t: float, request: np.ndarray) -> StoredModel:
    opt = LowSpeedTorqueOptimizer("task").optimize(MODEL.polytope, request, MODEL.gravity_torques)
    return StoredModel(t, MODEL.state.q, MODEL, MODEL.base_set, opt)


def test_snapshot_is_not_changed_by_later_writes() -> None:
    """A reader's snapshot stays as it was while the writer publishes more."""
    s = TorqueStorage(capacity=3)
    s.put(entry(0.0, MODEL.gravity_torques + 100))
    snap = s.snapshot()
    s.put(entry(1.0, MODEL.gravity_torques - 100))
    assert len(snap) == 1 and snap[0].time == 0.0
    assert s.latest() is not None and s.latest().time == 1.0  # type: ignore[union-attr]


def test_capacity_keeps_the_newest() -> None:
    """Only the newest entries are kept."""
    s = TorqueStorage(capacity=2)
    for t in range(5):
        s.put(entry(float(t), MODEL.gravity_torques + 100))
    assert [e.time for e in s.snapshot()] == [4.0, 3.0]


def test_nearest_optimum_is_the_closest_request() -> None:
    """The stored optimum whose request is nearest the query is picked [0056]."""
    s = TorqueStorage()
    g = MODEL.gravity_torques
    s.put(entry(0.0, g + np.array([100.0, 0, 0, 0, 0, 0])))
    s.put(entry(1.0, g + np.array([-100.0, 0, 0, 0, 0, 0])))
    best = s.nearest_optimum(g + np.array([90.0, 0, 0, 0, 0, 0]))
    assert best is not None and best.request[0] > g[0]


def test_stance_optima_are_the_stances_outside_optima_newest_first() -> None:
    """Per stance: the optima whose requests were outside, newest first; none for another."""
    s = TorqueStorage()
    g = MODEL.gravity_torques
    far = entry(0.0, g + np.array([400.0, 0, 0, 0, 0, 0]))
    near = entry(1.0, g + np.array([0.1, 0, 0, 0, 0, 0]))  # inside: no optimum to project from
    farther = entry(2.0, g + np.array([-400.0, 0, 0, 0, 0, 0]))
    assert far.optimized is not None and not far.optimized.inside
    assert near.optimized is not None and near.optimized.inside
    for e in (far, near, farther):
        s.put(e)
    assert s.stance_optima(MODEL.base_set.contact_set) == (farther.optimized, far.optimized)
    assert s.stance_optima(object()) == ()
    assert s.nearest_optimum(g, base_set=MODEL.base_set) in (farther.optimized, far.optimized)
