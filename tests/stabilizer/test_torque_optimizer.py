"""Low-speed torque optimizer: task and Euclidean projections, exact and SQP, checked."""

from __future__ import annotations

import numpy as np
import pytest

from steadyarm import ConfigError, load_robot, torque_limit_model
from steadyarm.stabilizer.torque_optimizer import LowSpeedTorqueOptimizer

ROBOT = load_robot("spot-arm")
MODEL = torque_limit_model(ROBOT, ROBOT.pose(), friction=0.6, min_normal_force=15.0)
G = MODEL.gravity_torques


def requests(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return G + rng.normal(size=(n, ROBOT.n_arm)) * 60.0


def test_task_projection_keeps_the_wrench_direction() -> None:
    """The task optimum is g + s (r - g) with 0 < s < 1, on the boundary."""
    opt = LowSpeedTorqueOptimizer("task")
    for r in requests(50):
        res = opt.optimize(MODEL.polytope, r, G)
        if res.inside:
            continue
        d, e = r - G, res.optimum - G
        assert np.allclose(e, res.scale * d, atol=1e-9)
        assert 0.0 <= res.scale < 1.0
        assert abs(MODEL.polytope.margin(res.optimum)) < 1e-9
        assert res.tangent is not None and abs(res.tangent.margin(res.optimum)) < 1e-9


def test_exact_and_sqp_agree_on_the_euclidean_projection() -> None:
    """The daqp answer is never farther than SLSQP, and SLSQP is within 0.1% of its distance."""
    exact = LowSpeedTorqueOptimizer("euclidean", "exact")
    sqp = LowSpeedTorqueOptimizer("euclidean", "sqp")
    for r in requests(30, seed=1):
        a = exact.optimize(MODEL.polytope, r, G)
        b = sqp.optimize(MODEL.polytope, r, G)
        assert MODEL.polytope.margin(a.optimum) <= 1e-9
        assert MODEL.polytope.margin(b.optimum) <= 1e-9
        da, db = np.linalg.norm(a.optimum - r), np.linalg.norm(b.optimum - r)
        assert da <= db + 1e-9
        assert db <= da * (1 + 1e-3)


def test_ellipsoid_projection_by_newton_and_sqp_agree() -> None:
    """On the ellipsoid, Newton on the multiplier and SLSQP agree."""
    exact = LowSpeedTorqueOptimizer("euclidean", "exact")
    sqp = LowSpeedTorqueOptimizer("euclidean", "sqp")
    for r in requests(10, seed=2):
        a = exact.optimize(MODEL.ellipsoid, r, G)
        b = sqp.optimize(MODEL.ellipsoid, r, G)
        da, db = np.linalg.norm(a.optimum - r), np.linalg.norm(b.optimum - r)
        assert da <= db + 1e-9
        assert db <= da * (1 + 1e-3)


def test_request_inside_is_returned_unchanged() -> None:
    """An allowable request comes back as it is, flagged inside."""
    r = G + 0.01
    for projection in ("task", "euclidean"):
        res = LowSpeedTorqueOptimizer(projection).optimize(MODEL.polytope, r, G)
        assert res.inside and np.array_equal(res.optimum, r) and res.tangent is None


def test_unknown_projection_is_rejected() -> None:
    """Unknown names are configuration errors naming the field."""
    with pytest.raises(ConfigError, match="projection"):
        LowSpeedTorqueOptimizer("nearest")
    with pytest.raises(ConfigError, match="method"):
        LowSpeedTorqueOptimizer("euclidean", "newton")
