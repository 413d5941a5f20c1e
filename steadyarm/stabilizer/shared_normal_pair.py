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
rows). Qhull's answers are checked: every input point inside every facet, and the triangulated
hull closed (every ridge in exactly two simplices), so a dropped facet is caught.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from steadyarm.stabilizer.contact_surfaces import ContactSurface
from steadyarm.stabilizer.wrench_polyhedron import (
    DIM,
    cone_facets,
    face_rank_filter,
    hull_normals_checked,
    slicing_direction,
    unique_rows,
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
    G1, G2 = (np.asarray(g, dtype=float) for g in groups)
    G = np.vstack([G1, G2])
    X = np.vstack([np.hstack([G1, np.ones((len(G1), 1))]), np.hstack([G2, np.zeros((len(G2), 1))])])
    c_w = slicing_direction(G)
    nu = hull_normals_checked(X, np.r_[c_w, 0.0])
    b, c = nu[:, :DIM], nu[:, DIM]
    scale = np.linalg.norm(nu, axis=1)
    n_w = np.r_[np.asarray(normal, dtype=float), np.zeros(3)]
    upper = c > 1e-12 * scale
    lower = c < -1e-12 * scale
    rows = [
        _cone_facets(G),
        b[upper],
        b[lower] + c[lower, None] * n_w,
        -n_w[None, :],
    ]
    A = np.vstack(rows)
    norm = np.linalg.norm(A, axis=1)
    A = A[norm > 1e-12] / norm[norm > 1e-12, None]
    A = unique_rows(A)
    tol = 1e-9 * max(1.0, float(np.abs(G).max()))
    A = A[(A @ G.T).max(axis=1) <= tol]  # in the polar cone: a bounded support
    return face_rank_filter(A, [G1, G2], np.ones(2))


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
