"""Simulation scenarios: a frozen :class:`Scenario` read from YAML, and the task each one runs.

A scenario is data (dm_control's "task as data"): the robot, its start pose, the task and its
parameters, the floor friction, the limiter settings, the loop rates, the duration and the seed.
:func:`load_scenario` validates every key when the file is read; a wrong key or value raises
:class:`~steadyarm.errors.ConfigError` naming the field (``task.wall_distance``), the value and
what was expected.

Schema (every key but ``name``, ``robot`` and ``task.kind`` is optional)::

    name: push-wall                  # free text
    robot: spot-arm                  # built-in name, or {description: FILE, config: FILE}
                                     # (paths relative to the scenario file)
    start_pose: reach                # a pose name of the robot config, or
                                     # {pose: NAME, joints: {joint: rad}} (on top of the pose)
    task: {kind: push-wall, ...}     # one of TASK_KINDS with its parameters (TASK_PARAMETERS)
    friction: 0.6                    # floor and feet Coulomb coefficient [-]
    min_normal_force: 15.0           # every foot keeps this in the model [N]
    duration: 4.0                    # simulated time [s], settling included
    settle_time: 0.5                 # arm holds its start pose first; metrics start after [s]
    seed: 0                          # randomness (sensor noise, ...), passed to the tasks
    limiter:                         # or just `limiter: on` / `limiter: off`
      enabled: true
      limit_fraction: 0.85           # share of the quasi-static limit the arm may use [-]
      projection: task               # task | euclidean
      observer: momentum             # external torque observer by name
      friction_sides: 8
    rates: {physics_hz: 1000, arm_hz: 1000, base_hz: 200}
    impedance: {stiffness: [800, 800, 800], damping: [80, 80, 80],
                rot_stiffness: [30, 30, 30], rot_damping: [2, 2, 2], joint_damping: 0.5}
    faults:                          # fault injection (steadyarm.sim.faults), each kind once
      - {kind: torque_sensor, noise_std: 1.0, bias: 2.0}         # [N m], scalar or per joint
      - {kind: base_updates, delay: 0.05, drop_probability: 0.1,
         drop_windows: [[0.5, 1.0]]}                             # [s], [-], task time [s]
      - {kind: friction, true_friction: 0.4}                     # MuJoCo's floor [-]
      - {kind: payload, mass: 2.0}                               # unknown mass at the hand [kg]

Positions of the task geometry are given relative to the end effector's start point (after the
robot is put on the floor), so one scenario file works on every robot.

The tasks (:class:`Task` and its subclasses) live here too: each adds its geometry to the MuJoCo
spec before the scene is compiled, produces the end-effector target before each control tick
and tells the metrics what force the end effector exerts on the world (read from MuJoCo's
contacts and constraints: the controller never sees it).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import mujoco
import numpy as np
import yaml

from steadyarm.errors import ConfigError
from steadyarm.limiter.torque_instructor import EndEffectorTarget
from steadyarm.robot.config import finite_float
from steadyarm.sim.faults import FAULT_KINDS as FAULT_KINDS  # the schema's fault kinds
from steadyarm.sim.faults import Fault, parse_faults

TASK_KINDS = (
    "push-wall",
    "pull-handle",
    "press-table",
    "fast-swing",
    "surprise-bump",
    "lift-payload",
)
PROJECTIONS = ("task", "euclidean")

TOP_LEVEL_KEYS = (
    "name",
    "robot",
    "start_pose",
    "task",
    "friction",
    "min_normal_force",
    "duration",
    "settle_time",
    "seed",
    "limiter",
    "rates",
    "impedance",
    "faults",
)
LIMITER_KEYS = ("enabled", "limit_fraction", "projection", "observer", "friction_sides")
RATE_KEYS = ("physics_hz", "arm_hz", "base_hz")
IMPEDANCE_KEYS = ("stiffness", "damping", "rot_stiffness", "rot_damping", "joint_damping")

_Check = Callable[[str, Any], Any]


def _number(*, positive: bool = False, nonneg: bool = False) -> _Check:
    def check(where: str, value: Any) -> float:
        return finite_float(where, value, positive=positive, nonneg=nonneg)

    return check


def _vector3(unit: bool = False) -> _Check:
    def check(where: str, value: Any) -> tuple[float, float, float]:
        if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != 3:
            raise ConfigError(where, value, "a list of 3 numbers")
        v = tuple(finite_float(f"{where}[{i}]", x) for i, x in enumerate(value))
        if unit:
            n = math.sqrt(sum(x * x for x in v))
            if n < 1e-9:
                raise ConfigError(where, value, "a non-zero direction")
            v = tuple(x / n for x in v)
        return (v[0], v[1], v[2])

    return check


def _positive3(where: str, value: Any) -> tuple[float, float, float]:
    v = _vector3()(where, value)
    if min(v) <= 0:
        raise ConfigError(where, value, "3 numbers > 0")
    return v


TASK_PARAMETERS: Mapping[str, Mapping[str, tuple[Any, _Check, str]]] = {
    "push-wall": {
        "direction": ((1.0, 0.0, 0.0), _vector3(unit=True), "push direction, world [-]"),
        "wall_distance": (0.08, _number(positive=True), "gripper sphere to wall at start [m]"),
        "target_depth": (0.25, _number(nonneg=True), "impedance target behind the wall [m]"),
        "push_force": (150.0, _number(nonneg=True), "feed-forward force on the wall [N]"),
        "ramp_time": (1.5, _number(positive=True), "target and force ramp in [s]"),
    },
    "pull-handle": {
        "direction": ((-1.0, 0.0, 0.0), _vector3(unit=True), "pull direction, world [-]"),
        "pull_distance": (0.3, _number(nonneg=True), "impedance target beyond the handle [m]"),
        "pull_force": (100.0, _number(nonneg=True), "feed-forward pull [N]"),
        "ramp_time": (1.5, _number(positive=True), "target and force ramp in [s]"),
    },
    "press-table": {
        "table_distance": (0.05, _number(positive=True), "gripper sphere above table [m]"),
        "target_depth": (0.2, _number(nonneg=True), "impedance target below the top [m]"),
        "press_force": (60.0, _number(nonneg=True), "feed-forward force down [N]"),
        "table_size": ((0.3, 0.4, 0.05), _positive3, "table top half sizes [m]"),
        "ramp_time": (1.5, _number(positive=True), "target and force ramp in [s]"),
    },
    "fast-swing": {
        "axis": ((0.0, 1.0, 0.0), _vector3(unit=True), "swing axis, world [-]"),
        "amplitude": (0.175, _number(nonneg=True), "half the swing [m]"),
        "frequency": (1.25, _number(positive=True), "swing frequency [Hz]"),
        "ramp_time": (0.5, _number(positive=True), "amplitude grows over [s]"),
    },
    "surprise-bump": {
        "axis": ((0.0, 1.0, 0.0), _vector3(unit=True), "planned motion axis, world [-]"),
        "amplitude": (0.25, _number(positive=True), "planned half swing [m]"),
        "frequency": (0.4, _number(positive=True), "planned swing frequency [Hz]"),
        "ramp_time": (0.5, _number(positive=True), "amplitude grows over [s]"),
        "obstacle_offset": ((0.0, 0.14, 0.0), _vector3(), "obstacle from ee start [m]"),
        "obstacle_size": ((0.1, 0.02, 0.3), _positive3, "obstacle half sizes [m]"),
    },
    "lift-payload": {
        "payload_mass": (5.0, _number(positive=True), "payload mass [kg]"),
        "grasp_time": (0.3, _number(nonneg=True), "payload attached after settling [s]"),
        "lift_height": (0.1, _number(), "target rise after the grasp [m]"),
        "ramp_time": (1.0, _number(positive=True), "lift duration [s]"),
    },
}
"""Per task kind: parameter -> (default, checker, meaning)."""

GRIPPER_SPHERE_RADIUS = 0.03
"""Collision sphere added at the end-effector point for contact tasks [m]."""
WELD_SOLREF = (0.002, 1.0)
"""Weld time constant and damping ratio; MuJoCo's default is soft on a light wrist (NOTES)."""
TASK_GEOM_PREFIX = "task_"


