r"""High-speed torque adjuster [0056]-[0057]: coarse then fine adjustment, no QP solver.

All adjusters derive from :class:`TorqueAdjuster`; :func:`make_adjuster` picks one from the
limiter parameters. Each limits a request onto the model's rows at the current pose (refreshed
every tick by :class:`~steadyarm.limiter.torque_rows.TorqueRows`), so the output is checked
against the model the arm is actually in.

- :class:`TaskAdjuster` (``projection="task"``, polytope): coarse = where the ray
  :math:`g + s(\tau_r - g)` meets the stored tangent hyperplane [0056]; fine = the level-set
  projection along that ray onto the model surface [0057]: the ratio test over all rows. Exact by
  construction. At 1 kHz it runs without building the rows (:meth:`TorqueRows.task_limit`).
- :class:`EuclideanAdjuster` (``projection="euclidean"``, polytope): coarse = projection onto the
  stored optimum's active face (the hyperplane itself when one row is active), computed with the
  current rows; when its multipliers are >= 0 and it is inside, it *is* the exact projection
  (KKT). Otherwise the fine step runs from that face: compiled, Goldfarb and Idnani's dual
  active-set method (multipliers kept >= 0, so a full face, a vertex or a dependent row is an
  ordinary step and it cannot stop on a wrong face; if it has not converged within
  ``max_iterations`` rows added, the nearer to the request of its last iterate and the coarse
  point, each pulled into the model along the ray from g: certified inside, flagged as not
  exact); on the NumPy backend, and beyond six joints, daqp warm-started from that face. At
  1 kHz (compiled, six joints) the rows, the check of the request, the choice of the nearest
  stored optimum and the step are one kernel call (:meth:`TorqueRows.euclidean_limit`).
- :class:`EllipsoidAdjuster` (``kind="ellipsoid"``): the inscribed ellipsoid of the current
  rows (rebuilt each tick: it depends on the pose), then the task ray or the exact projection.
"""

from __future__ import annotations

import abc
import math
from typing import NamedTuple

import daqp
import numpy as np

from steadyarm import kernels
from steadyarm.limiter.torque_rows import TorqueRows
from steadyarm.params import LimiterParams
from steadyarm.robot.robot import ArmTerms
from steadyarm.sets import HalfSpace, Polytope, ratio_test, ray_scale
from steadyarm.stabilizer.storage import StoredModel, TorqueStorage
from steadyarm.stabilizer.torque_modeler import inscribed_ellipsoid
from steadyarm.stabilizer.torque_optimizer import OptimizedTorque

TOL = 1e-9
"""Largest margin an adjusted torque may have and count as inside the model [N m]."""


class Adjustment(NamedTuple):
    """One tick's adjustment (a NamedTuple: built every tick, cheaper than a dataclass).

    Attributes:
        tau: Adjusted torques, inside the model [N m].
        coarse: The coarse adjustment joint torque set [N m] (FIG. 3C point 334); ``tau`` where
            there is no coarse step.
        adjusted: False when the request was inside and is returned unchanged.
        exact: True when ``tau`` is the exact answer of the chosen projection.
        iterations: Active-set iterations of the fine step (0 for the task projection).
        margin: Model margin at ``tau`` (<= 1e-9).
        scale: The share of the interaction torque kept, ``tau = g + scale (request - g)``, in
            [0, 1], where the adjuster knows it (the task projection); NaN: not known, the
            limiter computes it from ``tau``.
    """

    tau: np.ndarray
    coarse: np.ndarray
    adjusted: bool
    exact: bool
    iterations: int
    margin: float
    scale: float = math.nan


