r"""Exact facets for two loaded contacts on one ground normal: one lifted hull and one elimination.

Two contacts (points, spheres or soles) whose ground normals agree, with generator sets
:math:`G_1, G_2` (unit normal force each) and minimum normal forces :math:`f_1, f_2 > 0`. With
:math:`\lambda \ge 0` the generator weights, contact :math:`s` presses with
:math:`t_s = \sum_{g \in G_s} \lambda_g`, and since both normals are :math:`n`,
:math:`t_1 + t_2 = n^\top F` with :math:`F` the net force: only :math:`s = t_1` is hidden.

.. math:: W = \{ w : \exists s,\; (w, s) \in K,\; f_1 \le s \le n_w^\top w - f_2 \},
          \quad K = \mathrm{cone}\{(g, 1) : g \in G_1\} + \mathrm{cone}\{(g, 0) : g \in G_2\}

with :math:`n_w = (n, 0)`. :math:`K` is a cone in :math:`\mathbb{R}^7` (one 6-D Qhull of the
:math:`|G_1| + |G_2|` generators, one dimension fewer than the dual hull of
:mod:`steadyarm.stabilizer.wrench_polyhedron`). Eliminating :math:`s` from :math:`K`'s facets
:math:`b^\top w + c\,s \le 0` (Fourier-Motzkin) gives every facet of :math:`W` among

- :math:`b^\top w \le -c f_1` for :math:`c > 0` (the upper bound on :math:`s` against
  :math:`s \ge f_1`);
- :math:`(b + c\,n_w)^\top w \le c f_2` for :math:`c < 0` (the lower bound against
  :math:`s \le n_w^\top w - f_2`);
- :math:`-n_w^\top w \le -(f_1 + f_2)`;
- the pairs of an upper and a lower bound and the rows with :math:`c = 0`: together an
  H-representation of the projection of :math:`K`, the cone :math:`C` of all generators, for
  which its own facets (a 5-D Qhull) stand.

Each candidate's offset is then the support function (at most the eliminated offset, and still
valid), and only rows whose face has rank 5 are kept (the elimination also yields redundant
rows).

:math:`K` is highly degenerate (its ~500 facets at k 8 hold 6 to 30 generators each), so its
facets come from one Qhull without merging of the generators pushed apart by 1e-7, each facet
refitted through the original generators and the answer checked
(:mod:`steadyarm.stabilizer.perturbed_hull`: the closure and input checks of the merged hull,
every refit supporting every generator, every simplex on a refit); on any failure, from Qhull
with merging (checked: every input point inside every facet, the triangulated hull closed).
The facets of :math:`C` come from its own 5-D hull. (They were once taken from the pushed
hull, as the eliminations of an upper and a lower facet sharing a ridge of at least 5
generators: on degenerate pairs that missed facets with every check passed, limits 15-26 %
over the LP's for two flat soles 3e-6 to 7e-5 m apart or turned 1 mrad at some yaws.) With the
pushed hull, an upper facet through a generator of contact 1 (a lower one through one of
contact 2) whose generators span it is a facet of :math:`W` without the rank test. Two soles
at k 8: 573 facets (flat), 1,461 (one sole 15 cm higher), the same as the merged hull's.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from steadyarm.stabilizer import perturbed_hull
from steadyarm.stabilizer.contact_surfaces import ContactSurface
from steadyarm.stabilizer.perturbed_hull import first_rows, row_maxima, row_products
from steadyarm.stabilizer.wrench_polyhedron import (
    _ROUND,
    DIM,
    cone_facets,
    face_rank_filter,
    hull_normals_checked,
    slicing_direction,
)

_NORMAL_TOL = 1e-9


def applies(contacts: Sequence[ContactSurface]) -> bool:
    """Whether this construction covers ``contacts``: two, both loaded, one ground normal."""
    return (
        len(contacts) == 2
        and all(c.min_normal_force > 0.0 for c in contacts)
        and float(np.max(np.abs(contacts[0].normal - contacts[1].normal))) <= _NORMAL_TOL
    )


def facets(groups: Sequence[np.ndarray], normal: np.ndarray) -> np.ndarray:
    r"""Unit facet normals of :math:`f_1 \mathrm{conv}(G_1) + f_2 \mathrm{conv}(G_2) + C`: (m, 6).

    The normals do not depend on :math:`f_1, f_2 > 0` (only the offsets do, by the support
    function).

    Args:
        groups: The two contacts' generators, each shape (k_s, 6), unit normal force along
            ``normal`` each.
        normal: The shared unit ground normal, world axes, shape (3,) [-].

    Raises:
        scipy.spatial.QhullError: A hull failed or did not pass its checks.
    """
    from scipy.spatial import QhullError

    G1, G2 = (np.asarray(g, dtype=float) for g in groups)
    G = np.vstack([G1, G2])
    X = np.vstack([np.hstack([G1, np.ones((len(G1), 1))]), np.hstack([G2, np.zeros((len(G2), 1))])])
    c_w = slicing_direction(G)
    n_w = np.r_[np.asarray(normal, dtype=float), np.zeros(3)]
    projected = _cone_facets(G)  # its own hull, not the pushed hull's pairs (module docstring)
    try:
        lifted = perturbed_hull.cone_facets(X, np.r_[c_w, 0.0])
    except QhullError:
        lifted = None
    if lifted is None:
        nu = hull_normals_checked(X, np.r_[c_w, 0.0])
        known = np.zeros((0, DIM))
    else:
        nu = lifted.normals
        # an upper facet of K through a generator of contact 1 (a lower one through one of
        # contact 2) gives a facet of W: its face holds their differences and contact 2's
        # (1's) tight generators, which span the facet's 6 - 1 directions
        on = lifted.incidence
        spans = lifted.spans
        b, c = nu[:, :DIM], nu[:, DIM]
        scale = np.linalg.norm(nu, axis=1)
        up = spans & (c > 1e-6 * scale) & on[:, : len(G1)].any(axis=1)
        low = spans & (c < -1e-6 * scale) & on[:, len(G1) :].any(axis=1)
        known = np.vstack([b[up], b[low] + c[low, None] * n_w])
        nu = nu[~(up | low)]
    b, c = nu[:, :DIM], nu[:, DIM]
    scale = np.linalg.norm(nu, axis=1)
    upper = c > 1e-12 * scale
    lower = c < -1e-12 * scale
    tol = 1e-9 * max(1.0, float(np.abs(G).max()))
    rows = [b[upper], b[lower] + c[lower, None] * n_w, -n_w[None, :]]
    A = _unit_polar_rows(np.vstack(rows), G, tol)
    cone = face_rank_filter(_unit_polar_rows(projected, G, tol), [G1, G2], np.ones(2))
    H = [_unit_polar_rows(known, G, tol), face_rank_filter(A, [G1, G2], np.ones(2))]
    return _merge_close(np.vstack([*H, _polished(cone, G, tol)]))


def _polished(A: np.ndarray, G: np.ndarray, tol: float) -> np.ndarray:
    """Facets of the cone ``C`` recomputed through their own generators (full accuracy).

    The elimination of a pair of facets cancels terms (rows 1e-9 off); each row is refitted
    as the normal of the generators it holds, so that it equals the same facet found by
    another route to the last digits (one row, not two, after rounding).
    """
    if len(A) == 0:
        return A
    vals = row_products(A, G)  # (m, n), <= 0
    member = vals >= -1e-7 * max(1.0, float(np.abs(G).max()))
    outer = (G[:, :, None] * G[:, None, :]).reshape(len(G), DIM * DIM)
    a = perturbed_hull.null_directions(A, member, outer)[0]
    a *= np.sign(np.einsum("mk,mk->m", a, A))[:, None]
    # kept as they were: rows that moved (their generators do not fix them) or left the polar cone
    keep = (np.abs(a - A).max(axis=1) > 1e-7) | (row_maxima(a, G, tol) > tol)
    a[keep] = A[keep]
    return a


def _merge_close(A: np.ndarray, decimals: int = 7) -> np.ndarray:
    """Rows of ``A`` without near-repeats, the first seen kept.

    Near-repeats round alike to ``decimals`` on either of two grids half a step apart.
    Near-parallel soles (or one a hair higher) give facets a few 1e-8 apart, which the
    pushed hull finds separately where Qhull's merging keeps one; one is kept here too.
    """
    keep = np.arange(len(A))
    for shift in (0.0, 0.5):
        keep = keep[first_rows(np.round(A[keep] * 10.0**decimals + shift) + 0.0)]
    return A[keep]


def _unit_polar_rows(A: np.ndarray, G: np.ndarray, tol: float) -> np.ndarray:
    """The rows of ``A`` made unit, without repeats, that lie in the polar cone of ``G``."""
    norm = np.linalg.norm(A, axis=1)
    A = A[norm > 1e-12] / norm[norm > 1e-12, None]
    A = A[first_rows(np.round(A, _ROUND) + 0.0)]  # unique_rows(A), by the kernel where built
    return A[row_maxima(A, G, tol) <= tol]  # in the polar cone: a bounded support


def _cone_facets(G: np.ndarray) -> np.ndarray:
    """:func:`cone_facets` without pre-merging first (2-10 times faster), then with scipy's.

    Raises:
        scipy.spatial.QhullError: Both failed.
    """
    from scipy.spatial import QhullError

    try:
        return cone_facets(G, "Q0")
    except QhullError:
        return cone_facets(G, None)
