"""A closed half-space: the tangent hyperplane stored by the low-speed optimizer [0044]."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from steadyarm.sets.point import as_point
from steadyarm.sets.ray import RAY_TOL


@dataclass(frozen=True)
class HalfSpace:
    r"""The closed half-space :math:`\{x : n^\top x \le c\}`.

    Attributes:
        normal: Outward normal :math:`n`, unit length, shape (dim,).
        offset: :math:`c`, in the units of ``x``.
    """

    normal: np.ndarray
    offset: float

    def margin(self, x: np.ndarray) -> float:
        """Signed distance of ``x`` to the boundary plane (<= 0 inside), in the units of ``x``.

        Raises:
            ConfigError: ``x`` is not of the normal's shape.
        """
        x = as_point(x, self.normal.shape[0], "x", "HalfSpace")
        return float(self.normal @ x - self.offset)

    def project(self, x: np.ndarray) -> np.ndarray:
        """Nearest point of the half-space to ``x`` (``x`` itself when inside).

        Raises:
            ConfigError: ``x`` is not of the normal's shape.
        """
        x = as_point(x, self.normal.shape[0], "x", "HalfSpace")
        m = self.margin(x)
        return x - m * self.normal if m > 0.0 else np.array(x, dtype=float)

    def project_to_plane(self, x: np.ndarray) -> np.ndarray:
        """Nearest point of the boundary plane to ``x``."""
        return x - self.margin(x) * self.normal

    def segment_point(self, start: np.ndarray, end: np.ndarray) -> np.ndarray | None:
        r"""Where the segment from ``start`` to ``end`` meets the plane, clamped to the segment.

        ``start + s (end - start)`` with :math:`s = (c - n^\top start) / n^\top (end - start)`
        clamped to [0, 1]; None when the segment does not head outward (:math:`n^\top (end -
        start)` at most :data:`~steadyarm.sets.ray.RAY_TOL`). This is the task projection's
        coarse step [0056]: the ray from g(q) through the request, cut at the stored tangent
        hyperplane.
        """
        d = end - start
        nd = float(self.normal @ d)
        if nd <= RAY_TOL:
            return None
        s = (self.offset - float(self.normal @ start)) / nd
        return start + min(1.0, max(0.0, s)) * d
