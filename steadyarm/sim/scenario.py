"""Simulation scenarios: a frozen :class:`Scenario` read from YAML, validated when it is read.

A scenario is data (dm_control's "task as data"): the robot, its start pose, the task and its
parameters, the stance the limiter assumes (friction, minimum normal force), the limiter
settings, the loop rates, the duration and the seed. :func:`load_scenario` validates every key
when the file is read; a wrong key or value raises :class:`~steadyarm.errors.ConfigError` naming
the field (``task.wall_distance``), the value and what was expected.

Schema (every key but ``name``, ``robot`` and ``task.kind`` is optional, and those too in a
file that ``extends`` another)::

    extends: push-wall               # a shipped scenario or a file: its keys, these on top
                                     # (steadyarm.sim.scenario_extends)
    name: push-wall                  # free text
    robot: spot-arm                  # built-in name, or {description: FILE, config: FILE}
                                     # (paths relative to the scenario file)
    start_pose: reach                # a pose name of the robot config, or
                                     # {pose: NAME, joints: {joint: rad}} (on top of the pose)
    task: {kind: push-wall, ...}     # one of TASK_KINDS with its parameters (TASK_PARAMETERS)
    robots:                          # per built-in robot: what changes when the scenario runs
      g1: {start_pose: push, task: {ramp_time: 3.0}}   # on it (start pose; task parameters
                                     # on top of ``task``, its kind unchanged)
    friction: 0.6                    # floor and feet Coulomb coefficient [-]
    min_normal_force: 15.0           # every foot keeps this in the model [N]
    min_force_model: exact           # or reserved (StanceParams.min_force_model)
    foot_tolerance: 0.001            # foot movement that reuses the stance's set [m]
    ground_tolerance: 0.03           # how far a configured foot may be off the ground [m]
    ground: {slope_deg: 15, azimuth_deg: 180}  # the ground (StanceParams.ground), for the model
                                     # and for MuJoCo alike (steadyarm.sim.terrain): a tilted
                                     # floor, or one {height: m} per foot (steps under some)
    slope_pose: tilted               # on a slope: tilted with it (point feet's default) or
                                     # upright, the legs putting the feet on it (soles' default)
    gait:                            # feet that lift, move and land (steadyarm.sim.gait)
      - {foot: 2, start: 0.8, duration: 0.8, lift: 0.05, move: [0.1, 0, 0]}
    duration: 4.0                    # simulated time [s], settling included
    settle_time: 0.5                 # arm holds its start pose first; metrics start after [s]
    seed: 0                          # randomness (sensor noise, ...), passed to the tasks
    max_base_displacement: [0.02, 0.087]  # claim 2: base translation [m], rotation [rad]
    leg_joint_stiffness: 500         # the leg joints' gains the controller is told [N m/rad]
                                     # (or {joint: value}); leg_stiffness: [kx, ky, kz] [N/m]
                                     # overrides per foot; load_sharing: stiffness | best
    stance_gains: menagerie          # the simulated legs: stiff (default) | menagerie |
                                     # {leg_kp: 500, leg_kv: 40, arm_kp: 200, arm_kv: 5}
    stance_controller: pd            # or balance, or {kind: balance, frequency: 2.0, ...}:
                                     # a torque-controlled stance (steadyarm.sim.balance_stance)
    limiter:                         # or just `limiter: on` / `limiter: off`
      enabled: true
      limit_fraction: 0.85           # share of the quasi-static limit the arm may use [-]
      rest_limit_fraction: 1.0       # the share once the base has rested in contact
                                     # (steadyarm.limiter.rest_margin; default: 1.0 under
                                     # claim 2's bound, else limit_fraction); rest_time: 1.0
                                     # [s], rest_speed: [0.02, 0.05] [m/s, rad/s]
      projection: task               # task | euclidean
      observer: momentum             # external torque observer by name
      friction_sides: 8
      contact_levels: {arm_wr0: 1.5} # contact detector level of some arm joints [N m]; the
                                     # others are derived from the robot (README "Contact
                                     # detection levels"), the robot YAML's on top
    rates: {physics_hz: 1000, arm_hz: 1000, base_hz: 200}
    impedance: {stiffness: [800, 800, 800], damping: [80, 80, 80],
                rot_stiffness: [30, 30, 30], rot_damping: [2, 2, 2], joint_damping: 0.5}
    faults:                          # fault injection (steadyarm.sim.faults), each kind once
      - {kind: torque_sensor, noise_std: 1.0, bias: 2.0}         # [N m], scalar or per joint
      - {kind: base_updates, delay: 0.05, drop_probability: 0.1,
         drop_windows: [[0.5, 1.0]]}                             # [s], [-], task time [s]
      - {kind: friction, true_friction: 0.4}                     # MuJoCo's floor [-]
      - {kind: payload, mass: 2.0}                               # unknown mass at the hand [kg]

``robots`` lets one scenario file suit robots that need another pose or pace for the same task
(the G1's right arm is almost straight in its default pose: pushing a wall from it, its hand
rides up until the arm is a strut). The entry of the scenario's robot is applied when the file
is read; :meth:`Scenario.on_robot` puts the scenario on another robot with that robot's entry
(or none). Each entry is checked as the top-level keys are, its field named
``robots.g1.task.ramp_time``.

``friction``, ``min_normal_force``, the :data:`STANCE_KEYS` and ``limiter.friction_sides`` are
read into
:attr:`Scenario.stance` (a :class:`~steadyarm.params.StanceParams`), the other limiter keys into
:attr:`Scenario.limiter` (a :class:`~steadyarm.params.LimiterParams`): the controller is built
from exactly those two.

Positions of the task geometry are given relative to the end effector's start point (after the
robot is put on the floor), so one scenario file works on every robot. The tasks themselves
(MuJoCo geometry, targets, forces) are in :mod:`steadyarm.sim.tasks`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from types import MappingProxyType
from typing import Any

from steadyarm.errors import ConfigError
from steadyarm.limiter.observers.contact_detector import ContactLevels, joint_levels
from steadyarm.params import STANCE_FIELDS, LimiterParams, StanceParams
from steadyarm.sim.balance_stance import BalanceGains, stance_controller
from steadyarm.sim.faults import FAULT_KINDS as FAULT_KINDS  # the schema's fault kinds
from steadyarm.sim.faults import Fault, parse_faults
from steadyarm.sim.gait import GaitStep, parse_gait
from steadyarm.sim.scenario_extends import SHIPPED_DIR, read_scenario_file, resolve_extends
from steadyarm.sim.stance import StanceGains, stance_gains
from steadyarm.validation import (
    check_keys,
    finite_float,
    integer,
    mapping,
    renamed,
    unit_vector3,
    vector3,
)

TASK_KINDS = (
    "push-wall",
    "pull-handle",
    "press-table",
    "fast-swing",
    "surprise-bump",
    "lift-payload",
)
STANCE_KEYS = tuple(
    f for f in STANCE_FIELDS if f not in ("friction", "min_normal_force", "friction_sides")
)
"""Top-level keys read into :attr:`Scenario.stance` beside ``friction`` and ``min_normal_force``
(each a :class:`~steadyarm.params.StanceParams` field, checked by it)."""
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
    *STANCE_KEYS,
    "stance_gains",
    "stance_controller",
    "gait",
    "slope_pose",
    "robots",
)
ROBOT_OVERRIDE_KEYS = ("start_pose", "task")
"""Keys of one robot's entry under ``robots`` (:class:`RobotVariant`)."""
LIMITER_KEYS = (
    "enabled",
    "limit_fraction",
    "rest_limit_fraction",
    "rest_time",
    "rest_speed",
    "projection",
    "observer",
    "friction_sides",
    "contact_levels",
)
"""Keys of the ``limiter`` block; ``friction_sides`` goes to the stance, ``contact_levels`` to
``LimiterParams.thresholds`` (a
:class:`~steadyarm.limiter.observers.contact_detector.ContactLevels`)."""
RATE_KEYS = ("physics_hz", "arm_hz", "base_hz")
IMPEDANCE_KEYS = ("stiffness", "damping", "rot_stiffness", "rot_damping", "joint_damping")
DEFAULT_FRICTION = 0.6
"""Floor and feet Coulomb coefficient when a scenario gives none [-]."""
DEFAULT_MIN_NORMAL_FORCE = 15.0
"""Normal force every foot keeps in the model when a scenario gives none [N]."""

