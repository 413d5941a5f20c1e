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
from typing import Any

import numpy as np

from steadyarm.errors import ConfigError, InfeasibleBaseError
from steadyarm.limiter.torque_rows import TorqueRows
from steadyarm.params import KINDS, StanceParams, stance_params
from steadyarm.robot.robot import Robot, RobotState
from steadyarm.sets import ConvexSet, Ellipsoid, HalfSpace, Polytope, Projection, ratio_test
from steadyarm.stabilizer.arm_evaluator import AllowableArmForceSet, evaluate_arm
from steadyarm.stabilizer.base_evaluator import AllowableBaseWrenchSet, BaseEvaluator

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
        base_rows = slice(0, self.polytope.n_rows - 2 * self.n_arm)
        return self.polytope.scaled(self.gravity_torques, fraction, base_rows)

    def ee_wrench(self, tau: np.ndarray) -> np.ndarray:
        """End-effector wrench on the world implied by ``tau``: N (tau - g) [N, N m]."""
        return np.asarray(self.wrench_map @ (tau - self.gravity_torques))

    def max_base_force(self, direction: np.ndarray) -> float:
        """Largest force along a world direction the base allows at the end effector [N].

        Pure force at the end-effector point within the allowable set alone (the actuators not
        counted): where it is below :meth:`max_ee_force`'s, the base binds.
        """
        d = np.asarray(direction, dtype=float)
        F = np.concatenate([d / np.linalg.norm(d), np.zeros(3)])
        return _ratio(self.arm_set.A @ F, self.arm_set.b)

    def max_ee_force(self, direction: np.ndarray) -> float:
        """Largest force along a world direction the end effector may exert on the world [N].

        Pure force (no moment) at the end-effector point, within both the base's allowable set
        and the actuator limits (through tau = g + J^T F); the exact polytope is used whatever
        ``kind`` is.
        """
        d = np.asarray(direction, dtype=float)
        F = np.concatenate([d / np.linalg.norm(d), np.zeros(3)])
        s_base = self.max_base_force(d)
        dtau = self.state.ee_jacobian.T @ F
        g = self.gravity_torques
        lim = self.torque_limits
        s_act = min(_ratio(dtau, lim - g), _ratio(-dtau, lim + g))
        return float(min(s_base, s_act))

    def ee_force_limits(self) -> dict[str, dict[str, float | str]]:
        """Largest force along each world axis, and what binds it ("base" or "actuators")."""
        out: dict[str, dict[str, float | str]] = {}
        for name, d in AXES.items():
            s_base = self.max_base_force(d)
            total = self.max_ee_force(d)
            out[name] = {
                "force_N": total,
                "base_limit_N": s_base,
                "binding": "base" if s_base <= total + 1e-9 else "actuators",
            }
        return out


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


def _ratio(ad: np.ndarray, slack: np.ndarray) -> float:
    return ratio_test(ad, slack)[0]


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
    stance: StanceParams | None = None,
    *,
    kind: str = "polytope",
    **fields: Any,
) -> TorqueLimitModel:
    """Joint-torque-limit model of ``robot`` at configuration ``q``.

    With only these parameters the set is exactly the quasi-static set of
    :mod:`steadyarm.stabilizer.base_evaluator` (no extra margins).

    Args:
        robot: From :func:`steadyarm.load_robot`.
        q: Configuration, Pinocchio ordering, shape (nq,).
        stance: What is assumed of the feet and the ground (:class:`~steadyarm.StanceParams`).
        kind: ``"polytope"`` (exact, default) or ``"ellipsoid"``.
        **fields: Stance fields given one by one, on top of ``stance``
            (``friction=0.6, min_normal_force=15.0``).

    Raises:
        ConfigError: A parameter or ``q`` is invalid.
        InfeasibleBaseError: The base cannot hold even the unloaded arm at ``q``.
    """
    q = robot.check_configuration(q)
    stance = stance_params(stance, {"foot_tolerance": 0.0, **fields})
    evaluator = BaseEvaluator(robot, stance)
    return TorqueModeler(robot, evaluator, kind).build(robot.evaluate(q))
