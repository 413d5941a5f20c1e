"""Base stabilizer tick: a stored model from a pose, faults as reason codes, never raising."""

from __future__ import annotations

import numpy as np

from steadyarm import LimiterParams, StanceParams, load_robot
from steadyarm.stabilizer.base_stabilizer import BaseStabilizer

ROBOT = load_robot("spot-arm")
Q0 = ROBOT.pose()
STANCE = StanceParams(friction=0.6, min_normal_force=15.0)


def test_tick_stores_the_model_and_the_optimized_request() -> None:
    """A good tick returns the model and the entry to store, the optimum inside the scaled set."""
    stabilizer = BaseStabilizer(ROBOT, STANCE, LimiterParams(limit_fraction=0.8))
    update, entry = stabilizer.tick(Q0, None, 0.0)
    assert update.fault is None and update.model is not None and entry is not None
    g = update.model.gravity_torques
    request = g + np.array([80.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    update, entry = stabilizer.tick(Q0, request, 0.005)
    assert entry is not None and entry.optimized is update.optimized
    opt = update.optimized
    assert opt is not None and not opt.inside and opt.tangent is not None
    assert update.model is not None and update.model.limited(0.8).margin(opt.optimum) <= 1e-9
    assert update.model.margin(opt.optimum) < -1e-6  # the margin holds it off the full limit
    assert entry.time == 0.005 and np.array_equal(entry.q, Q0)


def test_a_bad_request_still_publishes_the_model() -> None:
    """A request of the wrong size or with NaN is left out; the model is still stored."""
    stabilizer = BaseStabilizer(ROBOT, STANCE, LimiterParams())
    for request in (np.zeros(4), np.full(6, np.nan)):
        update, entry = stabilizer.tick(Q0, request, 0.0)
        assert update.fault is None and update.optimized is None and entry is not None


def test_faults_are_reason_codes() -> None:
    """A bad q is input_invalid; a base that cannot hold the arm is no_allowable_set."""
    stabilizer = BaseStabilizer(ROBOT, STANCE, LimiterParams())
    update, entry = stabilizer.tick(np.zeros(3), None, 0.0)
    assert update.fault == "input_invalid" and entry is None and "q" in update.detail
    heavy = BaseStabilizer(ROBOT, StanceParams(0.6, 400.0), LimiterParams())
    update, entry = heavy.tick(Q0, None, 0.0)
    assert update.fault == "no_allowable_set" and entry is None and update.model is None


def test_ellipsoid_kind_optimizes_onto_the_ellipsoid() -> None:
    """With kind ellipsoid the optimum lies on the inscribed ellipsoid of the scaled model."""
    stabilizer = BaseStabilizer(ROBOT, STANCE, LimiterParams(kind="ellipsoid"))
    update, _ = stabilizer.tick(Q0, None, 0.0)
    assert update.model is not None
    request = update.model.gravity_torques + 200.0
    update, _ = stabilizer.tick(Q0, request, 0.005)
    assert update.optimized is not None and abs(update.optimized.margin) < 1e-6
