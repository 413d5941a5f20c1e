"""Torque modeler: the joint-torque-limit model against the contact-force LP and its invariants."""

from __future__ import annotations

import numpy as np
import pytest

from steadyarm import ConfigError, TorqueLimitModel, load_robot, torque_limit_model
from steadyarm.robot.robot import Robot
from tests.lp_reference import contact_groups, wrench_feasible

ROBOTS = ["spot-arm", "b1-z1", "anymal-kinova", "g1"]
_cache: dict[str, Robot] = {}


def robot_named(name: str) -> Robot:
    if name not in _cache:
        _cache[name] = load_robot(name)
    return _cache[name]


def lp_contains(model: TorqueLimitModel, tau: np.ndarray, robot: Robot) -> bool:
    """Second formulation: actuator limits, then contact-force LP on F = N (tau - g)."""
    if np.any(np.abs(tau) > model.torque_limits + 1e-9):
        return False
    F = model.ee_wrench(tau)
    groups = contact_groups(robot, model.state)
    return wrench_feasible(model.state, F, friction=0.6, min_normal_force=15.0, groups=groups)


@pytest.mark.parametrize("name", ROBOTS)
def test_contains_agrees_with_lp_on_random_torques(name: str) -> None:
    """contains(tau) equals the LP's verdict on 2500 random torques around the boundary."""
    robot = robot_named(name)
    model = torque_limit_model(robot, robot.pose(), friction=0.6, min_normal_force=15.0)
    rng = np.random.default_rng(7)
    g = model.gravity_torques
    n_in = n_out = 0
    for _ in range(2500):
        d = rng.normal(size=robot.n_arm)
        d /= np.linalg.norm(d)
        s = model.polytope.ray_limit(g, d) * rng.uniform(0.5, 1.5)
        tau = g + s * d
        margin = model.polytope.margin(tau)
        if abs(margin) < 1e-6:
            continue  # on the boundary both answers are right
        ours = model.contains(tau)
        assert ours == lp_contains(model, tau, robot), (tau, margin)
        n_in += ours
        n_out += not ours
    assert n_in > 800 and n_out > 800


@pytest.mark.parametrize("name", ROBOTS)
def test_gravity_torque_is_inside_and_ellipsoid_inside_polytope(name: str) -> None:
    """g(q) is strictly inside; every surface point of the ellipsoid is inside the polytope."""
    robot = robot_named(name)
    model = torque_limit_model(robot, robot.pose(), friction=0.6, min_normal_force=15.0)
    assert model.polytope.margin(model.gravity_torques) < 0
    E = model.ellipsoid
    L = np.linalg.cholesky(E.shape)
    rng = np.random.default_rng(0)
    u = rng.normal(size=(4000, robot.n_arm))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    pts = E.center + u @ L.T
    assert np.max(model.polytope.A @ pts.T - model.polytope.b[:, None]) <= 1e-9
    # it touches: some facet is within 1e-6 of the surface
    widths = np.sqrt(np.einsum("ij,jk,ik->i", model.polytope.A, E.shape, model.polytope.A))
    slack = model.polytope.b - model.polytope.A @ E.center
    assert np.min(slack - widths) < 1e-6


def test_allowable_ee_wrench_maps_into_model() -> None:
    """Tau = g + J^T F for an allowable F inside the actuator limits is in the model."""
    robot = robot_named("spot-arm")
    model = torque_limit_model(robot, robot.pose(), friction=0.6, min_normal_force=15.0)
    J = model.state.ee_jacobian
    rng = np.random.default_rng(2)
    checked = 0
    for _ in range(500):
        F = rng.normal(size=6) * np.array([40, 40, 40, 5, 5, 5])
        tau = model.gravity_torques + J.T @ F
        if model.arm_set.margin(F) < -1e-6 and np.all(np.abs(tau) < model.torque_limits):
            assert model.contains(tau)
            np.testing.assert_allclose(model.ee_wrench(tau), F, atol=1e-6)
            checked += 1
    assert checked > 50


def test_ellipsoid_kind_uses_the_ellipsoid() -> None:
    """kind='ellipsoid' makes contains/project act on the inscribed ellipsoid."""
    robot = robot_named("spot-arm")
    model = torque_limit_model(
        robot, robot.pose(), friction=0.6, min_normal_force=15.0, kind="ellipsoid"
    )
    far = model.gravity_torques + 100.0
    p = model.project(far).point
    assert model.ellipsoid.margin(p) == pytest.approx(0.0, abs=1e-9)
    assert model.polytope.contains(p)


def test_unknown_kind_is_rejected() -> None:
    """An unknown kind names the field and the valid choices."""
    robot = robot_named("spot-arm")
    with pytest.raises(ConfigError, match=r"kind.*polytope"):
        torque_limit_model(robot, robot.pose(), friction=0.6, min_normal_force=15.0, kind="box")


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"friction": -0.1, "min_normal_force": 1.0}, "friction"),
        ({"friction": float("nan"), "min_normal_force": 1.0}, "friction"),
        ({"friction": 0.5, "min_normal_force": -1.0}, "min_normal_force"),
        ({"friction": 0.5, "min_normal_force": 1.0, "friction_sides": 2}, "friction_sides"),
    ],
)
def test_bad_parameters_name_the_field(kwargs: dict[str, float], field: str) -> None:
    """Out-of-range parameters raise ConfigError naming the field."""
    robot = robot_named("spot-arm")
    with pytest.raises(ConfigError, match=field):
        torque_limit_model(robot, robot.pose(), **kwargs)  # type: ignore[arg-type]


def test_bad_configuration_vector_is_rejected() -> None:
    """A q of the wrong size or with NaN raises ConfigError naming q."""
    robot = robot_named("spot-arm")
    with pytest.raises(ConfigError, match="q"):
        torque_limit_model(robot, np.zeros(3), friction=0.5, min_normal_force=0.0)
    q = robot.pose()
    q[10] = np.nan
    with pytest.raises(ConfigError, match="q"):
        torque_limit_model(robot, q, friction=0.5, min_normal_force=0.0)


def test_weak_arm_binds_on_actuators_for_b1_z1() -> None:
    """On b1-z1 the Z1's actuators, not the base, bind vertical forces."""
    robot = robot_named("b1-z1")
    model = torque_limit_model(robot, robot.pose(), friction=0.6, min_normal_force=15.0)
    limits = model.ee_force_limits()
    assert limits["+z"]["binding"] == "actuators"
    assert float(limits["+z"]["force_N"]) < float(limits["+z"]["base_limit_N"])


def test_limited_model_equals_rows_scaled_at_the_pose() -> None:
    """limited(f) is the same set as the rows built with base_fraction f."""
    from steadyarm.stabilizer.torque_modeler import joint_torque_rows

    robot = robot_named("spot-arm")
    model = torque_limit_model(robot, robot.pose(), friction=0.6, min_normal_force=15.0)
    s = model.state
    A, b, _ = joint_torque_rows(
        model.base_set,
        s.ee_point,
        s.com,
        s.ee_jacobian,
        model.gravity_torques,
        model.torque_limits,
        0.85,
    )
    limited = model.limited(0.85)
    np.testing.assert_allclose(limited.A, A, atol=1e-12)
    np.testing.assert_allclose(limited.b, b, atol=1e-9)
