r"""Polytope :math:`\{x : A x \le b\}` with exact Euclidean projection by a dense QP (daqp)."""

from __future__ import annotations

import time

import daqp
import numpy as np

from steadyarm.errors import NoSolutionFound
from steadyarm.sets.convex_set import ConvexSet, Projection
from steadyarm.sets.half_space import HalfSpace
from steadyarm.sets.ray import ray_scale

ACTIVE_TOL = 1e-7
"""A row is active at a point when it is within this distance of its plane [units of x]."""


class Polytope(ConvexSet):
    r"""The polytope :math:`P = \{x \in \mathbb{R}^n : A x \le b\}`.

    Rows are normalised to unit length at construction, so :meth:`margin`,
    :math:`\max_i (a_i^\top x - b_i)`, is the distance to the farthest violated facet plane
    (a lower bound on the distance to :math:`P` outside, minus the depth inside).
    """

    def __init__(self, A: np.ndarray, b: np.ndarray, *, zero_row_tol: float = 1e-12) -> None:
        """Build from rows ``A`` (m, n) and offsets ``b`` (m,).

        Rows of norm below ``zero_row_tol`` are dropped when their offset is >= 0 (they constrain
        nothing); a zero row with a negative offset makes the set empty and is kept as a flag.
        """
        A = np.asarray(A, dtype=float)
        b = np.asarray(b, dtype=float).reshape(-1)
        if A.ndim != 2 or A.shape[0] != b.shape[0]:
            raise ValueError(f"{A.shape=} and {b.shape=} do not match")
        norms = np.linalg.norm(A, axis=1)
        keep = norms > zero_row_tol
        self.empty_by_zero_row = bool(np.any(~keep & (b < 0)))
        A = A[keep] / norms[keep, None]
        b = b[keep] / norms[keep]
        # daqp writes nothing but needs writable buffers: it gets its own copies
        self._A_qp = np.ascontiguousarray(A.copy())
        self._b_qp = b.copy()
        self._blower_qp = np.full(b.shape, -1e30)
        self._sense_qp = np.zeros(b.shape, dtype=np.int32)
        A.setflags(write=False)
        b.setflags(write=False)
        self.A = A
        self.b = b
        self.dim = A.shape[1]

    @property
    def n_rows(self) -> int:
        """Number of inequality rows."""
        return int(self.A.shape[0])

    def margin(self, x: np.ndarray) -> float:
        """Largest row violation :math:`\\max_i (a_i^\\top x - b_i)`, <= 0 inside.

        Raises:
            ConfigError: ``x`` is not of shape ``(dim,)``.
        """
        return float(np.max(self.A @ self._point(x) - self.b))

    def active_rows(self, x: np.ndarray, tol: float = ACTIVE_TOL) -> tuple[int, ...]:
        """Rows whose plane passes within ``tol`` of ``x``."""
        return tuple(int(i) for i in np.flatnonzero(self.A @ self._point(x) - self.b > -tol))

    def ray_limit(self, origin: np.ndarray, direction: np.ndarray) -> float:
        """Ratio test: :math:`\\min_{a_i d > 0} (b_i - a_i^\\top o) / (a_i^\\top d)`."""
        origin, direction = self._point(origin, "origin"), self._point(direction, "direction")
        return ray_scale(self.A, self.b, origin, direction)[0]

    def tangent_at(self, point: np.ndarray, toward: np.ndarray | None = None) -> HalfSpace:
        """Supporting half-space at ``point``.

        With ``toward`` (an outside point projecting to ``point``) the normal is
        ``toward - point``: a valid supporting plane at a vertex or edge, and the one that makes a
        later projection onto it agree with the exact one. Without it, the normalised sum of the
        active rows' normals.

        Raises:
            ConfigError: ``point`` or ``toward`` is not of shape ``(dim,)``.
        """
        point = self._point(point, "point")
        if toward is not None:
            n = self._point(toward, "toward") - point
            norm = float(np.linalg.norm(n))
            if norm > 1e-12:
                n = n / norm
                return HalfSpace(normal=n, offset=float(n @ point))
        rows = self.active_rows(point, tol=1e-6)
        if not rows:
            i = int(np.argmax(self.A @ point - self.b))
            rows = (i,)
        n = self.A[list(rows)].sum(axis=0)
        n /= np.linalg.norm(n)
        return HalfSpace(normal=n, offset=float(n @ point))

    def project(self, x: np.ndarray, tol: float = 1e-9) -> Projection:
        """Exact Euclidean projection (QP: min |y - x|^2 s.t. A y <= b) by daqp, checked.

        Raises:
            NoSolutionFound: daqp failed, or its point violates the set by more than ``tol``.
            ConfigError: ``x`` is not of shape ``(dim,)``.
        """
        t0 = time.perf_counter()
        x = np.asarray(self._point(x), dtype=float)
        m0 = self.margin(x)
        if m0 <= 0.0:
            return Projection(x.copy(), False, 0.0, m0, solve_time=time.perf_counter() - t0)
        y = self._daqp_project(x)
        m = self.margin(y)
        if m > tol:
            y = self._polish(x, y)
            m = self.margin(y)
        if m > tol:
            raise NoSolutionFound("polytope projection", f"daqp point has margin {m:.3g}", y)
        return self._moved(x, y, m, t0, "daqp", self.active_rows(y))

    def _polish(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Re-solve the KKT system on the rows active at y: exact if the active set is right."""
        active = list(self.active_rows(y, tol=1e-6))
        if not active:
            return y
        AS = self.A[active]
        lam = np.linalg.lstsq(AS @ AS.T, AS @ x - self.b[active], rcond=None)[0]
        z = x - AS.T @ lam
        return z if self.margin(z) < self.margin(y) else y

    def _daqp_project(self, x: np.ndarray) -> np.ndarray:
        y, _fval, exitflag, info = daqp.solve(
            np.eye(self.dim),
            -x,
            self._A_qp,
            self._b_qp,
            self._blower_qp,
            self._sense_qp,
            primal_tol=1e-12,
        )
        if exitflag < 1:
            raise NoSolutionFound("polytope projection", f"daqp exit flag {exitflag}", info)
        return np.asarray(y, dtype=float)

    def scaled(self, center: np.ndarray, fraction: float, rows: slice = slice(None)) -> Polytope:
        """The polytope scaled by ``fraction`` about ``center`` (which must be inside).

        :math:`\\{c + s (x - c) : x \\in P\\}` has rows :math:`a_i` and offsets
        :math:`a_i^\\top c + s (b_i - a_i^\\top c)`. Only ``rows`` are scaled; the others keep
        their offsets (the torque model's actuator rows are hard limits).
        """
        A, b = self.A, self.b.copy()
        ac = A[rows] @ center
        b[rows] = ac + fraction * (b[rows] - ac)
        return Polytope(A, b)