class TorqueAdjuster(abc.ABC):
    """Limits a request onto the model at 1 kHz using the stored optimum's local information."""

    def __init__(self, backend: str = "auto") -> None:
        """Pick the arithmetic.

        Args:
            backend: ``"auto"``, ``"numpy"`` or ``"compiled"`` (:mod:`steadyarm.kernels`).
        """
        self.backend = backend
        self._kernel = kernels.resolve(backend)

    @abc.abstractmethod
    def project(
        self,
        A: np.ndarray,
        b: np.ndarray,
        g: np.ndarray,
        request: np.ndarray,
        stored: OptimizedTorque | None,
    ) -> Adjustment:
        """Adjust ``request`` onto ``{tau : A tau <= b}`` (unit rows, containing ``g``).

        Args:
            A: Model rows at the current pose (m, n).
            b: Offsets (m,) [N m].
            g: Gravity torques at the current pose (n,) [N m], inside.
            request: Requested torques (n,) [N m].
            stored: The stored optimum closest to the request, or None.
        """

    def adjust(
        self,
        rows: TorqueRows,
        terms: ArmTerms,
        request: np.ndarray,
        fraction: float,
        entry: StoredModel,
        storage: TorqueStorage,
    ) -> Adjustment | None:
        """Adjust ``request`` onto the model at the pose of ``terms``.

        Args:
            rows: The stance's rows, refreshed here to this pose.
            terms: End-effector point, Jacobian, centre of gravity and g(q) of this tick.
            request: Requested torques (n,) [N m].
            fraction: Share of the base's quasi-static limit allowed, in (0, 1].
            entry: The newest stored model (its stance is the one ``rows`` holds).
            storage: Where the stored optima are looked up [0056].

        Returns:
            The adjustment, or None when g(q) itself is outside the model at this pose.
        """
        fast = self._without_rows(rows, terms, request, fraction, entry)
        if fast is not None:
            return fast
        g = terms.gravity_torques
        A, b = rows.update(terms.ee_point, terms.com, terms.ee_jacobian, g, fraction)
        if rows.g_margin > 0.0:
            return None
        # only optima of this stance: their active rows index these rows
        stored = storage.nearest_optimum(request, base_set=entry.base_set)
        return self.project(A, b, g, request, stored)

    def _without_rows(
        self,
        rows: TorqueRows,
        terms: ArmTerms,
        request: np.ndarray,
        fraction: float,
        entry: StoredModel,
    ) -> Adjustment | None:
        """An answer found without building the rows, or None (the default: never)."""
        return None

    def _coarse_step(
        self, tangent: HalfSpace | None, g: np.ndarray, request: np.ndarray
    ) -> np.ndarray | None:
        """Where the segment g -> request meets the stored tangent hyperplane [0056], or None."""
        if tangent is None:
            return None
        if self._kernel is None:
            return tangent.segment_point(g, request)
        out = np.empty(g.shape[0])
        met = self._kernel.segment_point(tangent.normal, tangent.offset, g, request, out)
        return out if met else None


class TaskAdjuster(TorqueAdjuster):
    """The task projection: the interaction torque scaled until it meets the model."""

    def _without_rows(
        self,
        rows: TorqueRows,
        terms: ArmTerms,
        request: np.ndarray,
        fraction: float,
        entry: StoredModel,
    ) -> Adjustment | None:
        """The task limit at this pose without building the rows (the common path).

        None sends the tick through the rows: when g(q) itself is not allowable (the safe
        fallback is decided there) or when rounding leaves the answer a hair outside (the
        certified back-off).
        """
        g = terms.gravity_torques
        tau, s, margin, g_inside = rows.task_limit(
            terms.ee_point, terms.com, terms.ee_jacobian, g, request, fraction
        )
        if not g_inside or margin > TOL:
            return None
        if s >= 1.0:
            return Adjustment(request, request, False, True, 0, margin)
        opt = entry.optimized
        coarse = self._coarse_step(opt.tangent if opt is not None else None, g, request)
        return Adjustment(tau, tau if coarse is None else coarse, True, True, 0, margin, s)

    def project(
        self,
        A: np.ndarray,
        b: np.ndarray,
        g: np.ndarray,
        request: np.ndarray,
        stored: OptimizedTorque | None,
    ) -> Adjustment:
        """The ratio test over every row, from one product with ``[request, g]``."""
        both = A @ np.stack([request, g], axis=1)
        margin = float(np.max(both[:, 0] - b))
        if margin <= 0.0:
            return Adjustment(request, request, False, True, 0, margin)
        ad = both[:, 0] - both[:, 1]
        s, _ = ratio_test(ad, b - both[:, 1], 1.0)
        tau = g + s * (request - g)
        margin = float(np.max(both[:, 1] + s * ad - b))  # A tau - b without another product
        coarse = self._coarse_step(stored.tangent if stored is not None else None, g, request)
        coarse = tau if coarse is None else coarse
        if margin > TOL:
            return _certified(A, b, g, tau, coarse, exact=True, iterations=0)
        return Adjustment(tau, coarse, True, True, 0, margin)


