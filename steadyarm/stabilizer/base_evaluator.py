r"""Base evaluator [0038]: from the robot's pose, the set of external wrenches the base can hold.

Stability metric (quasi-static, no lift-off, no slip): the external wrench on the robot (from
the arm's contact with the world) is allowable when contact forces at the feet can balance it
together with gravity, each inside its friction pyramid and pressing at least
``min_normal_force`` (:mod:`steadyarm.stabilizer.contact_wrench_set` has the exact facets).

The feet are the robot config's: points, spheres or flat rectangular soles
(:mod:`steadyarm.stabilizer.contact_surfaces`). Each stands on its own ground plane
(:class:`~steadyarm.params.FootGround`: normal, height, friction, in contact or in swing), given
in the stance parameters or per base tick. A foot's contact is put on its plane: millimetre
errors in the estimated foot heights do not turn a flat stance into a slightly tilted one
(which would multiply the facets and change nothing physical), while a slope or a step is
modelled as it is. A plane of unknown height passes through the feet on it (their mean).

Frame: world axes. Wrenches are ``[force; moment]`` [N, N m].
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from itertools import combinations
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from steadyarm.errors import ConfigError, InfeasibleBaseError
from steadyarm.params import FootGround, StanceParams, ground_params, stance_params
from steadyarm.robot.robot import Robot, RobotState
from steadyarm.spatial import GRAVITY, gravity_wrench, shift_matrix, sole_corners
from steadyarm.stabilizer.contact_surfaces import (
    ContactSurface,
    PointContact,
    SoleContact,
    cross,
)
from steadyarm.stabilizer.contact_wrench_set import ContactWrenchSet
from steadyarm.stabilizer.stance_compliance import (
    LegJointStiffness,
    StanceCompliance,
    compliance_from_feet,
    compliance_from_joints,
)

FEASIBILITY_TOL = 1e-9
"""The unloaded robot counts as balanced when every row's slack is above -this [N]."""

NORMAL_TOLERANCE = 1e-3
"""Ground normals closer than this [-] keep a stance's contact set (with ``foot_tolerance``)."""