@dataclass(frozen=True)
class RobotSpec:
    """Which robot a scenario runs.

    Attributes:
        name: Built-in name, or None when ``description`` is given.
        description: URDF/MJCF file, or None for a built-in robot.
        config: YAML configuration file for ``description``.
    """

    name: str | None = "spot-arm"
    description: Path | None = None
    config: Path | None = None

    @property
    def label(self) -> str:
        """Short name for reports."""
        return self.name if self.name is not None else Path(str(self.description)).stem


@dataclass(frozen=True)
class StartPose:
    """The arm's start configuration.

    Attributes:
        pose: Name of a pose in the robot config; None for the default pose.
        joints: Joint values on top of that pose [rad or m].
    """

    pose: str | None = None
    joints: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))


@dataclass(frozen=True)
class TaskSpec:
    """A task kind with its validated parameters (defaults filled in).

    Attributes:
        kind: One of :data:`TASK_KINDS`.
        params: Parameter values by name (see :data:`TASK_PARAMETERS`), read-only.
    """

    kind: str
    params: Mapping[str, Any]


@dataclass(frozen=True)
class LimiterSpec:
    """Arm controller settings.

    Attributes:
        enabled: Run the limiter; False sends the requested torques (clipped to the actuators).
        limit_fraction: Share of the quasi-static limit the arm may use [-], in (0, 1].
        projection: ``"task"`` or ``"euclidean"``.
        observer: External torque observer by name.
        friction_sides: Edges of the friction pyramid [-].
    """

    enabled: bool = True
    limit_fraction: float = 0.85
    projection: str = "task"
    observer: str = "momentum"
    friction_sides: int = 8