class EuclideanAdjuster(TorqueAdjuster):
    """The nearest allowable torque, from the stored optimum's active face."""

    def __init__(self, max_iterations: int = 8, backend: str = "auto") -> None:
        """Bound the fine step.

        Args:
            max_iterations: Iterations of the fine step [-], >= 1: rows added to the face,
                each one pass over the model rows (the drops between them are bounded by the
                rows added plus the joints and need no pass).
            backend: ``"auto"``, ``"numpy"`` or ``"compiled"`` (:mod:`steadyarm.kernels`).
        """
        super().__init__(backend)
        self.max_iterations = max_iterations
        self._eye = np.eye(6)
        self._lower = np.empty(0)

    def adjust(
        self,
        rows: TorqueRows,
        terms: ArmTerms,
        request: np.ndarray,
        fraction: float,
        entry: StoredModel,
        storage: TorqueStorage,
    ) -> Adjustment | None:
        """Adjust ``request`` onto the model at the pose of ``terms`` (see the base class).

        Compiled, six joints: one kernel call forms the rows, checks the request against them
        and, only when it is outside, picks the nearest stored optimum and runs the active-set
        step (:meth:`TorqueRows.euclidean_limit`): the same arithmetic as
        :meth:`TorqueStorage.nearest_optimum`, :meth:`TorqueRows.update` and :meth:`project`.
        Otherwise, or where J^T is singular: the base class's path, rows built and projected
        apart.
        """
        if self._kernel is not None:
            n = request.shape[0]
            tau, coarse = np.empty(n), np.empty(n)
            optima = storage.stance_optima(entry.base_set.contact_set)
            out = rows.euclidean_limit(
                terms.ee_point, terms.com, terms.ee_jacobian, terms.gravity_torques, request,
                fraction, optima, self.max_iterations, tau, coarse,
            )  # fmt: skip
            if out is not None:
                g_margin, adjusted, exact, iterations, margin, scale = out
                if g_margin > 0.0:
                    return None
                if not adjusted:
                    return Adjustment(request, request, False, True, 0, margin)
                return Adjustment(tau, coarse, True, exact, iterations, margin, scale)
        return super().adjust(rows, terms, request, fraction, entry, storage)

    def _without_rows(
        self,
        rows: TorqueRows,
        terms: ArmTerms,
        request: np.ndarray,
        fraction: float,
        entry: StoredModel,
    ) -> Adjustment | None:
        """A request inside the model is its own projection: found without building the rows.

        The task limit's ratio test answers "inside?" from two products; only a request outside
        needs the rows, the stored optimum and the active-set step.
        """
        _, s, margin, g_inside = rows.task_limit(
            terms.ee_point, terms.com, terms.ee_jacobian, terms.gravity_torques, request, fraction
        )
        if g_inside and s >= 1.0 and margin <= 0.0:
            return Adjustment(request, request, False, True, 0, margin)
        return None

    def project(
        self,
        A: np.ndarray,
        b: np.ndarray,
        g: np.ndarray,
        request: np.ndarray,
        stored: OptimizedTorque | None,
    ) -> Adjustment:
        """The compiled dual active-set step for up to six joints, else the NumPy reference."""
        request = np.asarray(request, dtype=float)
        if self._kernel is not None and A.shape[1] <= 6:
            n = request.shape[0]
            tau, coarse = np.empty(n), np.empty(n)
            adjusted, exact, iterations, margin = self._kernel.euclidean_adjust(
                np.ascontiguousarray(A),
                np.ascontiguousarray(b),
                g,
                request,
                stored.active if stored is not None else (),
                self.max_iterations,
                tau,
                coarse,
            )
            if not adjusted:
                return Adjustment(request, request, False, True, 0, margin)
            return Adjustment(tau, coarse, True, exact, iterations, margin)
        viol = A @ request
        viol -= b
        worst = int(viol.argmax())
        if viol[worst] <= 0.0:
            return Adjustment(request, request, False, True, 0, float(viol[worst]))
        return self._fine_step(A, b, g, request, viol, stored)

    def _fine_step(
        self,
        A: np.ndarray,
        b: np.ndarray,
        g: np.ndarray,
        request: np.ndarray,
        viol: np.ndarray,
        stored: OptimizedTorque | None,
    ) -> Adjustment:
        """Fine step from the stored optimum's face: daqp warm-started from it.

        The NumPy reference of the compiled active-set step, and the step itself beyond six
        joints: daqp (a dual active-set method too) from the stored active rows, exact;
        against the NumPy active set it replaced, 1.7x instead of 2.0x a fixed job at the
        median, 80 us instead of 353 us at the p99, exact instead of 1e-3 off at the p99
        (``benchmarks/bench_euclidean_fallback.py``). Its answer is certified like any other.
        """
        m = A.shape[0]
        active = [i for i in (stored.active if stored is not None else ()) if 0 <= i < m]
        if not active:
            active = [int(viol.argmax())]
        coarse = None
        if len(active) == 1:  # the common face: one unit row, its hyperplane in closed form
            coarse, lam = _face_projection(A, b, request, active)
            v = A @ coarse
            v -= b
            j = int(v.argmax())
            if lam[0] >= -TOL and v[j] <= TOL:  # KKT on one row: the projection is the answer
                return Adjustment(coarse, coarse, True, True, 0, float(v[j]))
        sense = np.zeros(m, dtype=np.int32)
        sense[active] = 1  # daqp's warm start: these rows start in its working set
        x, _f, flag, info = daqp.solve(
            self._identity(A.shape[1]), -request, A, b, self._no_lower(m), sense,
            primal_tol=1e-12,
        )  # fmt: skip
        if flag < 1:  # no answer: the safe pull along the ray from g
            fallback = request if coarse is None else coarse
            return _certified(A, b, g, request, fallback, exact=False, iterations=0)
        tau = np.asarray(x, dtype=float)
        # on a face of several rows the coarse point is daqp's warm start, not computed apart
        # (it would cost as much as the fine step): reported as the answer itself
        return _certified(
            A, b, g, tau, tau if coarse is None else coarse, exact=True,
            iterations=int(info["iterations"]),
        )  # fmt: skip

    def _identity(self, n: int) -> np.ndarray:
        if self._eye.shape[0] != n:
            self._eye = np.eye(n)
        return self._eye

    def _no_lower(self, m: int) -> np.ndarray:
        if self._lower.shape[0] != m:
            self._lower = np.full(m, -1e30)  # one-sided rows
        return self._lower


