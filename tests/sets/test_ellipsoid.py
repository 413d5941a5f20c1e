"""Ellipsoid: exact projection by Newton on the multiplier (hypothesis properties)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from steadyarm.sets import Ellipsoid


def random_ellipsoid(seed: int, n: int = 6) -> Ellipsoid:
    rng = np.random.default_rng(seed)
    L = rng.normal(size=(n, n)) + 2 * np.eye(n)
    return Ellipsoid(rng.normal(size=n), L @ L.T * rng.uniform(0.01, 10.0))


points = st.lists(st.floats(-20, 20), min_size=6, max_size=6).map(np.array)


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 10_000), x=points)
def test_projection_is_on_surface_and_optimal(seed: int, x: np.ndarray) -> None:
    """An outside point projects to the surface with x - y along the surface normal."""
    E = random_ellipsoid(seed)
    r = E.project(x)
    if not r.moved:
        assert E.margin(x) <= 0
        return
    assert abs(E.margin(r.point)) < 1e-9
    n = E.Q @ (r.point - E.center)
    v = x - r.point
    cos = n @ v / (np.linalg.norm(n) * np.linalg.norm(v))
    assert cos == pytest.approx(1.0, abs=1e-7)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), x=points)
def test_projection_is_nearest_among_surface_samples(seed: int, x: np.ndarray) -> None:
    """No sampled surface point is closer than the projection."""
    E = random_ellipsoid(seed)
    y = E.project(x).point
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(2000, 6))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    L = np.linalg.cholesky(E.shape)
    surf = E.center + u @ L.T
    assert np.linalg.norm(y - x) <= np.min(np.linalg.norm(surf - x, axis=1)) + 1e-9


def test_ray_limit_reaches_surface() -> None:
    """Center + ray_limit * d is on the surface."""
    E = random_ellipsoid(1)
    d = np.arange(6.0) - 2.5
    s = E.ray_limit(E.center, d)
    assert abs(E.margin(E.center + s * d)) < 1e-12


def test_non_positive_definite_shape_is_rejected() -> None:
    """A singular shape matrix raises ValueError."""
    with pytest.raises(ValueError, match="positive definite"):
        Ellipsoid(np.zeros(2), np.diag([1.0, 0.0]))
