"""The ratio test against a brute-force search along the ray."""

from __future__ import annotations

import math

import numpy as np

from steadyarm.sets import RAY_TOL, Polytope, ratio_test, ray_scale


def test_ray_stops_on_the_first_row_it_meets() -> None:
    """The scale puts the point on the boundary and names the row; a bisection agrees."""
    rng = np.random.default_rng(1)
    for _ in range(200):
        A = rng.normal(size=(12, 4))
        A /= np.linalg.norm(A, axis=1, keepdims=True)
        b = rng.uniform(0.1, 1.0, size=12)
        d = rng.normal(size=4)
        s, row = ray_scale(A, b, np.zeros(4), d)
        if row < 0:  # every row faces away: the ray never leaves
            assert s == math.inf and np.all(A @ d <= 0.0)
            continue
        assert abs(A[row] @ (s * d) - b[row]) < 1e-12
        assert np.max(A @ (s * d) - b) <= 1e-12
        lo, hi = 0.0, 1e3  # bisection on "inside"
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if np.all(A @ (mid * d) <= b) else (lo, mid)
        assert math.isclose(s, lo, rel_tol=1e-9)


def test_cap_and_parallel_rows() -> None:
    """s_max caps the answer, naming no row; rows along the ray (rate <= RAY_TOL) never bind."""
    ad = np.array([0.5 * RAY_TOL, -1.0, 2.0])
    slack = np.array([0.0, 1.0, 1.0])
    assert ratio_test(ad, slack) == (0.5, 2)
    assert ratio_test(ad, slack, 0.25) == (0.25, -1)
    assert ratio_test(np.array([0.0, -1.0]), np.ones(2)) == (math.inf, -1)


def test_polytope_ray_limit_uses_the_ratio_test() -> None:
    """Polytope.ray_limit is the same number."""
    P = Polytope(np.array([[1.0, 0.0], [0.0, 1.0]]), np.array([2.0, 3.0]))
    assert P.ray_limit(np.zeros(2), np.array([1.0, 1.0])) == 2.0
