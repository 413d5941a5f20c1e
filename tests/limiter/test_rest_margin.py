"""The rest margin: limit_fraction while the base moves, rest_limit_fraction once it rests."""

from __future__ import annotations

import numpy as np
import pytest

from steadyarm import ArmController, LimiterParams, StanceParams, load_robot
from steadyarm.limiter.rest_margin import RestMargin

DT = 0.001
STILL = np.zeros(12)
PARAMS = LimiterParams(limit_fraction=0.8, rest_limit_fraction=1.0, rest_time=0.1)


def _run(margin: RestMargin, ticks: int, dq: np.ndarray = STILL, stance: object = "a") -> float:
    fraction = float("nan")
    for _ in range(ticks):
        fraction = margin.update(dq, True, stance, DT)
    return fraction


def test_without_a_rest_fraction_it_is_always_the_limit_fraction() -> None:
    margin = RestMargin(LimiterParams(limit_fraction=0.7))
    assert _run(margin, 1000) == 0.7


def test_at_rest_it_waits_rest_time_then_rises_over_as_long() -> None:
    margin = RestMargin(PARAMS)
    assert _run(margin, 100) == 0.8  # the first tick adopts the stance: 99 ticks of rest
    assert _run(margin, 51) == pytest.approx(0.8 + 0.2 * 0.5, abs=1e-9)
    assert _run(margin, 49) == pytest.approx(0.998, abs=1e-9)
    assert _run(margin, 500) == 1.0


@pytest.mark.parametrize(
    "moving",
    [np.r_[0.021, 0.0, 0.0, 0.0, 0.0, 0.0], np.r_[0.0, 0.0, 0.0, 0.0, 0.051, 0.0]],
    ids=["linear", "angular"],
)
def test_a_moving_base_drops_it_at_once(moving: np.ndarray) -> None:
    margin = RestMargin(PARAMS)
    assert _run(margin, 400) == 1.0
    assert margin.update(np.r_[moving, np.zeros(6)], True, "a", DT) == 0.8
    assert margin.at_rest_for == 0.0
    # just under the thresholds (0.02 m/s, 0.05 rad/s) the base rests
    assert _run(margin, 400, np.r_[0.0199, 0.0, 0.0, 0.0, 0.0499, 0.0, np.zeros(6)]) == 1.0


def test_free_motion_a_new_stance_or_a_reset_end_the_rest() -> None:
    margin = RestMargin(PARAMS)
    _run(margin, 400)
    assert margin.update(STILL, False, "a", DT) == 0.8  # not limiting: free motion or stale
    _run(margin, 50)
    assert margin.update(STILL, True, "b", DT) == 0.8  # new stance, new rows
    assert not margin.spent  # the fraction had not risen yet
    assert _run(margin, 400, stance="b") == 1.0
    margin.reset()
    assert margin.fraction == 0.8 and margin.update(STILL, True, "b", DT) == 0.8


def test_a_new_stance_under_a_raised_fraction_spends_the_rest_until_a_reset() -> None:
    """A foot that moved under the raised load: no second rise in this contact."""
    margin = RestMargin(PARAMS)
    assert _run(margin, 160) > 0.8
    assert margin.update(STILL, True, "b", DT) == 0.8 and margin.spent
    assert _run(margin, 1000, stance="b") == 0.8
    margin.reset()  # the contact ended (free motion) or a fault
    assert not margin.spent and _run(margin, 400, stance="b") == 1.0


def test_the_arm_limiter_uses_it_in_contact_and_not_when_stale_or_after_a_fault() -> None:
    robot = load_robot("spot-arm")
    q, dq = robot.pose(), np.zeros(robot.model.nv)
    stance = StanceParams(friction=0.6, min_normal_force=15.0)
    ctrl = ArmController(robot, stance, PARAMS)
    g = ctrl.base_tick(q, None, t=0.0).model.gravity_torques  # type: ignore[union-attr]
    push = g + np.array([60.0, -30.0, 20.0, 5.0, 5.0, 2.0])
    fractions = []
    for k in range(1, 400):
        if k % 5 == 0:
            ctrl.base_tick(q, None, t=0.001 * k)
        cmd = ctrl.arm_tick(q, dq, push, g, contact=True, t=0.001 * k)
        fractions.append(cmd.fraction)
    assert fractions[0] == 0.8 and fractions[-1] == 1.0
    assert cmd.mode == "contact" and cmd.adjusted
    # more allowed at rest: the kept share of the same push is larger than at 0.8
    first = ArmController(robot, stance, PARAMS)
    first.base_tick(q, None, t=0.0)
    assert cmd.scale > first.arm_tick(q, dq, push, g, contact=True, t=0.001).scale
    stale = ctrl.arm_tick(q, dq, push, g, contact=True, t=1.0)  # no base tick for 0.6 s
    assert stale.mode == "stale" and stale.fraction == pytest.approx(0.8 * 0.5)
    ctrl.base_tick(q, None, t=1.0)
    bad = ctrl.arm_tick(q, dq, np.full(robot.n_arm, np.nan), g, contact=True, t=1.001)
    assert bad.fault == "input_invalid" and ctrl.limiter.rest.fraction == 0.8
    assert np.isnan(ctrl.arm_tick(q, dq, g, g, contact=False, t=1.002).fraction)  # free


def test_the_euclidean_projection_at_the_rest_fraction_is_exact(backend: str) -> None:
    """Stored optima are of limit_fraction's model: the fine step still gives the exact answer."""
    robot = load_robot("spot-arm")
    q, dq = robot.pose(), np.zeros(robot.model.nv)
    params = LimiterParams(
        projection="euclidean", limit_fraction=0.8, rest_limit_fraction=1.0, rest_time=0.05,
        backend=backend,
    )  # fmt: skip
    ctrl = ArmController(robot, StanceParams(friction=0.6, min_normal_force=15.0), params)
    model = ctrl.base_tick(q, None, t=0.0).model
    assert model is not None
    g, rng = model.gravity_torques, np.random.default_rng(0)
    for k in range(1, 300):
        if k % 5 == 0:
            ctrl.base_tick(q, None, t=0.001 * k)
        push = g + rng.normal(scale=30.0, size=robot.n_arm)
        cmd = ctrl.arm_tick(q, dq, push, g, contact=True, t=0.001 * k)
        if k > 150:
            assert cmd.fraction == 1.0 and cmd.exact
            exact = model.limited(1.0).project(push).point
            np.testing.assert_allclose(cmd.tau, exact, atol=1e-9)