_Z = np.array([0.0, 0.0, 1.0])
_FLAT = FootGround()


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
        foot_points: Contact points of the feet in contact, on their ground planes, shape
            (n_points, 3) [m]: one per point or sphere foot, a sole's four corners.
        support_polygon: Convex hull of the contact points in x-y, counter-clockwise [m], as
            they were when the stance's set was built (within ``foot_tolerance``).
        reference: Point the contact set was built about (contact points' centroid), shape
            (3,) [m].
        contact_set: Contact wrench set about ``reference``.
        offset: Offsets of ``rows`` at this centre of gravity [N]: an external wrench
            :math:`w_o` about the reference is allowable iff :math:`-R w_o \le` offset, with
            ``R = rows`` (the contact rows, then the displacement rows if any).
        rows: Rows acting on the contact wrench about ``reference``, shape (m, 6): the contact
            set's facets (``len(contact_set.h)`` of them), then, with a stiffness known, each
            foot's pyramid and minimum normal force on the force the stance shares to it
            (``load_sharing="stiffness"``), then the base-displacement rows of claim 2.
        row_offsets: Their stance-only offsets, shape (m,) [N].
        gravity_weight: Per row, 1 where the gravity wrench enters the offset (contact and
            shared-load rows: the feet carry the weight) and 0 for the displacement rows (the
            weight's deflection is the reference the displacement is measured from), (m,).
        base_stiffness: 6x6 stiffness of the base on its legs about ``reference`` [N/m, N m/rad]
            (gravity's tilt share included) when a leg stiffness is known, else None.
        compliance: The stance compliance it came from (the feet's stiffness, how they share
            a load), else None.
        friction: Coulomb coefficient [-] (the stance's; a foot's ground may have its own).
        min_normal_force: Normal force every foot (a sole as a whole) keeps [N].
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
    compliance: StanceCompliance | None = None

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
        self.ground_tolerance = stance.ground_tolerance
        self.min_force_model = stance.min_force_model
        n_points = sum(4 if f.sole is not None else 1 for f in robot.feet)
        if n_points < 3:
            raise ConfigError(
                "feet",
                len(robot.feet),
                "at least 3 contact points for a static stance (a sole counts its 4 corners): "
                "two point feet cannot hold a moment about the line through them",
            )
        self.ground: tuple[FootGround, ...] = self._per_foot(stance.ground, "ground")
        config = robot.config
        self.leg_stiffness: np.ndarray | None = None
        self.leg_joint_stiffness: LegJointStiffness | None = None
        # the Python API's fields first, then the robot config's; an explicit per-foot
        # stiffness overrides the joints' from the same source
        for per_foot, joints, where in (
            (stance.leg_stiffness, stance.leg_joint_stiffness, "leg_joint_stiffness"),
            (config.leg_stiffness, config.leg_joint_stiffness, "config.leg_joint_stiffness"),
        ):
            if per_foot is not None:
                self.leg_stiffness = np.array(per_foot, dtype=float)
                break
            if joints is not None:
                self.leg_joint_stiffness = LegJointStiffness.resolve(robot, joints, where)
                break
        self.max_base_displacement = stance.max_base_displacement or config.max_base_displacement
        self.has_stiffness = self.leg_stiffness is not None or self.leg_joint_stiffness is not None
        if self.max_base_displacement is not None and not self.has_stiffness:
            raise ConfigError(
                "leg_joint_stiffness",
                None,
                "a leg joint stiffness [N m/rad] (or a per-foot leg_stiffness [N/m]) when "
                "max_base_displacement is set",
            )
        sharing = stance.load_sharing or ("stiffness" if self.has_stiffness else "best")
        if sharing == "stiffness" and not self.has_stiffness:
            raise ConfigError(
                "load_sharing", sharing, "'best' unless a leg (joint) stiffness is given"
            )
        self.load_sharing = sharing
        if self.has_stiffness and any(f.sole is not None for f in robot.feet):
            raise ConfigError(
                "leg_joint_stiffness",
                "given",
                "none with sole feet: the stance compliance models point or sphere feet",
            )
        self._cache: list[tuple[tuple[object, ...], np.ndarray, ContactWrenchSet]] = []
        self._point_cache: list[tuple[np.ndarray, ContactWrenchSet]] = []
        self._points_only = all(f.sole is None for f in robot.feet)
        self._cache_size = cache_size
        self._stances: list[_StanceRows] = []
        self.contact_set_builds = 0

    def _per_foot(self, ground: Any, where: str) -> tuple[FootGround, ...]:
        """One :class:`FootGround` per configured foot from a stance's or a tick's ``ground``.

        Raises:
            ConfigError: Not ground values, or a list whose length is not the number of feet.
        """
        value = ground_params(ground, where)
        n = len(self.robot.feet)
        if value is None:
            return (_FLAT,) * n
        if isinstance(value, FootGround):
            return (value,) * n
        if len(value) != n:
            frames = [f.frame for f in self.robot.config.feet]
            raise ConfigError(where, len(value), f"one ground per configured foot, {n}: {frames}")
        return value

    def set_ground(self, ground: Any) -> None:
        """Use ``ground`` from the next evaluation on (a terrain estimate, feet in swing).

        Args:
            ground: A :class:`FootGround` for every foot, a list of one per foot, or their
                mappings; ``FootGround()`` is flat ground of unknown height under every foot.

        Raises:
            ConfigError: Not ground values, or not one per foot.
        """
        self.ground = self._per_foot(ground, "ground")

    def contact_set_for(self, relative_points: np.ndarray) -> ContactWrenchSet:
        """The contact wrench set for point feet at ``relative_points`` on flat ground (cached).

        The base ticks of a stance of point or sphere feet on flat ground come here: no contact
        objects are made unless the stance is new.
        """
        points = np.asarray(relative_points, dtype=float)
        for cached_points, cached in self._point_cache:
            if (
                cached_points.shape == points.shape
                and np.max(np.abs(cached_points - points)) <= self.foot_tolerance
            ):
                return cached
        built = ContactWrenchSet.build(
            points, self.friction, self.friction_sides, self.min_normal_force,
            self.min_force_model,
        )  # fmt: skip
        self.contact_set_builds += 1
        self._point_cache.insert(0, (points.copy(), built))
        del self._point_cache[self._cache_size :]
        return built

    def _contact_set(self, contacts: Sequence[ContactSurface]) -> ContactWrenchSet:
        """The set of ``contacts`` (relative to the reference), cached per stance.

        A cached set is reused when the contacts are of the same kinds, friction and minimum
        force, and each point has moved less than ``foot_tolerance`` and each normal less
        than :data:`NORMAL_TOLERANCE`.
        """
        key = tuple(
            (type(c).__name__, float(c.friction), float(c.min_normal_force)) for c in contacts
        )
        geometry = np.concatenate([_geometry(c) for c in contacts])
        for cached_key, cached_geometry, cached in self._cache:
            if cached_key == key and cached_geometry.shape == geometry.shape:
                d = np.abs(cached_geometry - geometry)
                if np.max(d[:, :3]) <= self.foot_tolerance and np.max(d[:, 3:]) <= NORMAL_TOLERANCE:
                    return cached
        built = self._build_contact_set(contacts)
        self.contact_set_builds += 1
        self._cache.insert(0, (key, geometry, built))
        del self._cache[self._cache_size :]
        return built

    def _build_contact_set(self, contacts: Sequence[ContactSurface]) -> ContactWrenchSet:
        if all(type(c) is PointContact for c in contacts) and all(
            c.normal[2] == 1.0 and c.friction == self.friction for c in contacts
        ):
            # point feet on one flat ground: the shared, memoised build
            points = np.array([c.contact_points()[0] for c in contacts])
            return ContactWrenchSet.build(
                points, self.friction, self.friction_sides, self.min_normal_force,
                self.min_force_model,
            )  # fmt: skip
        return ContactWrenchSet.from_contacts(contacts, self.friction_sides, self.min_force_model)

    def _flat(self, state: RobotState) -> tuple[ContactWrenchSet, np.ndarray, np.ndarray]:
        """Point or sphere feet all down on flat ground of unknown height: the cheap path.

        The contact points at their mean height (the plane through them), the set about their
        centroid; the same set :meth:`contacts` would give, without its objects.
        """
        feet = state.foot_points.copy()
        self._check_on_ground(feet, None, None)
        feet[:, 2] = feet[:, 2].mean()
        o = feet.mean(axis=0)
        return self.contact_set_for(feet - o), feet, o

    def contacts(
        self, state: RobotState, ground: tuple[FootGround, ...] | None = None
    ) -> tuple[list[ContactSurface], np.ndarray]:
        """The feet in contact as contact surfaces on their grounds, and the reference point.

        Positions of the returned contacts are relative to the reference (world axes), the
        centroid of their contact points [m].

        Raises:
            InfeasibleBaseError: A foot in contact is farther than ``ground_tolerance`` from
                its ground (reason ``foot_off_ground``; the foot, its frame and the distance in
                ``details``), or no foot is in contact (reason ``no_support``).
        """
        grounds = self.ground if ground is None else ground
        feet = self.robot.feet
        placed: list[tuple[int, np.ndarray, np.ndarray, FootGround]] = []  # foot, point, R
        unknown: list[int] = []
        for i, (foot, g) in enumerate(zip(feet, grounds, strict=True)):
            if not g.in_contact:
                continue
            n = np.asarray(g.normal)
            if foot.sole is not None:
                R = self._sole_frame(state, i, n)
                point = state.foot_points[i]
            else:
                R = np.eye(3)
                point = state.foot_points[i] + foot.radius * (_Z - n)  # sphere: touches along -n
            placed.append((i, point, R, g))
            if g.height is None:
                unknown.append(len(placed) - 1)
        if not placed:
            raise InfeasibleBaseError(
                "no configured foot is in contact: nothing supports the base",
                reason="no_support",
                details={"feet": [f.name for f in feet]},
            )
        if unknown:
            points = np.array([placed[k][1] for k in unknown])
            normals = np.array([placed[k][3].normal for k in unknown])
            self._check_on_ground(points, normals, [placed[k][0] for k in unknown])
            mean = points.mean(axis=0)
        world: list[tuple[int, np.ndarray, np.ndarray, FootGround]] = []
        for i, point, R, g in placed:
            n = np.asarray(g.normal)
            if g.height is None:
                anchor = mean
            else:
                anchor = np.array([point[0], point[1], g.height])
                self._check_distance(state, i, point, n, anchor, g.height)
            world.append((i, point - (n @ (point - anchor)) * n, R, g))
        points = np.vstack([self._points(i, p, R) for i, p, R, _ in world])
        o = points.mean(axis=0)
        contacts = [self._contact(i, p - o, R, g) for i, p, R, g in world]
        return contacts, o

    def _sole_frame(self, state: RobotState, i: int, n: np.ndarray) -> np.ndarray:
        """Sole frame on the ground: x the foot's x laid on the plane, z the ground normal."""
        if state.foot_rotations is None:
            raise ConfigError("state.foot_rotations", None, "the feet's rotations for a sole foot")
        x = state.foot_rotations[i][:, 0]
        x = x - (x @ n) * n
        if np.linalg.norm(x) < 1e-6:
            raise InfeasibleBaseError(
                f"sole of foot {i} ({self.robot.feet[i].name}) stands on its edge",
                reason="foot_off_ground",
                details={"foot": i, "frame": self.robot.feet[i].name},
            )
        x = x / np.linalg.norm(x)
        return np.column_stack([x, cross(n, x), n])

    def _points(self, i: int, centre: np.ndarray, R: np.ndarray) -> np.ndarray:
        sole = self.robot.feet[i].sole
        if sole is None:
            return centre[None, :]
        return sole_corners(centre, R, *sole)

    def _contact(
        self, i: int, position: np.ndarray, R: np.ndarray, g: FootGround
    ) -> ContactSurface:
        foot = self.robot.feet[i]
        mu = self.friction if g.friction is None else g.friction
        name = f"feet[{i}] ({foot.name})"
        if foot.sole is not None:
            return SoleContact(
                friction=mu, min_normal_force=self.min_normal_force, name=name,
                centre_position=position, rotation=R, length=foot.sole[0], width=foot.sole[1],
            )  # fmt: skip
        return PointContact(
            position=position, normal=np.asarray(g.normal), friction=mu,
            min_normal_force=self.min_normal_force, name=name,
        )  # fmt: skip

    def _check_distance(
        self,
        state: RobotState,
        i: int,
        point: np.ndarray,
        n: np.ndarray,
        anchor: np.ndarray,
        height: float,
    ) -> None:
        """Refuse a foot farther than ``ground_tolerance`` from its ground plane.

        A sole counts its farthest corner as it really is (a heel lifted off the ground too).
        """
        foot = self.robot.feet[i]
        if foot.sole is not None and state.foot_rotations is not None:
            corners = self._points(i, point, state.foot_rotations[i])
        else:
            corners = point[None, :]
        distances = (corners - anchor) @ n
        worst = float(distances[np.argmax(np.abs(distances))])
        if abs(worst) <= self.ground_tolerance:
            return
        where = "above" if worst > 0 else "below"
        raise InfeasibleBaseError(
            f"foot {i} ({foot.name}) is {100 * abs(worst):.1f} cm {where} its ground (height "
            f"{height:g} m), more than ground_tolerance {100 * self.ground_tolerance:g} cm: "
            "it is not standing on it (a foot in swing is given in_contact false)",
            reason="foot_off_ground",
            details={"foot": i, "frame": foot.name, "distance_m": worst},
        )

    def _stance_rows(
        self, contact: ContactWrenchSet, state: RobotState, o: np.ndarray, feet: np.ndarray
    ) -> _StanceRows:
        """The rows of this stance: built once per contact set, with the pose it was set at.

        So is its support polygon (a hull costs more than the rest of a warm evaluation).
        """
        for cached in self._stances:
            if cached.contact is contact:
                return cached
        # about o: a stance of the same shape elsewhere (one sole or the other) shares the set
        built = self._build_rows(contact, state, o, _ro(support_polygon((feet - o)[:, :2])))
        self._stances.insert(0, built)
        del self._stances[self._cache_size :]
        return built

    def _build_rows(
        self, contact: ContactWrenchSet, state: RobotState, o: np.ndarray, polygon: np.ndarray
    ) -> _StanceRows:
        r"""Contact rows, then the feet as the stance shares the load, then claim 2's rows.

        All act on the contact wrench :math:`w_c` about o, :math:`w_c = -(w_{ext} + w_{grav})`.

        - Shared load: foot i carries :math:`f_i = f_{i0} + S_i (w_c - w_{c0})` with
          :math:`S = K_c \Phi^\top K^{-1}` (the stance compliance) and :math:`f_{i0}` the
          weight shared as vertical forces of least norm when the stance was set (what a stand
          controller with gravity feed-forward holds, the simulation's among them); every
          row of its pyramid and its minimum normal force is linear in :math:`w_c`, with
          gravity weight 1 (the centre of gravity's later moves are a load like any other).
          With ``max_base_displacement`` set, its translation is also how far a foot may slip
          before the base counts as moved: feet that reach their friction limit slide, and
          sliding together by :math:`d` along a pyramid face's horizontal direction :math:`u`
          the set :math:`P` sheds :math:`d\,a^\top K^{slip}_P u` onto the others (:math:`a`
          the face's row, so the normal force a sliding foot loses counts too;
          :meth:`StanceCompliance.set_slip_stiffness`). So for every set of up to
          :data:`MAX_SLIP_SET` feet the sum of its feet's face rows may exceed the sum of their
          offsets by that much (a set's row that its feet's own rows imply is left out). Two
          feet that slide together shed less than each alone: a push slides both front feet.
          The rigid rows still bound the whole stance.
        - Displacement: :math:`\delta = K^{-1} w_{ext} = -K^{-1} (w_c + w_{grav})`: bounding
          :math:`\pm\delta_k` gives rows :math:`\mp e_k K^{-1}` on :math:`w_c` whose offsets
          on the end-effector wrench are the limits themselves (gravity weight 0: the weight's
          deflection is the reference the displacement is measured from).
        """
        H, h = contact.H, contact.h
        compliance = self._compliance(state, o)
        rows_list, offsets_list = [H], [h]
        weights = [np.ones(len(h))]
        if compliance is not None and self.load_sharing == "stiffness":
            R, c = self._shared_rows(compliance, state, o)
            rows_list.append(R)
            offsets_list.append(c)
            weights.append(np.ones(len(c)))
        if compliance is not None and self.max_base_displacement is not None:
            d, rot = self.max_base_displacement
            C = np.linalg.inv(compliance.base_stiffness)
            D = np.vstack([-C, C])
            limits = np.concatenate([np.full(3, d), np.full(3, rot)] * 2)
            norms = np.linalg.norm(D, axis=1)
            rows_list.append(D / norms[:, None])
            offsets_list.append(limits / norms)
            weights.append(np.zeros(len(limits)))
        rows = np.vstack(rows_list)
        offsets = np.concatenate(offsets_list)
        weight = np.concatenate(weights)
        K = None if compliance is None else compliance.base_stiffness
        return _StanceRows(contact, _ro(rows), _ro(offsets), _ro(weight), K, compliance, polygon)

    def _compliance_applies(self, grounds: tuple[FootGround, ...]) -> bool:
        return all(
            g.in_contact and g.normal == (0.0, 0.0, 1.0) and g.friction in (None, self.friction)
            for g in grounds
        )

    def _compliance(self, state: RobotState, o: np.ndarray) -> StanceCompliance | None:
        if self.leg_joint_stiffness is not None:
            return compliance_from_joints(
                self.robot, state.q, self.leg_joint_stiffness, o, state.mass, state.com
            )
        if self.leg_stiffness is not None:
            feet = state.foot_points.copy()
            feet[:, 2] = o[2]
            return compliance_from_feet(feet, o, self.leg_stiffness, state.mass, state.com)
        return None

    def _shared_rows(
        self, compliance: StanceCompliance, state: RobotState, o: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Rows ``R w_c <= c`` keeping every foot's shared force in its pyramid and >= f_min."""
        n = compliance.n_feet
        S = (
            compliance.foot_stiffness
            @ compliance.grasp.T
            @ np.linalg.inv(compliance.base_stiffness)
        )
        f0 = least_norm_weight_sharing(state.foot_points, state.com, state.mass)  # (n, 3)
        w_c0 = -gravity_wrench(state.mass, state.com, o)
        k, mu, f_min = self.friction_sides, self.friction, self.min_normal_force
        angles = (2.0 * np.arange(k) + 1.0) * np.pi / k  # face normals between the edges
        apothem = mu * np.cos(np.pi / k)
        faces = np.column_stack([np.cos(angles), np.sin(angles), np.full(k, -apothem)])
        a = np.vstack([faces, [0.0, 0.0, -1.0]])  # (k + 1, 3): a f <= c
        c = np.zeros(k + 1)
        c[-1] = -f_min
        if self.min_force_model == "reserved":
            c[:k] = -apothem * f_min  # the preload f_min z carries no friction
        slip = 0.0 if self.max_base_displacement is None else self.max_base_displacement[0]
        u = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(k)])
        # foot i's rows a (f0 + S_i (w_c - w_c0)) <= c: each row's normal and its offset
        own = [a @ S[3 * i : 3 * i + 3] for i in range(n)]
        base = [c - a @ f0[i] + own[i] @ w_c0 for i in range(n)]
        rows = [r[k:] for r in own]  # the minimum normal forces, never relaxed
        offsets = [b[k:] for b in base]
        if slip <= 0.0:
            rows += [r[:k] for r in own]
            offsets += [b[:k] for b in base]
        alone: list[np.ndarray] = []
        for feet in _slip_sets(n, MAX_SLIP_SET) if slip > 0.0 else ():
            # the feet slide together by `slip` along a face's direction u and shed
            # a . (K_slip u) each (the normal part too: a sliding foot unloads); the sum of their
            # face rows may exceed the sum of their offsets by what they shed together
            shed = np.einsum("ij,jk,ik->i", a[:k], compliance.set_slip_stiffness(feet), u)
            offset = sum(base[i][:k] for i in feet) + slip * np.maximum(shed, 0.0)
            if len(feet) == 1:
                alone.append(offset)
                keep = np.ones(k, dtype=bool)
            else:  # a face the feet's own rows already imply is left out
                keep = offset < sum(alone[i] for i in feet) - 1e-9 * (1.0 + np.abs(offset))
            rows.append(sum(own[i][:k] for i in feet)[keep])
            offsets.append(offset[keep])
        R = np.vstack(rows)
        off = np.concatenate(offsets)
        norms = np.linalg.norm(R, axis=1)
        return R / norms[:, None], off / norms

    def _check_on_ground(
        self, points: np.ndarray, normals: np.ndarray | None, index: list[int] | None
    ) -> None:
        """Refuse feet on ground of unknown height that are not all on one plane.

        Each foot's height is taken along its ground normal (``normals``, None: world z); on
        flat ground, its height above the lowest foot. ``index``: the feet's numbers (None:
        ``0..n-1``).

        Raises:
            InfeasibleBaseError: A foot is more than ``ground_tolerance`` above the lowest one
                (reason ``foot_off_ground``, the foot and its height in ``details``).
        """
        along = points[:, 2] if normals is None else np.einsum("ij,ij->i", points, normals)
        heights = along - along.min()
        k = int(np.argmax(heights))
        height = float(heights[k])
        if height <= self.ground_tolerance:
            return
        worst = k if index is None else index[k]
        frame = self.robot.config.feet[worst].frame
        raise InfeasibleBaseError(
            f"foot {worst} ({frame}) is {100 * height:.1f} cm above the lowest foot, "
            f"more than ground_tolerance {100 * self.ground_tolerance:g} cm: on ground of "
            "unknown height every foot in contact must be on one plane (give a lifted foot "
            "in_contact false, a foot on a step its ground height)",
            reason="foot_off_ground",
            details={"foot": worst, "frame": frame, "height_m": height},
        )

    def evaluate(self, state: RobotState, ground: Any = None) -> AllowableBaseWrenchSet:
        """The allowable base wrench set at ``state``.

        Args:
            state: The robot's state.
            ground: The ground for this evaluation only (see :meth:`set_ground`); None: the
                evaluator's (the stance's ``ground`` or the last :meth:`set_ground`).

        Raises:
            InfeasibleBaseError: The robot is not standing (a foot off its ground, no support)
                or cannot balance even with no external wrench.
            ConfigError: ``ground`` is not one ground per foot.
        """
        grounds = self.ground if ground is None else self._per_foot(ground, "ground")
        if self._points_only and all(g is _FLAT or g == _FLAT for g in grounds):
            contact, feet, o = self._flat(state)
        else:
            if self.has_stiffness and not self._compliance_applies(grounds):
                raise InfeasibleBaseError(
                    "the stance compliance (leg_joint_stiffness / leg_stiffness) models every "
                    "configured foot in contact on flat ground with the stance's friction: not "
                    "this stance (a foot in swing, a slope or step, or its own friction)",
                    reason="stance_unsupported",
                    details={"feet": [f.name for f in self.robot.feet]},
                )
            contacts, o = self.contacts(state, grounds)
            contact = self._contact_set(contacts)
            feet = np.vstack([c.contact_points() for c in contacts]) + o
        m, c = state.mass, state.com
        gravity_force = m * GRAVITY
        w_grav = gravity_wrench(m, c, o)
        stance = self._stance_rows(contact, state, o, feet)
        rows, row_offsets, weight = stance.rows, stance.row_offsets, stance.weight
        # the contact wrench about o is -(w_ext + w_grav); contact rows: H w <= h_c
        h = row_offsets + weight * (rows @ w_grav)
        A = -rows @ shift_matrix(c - o)
        polygon = stance.polygon + o[:2]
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
            base_stiffness=stance.base_stiffness,
            compliance=stance.compliance,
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


@dataclass(frozen=True)
class _StanceRows:
    """One stance's rows (see :meth:`BaseEvaluator._build_rows`), kept with its contact set."""

    contact: ContactWrenchSet
    rows: np.ndarray
    row_offsets: np.ndarray
    weight: np.ndarray
    base_stiffness: np.ndarray | None
    compliance: StanceCompliance | None
    polygon: np.ndarray


MAX_SLIP_SET = 4
"""Most feet sliding together that the shared-load rows consider (every set up to this size) [-].

Feet slide together more often than alone (a push's two front feet, a pull's two hind feet), and
together each sheds less than alone; sets are counted from one foot up, singles first."""


@lru_cache(maxsize=16)
def _slip_sets(n: int, largest: int) -> tuple[tuple[int, ...], ...]:
    """Every set of up to ``largest`` of ``n`` feet, the single feet first, in order."""
    return tuple(feet for r in range(1, min(n, largest) + 1) for feet in combinations(range(n), r))


def least_norm_weight_sharing(foot_points: np.ndarray, com: np.ndarray, mass: float) -> np.ndarray:
    """The ground's forces that hold the weight as vertical forces of least norm [N], (n, 3).

    The three static equations vertical forces can meet (total weight, moments about x and y
    at the centre of gravity), solved in the least-norm sense: the sharing the simulation's
    stand controller feeds forward (:func:`steadyarm.sim.stance.stance_feedforward`).
    """
    p = foot_points - com
    A = np.vstack([np.ones(len(p)), p[:, 1], -p[:, 0]])
    f = np.zeros((len(p), 3))
    f[:, 2] = np.linalg.pinv(A) @ np.array([mass * -GRAVITY[2], 0.0, 0.0])
    return f


def _geometry(contact: ContactSurface) -> np.ndarray:
    """A contact's points and its normal at each, shape (m, 6) [m, -]: what the cache compares."""
    p = contact.contact_points()
    return np.hstack([p, np.broadcast_to(contact.normal, p.shape)])


def _ro(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a
