r"""Contact wrench set of a stance, in H-representation.

:meth:`ContactWrenchSet.from_contacts` takes general contacts (points, spheres and rectangular
soles, each on its own ground plane with its own friction and minimum normal force; see
:mod:`steadyarm.stabilizer.contact_surfaces`) and any number of them: exact for up to 4 loaded
contacts (coplanar point feet by :mod:`steadyarm.stabilizer.coplanar_points`, two soles or other
pairs on one ground normal by :mod:`steadyarm.stabilizer.shared_normal_pair`, others by the
checked hulls of :mod:`steadyarm.stabilizer.wrench_polyhedron`), beyond that an inner set
certified within ``CERTIFIED_ACCURACY`` unless exact is asked for. :meth:`ContactWrenchSet.build`
keeps today's signature for point feet on flat ground and goes through it.

Today's construction, kept as an independent reference (:func:`exact_facets`):

Each foot :math:`i` at :math:`r_i` (relative to a reference point, world axes) may push with any
force in its friction pyramid :math:`K` (edges :math:`v_j`, inscribed in the Coulomb cone) that
presses at least :math:`f_{min}`: :math:`F_i = K \cap \{f_z \ge f_{min}\}`. The net contact wrench
about the reference point is

.. math:: W = \Big\{ \sum_i \begin{bmatrix} f_i \\ r_i \times f_i \end{bmatrix} :
          f_i \in F_i \Big\} = \{ w : H w \le h \}.

:math:`F_i = f_{min}\,\mathrm{conv}(v_j) + K`, so :math:`W = Q + C` with :math:`C` the cone of the
wrench generators and :math:`Q` the sum of the feet's bottom polygons. A facet normal
:math:`a` of :math:`W` is orthogonal to five independent directions taken from the faces of the
:math:`F_i` that maximise :math:`a` (bottom vertex: none; bottom edge; vertical edge; bottom
facet; side facet; the whole foot), lies in the polar cone of :math:`C`, and has offset
:math:`h(a) = f_{min} \sum_i \max_j a_i^\top v_j` (the support function). :func:`exact_facets`
enumerates these face combinations, computing each normal as the Hodge dual of the wedge of its
five directions, shared across combinations that start alike.
"""

from __future__ import annotations

import itertools
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from steadyarm.errors import ConfigError, InfeasibleBaseError
from steadyarm.spatial import point_force_wrench
from steadyarm.stabilizer import coplanar_points, shared_normal_pair
from steadyarm.stabilizer.contact_surfaces import (
    ContactSurface,
    PointContact,
    stance_generators,
)
from steadyarm.stabilizer.perturbed_hull import row_products
from steadyarm.stabilizer.wrench_polyhedron import (
    MAX_DUAL_CONTACTS,
    PolyhedronFacets,
    polyhedron_facets,
)

DIM = 6
MAX_EXACT_FEET = 4
"""Above this many feet :func:`exact_facets` grows too fast, and :meth:`ContactWrenchSet.build`
returns the inner set certified within :data:`CERTIFIED_ACCURACY` (``exact`` False)."""
CERTIFIED_ACCURACY = 0.02
"""Default relative accuracy of the certified inner set for many loaded contacts [-]."""
_TOL = 1e-9


def friction_pyramid_edges(friction: float, sides: int) -> np.ndarray:
    r"""Edges of the pyramid inscribed in the Coulomb cone, normal component 1, shape (sides, 3).

    Edge :math:`j` is :math:`(\mu \cos(2\pi j/k), \mu \sin(2\pi j/k), 1)`; each face then has
    apothem :math:`\mu \cos(\pi/k)`, so the pyramid is inside the cone.
    """
    angles = 2.0 * np.pi * np.arange(sides) / sides
    return np.stack([friction * np.cos(angles), friction * np.sin(angles), np.ones(sides)], axis=1)