_Check = Callable[[str, Any], Any]
_positive = partial(finite_float, positive=True)
_nonneg = partial(finite_float, nonneg=True)
_positive3 = partial(vector3, positive=True)

TASK_PARAMETERS: Mapping[str, Mapping[str, tuple[Any, _Check, str]]] = {
    "push-wall": {
        "direction": ((1.0, 0.0, 0.0), unit_vector3, "push direction, world [-]"),
        "wall_distance": (0.08, _positive, "gripper sphere to wall at start [m]"),
        "target_depth": (0.25, _nonneg, "impedance target behind the wall [m]"),
        "push_force": (150.0, _nonneg, "feed-forward force on the wall [N]"),
        "ramp_time": (1.5, _positive, "target and force ramp in [s]"),
    },
    "pull-handle": {
        "direction": ((-1.0, 0.0, 0.0), unit_vector3, "pull direction, world [-]"),
        "pull_distance": (0.3, _nonneg, "impedance target beyond the handle [m]"),
        "pull_force": (100.0, _nonneg, "feed-forward pull [N]"),
        "ramp_time": (1.5, _positive, "target and force ramp in [s]"),
    },
    "press-table": {
        "table_distance": (0.05, _positive, "gripper sphere above table [m]"),
        "target_depth": (0.2, _nonneg, "impedance target below the top [m]"),
        "press_force": (60.0, _nonneg, "feed-forward force down [N]"),
        "table_size": ((0.3, 0.4, 0.05), _positive3, "table top half sizes [m]"),
        "ramp_time": (1.5, _positive, "target and force ramp in [s]"),
    },
    "fast-swing": {
        "axis": ((0.0, 1.0, 0.0), unit_vector3, "swing axis, world [-]"),
        "amplitude": (0.175, _nonneg, "half the swing [m]"),
        "frequency": (1.25, _positive, "swing frequency [Hz]"),
        "ramp_time": (0.5, _positive, "amplitude grows over [s]"),
        "rise": (0.0, _nonneg, "vertical half swing at twice the frequency / amplitude [-]"),
    },
    "surprise-bump": {
        "axis": ((0.0, 1.0, 0.0), unit_vector3, "planned motion axis, world [-]"),
        "amplitude": (0.25, _positive, "planned half swing [m]"),
        "frequency": (0.4, _positive, "planned swing frequency [Hz]"),
        "ramp_time": (0.5, _positive, "amplitude grows over [s]"),
        "rise": (0.0, _nonneg, "vertical half swing at twice the frequency / amplitude [-]"),
        "obstacle_offset": ((0.0, 0.14, 0.0), vector3, "obstacle from ee start [m]"),
        "obstacle_size": ((0.1, 0.02, 0.3), _positive3, "obstacle half sizes [m]"),
    },
    "lift-payload": {
        "payload_mass": (5.0, _positive, "payload mass [kg]"),
        "grasp_time": (0.3, _nonneg, "payload attached after settling [s]"),
        "lift_height": (0.1, finite_float, "target rise after the grasp [m]"),
        "ramp_time": (1.0, _positive, "lift duration [s]"),
    },
}
"""Per task kind: parameter -> (default, checker ``check(field, value)``, meaning)."""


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
class RobotVariant:
    """The start pose and task a scenario runs with on one robot.

    Attributes:
        start_pose: The start configuration.
        task: The task with its parameters.
    """

    start_pose: StartPose
    task: TaskSpec


