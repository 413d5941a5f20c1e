r"""Contact wrench cone of point feet on flat ground, in H-representation (Qhull).

For feet at points :math:`r_i` (relative to a reference point) with friction pyramids of edges
:math:`v_j`, the net contact wrench about the reference point, world axes, is

.. math:: w = \sum_{ij} \lambda_{ij} \begin{bmatrix} v_j \\ r_i \times v_j \end{bmatrix},
          \quad \lambda_{ij} \ge 0,

a pointed polyhedral cone :math:`\{w : H w \le 0\}` in :math:`\mathbb{R}^6` when three or more
feet are not on one line.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from steadyarm.errors import InfeasibleBaseError


def friction_pyramid_edges(friction: float, sides: int) -> np.ndarray:
    r"""Edges of the pyramid inscribed in the Coulomb cone, normal component 1, shape (sides, 3).

    Edge :math:`j` is :math:`(\mu \cos(2\pi j/k), \mu \sin(2\pi j/k), 1)`; each face then has
    apothem :math:`\mu \cos(\pi/k)`, so the pyramid is inside the cone.
    """
    angles = 2.0 * np.pi * np.arange(sides) / sides
    return np.stack([friction * np.cos(angles), friction * np.sin(angles), np.ones(sides)], axis=1)


def contact_generators(points: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Wrench generators ``[v_j; r_i x v_j]`` for every foot and edge, shape (n_feet * k, 6)."""
    f = np.broadcast_to(edges, (points.shape[0], *edges.shape))  # (n, k, 3)
    r = np.broadcast_to(points[:, None, :], f.shape)
    return np.concatenate([f, np.cross(r, f)], axis=2).reshape(-1, 6)


@dataclass(frozen=True)
class ContactWrenchCone:
    r"""The cone :math:`\{w : H w \le 0\}` of contact wrenches about ``reference``.

    Attributes:
        H: Facet normals, unit rows, shape (m, 6).
        points: Foot points relative to the reference it was built for, shape (n_feet, 3) [m].
        generators: The generators it is the cone of, shape (n_feet * k, 6) [N, N m per N].
    """

    H: np.ndarray
    points: np.ndarray
    generators: np.ndarray

    @classmethod
    def build(cls, points: np.ndarray, friction: float, sides: int) -> ContactWrenchCone:
        """Facets of the cone by Qhull on the origin and the normalised generators.

        Args:
            points: Foot points relative to the reference point, shape (n_feet, 3) [m].
            friction: Coulomb coefficient [-].
            sides: Number of pyramid edges [-].

        Raises:
            InfeasibleBaseError: Fewer than three feet off one line (the cone is flat).
        """
        points = np.array(points, dtype=float)
        gens = contact_generators(points, friction_pyramid_edges(friction, sides))
        unit = gens / np.linalg.norm(gens, axis=1, keepdims=True)
        try:
            hull = ConvexHull(np.vstack([np.zeros(6), unit]))
        except QhullError as e:
            raise InfeasibleBaseError(
                "the feet do not span a full contact wrench cone (fewer than 3 feet, or all on "
                "one line)",
                reason="degenerate_support",
                details={"foot_points": points.tolist()},
            ) from e
        eq = hull.equations  # rows (normal, offset): normal . x + offset <= 0 inside, unit normals
        through_origin = np.abs(eq[:, 6]) < 1e-9
        H = eq[through_origin, :6]
        # Qhull triangulates non-simplicial facets (coplanar feet): merge repeated normals.
        H = np.unique(np.round(H, 9), axis=0)
        H /= np.linalg.norm(H, axis=1, keepdims=True)
        for a in (H, points, gens):
            a.setflags(write=False)
        return cls(H=H, points=points, generators=gens)
