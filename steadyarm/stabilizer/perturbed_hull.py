r"""Exact facets of a degenerate polyhedral cone from one Qhull of slightly perturbed points.

The lifted cone of two soles (:mod:`steadyarm.stabilizer.shared_normal_pair`) is highly
degenerate: its ~500 facets (k 8) hold 6 to 30 generators each. Qhull without pre-merging
(``Q0``) stops on it with a precision error, and merging the coplanar facets costs about twice
the unmerged hull. Pushing each point outward by a tiny random amount (about 1e-7 of its
distance from the points' mean) puts them in general position, where ``Q0`` succeeds; each of
its simplices then lies, up to the perturbation, on one face of the true hull, and the exact
hyperplane of each simplex that does not collapse is refitted through the *original* points.

With :math:`P` the original points sliced by :math:`c^\top x = 1` (as in
:func:`steadyarm.stabilizer.wrench_polyhedron._hull_normals`) and :math:`\tilde P` the pushed
ones, the answer is accepted only if

1. Qhull's hull of :math:`\tilde P` passes the checks of the unperturbed path: every pushed
   point inside every facet, and the triangulation closed (every ridge in an even number of
   simplices), so its simplices :math:`\Sigma` form the boundary of :math:`\mathrm{conv}
   \tilde P`, of degree 1 about an interior point;
2. every refitted hyperplane has every point of :math:`P` inside (tolerance 1e-9 of the
   points' spread): a supporting hyperplane of :math:`\mathrm{conv} P`;
3. every simplex of :math:`\Sigma`, its vertices moved back to :math:`P`, lies on one of them
   (its own refit, or for a simplex that collapses, one that holds all its vertices).

By 1 and 3 moving the vertices back maps :math:`\Sigma` into the boundary of
:math:`\mathrm{conv} P`, homotopic (the moves are tiny against the distance to an interior
point) to the pushed boundary, so of degree 1: it covers the whole boundary. A facet of
:math:`\mathrm{conv} P` is then covered, in positive measure, by a simplex that does not
collapse, and that simplex's supporting hyperplane is the facet's: no facet is missed, and by 2
none is wrong. These checks contain the unperturbed path's (1) and add 2 and 3; a failure
raises, and the caller falls back to Qhull with merging.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from steadyarm import kernels
from steadyarm.stabilizer.wrench_polyhedron import _closed

PUSH = 1e-7
"""Largest outward move of a point, relative to its distance from the points' mean [-]."""
_NEAR = 1e-6
"""Original points this close to a simplex's perturbed hyperplane (relative to the points'
spread) are taken as that simplex's face, to refit it from [-]."""


@dataclass(frozen=True)
class ConeFacets:
    r"""Facets :math:`\nu^\top x \le 0` of a cone and which generators each holds.

    Attributes:
        normals: Outward normals, one row per facet, shape (m, d).
        incidence: ``incidence[f, i]``: generator ``i`` lies on facet ``f``, shape (m, n).
        spans: Whether facet ``f``'s generators span it (d-1 independent ones), shape (m,):
            every row's do (supporting planes through fewer are dropped).
    """

    normals: np.ndarray
    incidence: np.ndarray
    spans: np.ndarray


