"""The two-sole build's kernels (``null_directions``, ``face_rank``) against the NumPy code."""

from __future__ import annotations

import numpy as np
import pytest

from steadyarm import kernels
from steadyarm.stabilizer import perturbed_hull, shared_normal_pair
from steadyarm.stabilizer.contact_surfaces import slope_normal
from steadyarm.stabilizer.wrench_polyhedron import _face_rank_keep, face_rank_filter
from tests.stabilizer.test_shared_normal_pair import sole_pair

K = kernels.built
needs_kernels = pytest.mark.skipif(K is None, reason="kernels not built")


def refit_inputs(
    rng: np.random.Generator, sets: int, d: int, degenerate: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Point sets on hyperplanes (``degenerate``: in lower subspaces, near-repeated, one empty)."""
    points = [rng.normal(size=(30, d))]
    member = np.zeros((sets, 30 + 12 * sets), dtype=bool)
    member[:, :30] = rng.random((sets, 30)) < 0.1
    guess = rng.normal(size=(sets, d))
    for i in range(sets):
        p = rng.normal(size=(12, d))
        rank = d - 1 - (int(rng.integers(0, 3)) if degenerate else 0)
        basis = np.linalg.qr(rng.normal(size=(d, d)))[0][:, :rank]
        p = (p @ basis) @ basis.T  # in a rank-dimensional subspace
        if degenerate and i % 3 == 0:
            p[6:] = p[:6] * (1.0 + 1e-12)  # near-repeats
        points.append(p)
        member[i, 30 + 12 * i : 42 + 12 * i] = True
        if not degenerate:
            member[i, :30] = False
        guess[i] = np.linalg.svd(p)[2][-1] + 1e-3 * rng.normal(size=d)
    if degenerate:
        member[-1] = False  # an empty set: a zero Gram matrix
    P = np.vstack(points)
    outer = (P[:, :, None] * P[:, None, :]).reshape(len(P), d * d)
    return guess, member, outer


@needs_kernels
@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
@pytest.mark.parametrize("d", [6, 7, 3])
@pytest.mark.parametrize("degenerate", [False, True])
def test_null_directions_equal_the_reference_to_the_last_digit(d: int, degenerate: bool) -> None:
    """The same operations in the same order: the same digits (sliver facets' refits need them)."""
    rng = np.random.default_rng(d + 10 * degenerate)
    for sets in (1, 3, 4, 5, 37):  # block sizes of the kernel's 4 groups at a time and their rest
        guess, member, outer = refit_inputs(rng, sets, d, degenerate)
        x, piv = perturbed_hull.null_directions(guess, member, outer, backend="compiled")
        x_ref, piv_ref = perturbed_hull.null_directions(guess, member, outer, backend="numpy")
        assert x.shape == x_ref.shape == piv.shape == (sets, d)
        assert np.array_equal(x, x_ref, equal_nan=True), np.abs(x - x_ref).max()
        assert np.array_equal(piv, piv_ref, equal_nan=True), np.abs(piv - piv_ref).max()
    if not degenerate:  # and the answer is each set's hyperplane normal
        guess, member, outer = refit_inputs(rng, 5, d, False)
        x = perturbed_hull.null_directions(guess, member, outer, backend="compiled")[0]
        for i in range(5):
            gram = outer[member[i]].sum(axis=0).reshape(d, d)
            assert abs(x[i] @ gram @ x[i]) <= 1e-14 * np.trace(gram)  # its roundoff


@needs_kernels
def test_null_directions_kernel_checks_its_arguments() -> None:
    assert K is not None
    with pytest.raises(ValueError, match="columns"):
        K.null_directions(np.zeros((2, 8)), np.zeros((2, 64)))
    with pytest.raises(ValueError, match="wrong shape"):
        K.null_directions(np.zeros((2, 7)), np.zeros((3, 49)))
    with pytest.raises(ValueError, match="contiguous"):
        K.null_directions(np.zeros((2, 14))[:, ::2], np.zeros((2, 49)))


def faces(
    rng: np.random.Generator, contacts: list, sides: int
) -> tuple[np.ndarray, list[np.ndarray]]:
    """Candidate rows as the build makes them (facets and redundant eliminations), and groups."""
    groups = [c.generators(sides) for c in contacts]
    G = np.vstack(groups)
    X = np.vstack(
        [
            np.hstack([groups[0], np.ones((sides * 4, 1))]),
            np.hstack([groups[1], np.zeros((sides * 4, 1))]),
        ]
    )
    c = np.r_[shared_normal_pair.slicing_direction(G), 0.0]
    lifted = perturbed_hull.cone_facets(X, c)
    b, s = lifted.normals[:, :6], lifted.normals[:, 6]
    n_w = np.r_[contacts[0].normal, np.zeros(3)]
    rows = [b[s > 1e-12], b[s < -1e-12] + s[s < -1e-12, None] * n_w, -n_w[None, :]]
    pairs = shared_normal_pair._cone_facets(G)
    tol = 1e-9 * max(1.0, float(np.abs(G).max()))
    H = shared_normal_pair._unit_polar_rows(np.vstack([*rows, pairs]), G, tol)
    i, j = rng.integers(0, len(H), (2, 200))
    mixed = H[i] + H[j]  # two facets' sum: a ridge's (lower rank) direction, or one facet
    H = np.vstack([H, mixed / np.linalg.norm(mixed, axis=1, keepdims=True)])
    return H[rng.permutation(len(H))], groups


@needs_kernels
@pytest.mark.parametrize(
    ("rise", "tilt", "turn"), [(0.0, 0.0, 0.0), (0.15, 0.0, 0.0), (0.05, 12.0, 0.3)]
)
def test_face_rank_keeps_the_reference_rows(rise: float, tilt: float, turn: float) -> None:
    """The kernel's rank decisions (Sturm counts, the reference on the undecided) are eigvalsh's."""
    rng = np.random.default_rng(int(100 * rise + tilt))
    normal = slope_normal(np.radians(tilt), 0.4)
    contacts = sole_pair(normal, (0.1, 0.1 + turn), rise, [0.7, 0.5], [10.0, 20.0])
    H, groups = faces(rng, contacts, 4 if tilt else 8)
    for scales in (np.ones(2), np.zeros(2), np.array([0.0, 1.0])):
        keep_ref = _face_rank_keep(H, groups, scales, 1e-6)
        assert 0 < keep_ref.sum() < len(H)  # both kinds of rows are there
        got = face_rank_filter(H, groups, scales, backend="compiled")
        assert np.array_equal(got, H[keep_ref])
        assert np.array_equal(face_rank_filter(H, groups, scales, backend="numpy"), H[keep_ref])


def threshold_face(ratio: float) -> tuple[np.ndarray, list[np.ndarray]]:
    """A row whose face's Gram matrix has eigenvalues 0, ``ratio`` * 1e-9 * 2, 1, 1, 1, 2."""
    a = np.eye(6)[5:]  # direction e6: tight generators have g_6 = 0
    eps = np.sqrt(ratio * 1e-9 * 2.0)
    tight = np.vstack([np.sqrt(2.0) * np.eye(6)[0], np.eye(6)[1:4], eps * np.eye(6)[4]])
    below = tight - np.eye(6)[5]  # a g < 0: not on the face
    return a, [np.vstack([tight, below])]


@needs_kernels
@pytest.mark.parametrize("ratio", [0.5, 0.999, 0.99999, 1.0, 1.00001, 1.001, 2.0])
def test_face_rank_near_the_threshold_is_the_reference_s(ratio: float) -> None:
    """Within 1e-3 of the threshold the kernel leaves the row to the reference; outside, decides."""
    assert K is not None
    a, groups = threshold_face(ratio)
    G = groups[0]
    verdict = K.face_rank(G, a @ G.T, (len(G),), (0,), 1e-6, 1e-9)
    if abs(ratio - 1.0) < 1e-3:
        assert verdict[0] == -1
    else:
        assert verdict[0] == int(ratio > 1.0)
    want = _face_rank_keep(a, groups, np.zeros(1), 1e-6)
    assert np.array_equal(face_rank_filter(a, groups, np.zeros(1), backend="compiled"), a[want])


@needs_kernels
def test_face_rank_kernel_checks_its_arguments() -> None:
    assert K is not None
    G, V = np.ones((5, 6)), np.zeros((3, 5))
    with pytest.raises(ValueError, match="sizes"):
        K.face_rank(G, V, (2, 2), (1, 1), 1e-6, 1e-9)
    with pytest.raises(ValueError, match="every group"):
        K.face_rank(G, V, (5, 0), (1, 1), 1e-6, 1e-9)
    with pytest.raises(ValueError, match="wrong shape"):
        K.face_rank(G, np.zeros((3, 4)), (5,), (1,), 1e-6, 1e-9)
    assert list(K.face_rank(G, np.full((1, 5), np.nan), (5,), (1,), 1e-6, 1e-9)) == [-1]


@needs_kernels
@pytest.mark.parametrize(
    ("tilt", "yaws", "rise", "sides"),
    [(0.0, (0.0, 0.0), 0.0, 8), (0.0, (0.2, -0.3), 0.15, 8), (15.0, (0.5, 0.1), -0.1, 4),
     (0.0, (0.0, 2e-3), 1e-4, 8)],
)  # fmt: skip
def test_two_sole_facets_with_and_without_kernels_are_identical(
    monkeypatch: pytest.MonkeyPatch, tilt: float, yaws: tuple[float, float], rise: float, sides: int
) -> None:
    """The whole two-sole build, kernels on and off: the same rows in the same order, all digits."""
    normal = slope_normal(np.radians(tilt), 1.0)
    contacts = sole_pair(normal, yaws, rise, [0.8, 0.6], [5.0, 30.0])
    groups = [c.generators(sides) for c in contacts]
    fast = shared_normal_pair.facets(groups, normal)
    monkeypatch.setenv("STEADYARM_NO_KERNELS", "1")
    assert kernels.resolve("auto") is None
    reference = shared_normal_pair.facets(groups, normal)
    assert fast.shape == reference.shape and np.array_equal(fast, reference)


@needs_kernels
@pytest.mark.parametrize("k", [1, 6, 7])
def test_first_rows_are_np_unique_s(k: int) -> None:
    """Each distinct row's first index, ascending, rows compared bit for bit as np.unique does."""
    rng = np.random.default_rng(k)
    R = np.round(rng.normal(size=(3000, k)), 1)  # many repeats
    R[::7] = -0.0  # -0.0 and 0.0 differ bit for bit (callers fold them first)
    R[1::7] = 0.0
    R[2::11] = np.nan
    for rows in (R, R[:1], R[:0]):
        got = perturbed_hull.first_rows(rows, backend="compiled")
        want = perturbed_hull.first_rows(rows, backend="numpy")
        assert got.dtype == np.int64 and np.array_equal(got, want)
    assert 10 < len(perturbed_hull.first_rows(R)) < 3000


@needs_kernels
def test_ridges_paired_is_the_sorted_check_s() -> None:
    """Closed exactly when the NumPy check says so: real hulls, simplices dropped or doubled."""
    from scipy.spatial import ConvexHull

    rng = np.random.default_rng(5)
    for n, d in ((64, 6), (20, 3), (40, 2), (8, 4)):
        S = np.asarray(ConvexHull(rng.normal(size=(n, d))).simplices, dtype=np.int32)
        cases = [S, S[1:], np.vstack([S, S]), np.vstack([S, S[:3]]), S[rng.permutation(len(S))]]
        cases += [np.vstack([S, S[[0, 0]]]), S[:0].reshape(0, d), S[:, :1].copy()]
        for sub in cases:
            sub = np.ascontiguousarray(sub)
            want = perturbed_hull.closed(sub, n, backend="numpy")
            assert perturbed_hull.closed(sub, n, backend="compiled") == want
        assert perturbed_hull.closed(S, n, backend="compiled")
        assert not perturbed_hull.closed(S[1:], n, backend="compiled")
    # many repeats of few ridges: the table's deletions
    T = np.asarray(ConvexHull(rng.normal(size=(6, 3))).simplices, dtype=np.int32)
    for reps in (1, 2, 3, 50, 51):
        sub = np.vstack([T] * reps + [T[:1]] * (reps % 2))
        assert perturbed_hull.closed(sub, 6, backend="compiled") == perturbed_hull.closed(
            sub, 6, backend="numpy"
        )
    with pytest.raises(ValueError, match="0 to 63"):
        assert K is not None
        K.ridges_paired(np.array([[0, 64, 1]], dtype=np.int32))


@needs_kernels
def test_row_maxima_compare_with_tol_as_the_product_does() -> None:
    """Equal to the product's maxima to roundoff; on the tolerance (within roundoff), exactly."""
    rng = np.random.default_rng(8)
    A, G = rng.normal(size=(500, 6)), rng.normal(size=(130, 6))
    A /= np.linalg.norm(A, axis=1, keepdims=True)
    want = perturbed_hull.row_products(A, G).max(axis=1)
    got = perturbed_hull.row_maxima(A, G, 0.0, backend="compiled")
    assert np.allclose(got, want, rtol=0.0, atol=1e-14) and not np.array_equal(got, want)
    tol = float(want[17])  # one row exactly on the tolerance: the product decides
    assert np.array_equal(perturbed_hull.row_maxima(A, G, tol, backend="compiled"), want)
    A[3] = np.nan
    assert np.array_equal(
        perturbed_hull.row_maxima(A, G, 0.0),
        perturbed_hull.row_products(A, G).max(axis=1),
        equal_nan=True,
    )
    assert len(perturbed_hull.row_maxima(A[:0], G, 0.0, backend="compiled")) == 0


@needs_kernels
def test_face_rank_of_large_groups_is_the_reference_s() -> None:
    """Groups beyond the kernel's 256 kept values a row (recomputed): the reference's rows."""
    rng = np.random.default_rng(9)
    flat = np.hstack([rng.normal(size=(300, 5)), np.zeros((300, 1))])  # a . g = 0 for a = e6
    G = np.vstack([flat, flat[:20] - np.eye(6)[5]])  # 320 generators
    H = rng.normal(size=(300, 6))
    H /= np.linalg.norm(H, axis=1, keepdims=True)
    H = np.vstack([H, np.eye(6)[5], np.eye(6)[5] + 1e-12 * rng.normal(size=(5, 6))])
    for scales in (np.ones(2), np.zeros(2)):
        groups = [G, G[:30]]
        keep = _face_rank_keep(H, groups, scales, 1e-6)
        assert keep[300:].all() and not keep[:300].all()
        assert np.array_equal(face_rank_filter(H, groups, scales, backend="compiled"), H[keep])


@needs_kernels
@pytest.mark.parametrize(
    ("tilt", "azimuth", "turn", "yaw", "rise", "friction"),
    [(0.0, -0.9339134340241517, -0.0012514443601684309, 0.32425069931667216, 0.0,
      [0.4583735002893925, 0.4138559554794954]),
     (8.51628904328641, -1.3259022349542264, -0.0023400923623203966, -0.02019682005372625,
      -0.05674674950495415, [0.7222751006953539, 0.7480752177303343])],
)  # fmt: skip
def test_near_parallel_soles_keep_the_reference_s_rows(
    monkeypatch: pytest.MonkeyPatch,
    tilt: float,
    azimuth: float,
    turn: float,
    yaw: float,
    rise: float,
    friction: list[float],
) -> None:
    """Soles turned 1e-3 apart: generators within roundoff of the maximisers' band edge.

    A kernel forming its own a.g values kept one row more here than the reference (found in
    random stances); with the reference's products the rows are the same.
    """
    normal = slope_normal(np.radians(tilt), azimuth)
    contacts = sole_pair(normal, (yaw, yaw + turn), rise, friction, [10.0, 10.0])
    groups = [c.generators(8) for c in contacts]
    fast = shared_normal_pair.facets(groups, normal)
    monkeypatch.setenv("STEADYARM_NO_KERNELS", "1")
    reference = shared_normal_pair.facets(groups, normal)
    assert fast.shape == reference.shape and np.array_equal(fast, reference)
