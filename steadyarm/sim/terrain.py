"""The ground of a simulation scenario: a tilted floor, steps under some feet, and the pose on it.

One source of truth: the scenario's ``ground`` (:attr:`StanceParams.ground`, what the model is
told) is also what MuJoCo is given. :func:`terrain_of` reads it into a :class:`Terrain`:

* one :class:`~steadyarm.params.FootGround` (or one per foot with a common normal) whose
  normal is tilted: the floor is the plane through the world origin with that normal. A robot
  on point or sphere feet is put on it tilted with it, its joints as on flat ground
  (:func:`place_on_slope`); a robot on soles stands upright with its soles turned onto the
  slope by its legs (:func:`place_upright_on_slope`: tilted with the ground, a humanoid's centre
  of gravity 0.68 m up moves 0.68 sin 15 deg = 0.18 m, beyond its 0.17 m soles);
* per-foot heights on flat ground: a foot whose ground is higher than 0 stands on a step, a box
  whose top is at that height under the foot (:func:`add_to_spec`); the standing pose gets those
  feet raised by :func:`~steadyarm.sim.leg_ik.move_feet`, the base and the other feet fixed.

Frames: world axes, z up; heights [m] are world z.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin

from steadyarm.errors import ConfigError
from steadyarm.params import FootGround, ground_params
from steadyarm.robot import Robot
from steadyarm.sim.contact_settings import make_ground
from steadyarm.sim.leg_ik import move_feet

STEP_MARGIN = 0.12
"""How far a step's top reaches beyond the feet standing on it, horizontally [m]."""
STEP_PREFIX = "terrain_step_"
"""Name prefix of the step boxes added to the world."""
FLAT_NORMAL = (0.0, 0.0, 1.0)
SLOPE_POSES = ("tilted", "upright")
"""How a robot stands on a slope (scenario key ``slope_pose``)."""


@dataclass(frozen=True)
class Terrain:
    """What the simulated ground looks like.

    Attributes:
        normal: Unit normal of the floor, world axes [-], (3,); the floor is the plane through
            the world origin with this normal.
        step_heights: Height of the ground under each foot above the floor [m], (n_feet,);
            0 where the foot stands on the floor. Only on a flat floor.
        slope_pose: ``tilted``, ``upright`` (:data:`SLOPE_POSES`), or None: upright on soles,
            else tilted.
    """

    normal: tuple[float, float, float] = FLAT_NORMAL
    step_heights: tuple[float, ...] = ()
    slope_pose: str | None = None

    def __post_init__(self) -> None:
        """Check ``slope_pose``."""
        if self.slope_pose is not None and self.slope_pose not in SLOPE_POSES:
            raise ConfigError("slope_pose", self.slope_pose, f"one of {', '.join(SLOPE_POSES)}")

    @property
    def tilted(self) -> bool:
        """The floor is not horizontal."""
        return self.normal[2] < 1.0 - 1e-12

    @property
    def has_steps(self) -> bool:
        """Some foot stands on a step."""
        return any(h > 0.0 for h in self.step_heights)

    @property
    def flat(self) -> bool:
        """Flat floor at z = 0 under every foot (the scene every other scenario has)."""
        return not self.tilted and not self.has_steps

    def foot_planes(self, n_feet: int) -> tuple[np.ndarray, np.ndarray]:
        """Each foot's ground plane: unit normals (n_feet, 3), offsets ``n . x`` [m] (n_feet,)."""
        normals = np.tile(np.asarray(self.normal, dtype=float), (n_feet, 1))
        offsets = np.zeros(n_feet)
        if self.step_heights:
            offsets[:] = self.step_heights
        return normals, offsets