def cone_facets(X: np.ndarray, c: np.ndarray, seed: int = 0) -> ConeFacets:
    r"""Every facet of ``cone(X)``, exactly, with its generators (see the module).

    Args:
        X: Generators of the cone, shape (n, d), each with ``X @ c > 0``.
        c: Slicing direction, unit, shape (d,).
        seed: Seed of the push (fixed: the same input gives the same answer).

    Raises:
        scipy.spatial.QhullError: Qhull failed on the pushed points, or a check did not pass.
    """
    from scipy.spatial import QhullError

    d = X.shape[1]
    basis = np.linalg.svd(np.eye(d) - np.outer(c, c))[0][:, : d - 1]  # (d, d-1), orthogonal to c
    Y = (X / (X @ c)[:, None]) @ basis
    n = len(Y)
    spread = max(1.0, float(np.ptp(Y, axis=0).max()))
    tol = 1e-9 * spread
    o = Y.mean(axis=0)
    push = _push(seed, n)
    Z = o + (Y - o) * (1.0 + push[:, None])
    hull = _hull(Z, "Q0")
    eq = np.asarray(hull.equations)  # (m, d): unit normal in the slice, offset
    S = np.asarray(hull.simplices)  # (m, d-1)
    # 1. the unperturbed path's checks, on the pushed points; and the original points near
    # each simplex's pushed hyperplane: its face, if it does not collapse (a guess only: the
    # refit and the checks decide)
    Pt = np.hstack([Y, np.ones((n, 1))])  # (n, d): (y, 1)
    outside, near = _distances(eq, Pt, np.hstack([Z, np.ones((n, 1))]), _NEAR * spread)
    if outside > tol:
        raise QhullError("the perturbed hull leaves an input point outside a facet")
    if not closed(S, n):
        raise QhullError("the perturbed triangulated hull is not closed: a facet is missing")
    _, first, group = np.unique(_row_keys(near), return_index=True, return_inverse=True)
    # refit each group's hyperplane through its original points: inverse iteration on their
    # Gram matrix (shifted a hair: positive definite), from the perturbed equation
    outer = (Pt[:, :, None] * Pt[:, None, :]).reshape(n, d * d)
    nu, pivots = null_directions(eq[first], near[first], outer)
    size = np.linalg.norm(nu[:, :-1], axis=1)
    nu = nu / np.maximum(size, 1e-300)[:, None]
    nu *= np.sign(np.einsum("gk,gk->g", nu, eq[first]))[:, None]  # outward, as Qhull's
    dist = row_products(nu, Pt)  # (groups, n)
    # 2. keep the refits that support the original points (the collapsed simplices' guesses
    # do not, and go)
    keep = (size > 1e-12) & (dist.max(axis=1) <= tol)
    on = np.abs(dist) <= tol  # (groups, n)
    # 3. every simplex, collapsed or not, has all its vertices on a kept refit: its own
    # group's, else any
    own = keep[group] & on[group[:, None], S].all(axis=1)
    # a group whose points are its facet's and span all but the normal (the first d-1 pivots
    # clear of roundoff: its Gram matrix has rank d-1) is a facet through d-1 independent ones
    spans = np.all(near[first] == on, axis=1) & (pivots[:, : d - 1].min(axis=1) > 1e-10)
    nu, on, spans = nu[keep], on[keep], spans[keep]
    rest = S[~own][~_each_on(on, S[~own])]
    if len(rest):
        # groups that mixed two facets at a small angle (near-parallel soles): refit those
        # simplices from their own vertices
        member = np.zeros((len(rest), n), dtype=bool)
        member[np.repeat(np.arange(len(rest)), d - 1), rest.ravel()] = True
        guess = eq[~own][~_each_on(on, S[~own])]
        extra = null_directions(guess, member, outer)[0]
        size = np.linalg.norm(extra[:, :-1], axis=1)
        extra = extra / np.maximum(size, 1e-300)[:, None]
        extra *= np.sign(np.einsum("gk,gk->g", extra, guess))[:, None]
        dist = row_products(extra, Pt)
        good = (size > 1e-12) & (dist.max(axis=1) <= tol)
        nu = np.vstack([nu, extra[good]])
        on = np.vstack([on, np.abs(dist[good]) <= tol])
        spans = np.r_[spans, np.zeros(int(good.sum()), dtype=bool)]
        if not np.all(_each_on(on, rest)):
            raise QhullError("a simplex of the perturbed hull lies on no refitted facet")
    # the moves are tiny against the mean's distance to the hull (the homotopy of the module)
    moved = float(np.max(push * np.linalg.norm(Y - o, axis=1)))
    if -float(np.max(nu[:, :-1] @ o + nu[:, -1])) <= 10.0 * moved:
        raise QhullError("the points' mean is too near the hull for the pushed hull's argument")
    first = first_rows(np.round(nu, 9) + 0.0)  # + 0.0 folds -0.0 into 0.0
    nu, on, spans = nu[first], on[first], spans[first]
    # the rest (a few): their generators' rank; a supporting plane through fewer than d-1
    # independent ones is a lower face's (a collapsed simplex's refit), not a facet: dropped
    check = np.flatnonzero(~spans)
    if len(check):
        gram = row_products(on[check].astype(float), outer.T).reshape(-1, d, d)
        eig = np.linalg.eigvalsh(gram)  # ascending
        full = eig[:, 1] > 1e-10 * np.maximum(eig[:, -1], 1e-300)
        spans[check[full]] = True
        facet = np.ones(len(nu), dtype=bool)
        facet[check[~full]] = False
        nu, on, spans = nu[facet], on[facet], spans[facet]
    return ConeFacets(np.asarray(nu[:, :-1] @ basis.T + nu[:, -1:] * c), on, spans)


