r"""Facets of a polyhedron given as a sum of scaled polytopes plus a cone, in wrench space.

The contact wrench set of contacts :math:`i` with generator sets :math:`G_i` (each generator
has unit normal force on its own contact) and minimum normal forces :math:`f_i` is

.. math:: W = \sum_i f_i\,\mathrm{conv}(G_i) + \mathrm{cone}(\textstyle\bigcup_i G_i),

since a contact's force set is its friction cone cut by :math:`n_i^\top f \ge f_i`, a linear
function of the generator weights. Its support function is closed-form,
:math:`h_W(a) = \sum_i f_i \max_{g \in G_i} a^\top g` for :math:`a` in the polar cone
(:math:`a^\top g \le 0` for every generator), so any direction gives a valid inequality and the
vertex of :math:`Q = \sum_i f_i \mathrm{conv}(G_i)` that attains it.

:func:`polyhedron_facets` builds an inner set :math:`\mathrm{conv}(V) + \mathrm{cone}(G)` from
a few such vertices :math:`V` (one 6-D Qhull of the homogenised points :math:`(v, 1)` and rays
:math:`(g, 0)`), then compares each of its facets' offsets with :math:`h_W`: where the true
support is larger, the attaining vertex joins :math:`V`. When no facet falls short the inner set
equals :math:`W` (every facet of the inner set is then a support plane of :math:`W`). Stopping
earlier, when every facet is within a relative tolerance of :math:`h_W` about an interior wrench
:math:`w_0`, certifies :math:`w_0 + (1 - \epsilon)(W - w_0) \subseteq W_{in} \subseteq W`: along
every ray from :math:`w_0` the inner boundary is at least :math:`1 - \epsilon` of the exact one.
With every :math:`f_i = 0` the set is the cone alone (a 5-D Qhull of the generators sliced by a
plane).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from steadyarm import kernels
from steadyarm.errors import InfeasibleBaseError, NoSolutionFound

DIM = 6
MAX_DUAL_CONTACTS = 4
QUICK_RETRY_S = 0.005
"""Retry the un-merged dual hull in another point order while failures cost less than this [s]."""
"""Most loaded contacts given to the dual hull (its dimension is 5 + their number)."""
_ROUND = 9  # decimals kept when merging Qhull's coplanar simplices into one facet


@dataclass(frozen=True)
class PolyhedronFacets:
    r"""Facets :math:`\{w : H w \le h\}` and how they were found.

    Attributes:
        H: Unit facet normals, shape (m, 6).
        h: Offsets, shape (m,) [N, N m mixed as the rows are].
        exact: True when every facet's offset equals the true support (within tolerance).
        shortfall: Largest relative gap :math:`(h_W(a) - h(a)) / (h_W(a) - a^\top w_0)` over
            the facets [-]; 0 for an exact set.
        n_vertices: Vertices of :math:`Q` used [-].
        iterations: Hull refinements [-].
    """

    H: np.ndarray
    h: np.ndarray
    exact: bool
    shortfall: float
    n_vertices: int
    iterations: int


def support(H: np.ndarray, groups: list[np.ndarray], scales: np.ndarray) -> np.ndarray:
    r""":math:`h_W(a) = \sum_i f_i \max_{g \in G_i} a^\top g` for each row ``a`` of ``H``."""
    h = np.zeros(len(H))
    for G, f in zip(groups, scales, strict=True):
        if f != 0.0:
            h += f * (H @ G.T).max(axis=1)
    return h


def _argmax_vertices(A: np.ndarray, groups: list[np.ndarray], scales: np.ndarray) -> np.ndarray:
    """The vertex of Q attaining the support in each direction (row of ``A``): (len(A), 6)."""
    V = np.zeros((len(A), DIM))
    for G, f in zip(groups, scales, strict=True):
        if f != 0.0:
            V += f * G[np.argmax(A @ G.T, axis=1)]
    return V


def slicing_direction(G: np.ndarray) -> np.ndarray:
    r"""A unit :math:`c` with :math:`c^\top g > 0` for every generator (the cone is pointed).

    Raises:
        InfeasibleBaseError: No such direction: the contact forces can cancel (the cone holds a
            line), which this construction does not represent.
    """
    unit = G / np.linalg.norm(G, axis=1, keepdims=True)
    c = unit.mean(axis=0)
    c /= np.linalg.norm(c)
    if np.min(unit @ c) > 1e-6:
        return np.asarray(c)
    from scipy.optimize import linprog

    # max t s.t. unit c >= t, -1 <= c <= 1
    res = linprog(
        np.r_[np.zeros(DIM), -1.0],
        A_ub=np.hstack([-unit, np.ones((len(unit), 1))]),
        b_ub=np.zeros(len(unit)),
        bounds=[(-1.0, 1.0)] * DIM + [(None, 1.0)],
        method="highs",
    )
    if res.status != 0 or -res.fun <= 1e-9:
        raise InfeasibleBaseError(
            "the contact forces can cancel each other (their wrench cone holds a line)",
            reason="not_pointed",
        )
    c = res.x[:DIM]
    return np.asarray(c / np.linalg.norm(c))


def _hull_normals(X: np.ndarray, c: np.ndarray, options: str | None = None) -> np.ndarray:
    r"""Outward normals :math:`\nu` (:math:`\nu^\top x \le 0` for all rows) of ``cone(X)``.

    The rows are scaled onto the plane :math:`c^\top x = 1`, written in an orthonormal basis of
    it and hulled by Qhull; a hull facet :math:`e^\top y + e_0 \le 0` is the cone facet
    :math:`\nu = B e + e_0 c`. Qhull can return a wrong hull without an error on degenerate
    input, so every input point is checked against every facet.

    Raises:
        scipy.spatial.QhullError: Qhull failed, or its hull leaves an input point outside.
    """
    from scipy.spatial import ConvexHull, QhullError

    d = X.shape[1]
    basis = np.linalg.svd(np.eye(d) - np.outer(c, c))[0][:, : d - 1]  # (d, d-1), orthogonal to c
    Y = (X / (X @ c)[:, None]) @ basis
    hull = ConvexHull(Y, qhull_options=options)
    eq = hull.equations
    spread = float(np.ptp(Y, axis=0).max())
    if np.max(Y @ eq[:, :-1].T + eq[:, -1]) > 1e-9 * max(1.0, spread):
        raise QhullError("the hull leaves an input point outside a facet")
    if not _closed(np.asarray(hull.simplices), len(Y)):
        raise QhullError("the triangulated hull is not closed: a facet is missing")
    nu = eq[:, :-1] @ basis.T + eq[:, -1:] * c
    return np.asarray(nu)


def _closed(simplices: np.ndarray, n_points: int) -> bool:
    """Whether every ridge of the triangulated hull lies in an even number of its simplices.

    A hull boundary is closed: each ridge is in two simplices (four where Qhull's triangulation
    of a degenerate facet leaves a ridge with four neighbours). A facet that Qhull dropped leaves
    its boundary ridges in one simplex each, an odd count (the input check alone cannot see a
    missing facet).
    """
    m, d = simplices.shape
    if m == 0:
        return False
    idx = np.sort(simplices, axis=1)
    drop = ~np.eye(d, dtype=bool)  # row r: every vertex but the r-th
    ridges = np.stack([idx[:, drop[r]] for r in range(d)], axis=1).reshape(-1, d - 1)
    bits = max(1, int(n_points).bit_length())
    if bits * (d - 1) <= 62:
        codes = np.zeros(len(ridges), dtype=np.int64)
        for col in range(d - 1):
            codes = (codes << bits) | ridges[:, col].astype(np.int64)
        _, counts = np.unique(codes, return_counts=True)
    else:
        _, counts = np.unique(ridges, axis=0, return_counts=True)
    return bool(np.all(counts % 2 == 0))


def hull_normals_checked(X: np.ndarray, c: np.ndarray) -> np.ndarray:
    """:func:`_hull_normals` of ``cone(X)`` without pre-merging first, then other merging rules.

    Qhull without pre-merging is fastest but stops on some degenerate inputs; scipy's options
    (exact pre-merge) can stop on a wide merge (QH6271) where another rule gets through. Every
    answer passes the same checks (input inside, hull closed).

    Raises:
        scipy.spatial.QhullError: Every run failed.
    """
    from scipy.spatial import QhullError

    errors = []
    shape = X.shape
    for options in ("Q0", None, "C-0", "Q14"):
        if options == "Q0" and _UNMERGED_FAILED.get(shape, False):
            continue  # it failed on an input of this shape (e.g. two soles at k 8)
        try:
            nu = _hull_normals(X, c, options)
        except QhullError as e:
            errors.append(f"{options}: {e}")
            if options == "Q0":
                _UNMERGED_FAILED[shape] = True
            continue
        if options == "Q0":
            _UNMERGED_FAILED[shape] = False
        return nu
    raise QhullError("; ".join(errors))


_UNMERGED_FAILED: dict[tuple[object, ...], bool] = {}
"""Per input shape, whether Qhull without pre-merging has failed on an input of that shape: then
it is skipped (a stepping robot's stances are alike; a failed try costs 6 ms for two soles at k 8).
Skipping only costs time where it would have worked; every answer is checked the same way."""


def unique_rows(A: np.ndarray) -> np.ndarray:
    """Rows of ``A`` without repeats (compared after rounding to 1e-9), in first-seen order."""
    return _unique_rows(A)


def face_rank_filter(
    H: np.ndarray,
    groups: list[np.ndarray],
    scales: np.ndarray,
    rel_tol: float = 1e-6,
    backend: str = "auto",
) -> np.ndarray:
    r"""The rows of ``H`` (polar-cone directions) whose face of the set has rank 5: its facets.

    The face of :math:`\sum_i f_i \mathrm{conv}(G_i) + \mathrm{cone}(\bigcup G_i)` in
    direction :math:`a` is spanned by, for each contact, the differences between its maximising
    generators (when :math:`f_i > 0`) and, where that maximum is 0, those generators
    themselves (the cone's face). Rank 5 (one zero Gram eigenvalue: :math:`a` itself) makes it a
    facet; lower ranks are redundant support planes.

    :func:`_face_rank_keep` is the reference; where the kernels are built (``backend`` as
    :func:`steadyarm.kernels.resolve` takes it) the kernel ``face_rank`` takes the same values
    :math:`a^\top g` (the same products, so the same maximisers to the bit: near-parallel soles
    have generators within roundoff of the maximising band's edge), forms the Gram matrices
    (its own summation order) and decides the rank by Sturm counts of their tridiagonal form. If
    any row's second eigenvalue lies within 1e-3 (relative) of the threshold, where the
    summation order could tip it, the reference decides them all (on all of ``H``: the last
    digits of its products depend on the rows multiplied together), so the kept rows are
    always the reference's.

    Args:
        H: Candidate directions, unit rows, shape (m, 6), each with :math:`a^\top g \le 0`.
        groups: Each contact's generators, shape (k_i, 6).
        scales: Minimum normal force of each contact, shape (n,) [N] (only whether > 0 matters).
        rel_tol: How close to the maximum a generator's value must be to count as maximising,
            relative to the generators' size [-]. Loose on purpose (hull normals carry
            roundoff): a generator counted in wrongly can only raise the rank, so a true facet
            is never dropped; at worst a redundant row stays.
        backend: ``"auto"``, ``"compiled"`` or ``"numpy"``.
    """
    if len(H) == 0:
        return H
    kernel = kernels.resolve(backend)
    if (
        kernel is not None
        and 1 <= len(groups) <= _KERNEL_MAX_GROUPS
        and all(len(g) for g in groups)
    ):
        scale = max(1.0, max(float(np.abs(g).max()) for g in groups))
        verdict = kernel.face_rank(
            np.ascontiguousarray(np.vstack(groups), dtype=float),
            np.hstack([H @ G.T for G in groups]),  # the reference's products, to the bit
            tuple(len(g) for g in groups),
            tuple(int(f > 0.0) for f in scales),
            rel_tol * scale,
            _RANK_REL,
        )
        if np.all(verdict >= 0):
            return np.asarray(H[verdict > 0])
    return np.asarray(H[_face_rank_keep(H, groups, scales, rel_tol)])


_RANK_REL = 1e-9
"""A face has rank 5 when its Gram matrix's second smallest eigenvalue is above this many times
its largest [-]."""
_KERNEL_MAX_GROUPS = 16
"""Most contacts the kernel ``face_rank`` takes [-]."""


def _face_rank_keep(
    H: np.ndarray, groups: list[np.ndarray], scales: np.ndarray, rel_tol: float
) -> np.ndarray:
    """Whether each row of ``H`` has a face of rank 5, (m,): the reference of face_rank_filter."""
    m = len(H)
    scale = max(1.0, max(float(np.abs(g).max()) for g in groups))
    gram = np.zeros((m, DIM, DIM))
    for G, f in zip(groups, scales, strict=True):
        vals = H @ G.T  # (m, k)
        top = vals.max(axis=1, keepdims=True)
        mask = vals >= top - rel_tol * scale
        tight = (top >= -rel_tol * scale) & mask
        GG = (G[:, :, None] * G[:, None, :]).reshape(len(G), DIM * DIM)  # g g^T per generator
        weight = tight.astype(float)  # the cone's face: tight generators
        if f > 0.0:
            # sum over the maximisers of (g - b)(g - b)^T, b the first maximiser, expanded:
            # sum g g^T - S b^T - b S^T + count b b^T with S the maximisers' sum
            w = mask.astype(float)
            weight = weight + w
            best = G[np.argmax(vals, axis=1)]  # (m, 6)
            S = w @ G  # (m, 6)
            cross = S[:, :, None] * best[:, None, :]
            gram -= cross + cross.transpose(0, 2, 1)
            gram += w.sum(axis=1)[:, None, None] * (best[:, :, None] * best[:, None, :])
        # einsum, not matmul: a (m, k) x (k, 36) BLAS product starts OpenBLAS's threads, which on a
        # busy 2-core machine made this line 50-100 times slower (5-16 ms against 0.1 ms)
        gram += np.einsum("mk,kq->mq", weight, GG).reshape(m, DIM, DIM)
    eig = np.linalg.eigvalsh(gram)  # ascending
    return np.asarray(eig[:, 1] > _RANK_REL * np.maximum(eig[:, -1], 1e-300))


def _hull_any(X: np.ndarray, c: np.ndarray) -> np.ndarray:
    """:func:`_hull_normals` with scipy's options, then other merging rules if Qhull fails.

    6-D hulls of many contacts' Minkowski vertices can stop on a wide merge (QH6271); another
    rule usually gets through, and every hull is checked against its input either way.
    """
    from scipy.spatial import QhullError

    errors = []
    for options in (None, "Q0", "C-0", "Q14"):
        try:
            return _hull_normals(X, c, options)
        except QhullError as e:
            errors.append(f"{options}: {e}")
    raise QhullError("; ".join(errors))


def _unique_rows(A: np.ndarray) -> np.ndarray:
    R = np.ascontiguousarray(np.round(A, _ROUND) + 0.0)  # + 0.0 folds -0.0 into 0.0
    _, first = np.unique(
        R.view(np.dtype((np.void, R.dtype.itemsize * R.shape[1]))), return_index=True
    )
    return A[np.sort(first)]


def cone_facets(G: np.ndarray, options: str | None = None) -> np.ndarray:
    """Unit facet normals of ``cone(G)``, rows ``a`` with ``a . g <= 0``: (m, 6).

    Raises:
        scipy.spatial.QhullError: Qhull failed.
    """
    nu = _hull_normals(G, slicing_direction(G), options)
    a = nu / np.linalg.norm(nu, axis=1, keepdims=True)
    return _unique_rows(a)


def dual_facets(
    groups: list[np.ndarray],
    scales: np.ndarray,
    options: str | None = None,
    order_seed: int | None = None,
    perturbed: bool = False,
) -> PolyhedronFacets:
    r"""The exact facets from the extreme rays of the dual cone, by one Qhull in :math:`5 + n`-D.

    By Farkas' lemma :math:`w \in W` iff :math:`a^\top w \le -\sum_i f_i y_i` for every
    :math:`(a, y)` with :math:`y \ge 0` and :math:`a^\top g + y_i \le 0` for each generator
    :math:`g` of contact :math:`i` (one :math:`y_i` per contact with :math:`f_i > 0`). That cone
    is the polar of the cone of the rows :math:`(g, e_i)` and :math:`(0, -e_i)`, so its extreme
    rays are that cone's facets. An extreme ray with :math:`y_i = -\max_{g \in G_i} a^\top g`
    for every loaded contact is a facet of :math:`W` (its face's directions leave only
    :math:`a` orthogonal); the others are dominated and dropped. Cost grows quickly with the
    number of loaded contacts (the dimension), not with the facets of the Minkowski sum.

    Args:
        groups: Each contact's generators, shape (k_i, 6) (unit normal force each).
        scales: Minimum normal force of each contact, shape (n,) [N].
        options: Qhull options (None: scipy's defaults, which merge coplanar facets).
        order_seed: Seed of a shuffle of the points given to Qhull (None: as built).
        perturbed: The cone's facets from one unmerged Qhull of its rows pushed apart, each
            refitted through the original rows and checked
            (:func:`steadyarm.stabilizer.perturbed_hull.cone_facets`; ``options`` and
            ``order_seed`` unused): on four feet on a step at k 8, 44 ms where the merging
            Qhull takes 250 ms and the unmerged one fails.

    Raises:
        scipy.spatial.QhullError: Qhull failed (the caller falls back to the primal hull).
    """
    loaded = [i for i, f in enumerate(scales) if f > 0.0]
    n = len(loaded)
    G = np.vstack(groups)
    c_w = slicing_direction(G)
    rows, slack = [], []
    for i, g in enumerate(groups):
        e = np.zeros((len(g), n))
        if i in loaded:
            e[:, loaded.index(i)] = 1.0
            slack.append(float(np.min(g @ c_w)))
        rows.append(np.hstack([g, e]))
    rows.append(np.hstack([np.zeros((n, DIM)), -np.eye(n)]))
    B = np.vstack(rows)
    c = np.r_[c_w, -0.5 * np.array(slack)]
    c /= np.linalg.norm(c)
    if perturbed:
        from steadyarm.stabilizer import perturbed_hull

        nu = perturbed_hull.cone_facets(B, c).normals
    else:
        if order_seed is not None:
            B = B[np.random.default_rng(order_seed).permutation(len(B))]
        nu = _hull_normals(B, c, options)
    a, y = nu[:, :DIM], nu[:, DIM:]
    norm = np.linalg.norm(a, axis=1)
    keep = norm > 1e-9 * np.linalg.norm(nu, axis=1)
    a, y = a[keep] / norm[keep, None], y[keep] / norm[keep, None]
    m = np.stack([(a @ groups[i].T).max(axis=1) for i in loaded], axis=1)  # (rows, n)
    scale = max(1.0, float(np.abs(G).max()))
    tight = np.all(np.abs(y + m) <= 1e-7 * scale, axis=1) & np.all(m <= 1e-9 * scale, axis=1)
    # without pre-merging Qhull can keep a near-flat pair of simplices as two facets: a row
    # that only supports a lower face of W; keep the rows whose face has rank 5
    H = face_rank_filter(_unique_rows(a[tight]), groups, scales)
    return PolyhedronFacets(H, support(H, groups, scales), True, 0.0, 0, 1)


def polyhedron_facets(
    groups: list[np.ndarray],
    scales: np.ndarray,
    *,
    rel_tolerance: float = 0.0,
    max_dual_contacts: int = MAX_DUAL_CONTACTS,
) -> PolyhedronFacets:
    r"""Facets of :math:`\sum_i f_i \mathrm{conv}(G_i) + \mathrm{cone}(\bigcup G_i)`.

    The cone alone (every :math:`f_i = 0`) by a 5-D Qhull; up to ``max_dual_contacts`` loaded
    contacts the exact set by :func:`dual_facets` (Qhull without pre-merging first, which is
    fastest and is checked; with scipy's merging if that fails; :func:`primal_facets` last);
    more contacts by :func:`primal_facets` with ``rel_tolerance``.

    Args:
        groups: Each contact's generators, shape (k_i, 6) (unit normal force each).
        scales: Minimum normal force of each contact :math:`f_i`, shape (n,) [N].
        rel_tolerance: 0 for the exact set; :math:`\epsilon > 0` accepts an inner set
            certified within :math:`\epsilon` (see the module) [-].
        max_dual_contacts: Most loaded contacts solved by the dual hull [-].

    Raises:
        InfeasibleBaseError: The generators do not span a full-dimensional pointed cone.
        NoSolutionFound: Every method failed numerically.
    """
    from scipy.spatial import QhullError

    G = np.vstack(groups)
    scales = np.asarray(scales, dtype=float)
    if np.linalg.matrix_rank(G, tol=1e-9 * max(1.0, float(np.abs(G).max()))) < DIM:
        raise InfeasibleBaseError(
            "the contacts do not span a full contact wrench set", reason="degenerate_support"
        )
    errors = []
    if not np.any(scales > 0.0):
        for options in ("Q0", None):
            try:
                H = cone_facets(G, options)
                return PolyhedronFacets(H, np.zeros(len(H)), True, 0.0, 0, 0)
            except QhullError as e:
                errors.append(str(e))
    elif int(np.sum(scales > 0.0)) <= max_dual_contacts:
        # Qhull without pre-merging fails on some degenerate inputs depending on the order
        # of the points; a failure that comes quickly is worth a retry in another order
        # before the merging run, which costs 2-10 times more (same facets either way)
        # (skipped for an input shape on which it failed before: a slow failure costs 24 ms of
        # a 250 ms build for four feet on a step at k 8)
        shape = ("dual", *(len(g) for g in groups), *(scales > 0.0))
        try:
            return dual_facets(groups, scales, perturbed=True)
        except QhullError as e:
            errors.append(str(e))
        started = time.perf_counter()
        for order_seed in () if _UNMERGED_FAILED.get(shape, False) else (None, 1, 2, 3):
            try:
                return dual_facets(groups, scales, "Q0", order_seed=order_seed)
            except QhullError as e:
                errors.append(str(e))
            if time.perf_counter() - started > QUICK_RETRY_S:
                _UNMERGED_FAILED[shape] = True
                break
        try:
            return dual_facets(groups, scales, None)
        except QhullError as e:
            errors.append(str(e))
    try:
        return primal_facets(groups, scales, rel_tolerance=rel_tolerance)
    except QhullError as e:
        errors.append(str(e))
    raise NoSolutionFound("contact wrench set", "every hull failed", result=errors)


def primal_facets(
    groups: list[np.ndarray],
    scales: np.ndarray,
    *,
    rel_tolerance: float = 0.0,
    max_iterations: int = 50,
    n_directions: int = 96,
    seed: int = 0,
) -> PolyhedronFacets:
    r"""The set by the homogenised primal hull, refined by the support function (see the module).

    Args:
        groups: Each contact's generators, shape (k_i, 6) (unit normal force each).
        scales: Minimum normal force of each contact :math:`f_i`, shape (n,) [N].
        rel_tolerance: 0 for the exact set; :math:`\epsilon > 0` to stop as soon as the inner
            set is certified within :math:`\epsilon` of the exact one (see the module) [-].
        max_iterations: Hull refinements allowed before giving up [-].
        n_directions: Random directions used to pick the first vertices [-].
        seed: Seed of those directions.

    Raises:
        NoSolutionFound: The refinement did not converge in ``max_iterations``.
        scipy.spatial.QhullError: Qhull failed.
    """
    G = np.vstack(groups)
    scales = np.asarray(scales, dtype=float)
    c = slicing_direction(G)
    scale = float(np.sum(scales))
    tol = 1e-9 * scale * max(1.0, float(np.abs(G).max()))
    # an interior wrench: the mean generator of each contact, pressed twice its minimum
    w0 = sum((2.0 * f + 1e-3 * scale) * g.mean(axis=0) for g, f in zip(groups, scales, strict=True))
    rng = np.random.default_rng(seed)
    A = np.vstack([rng.normal(size=(n_directions, DIM)), np.eye(DIM), -np.eye(DIM)])
    V = _unique_rows(_argmax_vertices(A, groups, scales))
    # homogenise: vertices (v, s), rays (g, 0); slice by c7 positive on all of them
    shift = max(0.0, -float(np.min(V @ c))) + scale
    c7 = np.r_[c, shift / scale]
    c7 /= np.linalg.norm(c7)
    rays = np.hstack([G, np.zeros((len(G), 1))])
    for iteration in range(1, max_iterations + 1):
        X = np.vstack([np.hstack([V, np.full((len(V), 1), scale)]), rays])
        if np.min(X @ c7) <= 0.0:  # a new vertex fell behind the slicing plane: tilt it
            shift = max(0.0, -float(np.min(V @ c))) + scale
            c7 = np.r_[c, shift / scale]
            c7 /= np.linalg.norm(c7)
        nu = _hull_any(X, c7)
        a = nu[:, :DIM]
        norm = np.linalg.norm(a, axis=1)
        keep = norm > 1e-9 * np.linalg.norm(nu, axis=1)  # drops the facet t >= 0
        H = _unique_rows(a[keep] / norm[keep, None])
        h_in = (H @ V.T).max(axis=1)
        h_true = support(H, groups, scales)
        gap = h_true - h_in
        depth = np.maximum(h_true - H @ w0, tol)
        ratio = np.maximum(gap, 0.0) / depth
        worst = float(ratio.max())
        short = gap > tol
        if not np.any(short):
            return PolyhedronFacets(H, h_true, True, 0.0, len(V), iteration)
        if rel_tolerance > 0.0 and worst <= rel_tolerance:
            return PolyhedronFacets(H, h_in, False, worst, len(V), iteration)
        new = _unique_rows(_argmax_vertices(H[short], groups, scales))
        V = _unique_rows(np.vstack([V, new]))
    raise NoSolutionFound(
        "contact wrench set",
        f"the hull refinement did not converge in {max_iterations} iterations",
        result={"n_vertices": len(V)},
    )