def terrain_of(
    ground: FootGround | Sequence[FootGround] | None, n_feet: int, slope_pose: str | None = None
) -> Terrain:
    """The simulated terrain of a scenario's ``ground`` (see the module docstring).

    Raises:
        ConfigError: Feet on different normals, a step on a tilted floor, a height below the
            floor, or a list that is not one ground per foot.
    """
    value = ground_params(ground)
    if value is None:
        return Terrain(slope_pose=slope_pose)
    grounds = (value,) * n_feet if isinstance(value, FootGround) else tuple(value)
    if len(grounds) != n_feet:
        raise ConfigError("ground", len(grounds), f"one ground per configured foot ({n_feet})")
    normals = {g.normal for g in grounds}
    if len(normals) != 1:
        raise ConfigError("ground", sorted(normals), "one normal for every foot in a simulation")
    normal = normals.pop()
    heights = tuple(0.0 if g.height is None else float(g.height) for g in grounds)
    if min(heights) < 0.0:
        raise ConfigError("ground.height", min(heights), "heights >= 0 (the floor is at 0)")
    if any(h > 0 for h in heights) and normal[2] < 1.0 - 1e-12:
        raise ConfigError("ground", "steps on a slope", "steps on a flat floor only")
    steps = heights if any(h > 0 for h in heights) else ()
    return Terrain(normal=normal, step_heights=steps, slope_pose=slope_pose)