@lru_cache(maxsize=8)
def _push(seed: int, n: int) -> np.ndarray:
    """Each point's relative push, ``PUSH`` times uniform in [0.5, 1), shape (n,), read-only."""
    push = PUSH * np.random.default_rng(seed).uniform(0.5, 1.0, n)
    push.setflags(write=False)
    return push


def _hull(points: np.ndarray, options: str) -> Any:
    """``scipy.spatial.ConvexHull(points, qhull_options=options)`` without its volume and area.

    scipy computes both for every hull (Qhull's facet areas: about 9 % of the pushed 6-D hull
    of two soles); nothing here reads them. The hull is otherwise scipy's own (same
    simplices and equations); if the way around stops working, scipy's class is used as is.
    """
    global _LEAN_HULL_WORKS
    from scipy.spatial import ConvexHull

    if _LEAN_HULL_WORKS:
        try:
            return _lean_hull_class(ConvexHull)(points, qhull_options=options)
        except (TypeError, AttributeError):
            _LEAN_HULL_WORKS = False
    return ConvexHull(points, qhull_options=options)


_LEAN_HULL_WORKS = True


@lru_cache(maxsize=4)
def _lean_hull_class(base: type) -> type:
    """``base`` (scipy's ``ConvexHull``, or what stands in for it) without ``volume_area``."""

    class _NoArea:
        """Forwards everything to scipy's Qhull object but the volume and area (None)."""

        __slots__ = ("_qhull",)

        def __init__(self, qhull: object) -> None:
            self._qhull = qhull

        def volume_area(self) -> tuple[None, None]:
            return None, None

        def __getattr__(self, name: str) -> object:
            return getattr(self._qhull, name)

    class LeanConvexHull(base):
        def _update(self, qhull: object) -> None:
            super()._update(_NoArea(qhull))

    return LeanConvexHull