def _default_stance() -> StanceParams:
    return StanceParams(friction=DEFAULT_FRICTION, min_normal_force=DEFAULT_MIN_NORMAL_FORCE)


@dataclass(frozen=True)
class Scenario:
    """One simulation run, as data.

    Attributes:
        name: Scenario name.
        robot: Which robot.
        task: The task and its parameters.
        start_pose: The start configuration.
        stance: What the controller assumes of the feet and the floor (YAML ``friction``,
            ``min_normal_force``, ``limiter.friction_sides``).
        duration: Simulated time [s], settling included.
        settle_time: Time the arm holds its start pose before the task; metrics start after [s].
        seed: Seed for the scenario's randomness [-].
        limiter: Controller settings (YAML ``limiter``); ``enabled`` false runs the controller
            in its limiter-off mode.
        rates: Loop rates.
        impedance: Torque instructor gains.
        faults: Injected faults (:mod:`steadyarm.sim.faults`), each kind at most once.
        source: File the scenario was read from, or None.
        stance_gains: The simulated legs' PD gains (YAML ``stance_gains``: a preset name,
            ``stiff`` or ``menagerie``, or ``{leg_kp, leg_kv, arm_kp, arm_kv}``); what the
            simulation does, not what the controller is told (``leg_joint_stiffness``).
        balance: The simulated legs' torque-controlled balance stance (YAML
            ``stance_controller: balance`` or ``{kind: balance, frequency: ..., ...}``,
            :mod:`steadyarm.sim.balance_stance`); None (``pd``, the default): the joint PD of
            ``stance_gains``.
        gait: Steps of the simulated legs during the task (YAML ``gait``,
            :mod:`steadyarm.sim.gait`); empty: the feet stay.
        slope_pose: How the robot stands on a sloped ``ground``: ``tilted`` or ``upright``
            (:mod:`steadyarm.sim.terrain`); None: upright on soles, else tilted.
        robot_variants: Start pose and task by built-in robot name (YAML ``robots``), each
            complete (the file's task with that robot's parameters on top), read-only.
        general: The file's own start pose and task (for a robot not in
            ``robot_variants``); None when the file has no ``robots``.
    """

    name: str
    robot: RobotSpec
    task: TaskSpec
    start_pose: StartPose = field(default_factory=StartPose)
    stance: StanceParams = field(default_factory=_default_stance)
    duration: float = 4.0
    settle_time: float = 0.5
    seed: int = 0
    limiter: LimiterParams = field(default_factory=LimiterParams)
    rates: Rates = field(default_factory=Rates)
    impedance: ImpedanceSpec = field(default_factory=ImpedanceSpec)
    faults: tuple[Fault, ...] = ()
    source: Path | None = None
    stance_gains: StanceGains = field(default_factory=StanceGains)
    balance: BalanceGains | None = None
    gait: tuple[GaitStep, ...] = ()
    slope_pose: str | None = None
    robot_variants: Mapping[str, RobotVariant] = field(default_factory=lambda: MappingProxyType({}))
    general: RobotVariant | None = None

    @property
    def friction(self) -> float:
        """Floor and feet Coulomb coefficient the controller assumes [-]."""
        return self.stance.friction

    @property
    def min_normal_force(self) -> float:
        """Normal force every foot keeps in the model [N]."""
        return self.stance.min_normal_force

    def on_robot(self, robot: RobotSpec | str) -> Scenario:
        """The same scenario on ``robot`` (a built-in name or a spec), with its ``robots`` entry.

        The start pose and task become that robot's variant, or the file's own ones when the
        file has none for it.
        """
        spec = RobotSpec(name=robot) if isinstance(robot, str) else robot
        variant = self.robot_variants.get(spec.label, self.general)
        if variant is None:
            return dataclasses.replace(self, robot=spec)
        return dataclasses.replace(
            self, robot=spec, start_pose=variant.start_pose, task=variant.task
        )

    def with_limiter(self, enabled: bool) -> Scenario:
        """The same scenario with the limiter switched on or off."""
        return dataclasses.replace(self, limiter=dataclasses.replace(self.limiter, enabled=enabled))


