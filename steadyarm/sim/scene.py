"""A MuJoCo scene for a steadyarm :class:`~steadyarm.robot.Robot`, and the state maps between them.

An MJCF description is used as it is (its actuators are replaced by torque motors and a floor is
added when it has none). In either, only the configured feet's geoms touch the floor (every
plane of the world): the robot's other collision shapes are kept off it
(:func:`~steadyarm.sim.contact_settings.keep_off_ground`), so the simulated support is the one
the model assumes. A URDF is compiled by MuJoCo after its mesh geoms are dropped: the
primitive collision shapes stay, a free joint goes on the root link and fixed links stay bodies
(``fusestatic`` off) so that every Pinocchio frame has a MuJoCo body to hang forces on.

Conventions (see ``NOTES.md``):

* Pinocchio's free-flyer quaternion is (x, y, z, w); MuJoCo's is (w, x, y, z).
* Pinocchio's free-flyer linear velocity is in the base frame, MuJoCo's in the world frame
  (``v_pin = R^T v_mj``); the angular velocity is in the base frame in both.
* Joints are matched by name (:func:`~steadyarm.sim.mujoco_state.joint_map`; the maps, the one
  conversion in the package, are :class:`~steadyarm.sim.mujoco_state.JointMap`); actuator ``k``
  drives Pinocchio velocity index ``6 + k``, so a Pinocchio joint-torque vector ``tau[6:]`` can
  be written to ``data.ctrl`` as it is.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from steadyarm.errors import ConfigError, RobotDescriptionError
from steadyarm.robot import Robot
from steadyarm.robot.builtin import BUILTIN_ROBOTS, builtin_paths
from steadyarm.sim.contact_settings import (
    NOSLIP_ITERATIONS,
    apply_recommended,
    keep_off_ground,
    make_ground,
)
from steadyarm.sim.mujoco_state import JointMap, joint_map, quat_wxyz_to_matrix

MIN_FOOT_RADIUS = 1e-3
"""Radius given to the sphere of a point foot (radius 0 in the configuration) [m]."""
SOLE_THICKNESS = 0.01
"""Thickness of the box a sole foot gets, above its sole plane [m]."""
SOLE_SOLREF = (0.005, 1.0)
"""MuJoCo ``solref`` (time constant [s], damping ratio [-]) of a sole box's contacts.

The model takes a sole as a rigid plate on a rigid floor; MuJoCo's default time constant
(0.02 s) lets a loaded humanoid sole sink and roll 1.1-1.5 deg towards its toes while the
leg joints hardly move (g1: the body pitches and the limit at the pose falls). 0.005 s is
stiffer by 16 in stiffness (k ~ 1 / timeconst^2) and still at least 2x the physics step
(0.001 s or less, :class:`SceneOptions`), below which MuJoCo's ``refsafe`` clamps it (MuJoCo
Menagerie's Spot feet use 0.004 s). The sole wins the contact's parameters (priority 1), so
the floor and any step it stands on use these. Point feet keep their description's own.
Standing, g1's soles sink 0.06 mm (0.56 mm at 0.02 s)."""
ARM_ARMATURE = 0.02
"""Reflected rotor inertia of every non-leg joint in the simulation (the runner's and the
real-time backend's scenes, and the runner's Pinocchio model) [kg m^2]. Geared arm motors have it
(a 100:1 gear turns 2e-6 kg m^2 of rotor into 0.02); without it the wrist roll (8e-4 kg m^2 of
link) is unstable at 1 kHz under the impedance's explicit damping."""


