r"""The ratio test, one copy for the package: how far a ray goes before it leaves a polytope.

For rows :math:`a_i^\top x \le b_i` and a ray :math:`x = o + s d` from a point inside, the
largest :math:`s` is :math:`\min_{a_i^\top d > 0} (b_i - a_i^\top o) / a_i^\top d`. Rows with
:math:`a_i^\top d \le` :data:`RAY_TOL` are taken as parallel to the ray: they never bind. The
compiled kernels use the same tolerance (``STEADYARM_RAY_TOL`` in ``steadyarm/csrc/ray.h``).
"""

from __future__ import annotations

import math

import numpy as np

RAY_TOL = 1e-15
"""Smallest row rate along the ray that counts as heading outward [N m per unit of s]."""


def ratio_test(ad: np.ndarray, slack: np.ndarray, s_max: float = math.inf) -> tuple[float, int]:
    """Largest s in [0, s_max] with ``s * ad <= slack`` row by row, and the binding row.

    Args:
        ad: Each row's rate along the ray, :math:`a_i^\\top d`.
        slack: Each row's slack at the ray's origin, :math:`b_i - a_i^\\top o` (>= 0 inside).
        s_max: Cap on the answer (1 for "at most the whole request").

    Returns:
        ``(s, row)``: the scale, and the row that binds (-1 when ``s_max`` or nothing binds).
    """
    pos = ad > RAY_TOL
    if not pos.any():
        return s_max, -1
    ratios = np.full(ad.shape, math.inf)
    ratios[pos] = slack[pos] / ad[pos]
    i = int(np.argmin(ratios))
    s = float(ratios[i])
    if s >= s_max:
        return s_max, -1
    return max(0.0, s), i


def ray_scale(
    A: np.ndarray, b: np.ndarray, origin: np.ndarray, direction: np.ndarray, s_max: float = math.inf
) -> tuple[float, int]:
    """:func:`ratio_test` for rows ``A x <= b`` and the ray ``origin + s direction``."""
    return ratio_test(A @ direction, b - A @ origin, s_max)
