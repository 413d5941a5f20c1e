r"""Base evaluator [0038]: from the robot's pose, the set of external wrenches the base can hold.

Stability metric (quasi-static, no lift-off, no slip): the external wrench on the robot (from
the arm's contact with the world) is allowable when contact forces :math:`f_i` at the foot points
can balance it together with gravity, each inside its friction pyramid and pressing at least
``min_normal_force`` (:mod:`steadyarm.stabilizer.contact_wrench_set` has the exact facets).

The ground is flat with normal +z: contact points are placed at their mean height, so that
millimetre differences in the estimated foot heights do not turn a flat stance into a
slightly tilted one (which would multiply the facets and change nothing physical).

Frame: world axes. Ground: flat, normal +z. Wrenches are ``[force; moment]`` [N, N m].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from steadyarm.errors import ConfigError, InfeasibleBaseError
from steadyarm.params import StanceParams, stance_params
from steadyarm.robot.robot import Robot, RobotState
from steadyarm.spatial import GRAVITY, gravity_wrench, shift_matrix
from steadyarm.stabilizer.contact_wrench_set import MAX_EXACT_FEET, ContactWrenchSet

FEASIBILITY_TOL = 1e-9
"""The unloaded robot counts as balanced when every row's slack is above -this [N]."""


def support_polygon(points_xy: np.ndarray) -> np.ndarray:
    """Convex hull of the foot points in x-y, counter-clockwise, shape (n_vertices, 2) [m]."""
    try:
        hull = ConvexHull(points_xy)
    except QhullError:
        return np.asarray(points_xy, dtype=float)
    return np.asarray(points_xy[hull.vertices], dtype=float)


def point_in_polygon(p: np.ndarray, polygon: np.ndarray) -> float:
    """Signed distance of ``p`` inside a counter-clockwise convex polygon (> 0 inside) [m]."""
    d = np.inf
    n = len(polygon)
    for i in range(n):
        a, b = polygon[i], polygon[(i + 1) % n]
        e = b - a
        length = float(np.hypot(e[0], e[1]))
        if length == 0.0:
            continue
        d = min(d, float((e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0])) / length))
    return float(d)


@dataclass(frozen=True)
class AllowableBaseWrenchSet:
    r"""Allowable base wrench set [0038]: external wrenches on the robot it can hold.

    :math:`\{w : A w \le b\}` with :math:`w = [f; n]` the external wrench on the robot (gravity
    excluded), moment about the centre of gravity, world axes [N, N m].

    Attributes:
        A: Rows, shape (m, 6).
        b: Offsets, shape (m,) [N]; all >= 0 when the unloaded robot is balanced.
        com: Centre of gravity, shape (3,) [m].
        mass: Whole-robot mass [kg].
        foot_points: Contact points, shape (n_feet, 3) [m].
        support_polygon: Convex hull of the foot points in x-y, counter-clockwise [m].
        reference: Point the contact set was built about (foot centroid), shape (3,) [m].
        contact_set: Contact wrench set about ``reference``.
        offset: Offsets of ``rows`` at this centre of gravity [N]: an external wrench
            :math:`w_o` about the reference is allowable iff :math:`-R w_o \le` offset, with
            ``R = rows`` (the contact rows, then the displacement rows if any).
        rows: Rows acting on the contact wrench about ``reference``, shape (m, 6): the contact
            set's facets, then the base-displacement rows of claim 2.
        row_offsets: Their stance-only offsets, shape (m,) [N].
        gravity_weight: Per row, 1 where the gravity wrench enters the offset (contact rows: the
            feet carry the weight) and 0 for the displacement rows (the weight's deflection is
            the reference the displacement is measured from), shape (m,).
        base_stiffness: 6x6 stiffness of the base on its legs about ``reference`` [N/m, N m/rad]
            when a leg stiffness is configured, else None.
        friction: Coulomb coefficient [-].
        min_normal_force: Preload every foot keeps [N].
    """

    A: np.ndarray
    b: np.ndarray
    com: np.ndarray
    mass: float
    foot_points: np.ndarray
    support_polygon: np.ndarray
    reference: np.ndarray
    contact_set: ContactWrenchSet
    offset: np.ndarray
    friction: float
    min_normal_force: float
    rows: np.ndarray
    row_offsets: np.ndarray
    gravity_weight: np.ndarray
    base_stiffness: np.ndarray | None = None

    def margin(self, wrench: np.ndarray) -> float:
        """Largest row violation for an external wrench about the CoM (<= 0 allowable) [N]."""
        return float(np.max(self.A @ wrench - self.b))

    def contains(self, wrench: np.ndarray, tol: float = 1e-9) -> bool:
        """True when the external wrench (about the CoM, world axes) is allowable."""
        return self.margin(wrench) <= tol

    def same_stance_rows(self, other: AllowableBaseWrenchSet) -> bool:
        """True when ``other`` has these stance rows and offsets.

        The very same arrays (base ticks in one process) or equal copies (through shared
        memory): a few microseconds, against rebuilding what depends on them.
        """
        return all(
            a is b or (a.shape == b.shape and bool(np.array_equal(a, b)))
            for a, b in ((self.rows, other.rows), (self.row_offsets, other.row_offsets))
        )

    def displacement(self, wrench: np.ndarray) -> np.ndarray:
        """Base displacement [dx, dy, dz, rx, ry, rz] under an external wrench about the CoM.

        Small translation of the reference point [m] and rotation [rad], world axes, from the
        legs' stiffness; raises ValueError when no stiffness is configured.
        """
        if self.base_stiffness is None:
            raise ValueError("no leg stiffness configured")
        w_o = shift_matrix(self.com - self.reference) @ wrench
        return np.asarray(np.linalg.solve(self.base_stiffness, w_o))

    @property
    def com_margin(self) -> float:
        """Distance of the CoM's ground projection inside the support polygon (< 0 outside) [m]."""
        return point_in_polygon(self.com[:2], self.support_polygon)