def slope_rotation(normal: Sequence[float] | np.ndarray) -> np.ndarray:
    """The smallest rotation taking world z to ``normal`` [-], (3, 3)."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, n)
    s = float(np.linalg.norm(axis))
    if s < 1e-12:
        return np.eye(3)
    angle = float(np.arctan2(s, float(z @ n)))
    return np.asarray(pin.exp3(axis / s * angle))


def place_on_slope(robot: Robot, q: np.ndarray, normal: Sequence[float] | np.ndarray) -> np.ndarray:
    """``q`` tilted with a floor of unit ``normal`` through the origin, its lowest contact on it.

    The whole standing pose is rotated about the world origin by :func:`slope_rotation`
    (joints unchanged: feet coplanar on flat ground stay coplanar on the slope), then moved
    along the normal until its lowest contact point lies on the plane.

    Args:
        robot: The robot.
        q: A standing configuration on flat ground (Pinocchio order).
        normal: Unit floor normal, world axes [-].

    Returns:
        The configuration on the slope.
    """
    q = robot.check_configuration(q).copy()
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    R = slope_rotation(n)
    M = pin.XYZQUATToSE3(q[:7])
    placed = pin.SE3(R, np.zeros(3)) * M
    q[:7] = pin.SE3ToXYZQUAT(placed)
    q[:3] -= plane_distance(robot, q, n).min() * n
    return q


def plane_distance(robot: Robot, q: np.ndarray, normal: Sequence[float] | np.ndarray) -> np.ndarray:
    """Distance of each contact to the plane of unit ``normal`` through the origin [m].

    A sphere's nearest point to a tilted plane is its centre minus radius times the normal (not
    its lowest point); a point foot's and a sole's corners are taken as they are. Rows as
    :meth:`Robot.contact_points`.
    """
    n = np.asarray(normal, dtype=float)
    points = robot.contact_points(q)
    rows = _points_per_foot(robot)
    radius = np.zeros(len(points))
    for foot, r in zip(robot.feet, rows, strict=True):
        if foot.sole is None:
            radius[r] = foot.radius
    centres = points.copy()
    centres[:, 2] += radius  # contact_points gives a sphere's lowest point
    return np.asarray(centres @ n - radius)


def stand_on_terrain(robot: Robot, q: np.ndarray, terrain: Terrain) -> np.ndarray:
    """``q`` standing on ``terrain``: raised onto its steps, or tilted onto its slope.

    On steps, the feet whose ground is higher are moved straight up by their step's height
    (:func:`~steadyarm.sim.leg_ik.move_feet`: base and other feet fixed, a sole kept level);
    then the lowest foot is put on the floor (z = 0).

    Raises:
        ConfigError: A raised foot cannot reach its step.
    """
    q = robot.put_on_ground(q, 0.0)
    if terrain.has_steps:
        moves = {i: np.array([0.0, 0.0, h]) for i, h in enumerate(terrain.step_heights) if h > 0.0}
        q = move_feet(robot, q, moves)
        low = [i for i, h in enumerate(terrain.step_heights) if h == 0.0]
        if low:
            points = robot.contact_points(q)
            per_foot = _points_per_foot(robot)
            z = min(float(np.min(points[per_foot[i], 2])) for i in low)
            q[2] -= z
    if terrain.tilted:
        pose = terrain.slope_pose
        if pose is None:
            pose = "upright" if any(f.sole is not None for f in robot.feet) else "tilted"
        if pose == "upright":
            q = place_upright_on_slope(robot, q, terrain.normal)
        else:
            q = place_on_slope(robot, q, terrain.normal)
    return q


def place_upright_on_slope(
    robot: Robot, q: np.ndarray, normal: Sequence[float] | np.ndarray
) -> np.ndarray:
    """``q`` with its base as it is and every foot turned and moved onto a slope.

    Each foot's contact point moves vertically onto the plane of unit ``normal`` through the
    lowest of them (the others move up: a leg bent to stand has more travel up than down;
    G1's knee at 0.6 rad leaves its foot under 3 cm to go down); a sole also turns by
    :func:`slope_rotation` about its centre; by leg IK;
    then the robot moves along the normal until its lowest contact point lies on the plane of
    ``normal`` through the world origin (the simulated floor).

    Raises:
        ConfigError: A foot cannot reach its place on the slope.
    """
    q = robot.check_configuration(q).copy()
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    points = robot.foot_points(data)
    mean = points.mean(axis=0)
    # height of the plane through the mean at each foot's x, y: n . (p - mean) = 0
    dz = -((points[:, :2] - mean[:2]) @ n[:2]) / n[2] - (points[:, 2] - mean[2])
    dz -= dz.min()  # the plane through the lowest foot instead: no foot moves down
    R = slope_rotation(n)
    moves = {i: np.array([0.0, 0.0, dz[i]]) for i in range(len(points))}
    q = move_feet(robot, q, moves, turns={i: R for i in range(len(points))})
    q[:3] -= plane_distance(robot, q, n).min() * n
    return q


def _points_per_foot(robot: Robot) -> list[list[int]]:
    """Rows of :meth:`Robot.contact_points` that belong to each foot."""
    out, k = [], 0
    for foot in robot.feet:
        n = 1 if foot.sole is None else 4
        out.append(list(range(k, k + n)))
        k += n
    return out


def add_to_spec(spec: mujoco.MjSpec, robot: Robot, q: np.ndarray, terrain: Terrain) -> None:
    """Tilt the floor planes of ``spec`` and add a step box under every raised foot.

    Args:
        spec: The scene's spec before its final compile (``build_scene``'s ``edit_spec``).
        robot: The robot.
        q: The standing configuration on the terrain (:func:`stand_on_terrain`).
        terrain: The terrain.
    """
    if terrain.tilted:
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, slope_rotation(terrain.normal).ravel())
        for g in spec.worldbody.geoms:
            if g.type == mujoco.mjtGeom.mjGEOM_PLANE:
                g.quat = quat
    if not terrain.has_steps:
        return
    points = robot.contact_points(q)
    per_foot = _points_per_foot(robot)
    floor = next((g for g in spec.worldbody.geoms if g.type == mujoco.mjtGeom.mjGEOM_PLANE), None)
    by_height: dict[float, list[int]] = {}
    for i, h in enumerate(terrain.step_heights):
        if h > 0.0:
            by_height.setdefault(h, []).append(i)
    for k, (h, feet) in enumerate(sorted(by_height.items())):
        xy = points[[r for i in feet for r in per_foot[i]], :2]
        lo, hi = xy.min(axis=0) - STEP_MARGIN, xy.max(axis=0) + STEP_MARGIN
        g = spec.worldbody.add_geom()
        g.name = f"{STEP_PREFIX}{k}"
        g.type = mujoco.mjtGeom.mjGEOM_BOX
        g.size = [(hi[0] - lo[0]) / 2, (hi[1] - lo[1]) / 2, h / 2]
        g.pos = [(hi[0] + lo[0]) / 2, (hi[1] + lo[1]) / 2, h / 2]
        g.rgba = [0.45, 0.45, 0.5, 1.0]
        if floor is not None:
            g.friction = floor.friction
            g.solref, g.solimp = floor.solref, floor.solimp
        make_ground(g)
