r"""Torque modeler [0041]: the joint-torque-limit model, a convex set of arm joint torques.

Under quasi-static contact the motors apply :math:`\tau = g(q) + J(q)^\top F` with :math:`F` the
wrench the end effector exerts on the world. The model is the set of :math:`\tau` whose wrench
:math:`F = N (\tau - g)`, :math:`N = (J^\top)^+`, is allowable for the base, intersected with
the actuator limits :math:`|\tau_j| \le \tau_{max,j}`:

.. math:: \{\tau : A_F N (\tau - g) \le b_F,\ -\tau_{max} \le \tau \le \tau_{max}\}.

For a 6-joint arm away from singularities :math:`N = J^{-\top}` and the map is exact. With fewer
joints (or at a singularity) the pseudo-inverse assumes the contact wrench is the least-norm one
that explains the torques, i.e. lies in the range of :math:`J`: wrench components the arm cannot
feel in its joints are taken as zero.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from steadyarm import kernels
from steadyarm.errors import ConfigError, InfeasibleBaseError
from steadyarm.robot.robot import GRAVITY, Robot, RobotState
from steadyarm.sets import ConvexSet, Ellipsoid, HalfSpace, Polytope, Projection
from steadyarm.stabilizer.arm_evaluator import AllowableArmForceSet, evaluate_arm
from steadyarm.stabilizer.base_evaluator import (
    AllowableBaseWrenchSet,
    BaseEvaluator,
    gravity_wrench,
)

KINDS = ("polytope", "ellipsoid")
PINV_RCOND = 1e-6
"""Singular values of J below this fraction of the largest are treated as zero."""

AXES = {
    "+x": np.array([1.0, 0.0, 0.0]),
    "-x": np.array([-1.0, 0.0, 0.0]),
    "+y": np.array([0.0, 1.0, 0.0]),
    "-y": np.array([0.0, -1.0, 0.0]),
    "+z": np.array([0.0, 0.0, 1.0]),
    "-z": np.array([0.0, 0.0, -1.0]),
}


@dataclass(frozen=True)
class TorqueLimitModel:
    """Joint-torque-limit model [0041] for one pose: the allowable arm joint torques.

    Behaves as the convex set of its ``kind``: :meth:`contains`, :meth:`margin`,
    :meth:`project`, :meth:`tangent_at` and :meth:`ray_limit` act on ``set``.

    Attributes:
        kind: ``"polytope"`` (the exact set) or ``"ellipsoid"`` (an inner approximation).
        set: The convex set of that kind, in arm joint-torque space [N m].
        polytope: The exact polytope (always built).
        ellipsoid: The inscribed ellipsoid, centred at ``gravity_torques`` (always built).
        gravity_torques: g(q), the torques of the unloaded arm [N m]; inside the model.
        torque_limits: Actuator limits [N m].
        wrench_map: N = pinv(J^T), end-effector wrench per torque, shape (6, n_arm).
        state: The robot state the model was built from.
        base_set: The allowable base wrench set.
        arm_set: The allowable end-effector wrench set.
    """

    kind: str
    set: ConvexSet
    polytope: Polytope
    ellipsoid: Ellipsoid
    gravity_torques: np.ndarray
    torque_limits: np.ndarray
    wrench_map: np.ndarray
    state: RobotState
    base_set: AllowableBaseWrenchSet
    arm_set: AllowableArmForceSet

    @property
    def n_arm(self) -> int:
        """Number of arm joints."""
        return int(self.gravity_torques.shape[0])

    def contains(self, tau: np.ndarray, tol: float = 1e-9) -> bool:
        """True when the arm torques ``tau`` [N m] are allowable."""
        return self.set.contains(tau, tol)

    def margin(self, tau: np.ndarray) -> float:
        """Signed level-set value of ``set`` at ``tau`` (<= 0 inside)."""
        return self.set.margin(tau)

    def project(self, tau: np.ndarray) -> Projection:
        """Exact Euclidean nearest allowable torque."""
        return self.set.project(tau)

    def tangent_at(self, tau: np.ndarray, toward: np.ndarray | None = None) -> HalfSpace:
        """Tangent hyperplane at a boundary point."""
        return self.set.tangent_at(tau, toward)

    def ray_limit(self, origin: np.ndarray, direction: np.ndarray) -> float:
        """Largest s >= 0 with origin + s direction in the set."""
        return self.set.ray_limit(origin, direction)

    def limited(self, fraction: float) -> Polytope:
        """The exact polytope with its base rows scaled by ``fraction`` about g(q).

        The actuator rows (the last ``2 n_arm``) are hard limits and stay as they are: the
        set the controller limits to with ``limit_fraction``.
        """
        if fraction == 1.0:
            return self.polytope
        A, b = self.polytope.A, self.polytope.b.copy()
        base = slice(0, A.shape[0] - 2 * self.n_arm)
        ag = A[base] @ self.gravity_torques
        b[base] = ag + fraction * (b[base] - ag)
        return Polytope(A, b)

    def ee_wrench(self, tau: np.ndarray) -> np.ndarray:
        """End-effector wrench on the world implied by ``tau``: N (tau - g) [N, N m]."""
        return np.asarray(self.wrench_map @ (tau - self.gravity_torques))

    def max_ee_force(self, direction: np.ndarray) -> float:
        """Largest force along a world direction the end effector may exert on the world [N].

        Pure force (no moment) at the end-effector point, within both the base's allowable set
        and the actuator limits (through tau = g + J^T F); the exact polytope is used whatever
        ``kind`` is.
        """
        d = np.asarray(direction, dtype=float)
        d = d / np.linalg.norm(d)
        F = np.concatenate([d, np.zeros(3)])
        s_base = _ratio(self.arm_set.A @ F, self.arm_set.b)
        dtau = self.state.ee_jacobian.T @ F
        g = self.gravity_torques
        lim = self.torque_limits
        s_act = min(_ratio(dtau, lim - g), _ratio(-dtau, lim + g))
        return float(min(s_base, s_act))

    def ee_force_limits(self) -> dict[str, dict[str, float | str]]:
        """Largest force along each world axis, and what binds it ("base" or "actuators")."""
        out: dict[str, dict[str, float | str]] = {}
        for name, d in AXES.items():
            F = np.concatenate([d, np.zeros(3)])
            s_base = _ratio(self.arm_set.A @ F, self.arm_set.b)
            total = self.max_ee_force(d)
            out[name] = {
                "force_N": total,
                "base_limit_N": s_base,
                "binding": "base" if s_base <= total + 1e-9 else "actuators",
            }
        return out


def _ratio(ad: np.ndarray, slack: np.ndarray) -> float:
    pos = ad > 1e-12
    if not np.any(pos):
        return float("inf")
    return float(max(0.0, np.min(slack[pos] / ad[pos])))


def skew(r: np.ndarray) -> np.ndarray:
    """The matrix [r]x with [r]x v = r x v."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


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