class BaseEvaluator:
    """Builds :class:`AllowableBaseWrenchSet` per pose; caches the contact set per stance.

    The contact set's facets depend only on where the feet are relative to each other; they are
    rebuilt (about 0.3 s for four feet and 8 edges) only when a foot moves more than
    ``foot_tolerance`` relative to the others. Everything that depends on the centre of gravity is
    recomputed exactly every call.
    """

    def __init__(
        self,
        robot: Robot,
        stance: StanceParams | None = None,
        *,
        cache_size: int = 4,
        **fields: Any,
    ) -> None:
        """Check the parameters against the robot.

        Args:
            robot: The robot.
            stance: What is assumed of the feet and the ground (:class:`StanceParams`).
            cache_size: Number of stances kept [-].
            **fields: :class:`StanceParams` fields given one by one (on top of ``stance``).

        Raises:
            ConfigError: A parameter is out of range or does not fit the robot.
        """
        self.robot = robot
        self.stance = stance = stance_params(stance, fields)
        self.friction = stance.friction
        self.min_normal_force = stance.min_normal_force
        self.friction_sides = stance.friction_sides
        self.foot_tolerance = stance.foot_tolerance
        self.min_force_model = stance.min_force_model
        if len(robot.feet) < 3:
            raise ConfigError("feet", len(robot.feet), "at least 3 feet for a static stance")
        if stance.min_force_model == "exact" and len(robot.feet) > MAX_EXACT_FEET:
            raise ConfigError(
                "min_force_model",
                stance.min_force_model,
                f"'reserved' for more than {MAX_EXACT_FEET} feet (got {len(robot.feet)})",
            )
        stiffness = stance.leg_stiffness or robot.config.leg_stiffness
        self.leg_stiffness = None if stiffness is None else np.array(stiffness, dtype=float)
        self.max_base_displacement = stance.max_base_displacement
        if self.max_base_displacement is not None and self.leg_stiffness is None:
            raise ConfigError(
                "leg_stiffness", None, "a leg stiffness [N/m] when max_base_displacement is set"
            )
        self._cache: list[ContactWrenchSet] = []
        self._cache_size = cache_size
        self._unit_weights: tuple[ContactWrenchSet, np.ndarray] | None = None
        self.contact_set_builds = 0

    def contact_set_for(self, relative_points: np.ndarray) -> ContactWrenchSet:
        """The contact wrench set for feet at ``relative_points`` (cached per stance)."""
        for cached in self._cache:
            if np.max(np.abs(cached.points - relative_points)) <= self.foot_tolerance:
                return cached
        built = ContactWrenchSet.build(
            relative_points,
            self.friction,
            self.friction_sides,
            self.min_normal_force,
            self.min_force_model,
        )
        self.contact_set_builds += 1
        self._cache.insert(0, built)
        del self._cache[self._cache_size :]
        return built

    def _rows(
        self, contact: ContactWrenchSet, rel: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
        """Contact rows plus claim 2's displacement rows, acting on the contact wrench about o.

        The displacement under an external wrench is delta = K^-1 w_ext = -K^-1 (w_c + w_grav):
        bounding +-delta_k gives rows -+e_k K^-1 on w_c whose offsets on the end-effector wrench
        are the limits themselves (gravity weight 0).
        """
        H, h = contact.H, contact.h
        if self.leg_stiffness is None:
            # the same weights object for the same stance: the 1 kHz side keeps it warm
            if self._unit_weights is None or self._unit_weights[0] is not contact:
                self._unit_weights = (contact, _ro(np.ones(len(h))))
            return H, h, self._unit_weights[1], None
        K = np.zeros((6, 6))
        k = np.diag(self.leg_stiffness)
        for r in rel:
            Phi = np.vstack([np.eye(3), shift_matrix(r)[3:, :3]])  # force at r -> wrench about o
            K += Phi @ k @ Phi.T
        if self.max_base_displacement is None:
            return H, h, np.ones(len(h)), _ro(K)
        d, rot = self.max_base_displacement
        C = np.linalg.inv(K)
        D = np.vstack([-C, C])
        limits = np.concatenate([np.full(3, d), np.full(3, rot), np.full(3, d), np.full(3, rot)])
        norms = np.linalg.norm(D, axis=1)
        rows = np.vstack([H, D / norms[:, None]])
        offsets = np.concatenate([h, limits / norms])
        weight = np.concatenate([np.ones(len(h)), np.zeros(len(limits))])
        for a in (rows, offsets, weight):
            a.setflags(write=False)
        return rows, offsets, weight, _ro(K)

    def evaluate(self, state: RobotState) -> AllowableBaseWrenchSet:
        """The allowable base wrench set at ``state``.

        Raises:
            InfeasibleBaseError: The robot cannot balance even with no external wrench.
        """
        feet = state.foot_points.copy()
        feet[:, 2] = feet[:, 2].mean()  # flat ground
        o = feet.mean(axis=0)
        contact = self.contact_set_for(feet - o)
        m, c = state.mass, state.com
        gravity_force = m * GRAVITY
        w_grav = gravity_wrench(m, c, o)
        rows, row_offsets, weight, K = self._rows(contact, feet - o)
        # the contact wrench about o is -(w_ext + w_grav); contact rows: H w <= h_c
        h = row_offsets + weight * (rows @ w_grav)
        A = -rows @ shift_matrix(c - o)
        polygon = support_polygon(feet[:, :2])
        base = AllowableBaseWrenchSet(
            A=_ro(A),
            b=_ro(h),
            com=c,
            mass=m,
            foot_points=_ro(feet),
            support_polygon=_ro(polygon),
            reference=_ro(o),
            contact_set=contact,
            offset=_ro(h.copy()),
            friction=self.friction,
            min_normal_force=self.min_normal_force,
            rows=rows,
            row_offsets=row_offsets,
            gravity_weight=weight,
            base_stiffness=K,
        )
        worst = float(np.min(h))
        if worst < -FEASIBILITY_TOL:
            inside = base.com_margin
            details = {
                "com": c.tolist(),
                "support_polygon": polygon.tolist(),
                "com_margin_m": inside,
                "worst_slack_N": worst,
                "min_normal_force": self.min_normal_force,
                "weight_N": float(-gravity_force[2]),
            }
            if inside <= 0.0:
                raise InfeasibleBaseError(
                    f"centre of gravity ({c[0]:.3f}, {c[1]:.3f}) is {-inside:.3f} m outside the "
                    "support polygon: the base cannot hold even the unloaded arm",
                    reason="com_outside_support",
                    details=details,
                )
            raise InfeasibleBaseError(
                f"the feet cannot all keep {self.min_normal_force} N with the centre of gravity "
                f"{inside:.3f} m inside the support polygon (weight {-gravity_force[2]:.1f} N)",
                reason="min_normal_force_unreachable",
                details=details,
            )
        return base


def _ro(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a
