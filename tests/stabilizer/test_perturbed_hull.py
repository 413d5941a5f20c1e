"""The lifted cone's facets from a Qhull of pushed points: exact, and a wrong hull is caught."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull, QhullError

from steadyarm.stabilizer import perturbed_hull, shared_normal_pair
from steadyarm.stabilizer.wrench_polyhedron import (
    hull_normals_checked,
    slicing_direction,
    unique_rows,
)
from tests.stabilizer.test_contact_wrench_set import soles


def lifted(contacts: list, sides: int) -> tuple[np.ndarray, np.ndarray]:
    """The two-sole lifted generators (g, 1) and (g, 0) and the slicing direction."""
    G1, G2 = (c.generators(sides) for c in contacts)
    X = np.vstack([np.hstack([G1, np.ones((len(G1), 1))]), np.hstack([G2, np.zeros((len(G2), 1))])])
    return X, np.r_[slicing_direction(np.vstack([G1, G2])), 0.0]


def unit(rows: np.ndarray) -> np.ndarray:
    return unique_rows(rows / np.linalg.norm(rows, axis=1, keepdims=True))


def assert_same_rows(a: np.ndarray, b: np.ndarray, tol: float = 1e-9) -> None:
    dist = np.abs(a[:, None, :] - b[None, :, :]).max(axis=2)
    assert dist.min(axis=1).max() < tol
    assert dist.min(axis=0).max() < tol
    assert len(a) == len(b)


@pytest.mark.parametrize(
    ("angle", "rise", "sides"), [(0.0, 0.0, 4), (0.0, 0.0, 8), (0.3, 0.0, 8), (0.0, 0.15, 8)]
)
def test_same_facets_as_the_merged_hull(angle: float, rise: float, sides: int) -> None:
    """Flat, on a 17 deg slope and one sole higher: the facets Qhull finds with merging."""
    X, c = lifted(soles(angle, rise=rise), sides)
    found = perturbed_hull.cone_facets(X, c)
    assert_same_rows(unit(found.normals), unit(hull_normals_checked(X, c)))
    # each facet holds the generators on it, and at least 6 of them (a facet of a 7-D cone)
    vals = found.normals @ X.T
    scale = np.linalg.norm(found.normals, axis=1, keepdims=True)
    assert np.all(vals <= 1e-9 * scale * np.linalg.norm(X, axis=1).max())
    assert np.all(found.incidence.sum(axis=1) >= 6)
    # facets shown to span: their generators have rank 6 (the others go to the rank filter)
    assert found.spans.mean() > 0.9
    ranks = [np.linalg.matrix_rank(X[on], tol=1e-9) for on in found.incidence[found.spans]]
    assert min(ranks) == 6


def test_a_dropped_simplex_is_caught(monkeypatch: pytest.MonkeyPatch) -> None:
    """Qhull's answer missing one simplex leaves the triangulation open: an error, not a set."""

    class Dropped:
        def __init__(self, points: np.ndarray, qhull_options: str | None = None) -> None:
            hull = ConvexHull(points, qhull_options=qhull_options)
            self.equations = hull.equations[1:]
            self.simplices = hull.simplices[1:]

    X, c = lifted(soles(), 4)
    monkeypatch.setattr("scipy.spatial.ConvexHull", Dropped)
    with pytest.raises(QhullError, match="not closed"):
        perturbed_hull.cone_facets(X, c)


def test_a_simplex_off_every_refit_is_caught(monkeypatch: pytest.MonkeyPatch) -> None:
    """A closed hull whose simplices do not lie on the original points' hull is refused.

    The hull of other points (the inputs shuffled) is closed and, with the equations of the
    true hull, passes check 1; its simplices join points of no common facet.
    """

    class Shuffled:
        def __init__(self, points: np.ndarray, qhull_options: str | None = None) -> None:
            hull = ConvexHull(points, qhull_options=qhull_options)
            order = np.random.default_rng(3).permutation(len(points))
            self.equations = hull.equations
            self.simplices = order[hull.simplices]

    X, c = lifted(soles(), 4)
    monkeypatch.setattr("scipy.spatial.ConvexHull", Shuffled)
    with pytest.raises(QhullError, match="lies on no refitted facet"):
        perturbed_hull.cone_facets(X, c)


def test_the_fallback_gives_the_same_facets(monkeypatch: pytest.MonkeyPatch) -> None:
    """When the pushed hull fails, the merged hull and C's own hull give the same facets."""
    contacts = soles(0.2, rise=0.1)
    groups = [c.generators(8) for c in contacts]
    fast = shared_normal_pair.facets(groups, contacts[0].normal)

    def fail(X: np.ndarray, c: np.ndarray, seed: int = 0) -> None:
        raise QhullError("refused for the test")

    monkeypatch.setattr(perturbed_hull, "cone_facets", fail)
    slow = shared_normal_pair.facets(groups, contacts[0].normal)
    assert_same_rows(fast, slow)


def test_null_directions_and_row_products() -> None:
    """The refit finds the normal of points on a hyperplane; blocked products equal one."""
    rng = np.random.default_rng(0)
    normal = rng.normal(size=(5, 7))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    points = rng.normal(size=(40, 7))
    member = np.zeros((5, 40), dtype=bool)
    sets = []
    for i in range(5):
        p = rng.normal(size=(9, 7))
        p -= np.outer(p @ normal[i], normal[i])  # on the hyperplane through 0
        sets.append(p)
    points = np.vstack([points, *sets])
    member = np.zeros((5, len(points)), dtype=bool)
    for i in range(5):
        member[i, 40 + 9 * i : 49 + 9 * i] = True
    outer = (points[:, :, None] * points[:, None, :]).reshape(len(points), 49)
    guess = normal + 1e-3 * rng.normal(size=normal.shape)
    got = perturbed_hull.null_directions(guess, member, outer)[0]
    got *= np.sign(np.sum(got * normal, axis=1))[:, None]
    assert np.allclose(got, normal, atol=1e-10)
    A, B = rng.normal(size=(5000, 7)), rng.normal(size=(64, 7))
    assert np.allclose(perturbed_hull.row_products(A, B), A @ B.T)


def test_the_closure_check_agrees_with_the_general_one() -> None:
    """The 64-bit ridge check says "closed" exactly when the general check does."""
    from steadyarm.stabilizer.wrench_polyhedron import _closed

    rng = np.random.default_rng(5)
    for n, d in [(64, 6), (40, 5), (12, 3), (70, 4)]:
        S = ConvexHull(rng.normal(size=(n, d))).simplices
        for sub in (S, S[1:], S[:0], np.vstack([S, S[:1]]), np.vstack([S, S[:3], S[:3]])):
            assert perturbed_hull.closed(sub, n) == _closed(sub, n)


def test_the_hull_without_volume_is_scipy_s_hull() -> None:
    """The hull that skips the volume and area has scipy's simplices and equations."""
    points = np.random.default_rng(2).normal(size=(60, 6))
    lean = perturbed_hull._hull(points, "Q0")
    full = ConvexHull(points, qhull_options="Q0")
    assert np.array_equal(lean.simplices, full.simplices)
    assert np.array_equal(lean.equations, full.equations)