def joint_torque_rows(
    base: AllowableBaseWrenchSet,
    ee_point: np.ndarray,
    com: np.ndarray,
    J: np.ndarray,
    g: np.ndarray,
    torque_limits: np.ndarray,
    base_fraction: float = 1.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Rows of the joint-torque-limit model at an arm pose, with a fixed row structure.

    The stance (contact set about the foot centroid) comes from ``base``; the end-effector point,
    centre of gravity, Jacobian and g(q) are those of the current pose, so this is exact at that
    pose. The base rows come first, then :math:`\tau \le \tau_{max}`, then
    :math:`-\tau \le \tau_{max}`.

    Args:
        base: The allowable base wrench set of the current stance.
        ee_point: End-effector point (3,) [m].
        com: Centre of gravity (3,) [m].
        J: End-effector point Jacobian, arm columns (6, n_arm).
        g: Gravity torques (n_arm,) [N m].
        torque_limits: Actuator limits (n_arm,) [N m].
        base_fraction: Share of the base's quasi-static limit allowed, in (0, 1]: the base rows
            are scaled about g (actuator rows are not: they are hard limits, not stability ones).

    Returns:
        ``(A, b, N)``: unit rows (m, n_arm), offsets (m,) [N m], and N = pinv(J^T), all owned by
        the caller.
    """
    rows = TorqueRows(base, torque_limits)
    A, b = rows.update(ee_point, com, J, g, base_fraction)
    return A, b, rows.N


class TorqueRows:
    r"""Rows of the model for one stance, refreshed per arm pose at 1 kHz into its own buffers.

    Base rows :math:`H S(p_e - o) N` with :math:`N = (J^\top)^+`, unit-normalised, then the
    actuator rows. The arrays returned by :meth:`update` are overwritten by the next call (copy
    them to keep them).
    """

    def __init__(self, base: AllowableBaseWrenchSet, torque_limits: np.ndarray) -> None:
        """Allocate for ``base``'s stance and the actuator limits [N m]."""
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
        self._kernel = kernels.compiled if n == 6 and m <= 4096 else None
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
            return TorqueRows(base, self._limits.copy())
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
        s = 1.0
        pos = ad > 1e-15
        if pos.any():
            s = min(s, float((slack[pos] / ad[pos]).min()))
        up, lo = d > 1e-15, d < -1e-15
        if up.any():
            s = min(s, float(((lim - g)[up] / d[up]).min()))
        if lo.any():
            s = min(s, float(((-lim - g)[lo] / d[lo]).min()))
        s = max(0.0, s)
        tau = g + s * d
        # margin in the unit-row model: the base rows' norms are those of H S N
        A_base = self._H @ SN
        norms = np.maximum(np.sqrt(np.einsum("ij,ij->i", A_base, A_base)), 1e-12)
        margin = max(float(((s * ad - slack) / norms).max()), float((np.abs(tau) - lim).max()))
        return tau, s, margin, g_inside


class TorqueModeler:
    """Builds the joint-torque-limit model from the base and arm evaluators."""

    def __init__(self, robot: Robot, base_evaluator: BaseEvaluator, kind: str = "polytope"):
        """Check ``kind``.

        Raises:
            ConfigError: Unknown kind.
        """
        if kind not in KINDS:
            raise ConfigError("kind", kind, f"one of {KINDS}")
        self.robot = robot
        self.base_evaluator = base_evaluator
        self.kind = kind

    def build(self, state: RobotState) -> TorqueLimitModel:
        """The model at ``state``.

        Raises:
            InfeasibleBaseError: The base cannot hold the unloaded arm, or g(q) exceeds the
                actuator limits.
        """
        base = self.base_evaluator.evaluate(state)
        arm = evaluate_arm(base, state)
        g = state.gravity_torques
        lim = self.robot.torque_limits
        if np.any(np.abs(g) > lim):
            j = int(np.argmax(np.abs(g) - lim))
            raise InfeasibleBaseError(
                f"holding the arm against gravity needs {g[j]:.2f} N m at "
                f"{self.robot.arm_joints[j]}, beyond its limit {lim[j]:.2f} N m",
                reason="gravity_exceeds_actuator_limit",
                details={"gravity_torques": g.tolist(), "torque_limits": lim.tolist()},
            )
        A, b, N = joint_torque_rows(base, state.ee_point, state.com, state.ee_jacobian, g, lim)
        polytope = Polytope(A, b)
        ellipsoid = inscribed_ellipsoid(polytope, g)
        N.setflags(write=False)
        return TorqueLimitModel(
            kind=self.kind,
            set=polytope if self.kind == "polytope" else ellipsoid,
            polytope=polytope,
            ellipsoid=ellipsoid,
            gravity_torques=g,
            torque_limits=lim,
            wrench_map=N,
            state=state,
            base_set=base,
            arm_set=arm,
        )


def inscribed_ellipsoid(polytope: Polytope, center: np.ndarray) -> Ellipsoid:
    r"""Dikin ellipsoid of the polytope at ``center``, grown until it touches a facet.

    With slacks :math:`s_i = b_i - a_i^\top c > 0`, the Dikin ellipsoid
    :math:`\{x : (x-c)^\top (\sum_i a_i a_i^\top / s_i^2)(x-c) \le 1\}` lies inside the polytope;
    scaling it by :math:`\kappa = \min_i s_i / \|a_i\|_{H^{-1}}` makes it touch the nearest facet
    while staying inside. Cost: one n x n inverse and two m x n products.

    Raises:
        InfeasibleBaseError: ``center`` is not strictly inside.
    """
    A, b = polytope.A, polytope.b
    s = b - A @ center
    if np.min(s) <= 0.0:
        raise InfeasibleBaseError(
            "the unloaded torque g(q) is on or outside the model's boundary: no ellipsoid fits",
            reason="center_on_boundary",
            details={"min_slack": float(np.min(s))},
        )
    H = (A / s[:, None] ** 2).T @ A
    Hinv = np.linalg.inv(H)
    widths = np.sqrt(np.einsum("ij,jk,ik->i", A, Hinv, A))
    kappa = float(np.min(s / widths))
    # a hair inside so that rounding cannot put the surface beyond a facet
    return Ellipsoid(center, (kappa * (1.0 - 1e-9)) ** 2 * Hinv)


def torque_limit_model(
    robot: Robot,
    q: np.ndarray,
    *,
    friction: float,
    min_normal_force: float,
    friction_sides: int = 8,
    kind: str = "polytope",
    min_force_model: str = "exact",
    max_base_displacement: tuple[float, float] | None = None,
    leg_stiffness: tuple[float, float, float] | None = None,
) -> TorqueLimitModel:
    """Joint-torque-limit model of ``robot`` at configuration ``q``.

    With only these parameters the set is exactly the quasi-static set of
    :mod:`steadyarm.stabilizer.base_evaluator` (no extra margins).

    Args:
        robot: From :func:`steadyarm.load_robot`.
        q: Configuration, Pinocchio ordering, shape (nq,).
        friction: Coulomb coefficient of the feet [-].
        min_normal_force: Normal force every foot keeps [N].
        friction_sides: Edges of the friction pyramid [-].
        kind: ``"polytope"`` (exact, default) or ``"ellipsoid"``.
        min_force_model: ``"exact"`` (default) or ``"reserved"``, see
            :class:`~steadyarm.stabilizer.base_evaluator.BaseEvaluator`.
        max_base_displacement: Claim 2's metric, (translation [m], rotation [rad]) per axis;
            None (default) for none.
        leg_stiffness: Leg stiffness at the feet [N/m] (x, y, z); default: the robot config's.

    Raises:
        ConfigError: A parameter or ``q`` is invalid.
        InfeasibleBaseError: The base cannot hold even the unloaded arm at ``q``.
    """
    q = robot.check_configuration(q)
    evaluator = BaseEvaluator(
        robot,
        friction=friction,
        min_normal_force=min_normal_force,
        friction_sides=friction_sides,
        foot_tolerance=0.0,
        min_force_model=min_force_model,
        max_base_displacement=max_base_displacement,
        leg_stiffness=leg_stiffness if leg_stiffness is not None else robot.config.leg_stiffness,
    )
    return TorqueModeler(robot, evaluator, kind).build(robot.evaluate(q))