def foot_wrenches(points: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """Wrenches ``[f; r x f]`` of forces ``(..., 3)`` at each of ``points (n, 3)``: (n, ..., 6)."""
    f = np.broadcast_to(forces, (points.shape[0], *forces.shape))
    r = points.reshape(points.shape[0], *([1] * (forces.ndim - 1)), 3)
    return point_force_wrench(r, f)


# Exterior algebra in R^6: k-vectors are stored by sorted k-subsets of the axes.
_SUBSETS = {k: list(itertools.combinations(range(DIM), k)) for k in range(DIM + 1)}
_INDEX = {k: {s: i for i, s in enumerate(_SUBSETS[k])} for k in _SUBSETS}


def _wedge_tables() -> dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """(X ^ v)_S = sum over s in S of sign * X_{S minus s} * v_s, as gather/scatter tables."""
    tables = {}
    for k in range(DIM):
        src, comp, sign, tgt = [], [], [], []
        for S in _SUBSETS[k + 1]:
            for s in S:
                rest = tuple(i for i in S if i != s)
                tgt.append(_INDEX[k + 1][S])
                src.append(_INDEX[k][rest])
                comp.append(s)
                sign.append((-1.0) ** sum(1 for i in rest if i > s))
        scatter = np.zeros((len(tgt), len(_SUBSETS[k + 1])))
        scatter[np.arange(len(tgt)), tgt] = 1.0
        tables[k] = (np.array(src), np.array(comp), np.array(sign), scatter)
    return tables


_WEDGE = _wedge_tables()
_HODGE_IDX = np.array([_INDEX[DIM - 1][tuple(i for i in range(DIM) if i != m)] for m in range(DIM)])
_HODGE_SIGN = np.array([(-1.0) ** (DIM - 1 - m) for m in range(DIM)])


def _face_options(edges: np.ndarray) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Faces of one foot's force set by dimension d: (directions (n_opt, d, 3), check edge).

    The check edge is, for a bottom edge, a vertex that must attain the maximum (-1: none).
    """
    k = edges.shape[0]
    x, y, z = np.eye(3)
    d1 = [np.array([edges[(j + 1) % k] - edges[j]]) for j in range(k)]  # bottom edges
    d1 += [np.array([edges[j]]) for j in range(k)]  # vertical edges (rays)
    d2 = [np.stack([edges[j], edges[(j + 1) % k]]) for j in range(k)]  # side facets
    d2 += [np.stack([x, y])]  # bottom facet
    return {
        0: (np.zeros((1, 0, 3)), np.array([-1])),
        1: (np.array(d1), np.concatenate([np.arange(k), -np.ones(k, dtype=int)])),
        2: (np.array(d2), -np.ones(k + 1, dtype=int)),
        3: (np.stack([x, y, z])[None], np.array([-1])),
    }


def exact_facets(points: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Unit facet normals of the contact wrench set (the offsets follow from the support function).

    Args:
        points: Foot points relative to the reference point, shape (n_feet, 3) [m].
        edges: Friction pyramid edges, shape (k, 3).

    Returns:
        Facet normals, shape (m, 6); empty when the feet do not span a full-dimensional set.
    """
    n, k = points.shape[0], edges.shape[0]
    G = foot_wrenches(points, edges).reshape(-1, DIM)  # (n k, 6)
    options = _face_options(edges)
    rows = {
        (i, d): foot_wrenches(points[i : i + 1], options[d][0])[0]
        for i in range(n)
        for d in options
    }  # (n_opt, d, 6)
    found = []
    for pattern in itertools.product(range(4), repeat=n):
        if sum(pattern) != DIM - 1:
            continue
        X = np.ones((1, 1))  # the 0-vector 1
        grade = 0
        choice = np.zeros((1, 0), dtype=int)
        for i, d in enumerate(pattern):
            R = rows[(i, d)]
            n_opt = R.shape[0]
            Y = np.broadcast_to(X[:, None, :], (X.shape[0], n_opt, X.shape[1]))
            for r in range(d):
                # wedge every combination so far with row r of every option of this foot
                src, comp, sign, scatter = _WEDGE[grade]
                Y = (Y[:, :, src] * (R[None, :, r, comp] * sign)) @ scatter
                grade += 1
            X = Y.reshape(-1, Y.shape[2])
            choice = np.concatenate(
                [np.repeat(choice, n_opt, axis=0), np.tile(np.arange(n_opt), len(choice))[:, None]],
                axis=1,
            )
        a = X[:, _HODGE_IDX] * _HODGE_SIGN
        norm = np.linalg.norm(a, axis=1)
        keep = norm > 1e-12  # five independent directions
        a, choice = a[keep] / norm[keep, None], choice[keep]
        vals = a @ G.T
        # one product serves both orientations: -a has values -vals
        for orientation, good in (
            (1.0, np.all(vals <= _TOL, axis=1)),
            (-1.0, np.all(vals >= -_TOL, axis=1)),
        ):
            if not np.any(good):
                continue  # not in the polar of the cone: the support is unbounded
            idx = np.flatnonzero(good)
            per_foot = (orientation * vals[idx]).reshape(len(idx), n, k)
            best = per_foot.max(axis=2)
            ok = np.ones(len(idx), dtype=bool)
            for i, d in enumerate(pattern):
                check = options[d][1][choice[idx, i]]
                has = check >= 0
                if np.any(has):
                    v = per_foot[np.arange(len(idx)), i, np.maximum(check, 0)]
                    ok &= ~has | (v >= best[:, i] - _TOL)  # the bottom edge maximises a
            found.append(orientation * a[idx[ok]])
    if not found:
        return np.zeros((0, DIM))
    H = np.concatenate(found)
    if H.shape[0] == 0:
        return H
    # coplanar feet repeat facets many times: deduplicate on the rounded rows' bytes
    R = np.ascontiguousarray(np.round(H, 9) + 0.0)  # + 0.0 folds -0.0 into 0.0
    _, first = np.unique(R.view(np.dtype((np.void, R.dtype.itemsize * DIM))), return_index=True)
    H = R[np.sort(first)]
    return np.asarray(H / np.linalg.norm(H, axis=1, keepdims=True))


def cone_facets(points: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Unit facet normals of the cone of the wrench generators, by Qhull."""
    from scipy.spatial import ConvexHull, QhullError

    G = foot_wrenches(points, edges).reshape(-1, DIM)
    unit = G / np.linalg.norm(G, axis=1, keepdims=True)
    try:
        hull = ConvexHull(np.vstack([np.zeros(DIM), unit]))
    except QhullError:
        return np.zeros((0, DIM))
    eq = hull.equations
    H = np.unique(np.round(eq[np.abs(eq[:, DIM]) < 1e-9, :DIM], 9), axis=0)
    return np.asarray(H / np.linalg.norm(H, axis=1, keepdims=True))


@dataclass(frozen=True)
class ContactWrenchSet:
    r"""The set :math:`\{w : H w \le h\}` of contact wrenches about a reference point.

    Attributes:
        H: Facet normals, unit rows, shape (m, 6).
        h: Offsets, shape (m,) [N].
        points: Foot points relative to the reference it was built for, shape (n_feet, 3) [m].
        generators: Wrench generators ``[v_j; r_i x v_j]``, shape (n_feet * k, 6).
        min_force_model: ``"exact"`` (f in the pyramid and f_z >= f_min) or ``"reserved"``
            (f = f_min z + u with u in the pyramid: the preload carries no friction).
        exact: True when H, h are the exact set; False for an inner set certified within
            ``shortfall`` of it (see :meth:`from_contacts`).
        shortfall: Largest relative gap to the exact set along any ray from an interior
            wrench [-]; 0 when exact.
    """

    H: np.ndarray
    h: np.ndarray
    points: np.ndarray
    generators: np.ndarray
    min_force_model: str
    exact: bool = True
    shortfall: float = 0.0

    def contains(self, wrench: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        """Whether each wrench ``(..., 6)`` [N, N m] satisfies ``H w <= h + tol``."""
        w = np.asarray(wrench, dtype=float)
        return np.asarray(np.all(w @ self.H.T <= self.h + tol, axis=-1))

    @classmethod
    def from_contacts(
        cls,
        contacts: Sequence[ContactSurface],
        sides: int = 8,
        min_force_model: str = "exact",
        accuracy: float | None = None,
    ) -> ContactWrenchSet:
        r"""The set for general contacts (points, spheres, soles, each on its own plane).

        .. math:: W = \sum_i f_i\,\mathrm{conv}(G_i) + \mathrm{cone}(\textstyle\bigcup_i G_i)

        with :math:`G_i` contact :math:`i`'s generators and :math:`f_i` its minimum normal
        force. Up to 4 point contacts on one plane, each with :math:`f_i > 0`, get their exact
        facets by direct enumeration (:mod:`steadyarm.stabilizer.coplanar_points`); two loaded
        contacts on one ground normal (two soles) by one lifted 6-D hull
        (:mod:`steadyarm.stabilizer.shared_normal_pair`); any other stance by a checked hull
        (:mod:`steadyarm.stabilizer.wrench_polyhedron`). ``"reserved"`` instead keeps
        :math:`f_i` along the normal at the contact's centre, with no friction:
        :math:`\sum_i f_i [n_i; c_i \times n_i] + \mathrm{cone}(G)`.

        Args:
            contacts: The contacts, positions relative to the reference point (world axes).
            sides: Pyramid edges per contact [-], >= 3.
            min_force_model: ``"exact"`` or ``"reserved"``.
            accuracy: 0 for the exact set; :math:`\epsilon` in (0, 0.05] to accept an inner
                set certified within :math:`\epsilon` along every ray from an interior
                wrench (cheaper when the exact set has many facets); None: exact up to
                ``MAX_DUAL_CONTACTS`` contacts with a minimum force, else
                ``CERTIFIED_ACCURACY`` [-]. Up to that many the set is exact whatever is asked.

        Raises:
            ConfigError: A parameter is out of range.
            InfeasibleBaseError: The contacts cannot hold a static stance (none, or their
                wrenches do not span all 6 directions); the message names them.
        """
        contacts = tuple(contacts)
        if min_force_model not in ("exact", "reserved"):
            raise ConfigError("min_force_model", min_force_model, "'exact' or 'reserved'")
        if int(sides) != sides or sides < 3:
            raise ConfigError("friction_sides", sides, "an integer >= 3")
        if accuracy is None:
            loaded = sum(c.min_normal_force > 0.0 for c in contacts)
            accuracy = 0.0 if loaded <= MAX_DUAL_CONTACTS else CERTIFIED_ACCURACY
        if not 0.0 <= accuracy <= 0.05:
            raise ConfigError("accuracy", accuracy, "0 (exact) or a fraction in (0, 0.05] [-]")
        if not contacts:
            raise InfeasibleBaseError(
                "no contact supports the base", reason="degenerate_support", details={}
            )
        key = (tuple(c.key() for c in contacts), int(sides), min_force_model, accuracy)
        cached = _FROM_CONTACTS_CACHE.get(key)
        if cached is not None:
            _FROM_CONTACTS_CACHE.move_to_end(key)
            return cached
        groups = stance_generators(contacts, int(sides))
        G = np.vstack(groups)
        _check_span(contacts, groups)
        points = np.vstack([c.contact_points() for c in contacts])
        f = np.array([c.min_normal_force for c in contacts])
        if min_force_model == "reserved":
            H = polyhedron_facets(groups, np.zeros(len(groups))).H
            preload = sum(
                (
                    fi * np.r_[c.normal, np.cross(c.centre(), c.normal)]
                    for c, fi in zip(contacts, f, strict=True)
                ),
                np.zeros(DIM),
            )
            result = PolyhedronFacets(H, H @ preload, True, 0.0, 0, 0)
        else:
            structured = _exact_structured(contacts, groups, f, int(sides))
            if structured is None:
                structured = polyhedron_facets(groups, f, rel_tolerance=accuracy)
            result = structured
        for a in (result.H, result.h, points, G):
            a.setflags(write=False)
        built = cls(
            H=result.H, h=result.h, points=points, generators=G,
            min_force_model=min_force_model, exact=result.exact, shortfall=result.shortfall,
        )  # fmt: skip
        _FROM_CONTACTS_CACHE[key] = built
        while len(_FROM_CONTACTS_CACHE) > _CACHE_SIZE:
            _FROM_CONTACTS_CACHE.popitem(last=False)
        return built

    @classmethod
    def build(
        cls,
        points: np.ndarray,
        friction: float,
        sides: int,
        min_normal_force: float,
        min_force_model: str = "exact",
    ) -> ContactWrenchSet:
        """Facets and offsets for feet at ``points``.

        Args:
            points: Foot points relative to the reference point, shape (n_feet, 3) [m].
            friction: Coulomb coefficient [-].
            sides: Pyramid edges [-].
            min_normal_force: Normal force every foot keeps [N].
            min_force_model: ``"exact"`` or ``"reserved"`` (see the class).

        Raises:
            InfeasibleBaseError: The feet do not span a full contact wrench set (fewer than three
                feet off one line).
        """
        points = np.array(points, dtype=float)
        key = (points.round(12).tobytes(), points.shape, friction, sides, min_normal_force)
        return _build_cached(*key, min_force_model)


@lru_cache(maxsize=32)
def _build_cached(
    points_bytes: bytes,
    shape: tuple[int, ...],
    friction: float,
    sides: int,
    min_normal_force: float,
    min_force_model: str,
) -> ContactWrenchSet:
    """Build once per exact stance and parameters (the set is immutable, so sharing is safe).

    Point feet on flat ground are :class:`PointContact` with the world-z normal, whose pyramid
    edges are :func:`friction_pyramid_edges`; :func:`exact_facets` stays as a second,
    independent construction of the same set (the tests compare them).
    """
    points = np.frombuffer(points_bytes, dtype=float).reshape(shape).copy()
    contacts = [
        PointContact(
            position=p, friction=friction, min_normal_force=min_normal_force, name=f"foot{i}"
        )
        for i, p in enumerate(points)
    ]
    # exact up to MAX_EXACT_FEET; beyond, the inner set certified within CERTIFIED_ACCURACY (an
    # exact set of 8 feet takes minutes, its certified inner one about 0.6 s)
    accuracy = 0.0 if len(points) <= MAX_EXACT_FEET else None
    try:
        return ContactWrenchSet.from_contacts(contacts, sides, min_force_model, accuracy=accuracy)
    except InfeasibleBaseError as e:
        raise InfeasibleBaseError(
            f"the feet do not span a full contact wrench set (fewer than 3 feet, or all on "
            f"one line): {e}",
            reason=e.reason,
            details={**e.details, "foot_points": points.tolist()},
        ) from e


_CACHE_SIZE = 32
_FROM_CONTACTS_CACHE: OrderedDict[tuple[object, ...], ContactWrenchSet] = OrderedDict()
"""The last stances built by :meth:`ContactWrenchSet.from_contacts` (sets are immutable)."""


def _exact_structured(
    contacts: tuple[ContactSurface, ...], groups: list[np.ndarray], f: np.ndarray, sides: int
) -> PolyhedronFacets | None:
    """The exact facets by a construction that uses the stance's structure, if one applies.

    Up to 4 point contacts on one plane: the direct enumeration of
    :mod:`steadyarm.stabilizer.coplanar_points` (no hull); two contacts on one ground normal
    (two soles on flat ground, or on one slope, or one sole higher): the lifted 6-D hull of
    :mod:`steadyarm.stabilizer.shared_normal_pair`. None: neither applies (or its hull failed),
    and the general hulls of :mod:`steadyarm.stabilizer.wrench_polyhedron` take over.
    """
    from scipy.spatial import QhullError

    if np.all(f > 0):
        direct = coplanar_points.facets(list(contacts), sides)
        if direct is not None and len(direct):
            return PolyhedronFacets(direct, _support(direct, groups, f), True, 0.0, 0, 0)
    if shared_normal_pair.applies(contacts):
        try:
            H = shared_normal_pair.facets(groups, contacts[0].normal)
        except QhullError:
            return None
        if len(H):
            return PolyhedronFacets(H, _support(H, groups, f), True, 0.0, 0, 1)
    return None


def _support(H: np.ndarray, groups: list[np.ndarray], f: np.ndarray) -> np.ndarray:
    """:func:`~steadyarm.stabilizer.wrench_polyhedron.support`, from one product for all groups.

    The same sums in the same order (each contact's maximum times its force, added contact by
    contact), so the same offsets; the maxima run over rows (NumPy reduces short rows slowly).
    The product goes in row blocks (:func:`~steadyarm.stabilizer.perturbed_hull.row_products`):
    in one piece, 64 generators against two soles' 1,461 facets started OpenBLAS's threads and
    took 20-30 ms on the busy machine, against 0.15 ms.
    """
    vals = row_products(np.vstack(groups), H)  # (sum k_i, m)
    h = np.zeros(len(H))
    start = 0
    for G, fi in zip(groups, f, strict=True):
        if fi != 0.0:
            h += fi * vals[start : start + len(G)].max(axis=0)
        start += len(G)
    return h


def _check_span(contacts: tuple[ContactSurface, ...], groups: list[np.ndarray]) -> None:
    """Raise unless the contacts' wrenches span all 6 directions (a static stance)."""
    G = np.vstack(groups)
    # quick accept: a Gram matrix this well conditioned has 6 singular values far above the
    # rank tolerance below (every generator has unit normal force, so the largest is >= 1;
    # the eigenvalues' roundoff is ~1e-16 of the largest); otherwise the SVD decides
    eig = np.linalg.eigvalsh(G.T @ G)
    if eig[0] > 1e-6 * eig[-1]:
        return
    tol = 1e-9 * max(1.0, float(np.abs(G).max()))
    rank = int(np.linalg.matrix_rank(G, tol=tol))
    if rank == DIM:
        return
    names = [c.name for c in contacts]
    raise InfeasibleBaseError(
        f"contacts {names} span only {rank} of 6 wrench directions: a static stance needs "
        "them to resist every force and moment (e.g. three point contacts off one line, or a "
        "sole with a length and a width)",
        reason="degenerate_support",
        details={"contacts": names, "rank": rank},
    )
