"""Base evaluator: hand-computed tipping and sliding limits, LP agreement, infeasible bases."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from steadyarm import InfeasibleBaseError, torque_limit_model
from steadyarm.robot.robot import GRAVITY
from steadyarm.stabilizer.base_evaluator import BaseEvaluator, shift_matrix
from tests.fixtures import box_robot, standing_q
from tests.lp_reference import max_force_along

G = -GRAVITY[2]


def test_box_tips_at_hand_computed_force(tmp_path: Path) -> None:
    """A horizontal push at height h tips the box at F = (m g - 4 f_min) a / h."""
    a, h, fmin = 0.3, 0.8, 10.0
    robot = box_robot(tmp_path, a, 0.2, h)
    model = torque_limit_model(robot, standing_q(robot), friction=2.0, min_normal_force=fmin)
    expected = (robot.mass * G - 4 * fmin) * a / h
    for d in ([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]):
        F = model.max_ee_force(np.array(d))
        assert F == pytest.approx(expected, rel=1e-6)


def test_box_slides_at_coulomb_limit(tmp_path: Path) -> None:
    """A low push slides the box at mu m g, whatever the min normal force."""
    a, h, mu, fmin = 0.4, 0.15, 0.3, 5.0
    robot = box_robot(tmp_path, a, 0.3, h)
    model = torque_limit_model(robot, standing_q(robot), friction=mu, min_normal_force=fmin)
    expected = mu * robot.mass * G
    assert model.max_ee_force(np.array([0.0, 1.0, 0.0])) == pytest.approx(expected, rel=1e-6)


def test_reserved_preload_slides_earlier(tmp_path: Path) -> None:
    """With the reserved preload the box slides at mu (m g - 4 f_min)."""
    a, h, mu, fmin = 0.4, 0.15, 0.3, 5.0
    robot = box_robot(tmp_path, a, 0.3, h)
    model = torque_limit_model(
        robot, standing_q(robot), friction=mu, min_normal_force=fmin, min_force_model="reserved"
    )
    expected = mu * (robot.mass * G - 4 * fmin)
    assert model.max_ee_force(np.array([0.0, 1.0, 0.0])) == pytest.approx(expected, rel=1e-6)


def test_box_sideways_tipping_uses_half_width(tmp_path: Path) -> None:
    """A sideways push tips about the side feet: F = (m g - 4 f_min) b / h."""
    b, h, fmin = 0.15, 1.0, 0.0
    robot = box_robot(tmp_path, 0.4, b, h)
    model = torque_limit_model(robot, standing_q(robot), friction=3.0, min_normal_force=fmin)
    assert model.max_ee_force(np.array([0.0, -1.0, 0.0])) == pytest.approx(
        robot.mass * G * b / h, rel=1e-6
    )


def test_pull_up_limited_by_weight_minus_preload(tmp_path: Path) -> None:
    """Pulling the world up (the robot pushed down) is free; pushing the world down lifts it."""
    robot = box_robot(tmp_path, 0.3, 0.2, 0.6)
    fmin = 12.0
    model = torque_limit_model(robot, standing_q(robot), friction=0.5, min_normal_force=fmin)
    # the end effector pushing the world down (-z) lifts the robot: limit m g - 4 f_min
    assert model.arm_set.contains(np.array([0, 0, -(robot.mass * G - 4 * fmin) + 1e-6, 0, 0, 0]))
    assert not model.arm_set.contains(
        np.array([0, 0, -(robot.mass * G - 4 * fmin) - 1e-3, 0, 0, 0])
    )


@pytest.mark.parametrize("min_force_model", ["exact", "reserved"])
@pytest.mark.parametrize("direction", [[1, 0, 0], [0, 1, 0], [0.6, -0.8, 0], [0.3, 0.2, -0.9]])
def test_spot_axis_limits_match_lp(direction: list[float], min_force_model: str) -> None:
    """The model's largest force along a direction equals the contact-force LP's."""
    from steadyarm import load_robot

    robot = load_robot("spot-arm")
    model = torque_limit_model(
        robot, robot.pose(), friction=0.6, min_normal_force=15.0, min_force_model=min_force_model
    )
    d = np.array(direction, dtype=float)
    d /= np.linalg.norm(d)
    F = np.concatenate([d, np.zeros(3)])
    s_base = float(
        np.min(
            model.arm_set.b[model.arm_set.A @ F > 1e-12]
            / (model.arm_set.A @ F)[model.arm_set.A @ F > 1e-12]
        )
    )
    lp = max_force_along(
        model.state,
        d,
        friction=0.6,
        min_normal_force=15.0,
        reserved_preload=min_force_model == "reserved",
    )
    assert s_base == pytest.approx(lp, rel=1e-6, abs=1e-6)


def test_reserved_preload_is_inside_the_exact_set() -> None:
    """The reserved-preload set is inside 'f in cone and f_z >= f_min' (it is never unsafe)."""
    from steadyarm import load_robot

    robot = load_robot("spot-arm")
    model = torque_limit_model(robot, robot.pose(), friction=0.6, min_normal_force=15.0)
    for d in np.random.default_rng(3).normal(size=(6, 3)):
        d /= np.linalg.norm(d)
        reserved = max_force_along(
            model.state, d, friction=0.6, min_normal_force=15.0, reserved_preload=True
        )
        exact = max_force_along(model.state, d, friction=0.6, min_normal_force=15.0)
        assert reserved <= exact * (1 + 1e-6)


def test_com_outside_support_is_reported(tmp_path: Path) -> None:
    """A centre of gravity beyond the feet raises InfeasibleBaseError naming the reason."""
    robot = box_robot(tmp_path, 0.2, 0.2, 0.6, com_x=0.35)
    with pytest.raises(InfeasibleBaseError) as info:
        torque_limit_model(robot, standing_q(robot), friction=0.5, min_normal_force=0.0)
    assert info.value.reason == "com_outside_support"
    assert info.value.details["com_margin_m"] < 0


def test_preload_beyond_weight_is_reported(tmp_path: Path) -> None:
    """Asking every foot for more than a quarter of the weight is infeasible, with its reason."""
    robot = box_robot(tmp_path, 0.2, 0.2, 0.6)
    with pytest.raises(InfeasibleBaseError) as info:
        torque_limit_model(robot, standing_q(robot), friction=0.5, min_normal_force=60.0)
    assert info.value.reason == "min_normal_force_unreachable"


def test_shift_matrix_moves_moments_like_cross_products() -> None:
    """S(r) [f; n] = [f; n + r x f], checked on random values."""
    rng = np.random.default_rng(0)
    for _ in range(20):
        r, f, n = rng.normal(size=(3, 3))
        np.testing.assert_allclose(
            shift_matrix(r) @ np.concatenate([f, n]), np.concatenate([f, n + np.cross(r, f)])
        )


def test_base_set_matches_lp_for_random_wrenches() -> None:
    """Allowable base wrench set membership agrees with the LP on random wrenches."""
    from steadyarm import load_robot
    from tests.lp_reference import wrench_feasible

    robot = load_robot("spot-arm")
    state = robot.evaluate(robot.pose())
    base = BaseEvaluator(robot, friction=0.6, min_normal_force=15.0).evaluate(state)
    rng = np.random.default_rng(1)
    agree = 0
    for _ in range(300):
        F = rng.normal(size=6) * np.array([80, 80, 80, 20, 20, 20]) * rng.uniform(0.1, 2.0)
        # the external wrench on the robot about the CoM from an EE wrench F on the world
        w_ext = -shift_matrix(state.ee_point - state.com) @ F
        model_says = base.margin(w_ext) <= 1e-9
        lp_says = wrench_feasible(state, F, friction=0.6, min_normal_force=15.0)
        agree += model_says == lp_says or abs(base.margin(w_ext)) < 1e-6
    assert agree == 300


def test_contact_set_is_rebuilt_only_when_feet_move() -> None:
    """The evaluator reuses its contact set for the same stance and rebuilds it after a step."""
    from steadyarm import load_robot

    robot = load_robot("spot-arm")
    ev = BaseEvaluator(robot, friction=0.6, min_normal_force=15.0, foot_tolerance=1e-3)
    q = robot.pose()
    ev.evaluate(robot.evaluate(q))
    q2 = q.copy()
    q2[robot.arm_q_idx[0]] += 0.3  # arm moves, feet stay
    ev.evaluate(robot.evaluate(q2))
    assert ev.contact_set_builds == 1
    q3 = q.copy()
    idx = robot.model.joints[robot.model.getJointId("fl_hx")].idx_q
    q3[idx] += 0.2  # a leg moves its foot
    ev.evaluate(robot.evaluate(q3))
    assert ev.contact_set_builds == 2


def test_displacement_metric_bounds_a_low_push_by_translation(tmp_path: Path) -> None:
    """Claim 2: a push at the feet plane moves the base F / (4 k): limit 4 k d_max."""
    k, d_max = 2.0e4, 0.002
    robot = box_robot(tmp_path, 0.4, 0.3, 0.101)  # arm tip 1 mm above the feet plane
    model = torque_limit_model(
        robot,
        standing_q(robot),
        friction=3.0,
        min_normal_force=0.0,
        max_base_displacement=(d_max, 1.0),
        leg_stiffness=(k, k, k),
    )
    assert model.max_ee_force(np.array([1.0, 0.0, 0.0])) == pytest.approx(4 * k * d_max, rel=2e-3)


def test_displacement_metric_bounds_a_high_push_by_rotation(tmp_path: Path) -> None:
    """Claim 2: a push at height h pitches the base F h / (4 k a^2): limit 4 k a^2 rot / h."""
    k, a, h, rot = 2.0e4, 0.4, 0.8, 0.002
    robot = box_robot(tmp_path, a, 0.3, h)
    model = torque_limit_model(
        robot,
        standing_q(robot),
        friction=3.0,
        min_normal_force=0.0,
        max_base_displacement=(1.0, rot),
        leg_stiffness=(k, k, k),
    )
    expected = 4 * k * a**2 * rot / h
    assert expected < robot.mass * G * a / h  # the metric binds before tipping
    assert model.max_ee_force(np.array([1.0, 0.0, 0.0])) == pytest.approx(expected, rel=1e-6)
    delta = model.base_set.displacement(
        -shift_matrix(model.state.ee_point - model.state.com) @ np.array([expected, 0, 0, 0, 0, 0])
    )
    assert abs(delta[4]) == pytest.approx(rot, rel=1e-6)


def test_displacement_metric_needs_a_stiffness() -> None:
    """max_base_displacement without a leg stiffness names the missing field."""
    from steadyarm import ConfigError, load_robot

    robot = load_robot("spot-arm")
    with pytest.raises(ConfigError, match="leg_stiffness"):
        torque_limit_model(
            robot,
            robot.pose(),
            friction=0.6,
            min_normal_force=0.0,
            max_base_displacement=(0.01, 0.01),
        )
