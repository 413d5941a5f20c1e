"""Convex sets: polytope, ellipsoid, half-space (contains, margin, project, tangent_at)."""

from steadyarm.sets.convex_set import ConvexSet, Projection
from steadyarm.sets.ellipsoid import Ellipsoid
from steadyarm.sets.half_space import HalfSpace
from steadyarm.sets.polytope import Polytope
from steadyarm.sets.ray import RAY_TOL, ratio_test, ray_scale

__all__ = [
    "RAY_TOL",
    "ConvexSet",
    "Ellipsoid",
    "HalfSpace",
    "Polytope",
    "Projection",
    "ratio_test",
    "ray_scale",
]