@dataclass(frozen=True)
class SceneOptions:
    """How the MuJoCo scene is built.

    Attributes:
        timestep: Physics step [s]; 0.001 (1 kHz) or smaller.
        friction: Sliding friction coefficient of the floor and the feet [-]. The feet win MuJoCo's
            friction mixing (priority 1), so both are set.
        noslip_iterations: MuJoCo noslip solver iterations; about 10 removes the creep of soft
            contacts under sustained tangential load [-]. The other contact options are the
            recommended ones (:mod:`~steadyarm.sim.contact_settings`).
        foot_condim: Contact dimensionality of the feet; 3 is a point contact with Coulomb
            friction, what the quasi-static model assumes [-].
        leg_armature: Reflected rotor inertia added to every leg joint [kg m^2]; 0.05 lets the stiff
            stance gains run at 1 kHz with explicit PD.
        arm_armature: Reflected rotor inertia added to every other joint [kg m^2].
        self_collision: Keep collisions between the robot's own geoms. Off by default for URDFs,
            whose primitive stand-ins for dropped meshes overlap; MJCF contact settings are kept.
        actuator_limits: Keep the description's joint force ranges (URDF ``effort``, MJCF
            ``actuatorfrcrange``); False lets every motor give any torque, e.g. to measure what
            the base alone can hold.
    """

    timestep: float = 0.001
    friction: float = 0.6
    noslip_iterations: int = NOSLIP_ITERATIONS
    foot_condim: int = 3
    leg_armature: float = 0.05
    arm_armature: float = 0.0
    self_collision: bool = False
    actuator_limits: bool = True

    def __post_init__(self) -> None:
        if not 0 < self.timestep <= 0.001:
            raise ConfigError("timestep", self.timestep, "a step in (0, 0.001] s (1 kHz or faster)")
        if not self.friction > 0:
            raise ConfigError("friction", self.friction, "a friction coefficient > 0")
        if self.noslip_iterations < 0:
            raise ConfigError("noslip_iterations", self.noslip_iterations, "an integer >= 0")
        if self.foot_condim not in (1, 3, 4, 6):
            raise ConfigError("foot_condim", self.foot_condim, "one of 1, 3, 4, 6")
        if self.leg_armature < 0 or self.arm_armature < 0:
            raise ConfigError("armature", (self.leg_armature, self.arm_armature), "values >= 0")


@dataclass(frozen=True)
class Scene:
    """A compiled MuJoCo model of a robot on a flat floor at z = 0.

    ``model`` and ``data`` are MuJoCo's own (mutable) objects; the scene only fixes which ones
    belong together and how to read them.

    Attributes:
        model: The compiled ``mujoco.MjModel``.
        data: Its ``mujoco.MjData``.
        robot: The steadyarm robot the scene was built for.
        joints: Index maps between MuJoCo and Pinocchio states.
        options: How the scene was built.
        root_body_id: MuJoCo body carrying the free joint [-].
        foot_geom_ids: MuJoCo geom of each configured foot, shape (n_feet,) [-]: a sphere, or
            for a sole a box whose bottom face is the sole.
        ee_body_id: MuJoCo body the end-effector point is fixed to [-].
        ee_point_in_body: End-effector point in that body's frame, shape (3,) [m].
        leg_joint_idx: Positions in :attr:`JointMap.names` (= actuator indices) of the leg
            joints: the joints between the base and a foot, shape (n_leg,) [-].
        arm_joint_idx: Actuator indices of the arm joints in ``robot.arm_joints`` order,
            shape (n_arm,) [-].
        other_joint_idx: Actuator indices of the remaining joints (grippers, ...) [-].
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    robot: Robot
    joints: JointMap
    options: SceneOptions
    root_body_id: int
    foot_geom_ids: np.ndarray
    ee_body_id: int
    ee_point_in_body: np.ndarray
    leg_joint_idx: np.ndarray
    arm_joint_idx: np.ndarray
    other_joint_idx: np.ndarray

    @property
    def n_actuators(self) -> int:
        """Number of motors, one per 1-DOF joint [-]."""
        return len(self.joints.names)

    def ee_point_world(self) -> np.ndarray:
        """End-effector point in the world from the current ``data`` (after kinematics) [m]."""
        b = self.ee_body_id
        return self.data.xpos[b] + self.data.xmat[b].reshape(3, 3) @ self.ee_point_in_body

    def foot_centres_world(self) -> np.ndarray:
        """Centres of the foot geoms in the world, shape (n_feet, 3) [m]."""
        return self.data.geom_xpos[self.foot_geom_ids].copy()

    def foot_depths(self) -> np.ndarray:
        """How far each foot geom reaches below its centre, world z, (n_feet,) [m].

        A sphere's radius; for a sole's box, its extent along world z at its orientation.
        """
        return foot_depths(self.model, self.data, self.foot_geom_ids)

    def foot_points_world(self) -> np.ndarray:
        """Lowest points of the foot geoms (contact points on flat ground), (n_feet, 3) [m]."""
        p = self.data.geom_xpos[self.foot_geom_ids].copy()
        p[:, 2] -= self.foot_depths()
        return p

    def base_rotation(self) -> np.ndarray:
        """Orientation of the root body in the world, shape (3, 3) [-]."""
        return self.data.xmat[self.root_body_id].reshape(3, 3).copy()


def foot_depths(model: mujoco.MjModel, data: mujoco.MjData, geoms: np.ndarray) -> np.ndarray:
    """Extent below the centre along world z of sphere and box geoms ``geoms`` [m]."""
    size = model.geom_size[geoms]
    depth = size[:, 0].copy()
    box = model.geom_type[geoms] == mujoco.mjtGeom.mjGEOM_BOX
    if np.any(box):
        z_row = data.geom_xmat[geoms[box]].reshape(-1, 3, 3)[:, 2, :]
        depth[box] = np.einsum("ij,ij->i", np.abs(z_row), size[box])
    return np.asarray(depth)


def mj_to_pin_q(scene: Scene, qpos: np.ndarray) -> np.ndarray:
    """Pinocchio configuration from MuJoCo's ``qpos`` (see :meth:`JointMap.to_pin_q`)."""
    return scene.joints.to_pin_q(qpos)


