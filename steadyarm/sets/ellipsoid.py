r"""Ellipsoid :math:`\{c + L u : \|u\| \le 1\}` with exact projection by a 1-D Newton method."""

from __future__ import annotations

import time

import numpy as np

from steadyarm.errors import NoSolutionFound
from steadyarm.sets.convex_set import ConvexSet, Projection
from steadyarm.sets.half_space import HalfSpace


class Ellipsoid(ConvexSet):
    r"""The ellipsoid :math:`E = \{x : (x - c)^\top Q (x - c) \le 1\}`, :math:`Q = (L L^\top)^{-1}`.

    :meth:`margin` is the gauge minus one, :math:`\|L^{-1}(x - c)\| - 1`: 0 on the surface,
    -1 at the centre, and scale-free.
    """

    def __init__(self, center: np.ndarray, shape: np.ndarray) -> None:
        """Build from the centre ``c`` (n,) and a positive definite shape ``E = L L^T`` (n, n).

        Raises:
            ValueError: ``shape`` is not symmetric positive definite.
        """
        c = np.array(center, dtype=float)
        E = np.array(shape, dtype=float)
        E = 0.5 * (E + E.T)
        w, V = np.linalg.eigh(E)
        if w.shape != c.shape or np.min(w) <= 0.0:
            raise ValueError(f"shape must be positive definite with {c.shape=}; eigenvalues {w}")
        self.center = c
        self.shape = E
        # Q = V diag(1/w) V^T: eigen-basis kept for the projection's secular equation.
        self._V = V
        self._q = 1.0 / w
        self.Q = (V * self._q) @ V.T
        self.semi_axes = np.sqrt(w)
        for a in (self.center, self.shape, self.Q, self._V, self._q, self.semi_axes):
            a.setflags(write=False)
        self.dim = c.shape[0]

    def margin(self, x: np.ndarray) -> float:
        """Gauge minus one: :math:`\\sqrt{(x-c)^\\top Q (x-c)} - 1`.

        Raises:
            ConfigError: ``x`` is not of shape ``(dim,)``.
        """
        d = self._point(x) - self.center
        return float(np.sqrt(max(d @ self.Q @ d, 0.0)) - 1.0)

    def ray_limit(self, origin: np.ndarray, direction: np.ndarray) -> float:
        """Positive root of :math:`(o + s d - c)^\\top Q (o + s d - c) = 1`."""
        direction = self._point(direction, "direction")
        e = self._point(origin, "origin") - self.center
        qd = self.Q @ direction
        a = float(direction @ qd)
        if a <= 0.0:
            return float("inf")
        bh = float(e @ qd)
        cc = float(e @ self.Q @ e) - 1.0
        disc = bh * bh - a * cc
        return float(max(0.0, (-bh + np.sqrt(max(disc, 0.0))) / a))

    def tangent_at(self, point: np.ndarray, toward: np.ndarray | None = None) -> HalfSpace:
        """Tangent plane at a surface point: normal :math:`Q (p - c)` normalised.

        The tangent plane of a smooth surface is unique: ``toward`` is only checked.
        """
        point = self._point(point, "point")
        if toward is not None:
            self._point(toward, "toward")
        n = self.Q @ (point - self.center)
        n = n / np.linalg.norm(n)
        return HalfSpace(normal=n, offset=float(n @ point))

    def project(self, x: np.ndarray, tol: float = 1e-9) -> Projection:
        """Exact Euclidean projection.

        The nearest point is :math:`y = c + (I + \\lambda Q)^{-1}(x - c)` with the multiplier
        :math:`\\lambda \\ge 0` solving :math:`\\sum_i q_i z_i^2 / (1 + \\lambda q_i)^2 = 1` in
        the eigen-basis; Newton on :math:`1/\\sqrt{\\phi(\\lambda)}` converges monotonically.

        Raises:
            NoSolutionFound: Newton did not reach the surface within 100 iterations.
            ConfigError: ``x`` is not of shape ``(dim,)``.
        """
        t0 = time.perf_counter()
        x = np.asarray(self._point(x), dtype=float)
        m0 = self.margin(x)
        if m0 <= 0.0:
            return Projection(x.copy(), False, 0.0, m0, solve_time=time.perf_counter() - t0)
        z = self._V.T @ (x - self.center)
        q = self._q
        lam = 0.0
        for _it in range(100):
            den = 1.0 + lam * q
            phi = float(np.sum(q * z * z / den**2))
            dphi = float(-2.0 * np.sum(q * q * z * z / den**3))
            # h = phi^-1/2 - 1 is concave and increasing: Newton from the left never overshoots.
            h = phi**-0.5 - 1.0
            if abs(h) < 1e-14:
                break
            dh = -0.5 * phi**-1.5 * dphi
            lam = lam - h / dh
        else:
            raise NoSolutionFound("ellipsoid projection", "Newton did not converge", lam)
        y = self.center + self._V @ (z / (1.0 + lam * q))
        m = self.margin(y)
        if m > tol:
            # pull onto the surface along the ray from the centre; still optimal to rounding
            y = self.center + (y - self.center) / (1.0 + m)
            m = self.margin(y)
        return self._moved(
            x, y, m, t0, "newton", extras={"iterations": float(_it), "multiplier": lam}
        )