class EllipsoidAdjuster(TorqueAdjuster):
    """The inscribed ellipsoid of the current rows, then the task ray or the nearest point."""

    def __init__(self, projection: str = "task", backend: str = "auto") -> None:
        """Pick the projection onto the ellipsoid.

        Args:
            projection: ``"task"`` or ``"euclidean"``.
            backend: Accepted for a common signature; the ellipsoid has no compiled step.
        """
        super().__init__(backend)
        self.projection = projection

    def project(
        self,
        A: np.ndarray,
        b: np.ndarray,
        g: np.ndarray,
        request: np.ndarray,
        stored: OptimizedTorque | None,
    ) -> Adjustment:
        """Onto the Dikin ellipsoid of ``A tau <= b`` at ``g`` (``stored`` is not used)."""
        ellipsoid = inscribed_ellipsoid(Polytope(A, b), g)
        m = ellipsoid.margin(request)
        if m <= 0.0:
            return Adjustment(request, request, False, True, 0, m)
        if self.projection == "task":
            d = request - g
            tau = g + min(1.0, ellipsoid.ray_limit(g, d)) * d
        else:
            tau = ellipsoid.project(request).point
        margin = ellipsoid.margin(tau)
        if margin > TOL:
            tau = g.copy()
            margin = ellipsoid.margin(tau)
        return Adjustment(tau, tau, True, True, 0, margin)


def make_adjuster(params: LimiterParams) -> TorqueAdjuster:
    """The high-speed adjuster for the model kind and projection of ``params``."""
    if params.kind == "ellipsoid":
        return EllipsoidAdjuster(params.projection, params.backend)
    if params.projection == "task":
        return TaskAdjuster(params.backend)
    return EuclideanAdjuster(params.max_iterations, params.backend)


def _face_projection(
    A: np.ndarray, b: np.ndarray, r: np.ndarray, active: list[int]
) -> tuple[np.ndarray, np.ndarray]:
    """Projection of r onto {x : A_S x = b_S} and its multipliers (least squares if dependent)."""
    if len(active) == 1:  # unit rows: the hyperplane projection in closed form
        a = A[active[0]]
        lam1 = float(a @ r - b[active[0]])
        return r - lam1 * a, np.array([lam1])
    AS = A[active]
    G = AS @ AS.T
    rhs = AS @ r - b[active]
    try:
        lam = np.linalg.solve(G, rhs)
    except np.linalg.LinAlgError:
        lam = np.linalg.lstsq(G, rhs, rcond=None)[0]
    return r - AS.T @ lam, lam


def _certified(
    A: np.ndarray,
    b: np.ndarray,
    g: np.ndarray,
    tau: np.ndarray,
    coarse: np.ndarray,
    *,
    exact: bool,
    iterations: int,
) -> Adjustment:
    """Return tau if inside within TOL; otherwise back off along the ray from g until it is."""
    margin = float(np.max(A @ tau - b))
    if margin > TOL:
        s, _row = ray_scale(A, b, g, tau - g, 1.0)
        tau = g + s * (tau - g)
        margin = float(np.max(A @ tau - b))
        exact = False
        if margin > TOL:  # only rounding can bring us here: g itself is the safe answer
            tau, margin = g.copy(), float(np.max(A @ g - b))
    return Adjustment(tau, coarse, True, exact, iterations, margin)
