"""Spatial algebra against its definitions: cross products and moments about points."""

from __future__ import annotations

import numpy as np

from steadyarm.spatial import GRAVITY, gravity_wrench, point_force_wrench, shift_matrix, skew

RNG = np.random.default_rng(0)


def test_skew_is_the_cross_product() -> None:
    """[r]x v = r x v."""
    for _ in range(20):
        r, v = RNG.normal(size=3), RNG.normal(size=3)
        np.testing.assert_allclose(skew(r) @ v, np.cross(r, v), atol=1e-14)


def test_shift_moves_the_moment_point() -> None:
    """A force f at o + r has moment r x f about o: S(r) [f; 0] = [f; r x f]."""
    r, f, n = RNG.normal(size=3), RNG.normal(size=3), RNG.normal(size=3)
    np.testing.assert_allclose(
        shift_matrix(r) @ np.concatenate([f, n]), np.concatenate([f, n + np.cross(r, f)])
    )
    np.testing.assert_allclose(shift_matrix(r) @ shift_matrix(-r), np.eye(6), atol=1e-14)


def test_gravity_wrench_is_the_weight_at_the_centre_of_gravity() -> None:
    """[m g; (c - o) x m g], the same as a point force at c about o."""
    m, c, o = 31.5, RNG.normal(size=3), RNG.normal(size=3)
    expected = point_force_wrench(c - o, m * GRAVITY)
    np.testing.assert_allclose(gravity_wrench(m, c, o), expected, atol=1e-12)
    assert GRAVITY[2] == -9.81 and not GRAVITY.flags.writeable


def test_point_force_wrench_broadcasts() -> None:
    """Forces (k, 3) at one point give wrenches (k, 6)."""
    f = RNG.normal(size=(5, 3))
    r = RNG.normal(size=3)
    w = point_force_wrench(r, f)
    assert w.shape == (5, 6)
    np.testing.assert_allclose(w[:, 3:], np.cross(r, f))
