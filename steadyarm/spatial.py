r"""Spatial algebra of wrenches, one copy for the whole package (the C side has its own one).

Wrenches are ``[force; moment]`` [N, N m], world axes. :math:`S(r)` moves a wrench given about
a point to the same wrench about a point :math:`r` behind it: :math:`S(r) [f; n] = [f; n + r
\times f]`.
"""

from __future__ import annotations

import numpy as np

GRAVITY = np.array([0.0, 0.0, -9.81])
"""Gravity in the world frame [m/s^2]."""
GRAVITY.setflags(write=False)


def skew(r: np.ndarray) -> np.ndarray:
    """The matrix [r]x with [r]x v = r x v."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def shift_matrix(r: np.ndarray) -> np.ndarray:
    r"""6x6 map of a wrench at a point to the same wrench about a point :math:`r` behind it.

    :math:`S(r) [f; n] = [f; n + r \times f]`: the moment about :math:`o` of a wrench
    given about :math:`o + r`.
    """
    S = np.eye(6)
    S[3:, :3] = skew(r)
    return S


def point_force_wrench(r: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Wrenches ``[f; r x f]`` of forces ``f`` at points ``r`` (broadcast over leading axes)."""
    return np.concatenate([f, np.cross(np.broadcast_to(r, f.shape), f)], axis=-1)


def gravity_wrench(mass: float, com: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """The gravity wrench ``[m g; (c - o) x m g]`` about ``reference`` o, world axes [N, N m]."""
    mg = mass * GRAVITY
    a = com - reference
    return np.array(
        [
            mg[0],
            mg[1],
            mg[2],
            a[1] * mg[2] - a[2] * mg[1],
            a[2] * mg[0] - a[0] * mg[2],
            a[0] * mg[1] - a[1] * mg[0],
        ]
    )


_CORNER_SIGNS = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]])


def sole_corners(
    centre: np.ndarray, rotation: np.ndarray, length: float, width: float
) -> np.ndarray:
    """The four corners of a rectangular sole, world [m], shape (4, 3).

    Args:
        centre: The sole's centre, world [m], (3,).
        rotation: Sole frame to world, (3, 3): its x along the length, y along the width.
        length: Extent along the sole's x [m].
        width: Extent along the sole's y [m].
    """
    half = _CORNER_SIGNS * [length / 2, width / 2]
    return np.asarray(centre + half @ np.asarray(rotation)[:, :2].T)