def mj_to_pin_v(scene: Scene, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
    """Pinocchio velocity from MuJoCo's ``qpos``, ``qvel`` (see :meth:`JointMap.to_pin_v`)."""
    return scene.joints.to_pin_v(qpos, qvel)


def pin_to_mj_q(scene: Scene, q: np.ndarray) -> np.ndarray:
    """MuJoCo ``qpos`` from a Pinocchio configuration (see :meth:`JointMap.to_mj_q`)."""
    return scene.joints.to_mj_q(q)


def pin_to_mj_v(scene: Scene, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """MuJoCo ``qvel`` from a Pinocchio state (see :meth:`JointMap.to_mj_v`)."""
    return scene.joints.to_mj_v(q, v)


def settle(scene: Scene, q: np.ndarray | None = None, *, on_floor: bool = True) -> np.ndarray:
    """Reset the simulation to ``q`` with the lowest foot sphere touching the floor.

    The base is moved vertically so that the lowest point of the lowest foot sphere is at z = 0;
    velocities, controls and applied forces are zeroed and ``mj_forward`` is run.

    Args:
        scene: The scene; its ``data`` is overwritten.
        q: Pinocchio configuration; the robot's default pose when None.
        on_floor: Move the base to put the lowest foot on z = 0; False keeps ``q`` as it is
            (a pose already placed on a slope or a step, :mod:`steadyarm.sim.terrain`).

    Returns:
        The configuration actually set (Pinocchio ordering), base height adjusted [m].
    """
    robot = scene.robot
    q = robot.check_configuration(robot.pose() if q is None else q).copy()
    m, d = scene.model, scene.data
    mujoco.mj_resetData(m, d)
    d.qpos[:] = scene.joints.to_mj_q(q)
    mujoco.mj_kinematics(m, d)
    if on_floor:
        q[2] -= float(np.min(scene.foot_points_world()[:, 2]))
    d.qpos[:] = scene.joints.to_mj_q(q)
    mujoco.mj_forward(m, d)
    return q


def build_scene(
    robot: Robot,
    options: SceneOptions | None = None,
    description: str | Path | None = None,
    edit_spec: Callable[[mujoco.MjSpec], None] | None = None,
) -> Scene:
    """Build the MuJoCo scene of ``robot``: the robot, its foot spheres, motors and a floor.

    Args:
        robot: The robot; its description file is read again (by MuJoCo this time).
        options: How to build the scene; defaults when None.
        description: The URDF or MJCF file ``robot`` was loaded from; needed unless the robot is
            built in (a :class:`Robot` does not keep its file path).
        edit_spec: Called with the MuJoCo spec just before the final compile, to add task
            geometry (walls, handles, payloads) to the world.

    Returns:
        The compiled scene, at MuJoCo's reference configuration (call :func:`settle`).

    Raises:
        RobotDescriptionError: MuJoCo cannot compile the description, or its joints do not match
            the Pinocchio model's.
    """
    options = options or SceneOptions()
    path = description_path(robot, description)
    spec = _load_spec(path)
    root = _root_body(spec, path)
    for key in list(spec.keys):
        spec.delete(key)  # keyframes index the description's qpos and ctrl, which change here
    _lock_joints(spec, robot)
    leg_names = leg_joint_names(robot)
    _set_physics(spec, options, leg_names)
    model_pin = robot.model
    names = tuple(str(model_pin.names[i]) for i in range(2, model_pin.njoints))
    _add_motors(spec, names)
    mj_model = _compile(spec, path)
    try:
        joints = joint_map(robot, mj_model, exact=True)
    except ConfigError as e:
        raise RobotDescriptionError(f"{robot.name}: joints of MuJoCo and Pinocchio: {e}") from e
    root_id = int(mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_BODY, root.name))
    locate = _FrameLocator(robot, mj_model, joints, root_id)
    foot_names = _add_feet(spec, robot, options, locate)
    robot_geoms = [g for b in spec.worldbody.find_all(mujoco.mjtObj.mjOBJ_BODY) for g in b.geoms]
    if not options.self_collision and path.suffix.lower() == ".urdf":
        # bit 2: robot geoms meet the world's own geoms, never each other
        for g in robot_geoms:
            g.contype, g.conaffinity = 2, 0
        for g in spec.worldbody.geoms:
            g.contype, g.conaffinity = 1, 2
    # only the configured feet touch the floor: the support the model assumes
    keep_off_ground(robot_geoms, foot_names)
    for g in spec.worldbody.geoms:
        if g.type == mujoco.mjtGeom.mjGEOM_PLANE:
            make_ground(g)
    ee_body, ee_point = locate(robot.ee_frame_id, robot.ee_offset)
    if edit_spec is not None:
        edit_spec(spec)
    mj_model = _compile(spec, path)
    foot_ids = np.array(
        [mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in foot_names], dtype=int
    )
    arm_names = set(robot.arm_joints)
    leg_idx = np.array([k for k, n in enumerate(names) if n in leg_names], dtype=int)
    arm_idx = np.array([names.index(n) for n in robot.arm_joints], dtype=int)
    other_idx = np.array(
        [k for k, n in enumerate(names) if n not in leg_names and n not in arm_names], dtype=int
    )
    for a in (foot_ids, ee_point, leg_idx, arm_idx, other_idx):
        a.setflags(write=False)
    return Scene(
        model=mj_model,
        data=mujoco.MjData(mj_model),
        robot=robot,
        joints=joints,
        options=options,
        root_body_id=root_id,
        foot_geom_ids=foot_ids,
        ee_body_id=ee_body,
        ee_point_in_body=ee_point,
        leg_joint_idx=leg_idx,
        arm_joint_idx=arm_idx,
        other_joint_idx=other_idx,
    )


def _set_physics(spec: mujoco.MjSpec, options: SceneOptions, leg_names: set[str]) -> None:
    """Armature, actuator limits, solver and contact options, a floor when there is none."""
    for j in spec.joints:
        if j.type == mujoco.mjtJoint.mjJNT_FREE:
            continue
        j.armature = options.leg_armature if j.name in leg_names else options.arm_armature
        if not options.actuator_limits:
            j.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
    opt = spec.option
    opt.timestep = options.timestep
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST  # the stance's implicit damping
    apply_recommended(spec, noslip_iterations=options.noslip_iterations)
    if not _has_floor(spec):
        floor = spec.worldbody.add_geom()
        floor.name = "floor"
        floor.type = mujoco.mjtGeom.mjGEOM_PLANE
        floor.size = [0.0, 0.0, 0.05]
        floor.rgba = [0.3, 0.35, 0.4, 1.0]
    for g in spec.worldbody.geoms:
        if g.type == mujoco.mjtGeom.mjGEOM_PLANE:
            g.friction = [options.friction, g.friction[1], g.friction[2]]


def _add_motors(spec: mujoco.MjSpec, names: tuple[str, ...]) -> None:
    """Replace the description's actuators by one torque motor per joint, in ``names`` order."""
    for a in list(spec.actuators):
        spec.delete(a)
    for name in names:
        act = spec.add_actuator()
        act.name = name
        act.target = name
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.gainprm[0] = 1.0  # motor: force = ctrl [N m or N]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE


class _FrameLocator:
    """Where Pinocchio frames sit in MuJoCo bodies: both models at the neutral configuration."""

    def __init__(self, robot: Robot, m: mujoco.MjModel, joints: JointMap, root_id: int) -> None:
        self.robot, self.model, self.root_id = robot, m, root_id
        self.data = mujoco.MjData(m)
        q0 = pin.neutral(robot.model)
        self.data.qpos[:] = joints.to_mj_q(q0)
        mujoco.mj_kinematics(m, self.data)
        pin.framesForwardKinematics(robot.model, robot.data, q0)
        self.body_names = [m.body(i).name for i in range(m.nbody)]

    def __call__(self, frame_id: int, offset: np.ndarray) -> tuple[int, np.ndarray]:
        """MuJoCo body of a frame and the point ``offset`` [m] (frame axes) in that body [m]."""
        d = self.data
        b = _body_of_frame(self.robot, frame_id, self.model, self.body_names, self.root_id)
        p = self.robot.data.oMf[frame_id].act(offset)
        R = d.xmat[b].reshape(3, 3)
        return b, R.T @ (p - d.xpos[b])

    def rotation(self, frame_id: int) -> np.ndarray:
        """Orientation of a frame in its MuJoCo body, (3, 3) [-]."""
        b = _body_of_frame(self.robot, frame_id, self.model, self.body_names, self.root_id)
        R = self.data.xmat[b].reshape(3, 3)
        return np.asarray(R.T @ self.robot.data.oMf[frame_id].rotation)


def _add_feet(
    spec: mujoco.MjSpec, robot: Robot, options: SceneOptions, locate: _FrameLocator
) -> list[str]:
    """A contact sphere at each configured foot (the description's own when it has one there).

    Returns:
        The names of the foot geoms, in ``robot.feet`` order.
    """
    names = []
    for i, foot in enumerate(robot.feet):
        if foot.sole is not None:
            names.append(_add_sole(spec, i, foot.frame_id, foot.offset, foot.sole, options, locate))
            continue
        b, centre = locate(foot.frame_id, foot.offset)
        radius = max(foot.radius, MIN_FOOT_RADIUS)
        body = spec.body(locate.body_names[b])
        g = _find_sphere(body, centre, radius)
        if g is None:
            g = body.add_geom()
            g.name = f"steadyarm_foot_{i}"
            g.type = mujoco.mjtGeom.mjGEOM_SPHERE
            g.size = [radius, 0.0, 0.0]
            g.pos = centre
            g.mass = 0.0
            g.rgba = [0.9, 0.5, 0.1, 1.0]
        if not g.name:
            g.name = f"steadyarm_foot_{i}"
        g.priority = 1
        g.condim = options.foot_condim
        g.friction = [options.friction, g.friction[1], g.friction[2]]
        names.append(g.name)
    return names


def _add_sole(
    spec: mujoco.MjSpec,
    i: int,
    frame_id: int,
    offset: np.ndarray,
    sole: tuple[float, float],
    options: SceneOptions,
    locate: _FrameLocator,
) -> str:
    """A box on the foot frame whose bottom face is the sole (MuJoCo touches it at its corners)."""
    above = np.asarray(offset) + np.array([0.0, 0.0, SOLE_THICKNESS / 2])
    b, centre = locate(frame_id, above)
    R = locate.rotation(frame_id)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, R.ravel())
    g = spec.body(locate.body_names[b]).add_geom()
    g.name = f"steadyarm_foot_{i}"
    g.type = mujoco.mjtGeom.mjGEOM_BOX
    g.size = [sole[0] / 2, sole[1] / 2, SOLE_THICKNESS / 2]
    g.pos = centre
    g.quat = quat
    g.mass = 0.0
    g.rgba = [0.9, 0.5, 0.1, 1.0]
    g.priority = 1
    g.condim = options.foot_condim
    g.friction = [options.friction, g.friction[1], g.friction[2]]
    g.solref = list(SOLE_SOLREF)
    return str(g.name)


