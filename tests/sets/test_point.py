"""Vectors given to a set: the wrong size is a ConfigError naming the argument, in every method."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from steadyarm.errors import ConfigError
from steadyarm.sets import ConvexSet, Ellipsoid, HalfSpace, Polytope
from steadyarm.sets.point import as_point

BOX = Polytope(np.vstack([np.eye(3), -np.eye(3)]), np.ones(6))
BALL = Ellipsoid(np.zeros(3), np.eye(3))
PLANE = HalfSpace(np.array([0.0, 0.0, 1.0]), 1.0)
INSIDE = np.zeros(3)
OUT = np.array([2.0, 0.0, 0.0])

CALLS: list[tuple[str, Callable[[ConvexSet, Any], Any], str]] = [
    ("contains", lambda s, v: s.contains(v), "x"),
    ("margin", lambda s, v: s.margin(v), "x"),
    ("project", lambda s, v: s.project(v), "x"),
    ("tangent_at", lambda s, v: s.tangent_at(v), "point"),
    ("tangent_at toward", lambda s, v: s.tangent_at(np.array([1.0, 0, 0]), toward=v), "toward"),
    ("ray_limit origin", lambda s, v: s.ray_limit(v, OUT), "origin"),
    ("ray_limit direction", lambda s, v: s.ray_limit(INSIDE, v), "direction"),
]
WRONG = [np.zeros(4), np.zeros(2), np.zeros((3, 1)), np.zeros((1, 3)), np.float64(0.5), [0.0] * 4]


@pytest.mark.parametrize("convex", [BOX, BALL], ids=["polytope", "ellipsoid"])
@pytest.mark.parametrize(("method", "call", "name"), CALLS, ids=[c[0] for c in CALLS])
@pytest.mark.parametrize("value", WRONG, ids=lambda v: str(np.shape(v)))
def test_wrong_size_is_a_config_error(
    convex: ConvexSet, method: str, call: Callable[[ConvexSet, Any], Any], name: str, value: Any
) -> None:
    """Another size (a column, a scalar that would broadcast): ConfigError on the argument."""
    with pytest.raises(ConfigError) as info:
        call(convex, value)
    assert info.value.field == name
    assert str(info.value).endswith(
        f"expected shape (3,), a point of this 3-D {type(convex).__name__}"
    )


@pytest.mark.parametrize("convex", [BOX, BALL], ids=["polytope", "ellipsoid"])
def test_a_list_of_the_right_size_is_a_point(convex: ConvexSet) -> None:
    """A list of dim numbers gives the array's answers."""
    as_list: Any = [2.0, 0.0, 0.0]
    assert convex.margin(as_list) == convex.margin(OUT)
    np.testing.assert_array_equal(convex.project(as_list).point, convex.project(OUT).point)


def test_half_space_checks_its_points() -> None:
    """HalfSpace.margin and project refuse a point of another size, too."""
    for call in (PLANE.margin, PLANE.project):
        with pytest.raises(ConfigError, match=r"^x: got \(2,\); expected shape \(3,\)"):
            call(np.zeros(2))
    as_list: Any = [0.0, 0.0, 3.0]
    assert PLANE.margin(as_list) == 2.0


def test_not_numbers_is_a_config_error() -> None:
    """Text where numbers belong: ConfigError naming the argument, not NumPy's ValueError."""
    with pytest.raises(ConfigError, match=r"^x: got 'abc'; expected 3 numbers"):
        as_point("abc", 3, "x", "Polytope")


def test_an_array_of_the_right_shape_is_passed_through() -> None:
    """The fast path: the very array comes back (no copy, no conversion)."""
    x = np.ones(3)
    assert as_point(x, 3, "x", "Polytope") is x
