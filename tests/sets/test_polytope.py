"""Polytope: exact projection properties (hypothesis) and the ratio test."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from steadyarm.sets import Polytope


def random_polytope(seed: int, n: int = 6, m: int = 40) -> Polytope:
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(m, n))
    b = rng.uniform(0.5, 2.0, size=m)  # contains the origin
    return Polytope(A, b)


points = st.lists(st.floats(-5, 5), min_size=6, max_size=6).map(np.array)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), x=points)
def test_projection_lands_inside_and_is_idempotent(seed: int, x: np.ndarray) -> None:
    """The projection is inside, and projecting it again returns it unchanged."""
    P = random_polytope(seed)
    y = P.project(x).point
    assert P.margin(y) <= 1e-9
    again = P.project(y)
    assert not again.moved or np.linalg.norm(again.point - y) < 1e-9


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), x=points)
def test_projection_is_nearest_among_sampled_points(seed: int, x: np.ndarray) -> None:
    """No sampled point of the polytope is closer to the query than the projection."""
    P = random_polytope(seed)
    y = P.project(x).point
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(300, 6))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    cand = np.array([P.ray_limit(np.zeros(6), di) * rng.uniform(0, 1) * di for di in d])
    cand = np.vstack([cand, y + 0.01 * rng.normal(size=(100, 6))])
    inside = np.max(cand @ P.A.T - P.b, axis=1) <= 0
    best = np.min(np.linalg.norm(cand[inside] - x, axis=1))
    assert np.linalg.norm(y - x) <= best + 1e-9


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), x=points)
def test_tangent_separates_query_from_set(seed: int, x: np.ndarray) -> None:
    """The stored tangent passes through the projection and has the set on its inner side."""
    P = random_polytope(seed)
    r = P.project(x)
    if not r.moved:
        return
    assert r.tangent is not None
    assert abs(r.tangent.margin(r.point)) < 1e-9
    assert r.tangent.margin(x) > 0
    # every vertex direction of the set stays inside the half-space: test on ray-limit points
    rng = np.random.default_rng(seed + 1)
    for d in rng.normal(size=(50, 6)):
        p = P.ray_limit(np.zeros(6), d) * d
        assert r.tangent.margin(p) <= 1e-7


def test_ray_limit_hits_the_boundary() -> None:
    """Origin + ray_limit * d lies on the boundary."""
    P = random_polytope(3)
    d = np.ones(6) / np.sqrt(6)
    s = P.ray_limit(np.zeros(6), d)
    assert abs(P.margin(s * d)) < 1e-12


def test_scaled_keeps_center_and_shrinks() -> None:
    """Scaling by 0.5 about an inside point halves the ray limit from it."""
    P = random_polytope(4)
    c = np.full(6, 0.05)
    d = np.array([1.0, -1, 0, 0, 2, 0])
    assert (
        P.scaled(c, 0.5).ray_limit(c, d) == np.float64(0.5 * P.ray_limit(c, d))
        or abs(P.scaled(c, 0.5).ray_limit(c, d) - 0.5 * P.ray_limit(c, d)) < 1e-12
    )