def description_path(robot: Robot, description: str | Path | None = None) -> Path:
    """Description file of ``robot``: ``description`` if given, else the file it was loaded from.

    Raises:
        RobotDescriptionError: No file given for a robot that is not built in, or no such file.
    """
    if description is None and robot.description is not None:
        description = robot.description  # a user's spot-arm.xml is not the built-in's
    if description is None:
        if robot.name not in BUILTIN_ROBOTS:
            raise RobotDescriptionError(
                f"robot {robot.name!r}: give the description file to build a MuJoCo scene; "
                f"built-in robots: {sorted(BUILTIN_ROBOTS)}"
            )
        return builtin_paths(robot.name)[0]
    path = Path(description)
    if not path.is_file():
        raise RobotDescriptionError(f"description {str(path)!r}: no such file")
    return path


def _load_spec(path: Path) -> mujoco.MjSpec:
    suffix = path.suffix.lower()
    try:
        if suffix == ".urdf":
            spec = mujoco.MjSpec.from_string(_urdf_without_meshes(path))
            spec.compiler.fusestatic = False  # keep fixed links: frames need bodies
            # masses from <inertial> only, as Pinocchio reads them
            spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
            spec.compiler.balanceinertia = True
            spec.modelname = path.stem
        else:
            spec = mujoco.MjSpec.from_file(str(path))
    except ValueError as e:
        raise RobotDescriptionError(f"description {str(path)!r}: MuJoCo: {e}") from e
    return spec