def _distances(
    eq: np.ndarray, Pt: np.ndarray, Zt: np.ndarray, near_tol: float
) -> tuple[float, np.ndarray]:
    r"""Pushed points' largest distance outside the facets; original points near each facet.

    ``Pt``, ``Zt``: the original and the pushed points, each with a column of ones, (n, d).
    An original point is :math:`y_j = o + (z_j - o) / (1 + \epsilon_j)`, a convex combination
    of the pushed one and the mean :math:`o`, itself a convex combination of the pushed points;
    so once every pushed point is within :math:`\tau` of every facet (the caller raises
    otherwise) so is every original one, and "within ``near_tol`` of the hyperplane" is one
    comparison, :math:`D_j \ge -` ``near_tol``. Blocks of rows stay in cache.

    Returns:
        The largest distance, and which original points lie within ``near_tol`` of each
        facet's hyperplane, shape (m, n) bool (valid when the distance is below ``near_tol``).
    """
    m = len(eq)
    near = np.empty((m, len(Pt)), dtype=bool)
    outside = -np.inf
    block = max(1, _SINGLE_THREAD_MNK // max(1, Pt.size))
    for i in range(0, m, block):
        rows = eq[i : i + block]
        outside = max(outside, float((rows @ Zt.T).max()))
        np.greater_equal(rows @ Pt.T, -near_tol, out=near[i : i + block])
    return outside, near


def closed(simplices: np.ndarray, n_points: int, backend: str = "auto") -> bool:
    """:func:`~steadyarm.stabilizer.wrench_polyhedron._closed`, cheaper for up to 64 points.

    Every ridge of the triangulated hull in an even number of its simplices: each ridge as the
    bit set of its vertices (one 64-bit word), all sorted; every value occurs an even number of
    times exactly when the sorted list pairs up (entries 2i and 2i+1 equal). Where the kernels
    are built (``backend`` as :func:`steadyarm.kernels.resolve` takes it) the kernel
    ``ridges_paired`` keeps the ridges seen an odd number of times in a hash table instead
    (closed when it ends empty).
    """
    m, d = simplices.shape
    if n_points > 64 or m == 0:
        return _closed(simplices, n_points)
    kernel = kernels.resolve(backend)
    if kernel is not None:
        return bool(kernel.ridges_paired(np.ascontiguousarray(simplices, dtype=np.int32)))
    bit = np.left_shift(np.uint64(1), simplices.astype(np.uint64))  # (m, d)
    full = bit[:, 0].copy()
    for col in range(1, d):
        full |= bit[:, col]
    ridges = (full[:, None] ^ bit).ravel()  # each simplex without one vertex
    ridges.sort()
    return bool(np.array_equal(ridges[0::2], ridges[1::2]))


def null_directions(
    guess: np.ndarray, member: np.ndarray, outer: np.ndarray, backend: str = "auto"
) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors orthogonal to given sets of points, refined from a guess each.

    Two steps of inverse iteration on each set's Gram matrix, shifted by 1e-13 of its trace
    (positive definite), from the guess: the eigenvector of the smallest eigenvalue, which
    is the set's normal when the points span all other directions.

    The code here is the reference; where the kernels are built (``backend`` as
    :func:`steadyarm.kernels.resolve` takes it) the kernel ``null_directions`` factors and
    solves in one call, the same operations in the same order (the same digits: the refits of
    near-parallel facets depend on the last ones); the Gram matrices are NumPy's product in
    either case.

    Args:
        guess: A starting direction per set, shape (m, d).
        member: Which points are in each set, shape (m, n) bool.
        outer: Each point's outer product ``p p^T``, flattened, shape (n, d * d).
        backend: ``"auto"``, ``"compiled"`` or ``"numpy"``.

    Returns:
        The unit directions, shape (m, d), and the Cholesky pivots of each shifted Gram
        matrix relative to its trace, shape (m, d) (squared diagonal of the factor).
    """
    d = guess.shape[1]
    gram = row_products(member.astype(float), outer.T)  # (m, d * d)
    kernel = kernels.resolve(backend)
    if kernel is not None and 1 <= d <= _KERNEL_MAX_DIM:
        return kernel.null_directions(
            np.ascontiguousarray(guess, dtype=float), np.ascontiguousarray(gram)
        )
    gram = gram.reshape(-1, d, d)
    trace = np.einsum("gii->g", gram)
    gram += (1e-13 * trace)[:, None, None] * np.eye(d)
    # not np.linalg.cholesky (0.1 ms faster for 500 groups): its last-digit differences moved
    # one near-parallel facet pair of two soles at k 16 (3,559 facets became 3,560)
    L = _cholesky(gram)
    x = guess
    for _ in range(2):
        x = _cholesky_solve(L, x)
        x /= np.linalg.norm(x, axis=1, keepdims=True)
    pivots = np.einsum("gii->gi", L) ** 2 / np.maximum(trace, 1e-300)[:, None]
    return np.asarray(x), pivots


def row_products(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A @ B.T`` in row blocks small enough that OpenBLAS does not start its threads.

    On a busy 2-core machine a threaded product of a few million multiply-adds took 5-15 ms
    against 0.1-0.3 ms on one thread (OpenBLAS threads products above 65,536 x 4 of them).
    """
    block = max(1, _SINGLE_THREAD_MNK // max(1, B.shape[0] * B.shape[1]))
    if len(A) <= block:
        return np.asarray(A @ B.T)
    # each block's product into its rows of one array (the same products as stacking blocks)
    out = np.empty((len(A), B.shape[0]), dtype=np.result_type(A, B))
    for i in range(0, len(A), block):
        np.matmul(A[i : i + block], B.T, out=out[i : i + block])
    return out


_SINGLE_THREAD_MNK = 400_000


def row_maxima(A: np.ndarray, B: np.ndarray, tol: float, backend: str = "auto") -> np.ndarray:
    """``row_products(A, B).max(axis=1)``, for comparing with ``tol``: shape (m,).

    Where the kernels are built (``backend`` as :func:`steadyarm.kernels.resolve` takes it) the
    kernel ``row_max`` computes them without the (m, n) product, its sums in another order than
    BLAS's (equal to roundoff, a few 1e-16 of ``|a| |b|``); if any is within 1e-12 of that scale
    of ``tol`` (or not finite), the product decides, so a comparison with ``tol`` is always the
    product's.
    """
    kernel = kernels.resolve(backend)
    if kernel is not None and len(A) and len(B):
        top = np.asarray(
            kernel.row_max(np.ascontiguousarray(A, float), np.ascontiguousarray(B, float))
        )
        band = 1e-12 * A.shape[1] * float(np.abs(A).max()) * float(np.abs(B).max())
        if np.all(np.isfinite(top)) and not np.any(np.abs(top - tol) <= band):
            return top
    return row_products(A, B).max(axis=1)


_KERNEL_MAX_DIM = 7
"""Largest point dimension the kernel ``null_directions`` takes [-]: it sums runs below 8 long in
NumPy's orders (from 8 on, NumPy's norm sums pairwise in 8 lanes)."""


def first_rows(R: np.ndarray, backend: str = "auto") -> np.ndarray:
    """The first occurrence of each distinct row of ``R`` (m, k), ascending, shape (distinct,).

    Rows are compared bit for bit, as ``np.unique`` compares a void view of them (callers round
    first, and add 0.0 to fold -0.0 into 0.0): ``np.sort`` of ``np.unique``'s ``return_index``.
    Where the kernels are built (``backend`` as :func:`steadyarm.kernels.resolve` takes it) the
    kernel ``first_rows`` finds them with a hash table instead of sorting the void rows (about
    0.2 ms for 1,500 rows of 7).
    """
    R = np.ascontiguousarray(R, dtype=float)
    kernel = kernels.resolve(backend)
    if kernel is not None and R.ndim == 2 and R.shape[1] > 0:
        return np.asarray(kernel.first_rows(R))
    _, first = np.unique(
        R.view(np.dtype((np.void, R.dtype.itemsize * R.shape[1]))), return_index=True
    )
    return np.sort(first)


def _row_keys(rows: np.ndarray) -> np.ndarray:
    """One hashable key per row of a bool matrix (its bits), shape (m,), for ``np.unique``."""
    packed = np.packbits(rows, axis=1)
    if packed.shape[1] <= 8:
        padded = np.zeros((len(packed), 8), dtype=np.uint8)  # np.pad costs ~30 us more
        padded[:, : packed.shape[1]] = packed
        return padded.view(np.uint64).ravel()
    packed = np.ascontiguousarray(packed)
    return packed.view(np.dtype((np.void, packed.shape[1]))).ravel()


def _each_on(on: np.ndarray, S: np.ndarray) -> np.ndarray:
    """Whether each simplex (rows of vertex indices) has all its vertices on one facet, (m,).

    ``on``: (facets, n) incidence; each vertex's bit set of facets, intersected over a simplex.
    """
    if len(S) == 0 or len(on) == 0:
        return np.zeros(len(S), dtype=bool)
    bits = np.packbits(on, axis=0)  # (ceil(facets / 8), n): facet bit sets per vertex
    common = np.bitwise_and.reduce(bits[:, S], axis=2)  # (bytes, simplices)
    return np.asarray(common.any(axis=0))


def _cholesky(A: np.ndarray) -> np.ndarray:
    """Lower Cholesky factors of positive definite matrices (m, d, d), vectorised over m.

    Written out (d is small) since ``np.linalg.cholesky`` costs microseconds per matrix.
    """
    d = A.shape[1]
    L = np.zeros_like(A)
    for j in range(d):
        diag = A[:, j, j] - np.einsum("mk,mk->m", L[:, j, :j], L[:, j, :j])
        L[:, j, j] = np.sqrt(np.maximum(diag, 1e-300))
        if j + 1 < d:
            below = A[:, j + 1 :, j] - np.einsum("mik,mk->mi", L[:, j + 1 :, :j], L[:, j, :j])
            L[:, j + 1 :, j] = below / L[:, j, j][:, None]
    return L


def _cholesky_solve(L: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve ``L L^T x = b`` for each of the (m, d, d) factors and (m, d) right-hand sides."""
    d = L.shape[1]
    y = np.zeros_like(b)
    for i in range(d):
        y[:, i] = (b[:, i] - np.einsum("mk,mk->m", L[:, i, :i], y[:, :i])) / L[:, i, i]
    x = np.zeros_like(b)
    for i in reversed(range(d)):
        x[:, i] = (y[:, i] - np.einsum("mk,mk->m", L[:, i + 1 :, i], x[:, i + 1 :])) / L[:, i, i]
    return x