@dataclass(frozen=True)
class Rates:
    """Loop rates; the runner checks that they divide into each other.

    Attributes:
        physics_hz: Physics rate [Hz] (1 / MuJoCo timestep), >= 1000.
        arm_hz: Arm limiter rate [Hz].
        base_hz: Base stabilizer rate [Hz].
    """

    physics_hz: float = 1000.0
    arm_hz: float = 1000.0
    base_hz: float = 200.0


@dataclass(frozen=True)
class ImpedanceSpec:
    """Gains of the torque instructor (``ImpedanceInstructor``).

    Attributes:
        stiffness: Translational stiffness per world axis [N/m].
        damping: Translational damping [N s/m].
        rot_stiffness: Rotational stiffness [N m/rad].
        rot_damping: Rotational damping [N m s/rad].
        joint_damping: Joint damping on the arm [N m s/rad].
    """

    stiffness: tuple[float, float, float] = (800.0, 800.0, 800.0)
    damping: tuple[float, float, float] = (80.0, 80.0, 80.0)
    rot_stiffness: tuple[float, float, float] = (30.0, 30.0, 30.0)
    rot_damping: tuple[float, float, float] = (2.0, 2.0, 2.0)
    joint_damping: float = 0.5


@dataclass(frozen=True)
class Scenario:
    """One simulation run, as data.

    Attributes:
        name: Scenario name.
        robot: Which robot.
        start_pose: The start configuration.
        task: The task and its parameters.
        friction: Floor and feet Coulomb coefficient [-].
        min_normal_force: Normal force every foot keeps in the model [N].
        duration: Simulated time [s], settling included.
        settle_time: Time the arm holds its start pose before the task; metrics start after [s].
        seed: Seed for the scenario's randomness [-].
        limiter: Controller settings.
        rates: Loop rates.
        impedance: Torque instructor gains.
        faults: Injected faults (:mod:`steadyarm.sim.faults`), each kind at most once.
        source: File the scenario was read from, or None.
    """

    name: str
    robot: RobotSpec
    task: TaskSpec
    start_pose: StartPose = field(default_factory=StartPose)
    friction: float = 0.6
    min_normal_force: float = 15.0
    duration: float = 4.0
    settle_time: float = 0.5
    seed: int = 0
    limiter: LimiterSpec = field(default_factory=LimiterSpec)
    rates: Rates = field(default_factory=Rates)
    impedance: ImpedanceSpec = field(default_factory=ImpedanceSpec)
    faults: tuple[Fault, ...] = ()
    source: Path | None = None

    def with_limiter(self, enabled: bool) -> Scenario:
        """The same scenario with the limiter switched on or off."""
        return dataclasses.replace(self, limiter=dataclasses.replace(self.limiter, enabled=enabled))


def scenario_dir() -> Path:
    """Folder of the scenarios shipped with steadyarm."""
    return Path(__file__).with_name("scenarios")


def shipped_scenarios() -> list[Path]:
    """The shipped scenario files, sorted by name (not the fault-injection ones)."""
    return sorted(scenario_dir().glob("*.yaml"))


def fault_scenario_dir() -> Path:
    """Folder of the shipped fault-injection scenarios (``scenarios/faults``)."""
    return scenario_dir() / "faults"