def _urdf_without_meshes(path: Path) -> str:
    """URDF text with visuals and mesh collisions removed and degenerate inertias repaired."""
    try:
        root = ET.fromstring(path.read_text())
    except (OSError, ET.ParseError) as e:
        raise RobotDescriptionError(f"description {str(path)!r}: {e}") from e
    for link in root.iter("link"):
        for el in list(link.findall("visual")):
            link.remove(el)
        for el in list(link.findall("collision")):
            if el.find("geometry/mesh") is not None:
                link.remove(el)
        inertia = link.find("inertial/inertia")
        if inertia is not None:
            keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
            xx, xy, xz, yy, yz, zz = (float(inertia.get(k, 0.0)) for k in keys)
            eig = np.linalg.eigvalsh(np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]))
            if eig.min() <= 0:
                # e.g. a 1e-6 kg dummy root link with all six entries 1e-6: keep the diagonal
                for k in ("ixy", "ixz", "iyz"):
                    inertia.set(k, "0")
                for k in ("ixx", "iyy", "izz"):
                    inertia.set(k, repr(max(float(inertia.get(k, 0.0)), 1e-9)))
    for tag in ("transmission", "gazebo"):
        for el in list(root.findall(tag)):
            root.remove(el)
    return ET.tostring(root, encoding="unicode")