def scenario_dir() -> Path:
    """Folder of the scenarios shipped with steadyarm."""
    return SHIPPED_DIR


def shipped_scenarios() -> list[Path]:
    """The shipped scenario files, sorted by name (not the fault-injection ones)."""
    return sorted(scenario_dir().glob("*.yaml"))


def fault_scenario_dir() -> Path:
    """Folder of the shipped fault-injection scenarios (``scenarios/faults``)."""
    return scenario_dir() / "faults"


def shipped_fault_scenarios() -> list[Path]:
    """The shipped fault-injection scenario files, sorted by name."""
    return sorted(fault_scenario_dir().glob("*.yaml"))


def terrain_scenario_dir() -> Path:
    """Folder of the shipped terrain scenarios (``scenarios/terrain``: slope, stairs, steps)."""
    return scenario_dir() / "terrain"


def shipped_terrain_scenarios() -> list[Path]:
    """The shipped terrain scenario files, sorted by name; each names its robot."""
    return sorted(terrain_scenario_dir().glob("*.yaml"))


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file.

    Args:
        path: The file; relative robot paths in it are taken from its folder.

    Raises:
        ConfigError: The file is missing, not YAML, or a key or value is wrong (the message
            names the field).
    """
    path = Path(path)
    return scenario_from_dict(read_scenario_file(path), base_dir=path.parent, source=path)


def scenario_from_dict(
    raw: Any, *, base_dir: Path | None = None, source: Path | None = None
) -> Scenario:
    """Validate a scenario given as a mapping (the parsed YAML).

    Args:
        raw: The mapping; an ``extends`` in it is resolved first
            (:mod:`steadyarm.sim.scenario_extends`).
        base_dir: Folder relative robot paths (and an ``extends`` file) are taken from; the
            working directory when None.
        source: Where the mapping came from, kept in :attr:`Scenario.source`.

    Raises:
        ConfigError: A key or value is wrong.
    """
    raw = resolve_extends(raw, base_dir)
    if not isinstance(raw, Mapping):
        raise ConfigError("scenario", raw, "a mapping of scenario keys")
    check_keys("", raw, TOP_LEVEL_KEYS, required=("name", "robot", "task"))
    name = raw["name"]
    if not isinstance(name, str) or not name:
        raise ConfigError("name", name, "a non-empty string")
    duration = finite_float("duration", raw.get("duration", 4.0), positive=True)
    settle_time = finite_float("settle_time", raw.get("settle_time", 0.5), nonneg=True)
    if settle_time >= duration:
        raise ConfigError("settle_time", settle_time, f"less than duration ({duration} s)")
    limiter_raw = raw.get("limiter", True)
    robot = _robot(raw["robot"], base_dir or Path.cwd())
    general = RobotVariant(_start_pose(raw.get("start_pose")), _task(raw["task"]))
    variants = _robot_variants(raw.get("robots"), raw)
    variant = variants.get(robot.label, general)
    return Scenario(
        name=name,
        robot=robot,
        start_pose=variant.start_pose,
        task=variant.task,
        stance=_stance(raw, limiter_raw),
        duration=duration,
        settle_time=settle_time,
        seed=integer("seed", raw.get("seed", 0), minimum=0),
        limiter=_limiter(limiter_raw),
        rates=_rates(raw.get("rates", {})),
        impedance=_impedance(raw.get("impedance", {})),
        faults=parse_faults(raw.get("faults", [])),
        source=source,
        stance_gains=stance_gains(raw.get("stance_gains", "stiff")),
        balance=stance_controller(raw.get("stance_controller", "pd")),
        gait=parse_gait(raw.get("gait")),
        slope_pose=_slope_pose(raw.get("slope_pose")),
        robot_variants=MappingProxyType(variants),
        general=general if variants else None,
    )


def _robot_variants(raw: Any, scenario: Mapping[str, Any]) -> dict[str, RobotVariant]:
    """The ``robots`` block: per built-in robot, the start pose and task it runs with."""
    from steadyarm.robot import BUILTIN_ROBOTS

    if raw is None:
        return {}
    out = {}
    for name, entry in mapping("robots", raw).items():
        where = f"robots.{name}"
        if name not in BUILTIN_ROBOTS:
            raise ConfigError(
                "robots", name, f"built-in robot names ({', '.join(sorted(BUILTIN_ROBOTS))})"
            )
        entry = mapping(where, entry)
        check_keys(where, entry, ROBOT_OVERRIDE_KEYS)
        task = mapping(f"{where}.task", entry.get("task", {}))
        if "kind" in task:
            raise ConfigError(f"{where}.task.kind", task["kind"], "no kind (the file's task's)")
        try:
            start = _start_pose(entry.get("start_pose", scenario.get("start_pose")))
            spec = _task({**mapping("task", scenario["task"]), **task})
        except ConfigError as e:
            raise renamed(where, e) from e
        out[name] = RobotVariant(start_pose=start, task=spec)
    return out


def _slope_pose(raw: Any) -> str | None:
    if raw is None or raw in ("tilted", "upright"):
        return raw
    raise ConfigError("slope_pose", raw, "tilted or upright")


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
    raw = mapping("robot", raw)
    check_keys("robot", raw, ("description", "config"), required=("description", "config"))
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
    raw = mapping("start_pose", raw)
    check_keys("start_pose", raw, ("pose", "joints"))
    pose = raw.get("pose")
    if pose is not None and not isinstance(pose, str):
        raise ConfigError("start_pose.pose", pose, "a pose name")
    joints = mapping("start_pose.joints", raw.get("joints", {}))
    values = {k: finite_float(f"start_pose.joints.{k}", v) for k, v in joints.items()}
    return StartPose(pose=pose, joints=MappingProxyType(values))


def _task(raw: Any) -> TaskSpec:
    raw = mapping("task", raw)
    kind = raw.get("kind")
    if kind not in TASK_KINDS:
        raise ConfigError("task.kind", kind, f"one of {', '.join(TASK_KINDS)}")
    table = TASK_PARAMETERS[kind]
    check_keys("task", raw, ("kind", *table))
    params = {}
    for key, (default, check, _) in table.items():
        params[key] = check(f"task.{key}", raw[key]) if key in raw else default
    return TaskSpec(kind=kind, params=MappingProxyType(params))


def _limiter_block(raw: Any) -> Mapping[str, Any]:
    """The ``limiter`` block as a mapping; ``on`` / ``off`` (YAML 1.1 booleans) too."""
    if isinstance(raw, bool):
        return {"enabled": raw}
    if isinstance(raw, str):
        if raw not in ("on", "off"):
            raise ConfigError("limiter", raw, "on, off or a mapping")
        return {"enabled": raw == "on"}
    raw = mapping("limiter", raw)
    check_keys("limiter", raw, LIMITER_KEYS)
    return raw


def _limiter(raw: Any) -> LimiterParams:
    block = _limiter_block(raw)
    params = {k: v for k, v in block.items() if k not in ("friction_sides", "contact_levels")}
    limiter = LimiterParams.from_mapping(params, where="limiter")
    if "contact_levels" not in block:
        return limiter
    try:
        levels = ContactLevels(joint_levels("contact_levels", block["contact_levels"]))
    except ConfigError as e:
        raise renamed("limiter", e) from e
    return dataclasses.replace(limiter, thresholds=levels)


def _stance(raw: Mapping[str, Any], limiter_raw: Any) -> StanceParams:
    """The stance: top-level ``friction``, ``min_normal_force``, the :data:`STANCE_KEYS`.

    With ``limiter.friction_sides``; every value is checked by :class:`StanceParams` itself, so
    a refusal is its message (``friction: 0`` as ``StanceParams(friction=0)``).
    """
    values = {
        "friction": raw.get("friction", DEFAULT_FRICTION),
        "min_normal_force": raw.get("min_normal_force", DEFAULT_MIN_NORMAL_FORCE),
    }
    block = _limiter_block(limiter_raw)
    if "friction_sides" in block:
        values["friction_sides"] = block["friction_sides"]
    for key in STANCE_KEYS:
        if key in raw:
            value = raw[key]
            values[key] = tuple(value) if isinstance(value, list) else value
    try:
        return StanceParams(**values)
    except ConfigError as e:
        if e.field != "friction_sides":
            raise
        raise renamed("limiter", e) from e


def _rates(raw: Any) -> Rates:
    raw = mapping("rates", raw)
    check_keys("rates", raw, RATE_KEYS)
    default = Rates()
    values = {
        k: finite_float(f"rates.{k}", raw.get(k, getattr(default, k)), positive=True)
        for k in RATE_KEYS
    }
    if values["physics_hz"] < 1000:
        raise ConfigError("rates.physics_hz", values["physics_hz"], "at least 1000 Hz")
    return Rates(**values)


def _impedance(raw: Any) -> ImpedanceSpec:
    raw = mapping("impedance", raw)
    check_keys("impedance", raw, IMPEDANCE_KEYS)
    default = ImpedanceSpec()
    out: dict[str, Any] = {}
    for key in IMPEDANCE_KEYS[:4]:
        if key in raw:
            v = vector3(f"impedance.{key}", raw[key])
            if min(v) < 0:
                raise ConfigError(f"impedance.{key}", raw[key], "3 gains >= 0")
            out[key] = v
        else:
            out[key] = getattr(default, key)
    out["joint_damping"] = finite_float(
        "impedance.joint_damping", raw.get("joint_damping", default.joint_damping), nonneg=True
    )
    return ImpedanceSpec(**out)
