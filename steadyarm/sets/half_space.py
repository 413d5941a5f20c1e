"""A closed half-space: the tangent hyperplane stored by the low-speed optimizer [0044]."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
        """Signed distance of ``x`` to the boundary plane (<= 0 inside), in the units of ``x``."""
        return float(self.normal @ x - self.offset)

    def project(self, x: np.ndarray) -> np.ndarray:
        """Nearest point of the half-space to ``x`` (``x`` itself when inside)."""
        m = self.margin(x)
        return x - m * self.normal if m > 0.0 else np.array(x, dtype=float)

    def project_to_plane(self, x: np.ndarray) -> np.ndarray:
        """Nearest point of the boundary plane to ``x``."""
        return x - self.margin(x) * self.normal