def _root_body(spec: mujoco.MjSpec, path: Path) -> mujoco.MjsBody:
    bodies = list(spec.worldbody.bodies)
    if len(bodies) != 1:
        raise RobotDescriptionError(
            f"description {str(path)!r}: expected one root body in the world, got "
            f"{[b.name for b in bodies]}"
        )
    root = bodies[0]
    free = [j for j in root.joints if j.type == mujoco.mjtJoint.mjJNT_FREE]
    if not free:
        if list(root.joints):
            raise RobotDescriptionError(
                f"description {str(path)!r}: root body {root.name!r} has joints but no free joint"
            )
        root.add_freejoint()
    return root


def _lock_joints(spec: mujoco.MjSpec, robot: Robot) -> None:
    """Remove the configuration's locked joints, fixing each body at the locked value."""
    for name, value in robot.config.locked_joints.items():
        j = spec.joint(name)
        if j is None:
            raise RobotDescriptionError(f"locked joint {name!r} is not in the MuJoCo model")
        body = j.parent
        axis = np.asarray(j.axis, dtype=float)
        axis = axis / np.linalg.norm(axis)
        pos = np.asarray(j.pos, dtype=float)
        bquat = np.asarray(body.quat, dtype=float)
        bpos = np.asarray(body.pos, dtype=float)
        Rb = quat_wxyz_to_matrix(bquat)
        if j.type == mujoco.mjtJoint.mjJNT_HINGE:
            dq = np.empty(4)
            mujoco.mju_axisAngle2Quat(dq, axis, value)
            Rj = quat_wxyz_to_matrix(dq)
            # parent <- body: T_b * T(pos) * R * T(-pos)
            new_pos = bpos + Rb @ (pos - Rj @ pos)
            new_quat = np.empty(4)
            mujoco.mju_mulQuat(new_quat, bquat, dq)
        elif j.type == mujoco.mjtJoint.mjJNT_SLIDE:
            new_pos, new_quat = bpos + Rb @ (axis * value), bquat
        else:
            raise RobotDescriptionError(f"locked joint {name!r}: only hinge or slide joints")
        body.pos, body.quat = new_pos, new_quat
        for a in list(spec.actuators):
            if a.target == name:
                spec.delete(a)
        spec.delete(j)


