r"""The joint-torque-limit model's rows at the arm's current pose, refreshed at 1 kHz [0041].

The base stabilizer builds the stance (the contact wrench set about the foot centroid) at its
low rate; the arm limiter re-evaluates the model's rows at every pose it limits at, from the
end-effector point, Jacobian, centre of gravity and g(q) of that tick, so its output is inside
the model of the pose the arm is actually in. The torque modeler builds its polytope from the
same rows (:func:`~steadyarm.stabilizer.torque_modeler.joint_torque_rows`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from steadyarm import kernels
from steadyarm.sets.ray import ratio_test
from steadyarm.spatial import GRAVITY, gravity_wrench, skew
from steadyarm.stabilizer.base_evaluator import AllowableBaseWrenchSet
from steadyarm.stabilizer.torque_optimizer import OptimizedTorque

PINV_RCOND = 1e-6
"""Singular values of J below this fraction of the largest are treated as zero."""


def wrench_map(J: np.ndarray) -> np.ndarray:
    """N = pinv(J^T), shape (6, n_arm): the end-effector wrench that explains joint torques."""
    if J.shape[1] == 6:
        # the square case: an LU solve is 3x cheaper than the SVD; fall back near singularities
        try:
            N = np.linalg.inv(J.T)
            if np.abs(N).max() < 1e6:
                return N
        except np.linalg.LinAlgError:
            pass
    return np.linalg.pinv(J.T, rcond=PINV_RCOND)


class TorqueRows:
    r"""Rows of the model for one stance, refreshed per arm pose at 1 kHz into its own buffers.

    Base rows :math:`H S(p_e - o) N` with :math:`N = (J^\top)^+`, unit-normalised, then the
    actuator rows. The arrays returned by :meth:`update` are overwritten by the next call (copy
    them to keep them).
    """

    def __init__(
        self, base: AllowableBaseWrenchSet, torque_limits: np.ndarray, backend: str = "auto"
    ) -> None:
        """Allocate for ``base``'s stance and the actuator limits [N m].

        Args:
            base: The stance's allowable base wrench set.
            torque_limits: Actuator limits (n_arm,) [N m].
            backend: ``"auto"``, ``"numpy"`` or ``"compiled"`` (:mod:`steadyarm.kernels`).
        """
        self.base = base
        H = base.rows
        m, n = H.shape[0], torque_limits.shape[0]
        # contiguous: the compiled task limit reads them as plain arrays (usually no copy)
        self._H, self._m, self._n = H, m, n
        self._h = np.ascontiguousarray(base.row_offsets)
        self._sign = np.ascontiguousarray(base.gravity_weight)
        self._mass = base.mass
        self._ref = base.reference
        self._mg = base.mass * GRAVITY
        # the compiled rows handle the square (6-joint) case; the NumPy code everything else
        self.backend = backend
        kernel = kernels.resolve(backend)
        self._kernel = kernel if n == 6 and m <= 4096 else None
        if self._kernel is not None:
            self._Ht = np.ascontiguousarray(H.T)  # the task limit's layout: rows innermost
        self.A = np.empty((m + 2 * n, n))
        self.A[m : m + n] = np.eye(n)
        self.A[m + n :] = -np.eye(n)
        self.b = np.empty(m + 2 * n)
        self.b[m : m + n] = torque_limits
        self.b[m + n :] = torque_limits
        self._limits = self.b[m : m + n]
        self._rhs = np.empty((6, n + 1))
        self.N = np.zeros((6, n))
        """The wrench map of the last update, pinv(J^T)."""
        self.g_margin = np.nan
        """max(A g - b) at the last update [N m]: > 0 when g(q) itself is outside the model."""

    def rebase(self, base: AllowableBaseWrenchSet) -> TorqueRows:
        """Rows for ``base``: these, re-pointed, or new ones for a new stance.

        A base tick on an unchanged stance hands over the same row arrays (the very same objects
        in one process, equal copies through the real-time runner's shared memory): then only
        the reference point and mass are taken over and the buffers are kept.
        """
        if base is self.base:
            return self
        if not self.base.same_stance_rows(base):
            return TorqueRows(base, self._limits.copy(), self.backend)
        self.base = base
        self._sign = np.ascontiguousarray(base.gravity_weight)
        self._mass = base.mass
        self._ref = base.reference
        self._mg = base.mass * GRAVITY
        return self

    def _pose(
        self, H: np.ndarray, J: np.ndarray, ee_point: np.ndarray, com: np.ndarray, g: np.ndarray
    ) -> tuple[object, ...]:
        """The stance and pose arguments both compiled kernels take, in their order."""
        return (H, self._h, self._sign, J, ee_point, com, self._ref, self._mg, g)

    def _load(self, ee_point: np.ndarray, com: np.ndarray, J: np.ndarray) -> np.ndarray:
        """Fill ``[S N | w_grav]`` for this pose; returns the (6, n + 1) buffer."""
        n = self._n
        self.N = wrench_map(J)
        rhs = self._rhs
        # S(r) [f; n] = [f; n + r x f]: the end-effector wrench moved to the reference point
        rhs[:, :n] = self.N
        rhs[3:, :n] += skew(ee_point - self._ref) @ self.N[:3]
        rhs[:, n] = gravity_wrench(self._mass, com, self._ref)
        return rhs

    def update(
        self, ee_point: np.ndarray, com: np.ndarray, J: np.ndarray, g: np.ndarray, fraction: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Rows ``(A, b)`` at this pose, base rows scaled by ``fraction`` about g."""
        n, m = self._n, self._m
        if self._kernel is not None:
            g_margin = self._kernel.torque_rows(
                *self._pose(self._H, J, ee_point, com, g), fraction, self.A, self.b, self.N
            )
            if g_margin is not None:
                self.g_margin = g_margin
                return self.A, self.b
        P = self._H @ self._load(ee_point, com, J)  # (m, n + 1): rows and gravity's share
        A_base = P[:, :n]
        norms = np.sqrt(np.einsum("ij,ij->i", A_base, A_base))
        norms[norms < 1e-12] = 1.0  # a zero row stays zero (it constrains nothing)
        inv = 1.0 / norms
        np.multiply(A_base, inv[:, None], out=self.A[:m])
        self.b[:m] = (A_base @ g + fraction * (self._h + self._sign * P[:, n])) * inv
        self.g_margin = float(np.max(self.A @ g - self.b))
        return self.A, self.b

    def euclidean_limit(
        self,
        ee_point: np.ndarray,
        com: np.ndarray,
        J: np.ndarray,
        g: np.ndarray,
        request: np.ndarray,
        fraction: float,
        optima: Sequence[OptimizedTorque],
        max_iterations: int,
        tau: np.ndarray,
        coarse: np.ndarray,
    ) -> tuple[float, bool, bool, int, float, float] | None:
        """:meth:`update`, then the Euclidean adjustment on its rows, in one compiled call.

        The Euclidean tick's arithmetic where the kernels are built (six joints): the rows
        are formed and the request checked against them in one pass; then, when g(q) is
        inside and the request is not, the optimum of ``optima`` (this stance's stored optima,
        newest first) nearest to the request is picked as
        :meth:`~steadyarm.stabilizer.storage.TorqueStorage.nearest_optimum` picks it, and the
        compiled step of :meth:`~steadyarm.limiter.torque_adjuster.EuclideanAdjuster.project`
        runs on the rows from its active rows. ``A``, ``b``, ``N`` and :attr:`g_margin` are left
        as :meth:`update` leaves them; ``tau`` and ``coarse`` (n,) are written (the request
        itself when it is inside).

        Returns:
            ``(g_margin, adjusted, exact, iterations, margin, scale)`` (``margin``: max(A tau -
            b) [N m]; nothing adjusted when ``g_margin`` > 0; ``scale``: the share of
            ``tau - g`` kept along ``request - g``, in [0, 1]), or None where there is no kernel or
            J^T is singular or ill-conditioned (then nothing is written: use :meth:`update`).
        """
        if self._kernel is None:
            return None
        out = self._kernel.euclidean_limit(
            *self._pose(self._Ht, J, ee_point, com, g), fraction, request, optima,
            max_iterations, self.A, self.b, self.N, tau, coarse,
        )  # fmt: skip
        if out is not None:
            self.g_margin = out[0]
        return out

    def task_limit(
        self,
        ee_point: np.ndarray,
        com: np.ndarray,
        J: np.ndarray,
        g: np.ndarray,
        request: np.ndarray,
        fraction: float,
    ) -> tuple[np.ndarray, float, float, bool]:
        r"""The task-preserving limit :math:`g + s (\tau_r - g)` at this pose, rows never built.

        The same answer as the ratio test on :meth:`update`'s rows, from two products: the
        base rows act on the end-effector wrench through :math:`H S`, so with
        :math:`u = S N (\tau_r - g)` their ratio test needs only :math:`H [u, w_{grav}]`;
        the slack of a base row at g is ``fraction`` times its wrench-space offset.

        Returns:
            ``(tau, s, margin, g_inside)``: the limited torques [N m], the scale kept [-], the
            margin of tau in the unit-row model [N m] and whether g(q) itself is allowable.
        """
        n = self._n
        if self._kernel is not None:
            tau = np.empty(n)
            out = self._kernel.task_limit(
                *self._pose(self._Ht, J, ee_point, com, g), request, self._limits, fraction, tau
            )
            if out is not None:
                return tau, out[0], out[1], out[2]
        rhs = self._load(ee_point, com, J)
        SN = rhs[:, :n]
        d = request - g
        P = self._H @ np.stack([SN @ d, rhs[:, n]], axis=1)  # (m, 2): along d, gravity's share
        slack = fraction * (self._h + self._sign * P[:, 1])  # base slack at g
        ad = P[:, 0]
        lim = self._limits
        g_inside = bool(slack.min() >= 0.0) and bool(np.all(np.abs(g) <= lim))
        # the base rows, then tau <= lim and -tau <= lim along d
        s, _ = ratio_test(
            np.concatenate((ad, d, -d)), np.concatenate((slack, lim - g, lim + g)), 1.0
        )
        tau = g + s * d
        # margin in the unit-row model: the base rows' norms are those of H S N
        A_base = self._H @ SN
        norms = np.maximum(np.sqrt(np.einsum("ij,ij->i", A_base, A_base)), 1e-12)
        margin = max(float(((s * ad - slack) / norms).max()), float((np.abs(tau) - lim).max()))
        return tau, s, margin, g_inside