def shipped_fault_scenarios() -> list[Path]:
    """The shipped fault-injection scenario files, sorted by name."""
    return sorted(fault_scenario_dir().glob("*.yaml"))


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file.

    Args:
        path: The file; relative robot paths in it are taken from its folder.

    Raises:
        ConfigError: The file is missing, not YAML, or a key or value is wrong (the message
            names the field).
    """
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text())
    except OSError as e:
        raise ConfigError("scenario", str(path), f"a readable YAML file ({e})") from e
    except yaml.YAMLError as e:
        raise ConfigError("scenario", str(path), f"valid YAML ({e})") from e
    return scenario_from_dict(raw, base_dir=path.parent, source=path)


def scenario_from_dict(
    raw: Any, *, base_dir: Path | None = None, source: Path | None = None
) -> Scenario:
    """Validate a scenario given as a mapping (the parsed YAML).

    Args:
        raw: The mapping.
        base_dir: Folder relative robot paths are taken from; the working directory when None.
        source: Where the mapping came from, kept in :attr:`Scenario.source`.

    Raises:
        ConfigError: A key or value is wrong.
    """
    if not isinstance(raw, Mapping):
        raise ConfigError("scenario", raw, "a mapping of scenario keys")
    _check_keys("", raw, TOP_LEVEL_KEYS, required=("name", "robot", "task"))
    name = raw["name"]
    if not isinstance(name, str) or not name:
        raise ConfigError("name", name, "a non-empty string")
    base_dir = base_dir or Path.cwd()
    duration = finite_float("duration", raw.get("duration", 4.0), positive=True)
    settle_time = finite_float("settle_time", raw.get("settle_time", 0.5), nonneg=True)
    if settle_time >= duration:
        raise ConfigError("settle_time", settle_time, f"less than duration ({duration} s)")
    seed = raw.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError("seed", seed, "an integer >= 0")
    friction = finite_float("friction", raw.get("friction", 0.6), positive=True)
    f_min = finite_float("min_normal_force", raw.get("min_normal_force", 15.0), nonneg=True)
    return Scenario(
        name=name,
        robot=_robot(raw["robot"], base_dir),
        start_pose=_start_pose(raw.get("start_pose")),
        task=_task(raw["task"]),
        friction=friction,
        min_normal_force=f_min,
        duration=duration,
        settle_time=settle_time,
        seed=seed,
        limiter=_limiter(raw.get("limiter", True)),
        rates=_rates(raw.get("rates", {})),
        impedance=_impedance(raw.get("impedance", {})),
        faults=parse_faults(raw.get("faults", [])),
        source=source,
    )


def _check_keys(
    where: str, data: Mapping[str, Any], allowed: Sequence[str], required: Sequence[str] = ()
) -> None:
    prefix = f"{where}." if where else ""
    for key in data:
        if key not in allowed:
            raise ConfigError(f"{prefix}{key}", data[key], f"a known key: {', '.join(allowed)}")
    for key in required:
        if key not in data:
            raise ConfigError(f"{prefix}{key}", None, "this key (it is required)")


def _mapping(where: str, value: Any) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ConfigError(where, value, "a mapping")
    return value


def _robot(raw: Any, base_dir: Path) -> RobotSpec:
    from steadyarm.robot import BUILTIN_ROBOTS

    if isinstance(raw, str):
        if raw not in BUILTIN_ROBOTS:
            raise ConfigError(
                "robot",
                raw,
                f"a built-in robot ({', '.join(sorted(BUILTIN_ROBOTS))}) or "
                "{description: FILE, config: FILE}",
            )
        return RobotSpec(name=raw)
    raw = _mapping("robot", raw)
    _check_keys("robot", raw, ("description", "config"), required=("description", "config"))
    paths = []
    for key in ("description", "config"):
        value = raw[key]
        if not isinstance(value, str):
            raise ConfigError(f"robot.{key}", value, "a file path")
        p = Path(value)
        p = p if p.is_absolute() else base_dir / p
        if not p.is_file():
            raise ConfigError(f"robot.{key}", value, f"an existing file (looked at {p})")
        paths.append(p)
    return RobotSpec(name=None, description=paths[0], config=paths[1])


def _start_pose(raw: Any) -> StartPose:
    if raw is None:
        return StartPose()
    if isinstance(raw, str):
        return StartPose(pose=raw)
    raw = _mapping("start_pose", raw)
    _check_keys("start_pose", raw, ("pose", "joints"))
    pose = raw.get("pose")
    if pose is not None and not isinstance(pose, str):
        raise ConfigError("start_pose.pose", pose, "a pose name")
    joints = _mapping("start_pose.joints", raw.get("joints", {}))
    values = {}
    for k, v in joints.items():
        if not isinstance(k, str):
            raise ConfigError("start_pose.joints", k, "joint names")
        values[k] = finite_float(f"start_pose.joints.{k}", v)
    return StartPose(pose=pose, joints=MappingProxyType(values))


def _task(raw: Any) -> TaskSpec:
    raw = _mapping("task", raw)
    kind = raw.get("kind")
    if kind not in TASK_KINDS:
        raise ConfigError("task.kind", kind, f"one of {', '.join(TASK_KINDS)}")
    table = TASK_PARAMETERS[kind]
    _check_keys("task", raw, ("kind", *table))
    params = {}
    for key, (default, check, _) in table.items():
        params[key] = check(f"task.{key}", raw[key]) if key in raw else default
    return TaskSpec(kind=kind, params=MappingProxyType(params))


def _limiter(raw: Any) -> LimiterSpec:
    if isinstance(raw, bool):  # YAML 1.1 reads `on` / `off` as booleans
        return LimiterSpec(enabled=raw)
    if isinstance(raw, str):
        if raw not in ("on", "off"):
            raise ConfigError("limiter", raw, "on, off or a mapping")
        return LimiterSpec(enabled=raw == "on")
    raw = _mapping("limiter", raw)
    _check_keys("limiter", raw, LIMITER_KEYS)
    enabled = raw.get("enabled", True)
    if not isinstance(enabled, bool):
        raise ConfigError("limiter.enabled", enabled, "true or false")
    frac = finite_float("limiter.limit_fraction", raw.get("limit_fraction", 0.85))
    if not 0 < frac <= 1:
        raise ConfigError("limiter.limit_fraction", frac, "a fraction in (0, 1]")
    projection = raw.get("projection", "task")
    if projection not in PROJECTIONS:
        raise ConfigError("limiter.projection", projection, f"one of {', '.join(PROJECTIONS)}")
    observer = raw.get("observer", "momentum")
    if not isinstance(observer, str):
        raise ConfigError("limiter.observer", observer, "an observer name, e.g. momentum")
    sides = raw.get("friction_sides", 8)
    if isinstance(sides, bool) or not isinstance(sides, int) or sides < 3:
        raise ConfigError("limiter.friction_sides", sides, "an integer >= 3")
    return LimiterSpec(
        enabled=enabled,
        limit_fraction=frac,
        projection=projection,
        observer=observer,
        friction_sides=sides,
    )


def _rates(raw: Any) -> Rates:
    raw = _mapping("rates", raw)
    _check_keys("rates", raw, RATE_KEYS)
    default = Rates()
    values = {
        k: finite_float(f"rates.{k}", raw.get(k, getattr(default, k)), positive=True)
        for k in RATE_KEYS
    }
    if values["physics_hz"] < 1000:
        raise ConfigError("rates.physics_hz", values["physics_hz"], "at least 1000 Hz")
    return Rates(**values)


def _impedance(raw: Any) -> ImpedanceSpec:
    raw = _mapping("impedance", raw)
    _check_keys("impedance", raw, IMPEDANCE_KEYS)
    default = ImpedanceSpec()
    out: dict[str, Any] = {}
    for key in IMPEDANCE_KEYS[:4]:
        if key in raw:
            v = _vector3()(f"impedance.{key}", raw[key])
            if min(v) < 0:
                raise ConfigError(f"impedance.{key}", raw[key], "3 gains >= 0")
            out[key] = v
        else:
            out[key] = getattr(default, key)
    out["joint_damping"] = finite_float(
        "impedance.joint_damping", raw.get("joint_damping", default.joint_damping), nonneg=True
    )
    return ImpedanceSpec(**out)


# ---------------------------------------------------------------------------------------------
# Tasks: geometry, targets, and the force the end effector exerts on the world (metrics only).


@dataclass(frozen=True)
class TaskContext:
    """What a task knows about the scene when it adds its geometry.

    Attributes:
        ee_body: Name of the MuJoCo body carrying the end-effector point.
        ee_point_in_body: End-effector point in that body's frame [m], shape (3,).
        ee_start: End-effector point in the world at the start pose, on the floor [m], (3,).
        ee_rotation: End-effector frame orientation in the world at the start [-], (3, 3).
        robot_mass: Robot mass [kg].
    """

    ee_body: str
    ee_point_in_body: np.ndarray
    ee_start: np.ndarray
    ee_rotation: np.ndarray
    robot_mass: float


def _ramp(t: float, duration: float) -> float:
    """Smooth 0 -> 1 over ``duration`` [s] (cosine), 0 before t = 0."""
    if t <= 0:
        return 0.0
    if t >= duration:
        return 1.0
    return 0.5 - 0.5 * math.cos(math.pi * t / duration)


class Task:
    """Base of the scenario tasks (dm_control's Task: geometry, hooks before/after each step).

    Times given to the hooks are task times: 0 at the end of settling [s]; negative while
    settling, when the target is the start pose.
    """

    contact_task = True
    """The task touches something; a collision sphere is added at the end effector."""

    def __init__(self, spec: TaskSpec, seed: int = 0) -> None:
        """Keep the parameters and a seeded random generator."""
        self.spec = spec
        self.p = spec.params
        self.rng = np.random.default_rng(seed)
        self.ctx: TaskContext | None = None
        self._geoms: set[int] = set()
        self._robot_geoms: np.ndarray = np.zeros(0, dtype=int)
        self._ee_body_id = -1

    @property
    def direction(self) -> np.ndarray:
        """Nominal direction of the force the end effector exerts on the world [-], (3,)."""
        return np.array([1.0, 0.0, 0.0])

    def add_geometry(self, spec: mujoco.MjSpec, ctx: TaskContext) -> None:
        """Add the task's bodies and geoms to the MuJoCo spec (idempotent: by name)."""
        self.ctx = ctx
        if self.contact_task:
            body = spec.body(ctx.ee_body)
            if spec.geom(TASK_GEOM_PREFIX + "gripper_sphere") is None:
                g = body.add_geom()
                g.name = TASK_GEOM_PREFIX + "gripper_sphere"
                g.type = mujoco.mjtGeom.mjGEOM_SPHERE
                g.size = [GRIPPER_SPHERE_RADIUS, 0, 0]
                g.pos = ctx.ee_point_in_body
                g.mass = 0.0
                g.contype, g.conaffinity = 4, 4
                g.condim = 3
                g.friction = [0.5, 0.005, 0.0001]
                g.rgba = [0.2, 0.8, 0.2, 0.6]
        self._add(spec, ctx)

    def _add(self, spec: mujoco.MjSpec, ctx: TaskContext) -> None:
        """Task-specific geometry; nothing by default."""

    def _world_box(
        self, spec: mujoco.MjSpec, name: str, pos: np.ndarray, half: Sequence[float]
    ) -> None:
        if spec.geom(TASK_GEOM_PREFIX + name) is not None:
            return
        g = spec.worldbody.add_geom()
        g.name = TASK_GEOM_PREFIX + name
        g.type = mujoco.mjtGeom.mjGEOM_BOX
        g.size = list(half)
        g.pos = pos
        g.contype, g.conaffinity = 4, 4
        g.condim = 3
        g.friction = [0.5, 0.005, 0.0001]
        g.rgba = [0.7, 0.6, 0.5, 0.5]

    def bind(self, model: mujoco.MjModel, robot_root_body: int, ee_body_id: int) -> None:
        """Look up the compiled ids the task reads at run time."""
        self._geoms = {
            i for i in range(model.ngeom) if model.geom(i).name.startswith(TASK_GEOM_PREFIX)
        }
        self._geoms.discard(
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, TASK_GEOM_PREFIX + "gripper_sphere")
        )
        roots = model.body_rootid[model.geom_bodyid]
        self._robot_geoms = np.flatnonzero(roots == robot_root_body)
        self._ee_body_id = ee_body_id

    def initialize(self, model: mujoco.MjModel, data: mujoco.MjData, ee_start: np.ndarray) -> None:
        """Called once after the robot is put on the floor; ``ee_start`` world [m]."""
        self.ee0 = np.asarray(ee_start, dtype=float).copy()

    def target(self, t: float) -> EndEffectorTarget:
        """End-effector request at task time ``t`` [s]."""
        return EndEffectorTarget(position=self.ee0.copy())

    def before_step(self, model: mujoco.MjModel, data: mujoco.MjData, t: float) -> None:
        """Hook before each physics step (task time ``t`` [s])."""

    def after_step(self, model: mujoco.MjModel, data: mujoco.MjData, t: float) -> None:
        """Hook after each physics step (task time ``t`` [s])."""

    def ee_force_on_world(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Force the robot exerts on the task's objects, world axes [N], (3,).

        From MuJoCo's contacts between robot geoms and task geoms (metrics only).
        """
        total = np.zeros(3)
        if not self._geoms:
            return total
        f6 = np.zeros(6)
        for i in range(data.ncon):
            c = data.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            if g1 in self._geoms:
                sign = -1.0  # force on geom2 (robot) from geom1; the robot exerts the opposite
            elif g2 in self._geoms:
                sign = 1.0
            else:
                continue
            mujoco.mj_contactForce(model, data, i, f6)
            frame = c.frame.reshape(3, 3)
            total += sign * (frame.T @ f6[:3])
        return total


class PushWall(Task):
    """Drive the end effector into a wall, impedance target behind it, plus a feed-forward."""

    @property
    def direction(self) -> np.ndarray:  # noqa: D102
        return np.asarray(self.p["direction"])

    def _add(self, spec: mujoco.MjSpec, ctx: TaskContext) -> None:
        d = self.direction
        thickness = 0.05
        surface = ctx.ee_start + d * (self.p["wall_distance"] + GRIPPER_SPHERE_RADIUS)
        centre = surface + d * thickness
        # a slab perpendicular to d, 1.5 m wide, 1.5 m tall about the start height
        R = _frame_with_x(d)
        g_name = "wall"
        self._world_box(spec, g_name, centre, [thickness, 0.75, 0.75])
        g = spec.geom(TASK_GEOM_PREFIX + g_name)
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, R.ravel())
        g.quat = quat

    def target(self, t: float) -> EndEffectorTarget:  # noqa: D102
        s = _ramp(t, self.p["ramp_time"])
        travel = self.p["wall_distance"] + self.p["target_depth"]
        d = self.direction
        return EndEffectorTarget(
            position=self.ee0 + s * travel * d, force=s * self.p["push_force"] * d
        )


class PressTable(Task):
    """Push down on a table in front of the robot."""

    @property
    def direction(self) -> np.ndarray:  # noqa: D102
        return np.array([0.0, 0.0, -1.0])

    def _add(self, spec: mujoco.MjSpec, ctx: TaskContext) -> None:
        half = self.p["table_size"]
        top = ctx.ee_start[2] - GRIPPER_SPHERE_RADIUS - self.p["table_distance"]
        centre = np.array([ctx.ee_start[0], ctx.ee_start[1], top - half[2]])
        self._world_box(spec, "table", centre, half)

    def target(self, t: float) -> EndEffectorTarget:  # noqa: D102
        s = _ramp(t, self.p["ramp_time"])
        travel = self.p["table_distance"] + self.p["target_depth"]
        d = self.direction
        return EndEffectorTarget(
            position=self.ee0 + s * travel * d, force=s * self.p["press_force"] * d
        )


class PullHandle(Task):
    """Hold a fixed handle (a weld between the hand and the world) and pull on it."""

    contact_task = False

    @property
    def direction(self) -> np.ndarray:  # noqa: D102
        return np.asarray(self.p["direction"])

    def _add(self, spec: mujoco.MjSpec, ctx: TaskContext) -> None:
        if spec.geom(TASK_GEOM_PREFIX + "handle") is None:
            g = spec.worldbody.add_geom()
            g.name = TASK_GEOM_PREFIX + "handle"
            g.type = mujoco.mjtGeom.mjGEOM_CAPSULE
            g.size = [0.015, 0.1, 0]
            g.pos = ctx.ee_start
            g.contype, g.conaffinity = 0, 0
            g.rgba = [0.8, 0.7, 0.1, 1.0]
        if not any(e.name == TASK_GEOM_PREFIX + "weld" for e in spec.equalities):
            e = spec.add_equality()
            e.name = TASK_GEOM_PREFIX + "weld"
            e.type = mujoco.mjtEq.mjEQ_WELD
            e.objtype = mujoco.mjtObj.mjOBJ_BODY
            e.name1 = ctx.ee_body
            e.name2 = "world"
            e.solref = list(WELD_SOLREF)
            e.active = False  # welded where the hand is at the end of settling

    def bind(self, model: mujoco.MjModel, robot_root_body: int, ee_body_id: int) -> None:
        """Also find the weld."""
        super().bind(model, robot_root_body, ee_body_id)
        self._eq = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, TASK_GEOM_PREFIX + "weld")
        self._welded = False

    def initialize(self, model: mujoco.MjModel, data: mujoco.MjData, ee_start: np.ndarray) -> None:
        """Weld the hand to the world where it stands now (anchor at the end-effector point)."""
        super().initialize(model, data, ee_start)
        eq = self._eq
        self._welded = True
        b = self._ee_body_id
        assert self.ctx is not None
        # MuJoCo's weld data: the anchor in body2's frame (0:3; body2 is the world here), the
        # same point in body1's frame (3:6), the relative orientation (6:10), torque scale (10)
        quat = np.empty(4)
        mujoco.mju_negQuat(quat, data.xquat[b])
        model.eq_data[eq, 0:3] = ee_start
        model.eq_data[eq, 3:6] = self.ctx.ee_point_in_body
        model.eq_data[eq, 6:10] = quat
        model.eq_data[eq, 10] = 1.0
        data.eq_active[eq] = 1

    def target(self, t: float) -> EndEffectorTarget:  # noqa: D102
        s = _ramp(t, self.p["ramp_time"])
        d = self.direction
        return EndEffectorTarget(
            position=self.ee0 + s * self.p["pull_distance"] * d,
            force=s * self.p["pull_force"] * d,
        )

    def ee_force_on_world(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Minus the weld's constraint force on the hand (world axes, the first 3 rows) [N]."""
        if not self._welded:
            return np.zeros(3)
        rows = np.flatnonzero(
            (data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY) & (data.efc_id == self._eq)
        )
        if rows.size < 3:
            return np.zeros(3)
        return -np.asarray(data.efc_force[rows[:3]], dtype=float)


class FastSwing(Task):
    """Free motion: the hand swings side to side fast; nothing is touched."""

    contact_task = False

    @property
    def direction(self) -> np.ndarray:  # noqa: D102
        return np.asarray(self.p["axis"])

    def target(self, t: float) -> EndEffectorTarget:  # noqa: D102
        if t <= 0:
            return EndEffectorTarget(position=self.ee0.copy())
        a, w = self.p["amplitude"], 2 * math.pi * self.p["frequency"]
        env = _ramp(t, self.p["ramp_time"])  # the amplitude grows smoothly
        axis = self.direction
        return EndEffectorTarget(
            position=self.ee0 + env * a * math.sin(w * t) * axis,
            velocity=env * a * w * math.cos(w * t) * axis,
        )


class SurpriseBump(FastSwing):
    """Planned free swing; an obstacle the plan does not know is in the way."""

    contact_task = True

    def _add(self, spec: mujoco.MjSpec, ctx: TaskContext) -> None:
        self._world_box(
            spec,
            "obstacle",
            ctx.ee_start + np.asarray(self.p["obstacle_offset"]),
            self.p["obstacle_size"],
        )


class LiftPayload(Task):
    """Grasp a payload at reach (its mass appears on the hand) and lift it.

    The payload is a box geom on the end-effector body; its mass is added to that body in the
    compiled model at the grasp time (the robot model the controller uses never knows it). The
    force on the world is the payload's weight plus its inertia, ``m (g + a)`` upward.
    """

    contact_task = False

    @property
    def direction(self) -> np.ndarray:  # noqa: D102
        return np.array([0.0, 0.0, 1.0])

    def _add(self, spec: mujoco.MjSpec, ctx: TaskContext) -> None:
        if spec.geom(TASK_GEOM_PREFIX + "payload_visual") is None:
            g = spec.body(ctx.ee_body).add_geom()
            g.name = TASK_GEOM_PREFIX + "payload_visual"
            g.type = mujoco.mjtGeom.mjGEOM_BOX
            side = 0.5 * (self.p["payload_mass"] / PAYLOAD_DENSITY) ** (1 / 3)
            g.size = [side, side, side]
            g.pos = ctx.ee_point_in_body
            g.mass = 0.0
            g.contype, g.conaffinity = 0, 0
            g.rgba = [0.2, 0.3, 0.9, 1.0]

    def bind(self, model: mujoco.MjModel, robot_root_body: int, ee_body_id: int) -> None:
        """Also clear the grasp state."""
        super().bind(model, robot_root_body, ee_body_id)
        self._attached = False
        self._v_prev: np.ndarray | None = None
        self._force = np.zeros(3)

    def initialize(self, model: mujoco.MjModel, data: mujoco.MjData, ee_start: np.ndarray) -> None:
        """Remember the body's inertia; the payload comes at the grasp time."""
        super().initialize(model, data, ee_start)
        b = self._ee_body_id
        self._inertial0 = (
            float(model.body_mass[b]),
            model.body_ipos[b].copy(),
            model.body_iquat[b].copy(),
            model.body_inertia[b].copy(),
        )

    def _attach(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        assert self.ctx is not None
        attach_point_mass(
            model, self._ee_body_id, self.p["payload_mass"], self.ctx.ee_point_in_body
        )
        self._attached = True

    def before_step(self, model: mujoco.MjModel, data: mujoco.MjData, t: float) -> None:
        """Attach the payload at the grasp time."""
        if not self._attached and t >= self.p["grasp_time"] and hasattr(self, "_inertial0"):
            self._attach(model, data)

    def after_step(self, model: mujoco.MjModel, data: mujoco.MjData, t: float) -> None:
        """Estimate the payload's acceleration for the force metric."""
        assert self.ctx is not None
        v = point_velocity(model, data, self._ee_body_id, self.ctx.ee_point_in_body)
        if self._attached and self._v_prev is not None:
            a = (v - self._v_prev) / model.opt.timestep
            self._force = self.p["payload_mass"] * (a + np.array([0.0, 0.0, 9.81]))
        self._v_prev = v

    def target(self, t: float) -> EndEffectorTarget:  # noqa: D102
        s = _ramp(t - self.p["grasp_time"], self.p["ramp_time"])
        return EndEffectorTarget(
            position=self.ee0 + np.array([0.0, 0.0, s * self.p["lift_height"]])
        )

    def ee_force_on_world(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Force the hand exerts on the payload, ``m (a + g)`` [N] (zero before the grasp)."""
        return self._force.copy() if self._attached else np.zeros(3)


PAYLOAD_DENSITY = 2000.0
"""Density of the box a payload is modelled as (for its inertia) [kg/m^3]."""


def attach_point_mass(
    model: mujoco.MjModel, body: int, mass: float, point_in_body: np.ndarray
) -> None:
    """Add a payload to a body of the compiled model: a small cube of ``mass`` [kg] at a point.

    The body's mass, centre of mass and inertia become those of the body and the cube together
    (the cube of :data:`PAYLOAD_DENSITY` centred at ``point_in_body`` [m], body frame), and
    MuJoCo's derived constants are recomputed. Robot models built from the description never
    know it.
    """
    m0 = float(model.body_mass[body])
    c0 = model.body_ipos[body].copy()
    flat = np.empty(9)
    mujoco.mju_quat2Mat(flat, model.body_iquat[body])
    R0 = flat.reshape(3, 3)
    cp = np.asarray(point_in_body, dtype=float)
    m = m0 + mass
    c = (m0 * c0 + mass * cp) / m
    side = (mass / PAYLOAD_DENSITY) ** (1 / 3)
    Ip = np.eye(3) * mass * side**2 / 6.0

    def shift(mass: float, r: np.ndarray) -> np.ndarray:
        return mass * (float(r @ r) * np.eye(3) - np.outer(r, r))

    inertia = R0 @ np.diag(model.body_inertia[body]) @ R0.T + Ip
    inertia = inertia + shift(m0, c0 - c) + shift(mass, cp - c)
    w, V = np.linalg.eigh(inertia)
    if np.linalg.det(V) < 0:
        V[:, 0] *= -1
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, V.ravel())
    model.body_mass[body] = m
    model.body_ipos[body] = c
    model.body_iquat[body] = quat
    model.body_inertia[body] = w
    mujoco.mj_setConst(model, mujoco.MjData(model))  # it overwrites the data it is given


def point_velocity(
    model: mujoco.MjModel, data: mujoco.MjData, body: int, point_in_body: np.ndarray
) -> np.ndarray:
    """World velocity of a point fixed in a body [m/s], (3,)."""
    v6 = np.zeros(6)
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, body, v6, 0)
    # body origin velocity + omega x r, both in world axes
    r = data.xmat[body].reshape(3, 3) @ np.asarray(point_in_body, dtype=float)
    return v6[3:] + np.cross(v6[:3], r)


TASKS: Mapping[str, type[Task]] = {
    "push-wall": PushWall,
    "pull-handle": PullHandle,
    "press-table": PressTable,
    "fast-swing": FastSwing,
    "surprise-bump": SurpriseBump,
    "lift-payload": LiftPayload,
}
"""Task class of each kind."""


def make_task(scenario: Scenario) -> Task:
    """The task object of a scenario, seeded with the scenario's seed."""
    return TASKS[scenario.task.kind](scenario.task, scenario.seed)


def _frame_with_x(d: np.ndarray) -> np.ndarray:
    """A rotation whose x axis is ``d`` (unit) [-], (3, 3)."""
    x = d / np.linalg.norm(d)
    helper = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    y = np.cross(helper, x)
    y /= np.linalg.norm(y)
    z = np.cross(x, y)
    return np.column_stack([x, y, z])
