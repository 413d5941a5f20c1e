r"""High-speed torque adjuster [0056]-[0057]: coarse then fine adjustment, no QP solver.

The model's rows ``A tau <= b`` are given at the current pose (refreshed every tick), so the
output is checked against the model the arm is actually in.

``projection="task"``: coarse = where the ray :math:`g + s(\tau_r - g)` meets the stored tangent
hyperplane [0056]; fine = the level-set projection along that ray onto the model surface
[0057]: the ratio test over all rows, one matrix-vector product. Exact by construction.

``projection="euclidean"``: coarse = projection onto the stored optimum's active face (the
hyperplane itself when one row is active), computed with the current rows; when its
multipliers are >= 0 and it is inside, it *is* the exact projection (KKT). Otherwise the fine
step runs a bounded primal active-set method from that face; if it has not converged within
``max_iterations`` the last iterate is pulled into the model along the ray from g (certified
inside, flagged as not exact).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from steadyarm import kernels
from steadyarm.errors import ConfigError
from steadyarm.stabilizer.torque_optimizer import PROJECTIONS, OptimizedTorque, task_scale

TOL = 1e-9


class Adjustment(NamedTuple):
    """One tick's adjustment (a NamedTuple: built every tick, cheaper than a dataclass).

    Attributes:
        tau: Adjusted torques, inside the model [N m].
        coarse: The coarse adjustment joint torque set [N m] (FIG. 3C point 334).
        adjusted: False when the request was inside and is returned unchanged.
        exact: True when ``tau`` is the exact answer of the chosen projection.
        iterations: Active-set iterations of the fine step (0 for the task projection).
        margin: Model margin at ``tau`` (<= 1e-9).
    """

    tau: np.ndarray
    coarse: np.ndarray
    adjusted: bool
    exact: bool
    iterations: int
    margin: float


class HighSpeedTorqueAdjuster:
    """Limits a request onto the model at 1 kHz using the stored optimum's local information."""

    def __init__(self, projection: str = "task", max_iterations: int = 8) -> None:
        """Check the choices.

        Raises:
            ConfigError: Unknown projection or a non-positive iteration count.
        """
        if projection not in PROJECTIONS:
            raise ConfigError("projection", projection, f"one of {PROJECTIONS}")
        if isinstance(max_iterations, bool) or not isinstance(max_iterations, int):
            raise ConfigError("max_iterations", max_iterations, "an int >= 1")
        if max_iterations < 1:
            raise ConfigError("max_iterations", max_iterations, "an int >= 1")
        self.projection = projection
        self.max_iterations = max_iterations
        # the compiled active-set step; the NumPy code below is its reference and takes over
        # for dependent faces and more than six joints
        self._kernel = kernels.compiled

    def adjust(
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
        if self._kernel is not None and self.projection == "euclidean" and A.shape[1] <= 6:
            request = np.asarray(request, dtype=float)
            n = request.shape[0]
            tau, coarse = np.empty(n), np.empty(n)
            out = self._kernel.euclidean_adjust(
                np.ascontiguousarray(A),
                np.ascontiguousarray(b),
                g,
                request,
                stored.active if stored is not None else (),
                self.max_iterations,
                tau,
                coarse,
            )
            if out is not None:
                adjusted, exact, iterations, margin = out
                if not adjusted:
                    return Adjustment(request, request, False, True, 0, margin)
                return Adjustment(tau, coarse, True, exact, iterations, margin)
        viol = A @ request
        viol -= b
        worst = int(viol.argmax())
        if viol[worst] <= 0.0:
            return Adjustment(request, request, False, True, 0, float(viol[worst]))
        if self.projection == "task":
            return self._task(A, b, g, request, stored)
        return self._euclidean(A, b, g, request, viol, stored)

    def _task(
        self,
        A: np.ndarray,
        b: np.ndarray,
        g: np.ndarray,
        request: np.ndarray,
        stored: OptimizedTorque | None,
    ) -> Adjustment:
        d = request - g
        coarse = request
        if stored is not None and stored.tangent is not None:
            # where the ray meets the stored tangent plane; the request itself when it does not
            met = stored.tangent.segment_point(g, request)
            coarse = request if met is None else met
        # fine: the ratio test over every row, from one product with [request, g]
        both = A @ np.stack([request, g], axis=1)
        ad = both[:, 0] - both[:, 1]
        slack = b - both[:, 1]
        pos = ad > 1e-15
        s = float(min(1.0, np.min(slack[pos] / ad[pos]))) if np.any(pos) else 1.0
        s = max(0.0, s)
        tau = g + s * d
        margin = float(np.max(both[:, 1] + s * ad - b))  # A tau - b without another product
        if margin > TOL:
            return _certified(A, b, g, tau, coarse, exact=True, iterations=0)
        return Adjustment(tau, coarse, True, True, 0, margin)

    def _euclidean(
        self,
        A: np.ndarray,
        b: np.ndarray,
        g: np.ndarray,
        request: np.ndarray,
        viol: np.ndarray,
        stored: OptimizedTorque | None,
    ) -> Adjustment:
        n = A.shape[1]
        m = A.shape[0]
        active = [i for i in (stored.active if stored is not None else ()) if 0 <= i < m]
        if not active:
            active = [int(viol.argmax())]
        if len(active) == 1:
            # the common case, inline: projection onto one (unit) row's hyperplane
            i = active[0]
            a = A[i]
            lam1 = float(a @ request - b[i])
            if lam1 >= -TOL:
                x = request - lam1 * a
                v = A @ x
                v -= b
                j = int(v.argmax())
                if v[j] <= TOL:
                    return Adjustment(x, x, True, True, 0, float(v[j]))
        x, lam = _face_projection(A, b, request, active)
        coarse = x
        for it in range(1, self.max_iterations + 1):
            if lam.size and np.min(lam) < -TOL:
                del active[int(np.argmin(lam))]
                if not active:
                    active = [int(np.argmax(viol))]
                x, lam = _face_projection(A, b, request, active)
                continue
            v = A @ x - b
            j = int(np.argmax(v))
            if v[j] <= TOL:
                # KKT holds: feasible, multipliers >= 0; x is the exact projection
                return Adjustment(x, coarse, True, True, it - 1, float(v[j]))
            if len(active) >= n or j in active:
                break
            active.append(j)
            x, lam = _face_projection(A, b, request, active)
        # not converged: pull the last iterate into the model along the ray from g
        s, _row = task_scale(A, b, g, x - g)
        return _certified(
            A, b, g, g + s * (x - g), coarse, exact=False, iterations=self.max_iterations
        )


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
    k = len(active)
    if k <= 3:
        # Cramer's rule on Python floats: np.linalg.solve's call overhead is most of its time
        lam_small = _small_solve(G.tolist(), rhs.tolist(), k)
        if lam_small is not None:
            lam = np.array(lam_small)
            return r - AS.T @ lam, lam
    try:
        lam = np.linalg.solve(G, rhs)
    except np.linalg.LinAlgError:
        lam = np.linalg.lstsq(G, rhs, rcond=None)[0]
    return r - AS.T @ lam, lam


def _small_solve(G: list[list[float]], y: list[float], k: int) -> list[float] | None:
    """Solve a 2x2 or 3x3 system by Cramer's rule; None when it is near singular."""
    if k == 2:
        (a, b_), (c, d) = G
        det = a * d - b_ * c
        if abs(det) < 1e-12:
            return None
        return [(d * y[0] - b_ * y[1]) / det, (a * y[1] - c * y[0]) / det]
    (a, b_, c), (d, e, f), (g, h, i) = G
    co0, co1, co2 = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * co0 + b_ * co1 + c * co2
    if abs(det) < 1e-12:
        return None
    y0, y1, y2 = y
    return [
        (y0 * co0 + b_ * (f * y2 - y1 * i) + c * (y1 * h - e * y2)) / det,
        (a * (y1 * i - f * y2) + y0 * co1 + c * (d * y2 - y1 * g)) / det,
        (a * (e * y2 - y1 * h) + b_ * (y1 * g - d * y2) + y0 * co2) / det,
    ]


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
        s, _row = task_scale(A, b, g, tau - g)
        tau = g + s * (tau - g)
        margin = float(np.max(A @ tau - b))
        exact = False
        if margin > TOL:  # only rounding can bring us here: g itself is the safe answer
            tau, margin = g.copy(), float(np.max(A @ g - b))
    return Adjustment(tau, coarse, True, exact, iterations, margin)