def leg_joint_names(robot: Robot) -> set[str]:
    """Joints on the path from the base to a foot frame (:meth:`Robot.leg_joints`)."""
    return set(robot.leg_joints())


def _has_floor(spec: mujoco.MjSpec) -> bool:
    return any(g.type == mujoco.mjtGeom.mjGEOM_PLANE for g in spec.worldbody.geoms)


def _compile(spec: mujoco.MjSpec, path: Path) -> mujoco.MjModel:
    try:
        return spec.compile()
    except ValueError as e:
        raise RobotDescriptionError(f"description {str(path)!r}: MuJoCo: {e}") from e


def _body_of_frame(
    robot: Robot, frame_id: int, m: mujoco.MjModel, body_names: list[str], root_id: int
) -> int:
    """MuJoCo body of a Pinocchio frame: same name, else the body moved by its parent joint."""
    frame = robot.model.frames[frame_id]
    if frame.name in body_names:
        return body_names.index(frame.name)
    jid = frame.parentJoint
    if jid <= 1:
        return root_id
    name = str(robot.model.names[jid])
    j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
    if j < 0:
        raise RobotDescriptionError(f"frame {frame.name!r}: joint {name!r} not in MuJoCo model")
    return int(m.jnt_bodyid[j])


def _find_sphere(body: mujoco.MjsBody, centre: np.ndarray, radius: float) -> mujoco.MjsGeom | None:
    """A sphere geom of ``body`` at ``centre`` [m] with ``radius`` [m], within 1 mm."""
    for g in body.geoms:
        if (
            g.type == mujoco.mjtGeom.mjGEOM_SPHERE
            and np.linalg.norm(np.asarray(g.pos) - centre) < 1e-3
            and abs(g.size[0] - radius) < 1e-3
        ):
            return g
    return None
