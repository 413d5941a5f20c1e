r"""Low-speed torque optimizer [0042]-[0044]: a requested torque set limited onto the model.

Two projections:

- ``"task"`` (default): :math:`\tau^* = g + s (\tau_r - g)`, :math:`s = \min(1, s_{max})` the
  largest scale that stays in the model. :math:`\tau - g = J^\top F` is linear in the
  end-effector wrench, so the limited torque asks for the same wrench direction as the request:
  the task keeps its direction (a push stays a push along the same line).
- ``"euclidean"``: the nearest point of the model (the patent's projection), by an exact convex
  method (daqp for the polytope, Newton on the multiplier for the ellipsoid) or by SciPy's SLSQP
  on the level-set function (the patent's SQP, kept as a reference).

Every result is checked against the model before it is returned; local information (the tangent
hyperplane at the optimum and the active rows) is computed with it [0044].
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from steadyarm.errors import ConfigError, NoSolutionFound
from steadyarm.params import OPTIMIZERS as METHODS
from steadyarm.params import PROJECTIONS
from steadyarm.sets import ConvexSet, Ellipsoid, HalfSpace, Polytope, ray_scale

MARGIN_TOL = 1e-9
"""Largest margin an answer may have and still count as inside the model."""


@dataclass(frozen=True)
class OptimizedTorque:
    """An optimized joint torque set and its local information [0044].

    Attributes:
        request: The requested arm torques [N m].
        optimum: The optimized torques, inside the model [N m].
        inside: True when the request was already allowable (then ``optimum == request``).
        tangent: Tangent hyperplane of the model at ``optimum``; None when ``inside``.
        active: Model rows active at ``optimum`` (polytope only).
        scale: For the task projection, the share s of the interaction torque kept [-].
        margin: The model's margin at ``optimum`` (<= 1e-9).
        method: Which method produced it.
        solve_time: Wall time [s].
    """

    request: np.ndarray
    optimum: np.ndarray
    inside: bool
    tangent: HalfSpace | None
    active: tuple[int, ...]
    scale: float
    margin: float
    method: str
    solve_time: float


def task_scale(A: np.ndarray, b: np.ndarray, g: np.ndarray, d: np.ndarray) -> tuple[float, int]:
    """Largest s in [0, 1] with A (g + s d) <= b, and the row that binds (-1 if none).

    ``g`` must be inside (b - A g >= 0): then the answer is inside by construction.
    """
    return ray_scale(A, b, g, d, 1.0)


class LowSpeedTorqueOptimizer:
    """Optimizes a requested joint torque set onto a joint-torque-limit model [0044]."""

    def __init__(self, projection: str = "task", method: str = "exact") -> None:
        """Check the choices.

        Args:
            projection: ``"task"`` or ``"euclidean"``.
            method: For ``"euclidean"``: ``"exact"`` (default) or ``"sqp"`` (SLSQP reference).

        Raises:
            ConfigError: Unknown projection or method.
        """
        if projection not in PROJECTIONS:
            raise ConfigError("projection", projection, f"one of {PROJECTIONS}")
        if method not in METHODS:
            raise ConfigError("method", method, f"one of {METHODS}")
        self.projection = projection
        self.method = method

    def optimize(self, model: ConvexSet, request: np.ndarray, g: np.ndarray) -> OptimizedTorque:
        """Optimize ``request`` onto ``model`` (which contains ``g``).

        Args:
            model: The (possibly scaled) joint-torque-limit model.
            request: Requested arm torques [N m].
            g: Gravity torques at the pose [N m], inside ``model``.

        Raises:
            NoSolutionFound: The method failed or its answer is outside the model.
        """
        t0 = time.perf_counter()
        request = np.asarray(request, dtype=float)
        m = model.margin(request)
        if m <= 0.0:
            return OptimizedTorque(
                request, request.copy(), True, None, (), 1.0, m, "inside", time.perf_counter() - t0
            )
        tangent: HalfSpace | None
        if self.projection == "task":
            d = request - g
            if isinstance(model, Polytope):
                s, row = task_scale(model.A, model.b, g, d)
                point = g + s * d
                tangent = (
                    HalfSpace(model.A[row].copy(), float(model.b[row]))
                    if row >= 0
                    else model.tangent_at(point)
                )
                active = model.active_rows(point)
            else:
                s = min(1.0, model.ray_limit(g, d))
                point = g + s * d
                tangent, active = model.tangent_at(point), ()
            method = "task"
        elif self.method == "exact":
            result = model.project(request)
            point, tangent, active, s = result.point, result.tangent, result.active, np.nan
            method = result.solver
        else:
            point = _slsqp_project(model, request, g)
            tangent = model.tangent_at(point, toward=request)
            active = model.active_rows(point) if isinstance(model, Polytope) else ()
            s, method = np.nan, "slsqp"
        margin = model.margin(point)
        if margin > MARGIN_TOL:
            raise NoSolutionFound(
                "low-speed torque optimization", f"{method} answer has margin {margin:.3g}", point
            )
        return OptimizedTorque(
            request=request,
            optimum=point,
            inside=False,
            tangent=tangent,
            active=tuple(active),
            scale=float(s),
            margin=margin,
            method=method,
            solve_time=time.perf_counter() - t0,
        )


def _slsqp_project(model: ConvexSet, request: np.ndarray, g: np.ndarray) -> np.ndarray:
    """SLSQP on min |x - r|^2 s.t. the level set; pulled onto the set along the ray from g."""
    if isinstance(model, Polytope):
        A, b = model.A, model.b
        cons = {"type": "ineq", "fun": lambda x: b - A @ x, "jac": lambda x: -A}
    elif isinstance(model, Ellipsoid):
        c, Q = model.center, model.Q
        cons = {
            "type": "ineq",
            "fun": lambda x: np.array([1.0 - (x - c) @ Q @ (x - c)]),
            "jac": lambda x: (-2.0 * Q @ (x - c))[None, :],
        }
    else:
        cons = {"type": "ineq", "fun": lambda x: np.array([-model.margin(x)])}
    # the objective scaled to O(1) at the start, so that ftol means the same for any request
    scale = max(float((g - request) @ (g - request)), 1e-12)
    # started at the task projection (feasible, and nearer than g), ftol 1e-12 on the objective
    # scaled to 1: from g, or at 1e-14, SLSQP ran out of iterations (up to 1,585) on spot-arm
    # ellipsoid requests that it now solves in under 75
    start = g + min(1.0, model.ray_limit(g, request - g)) * (request - g)
    res = minimize(
        lambda x: 0.5 * float((x - request) @ (x - request)) / scale,
        start,
        jac=lambda x: (x - request) / scale,
        constraints=[cons],
        method="SLSQP",
        options={"ftol": 1e-12, "maxiter": 1000},
    )
    # status 8 (line search could not improve) is SLSQP's way of stopping at its precision
    if not (res.success or res.status == 8):
        raise NoSolutionFound("SLSQP projection", str(res.message), res)
    x = np.asarray(res.x, dtype=float)
    if model.margin(x) > 0.0:
        # SLSQP stops a hair outside; move to the boundary along the ray from g (inside)
        s = model.ray_limit(g, x - g)
        x = g + min(1.0, s) * (x - g)
    return x
