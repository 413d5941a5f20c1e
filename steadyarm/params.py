"""The parameters of the two loops, each declared once, checked once when built.

- :class:`StanceParams`: what the base evaluator [0038] assumes of the feet and the ground
  (friction, minimum normal force, the friction pyramid, claim 2's displacement metric).
- :class:`LimiterParams`: how the arm controller limits (projection, margin, model kind,
  observer, stale-model handling, compiled or NumPy steps).

Every entry point takes these types: :class:`~steadyarm.controller.ArmController`,
:func:`~steadyarm.stabilizer.torque_modeler.torque_limit_model`, the scenario YAML, the
real-time spec and the CLI. :func:`split_fields` routes keyword arguments named after their
fields, so ``ArmController(robot, friction=0.6, min_normal_force=15.0, projection="task")``
means the same as passing the two objects.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from steadyarm.errors import ConfigError
from steadyarm.kernels import BACKENDS
from steadyarm.limiter.observers.contact_detector import ContactLevels, ContactThresholds
from steadyarm.robot.config import joint_stiffness
from steadyarm.validation import (
    boolean,
    check_keys,
    choice,
    finite_float,
    fraction,
    integer,
    mapping,
    renamed,
    unit_vector3,
    vector,
)

MIN_FORCE_MODELS = ("exact", "reserved")
LOAD_SHARINGS = ("stiffness", "best")
PROJECTIONS = ("task", "euclidean")
KINDS = ("polytope", "ellipsoid")
OPTIMIZERS = ("exact", "sqp")

DEFAULT_LIMIT_FRACTION = 0.85
"""Share of the quasi-static limit the arm may use by default (see the README's measurements)."""


def default_rest_fraction(limit_fraction: float) -> float:
    """The rest fraction under claim 2's limit when none is given [-].

    The default ``limit_fraction``'s margin is the one for a changing load and is released once
    the base rests (1.0); a ``limit_fraction`` below the default keeps its extra margin at rest
    (0.5 rests at 0.5 / 0.85 = 0.59), so lowering it lowers both.
    """
    return min(1.0, limit_fraction / DEFAULT_LIMIT_FRACTION)


GROUND_KEYS = ("height", "normal", "friction", "in_contact", "slope_deg", "azimuth_deg")


@dataclass(frozen=True)
class FootGround:
    """The ground under one configured foot, and whether the foot stands on it.

    The foot's ground is the plane with unit normal ``normal`` (world axes, pointing up, out of
    the ground) through the point at height ``height`` under the foot (world z at the foot's
    horizontal position). The model puts the foot's contact on that plane and its friction
    pyramid about the normal (a sloped or stepped stance is modelled as it is, not flattened).

    Attributes:
        height: Height of the ground under the foot [m], world z. None: the plane through
            the feet themselves (their mean), as on flat ground of unknown height; a foot
            more than ``ground_tolerance`` from a given plane is refused as not standing.
        normal: Unit ground normal, world axes [-]; world z by default. In YAML,
            ``slope_deg`` and ``azimuth_deg`` give it instead: the ground tilted by the slope
            [deg] and rising towards ``azimuth_deg + 180`` [deg about world z].
        friction: Coulomb coefficient of this foot on this ground [-], > 0; None: the stance's
            ``friction``.
        in_contact: False for a foot in swing: it is no support and carries nothing.
    """

    height: float | None = None
    normal: tuple[float, float, float] = (0.0, 0.0, 1.0)
    friction: float | None = None
    in_contact: bool = True

    def __post_init__(self) -> None:
        """Check every field.

        Raises:
            ConfigError: A field is out of range; the message names it.
        """
        if self.height is not None:
            _set(self, "height", finite_float("ground.height", self.height))
        n = unit_vector3("ground.normal", self.normal)
        if n[2] <= 1e-6:
            raise ConfigError("ground.normal", self.normal, "a normal pointing up (world z > 0)")
        _set(self, "normal", n)
        if self.friction is not None:
            _set(self, "friction", finite_float("ground.friction", self.friction, positive=True))
        boolean("ground.in_contact", self.in_contact)

    @classmethod
    def from_mapping(cls, raw: Any, where: str = "ground") -> FootGround:
        """Read from YAML: the fields, or ``slope_deg`` / ``azimuth_deg`` for the normal."""
        raw = dict(mapping(where, raw))
        check_keys(where, raw, GROUND_KEYS)
        if "slope_deg" in raw or "azimuth_deg" in raw:
            if "normal" in raw:
                raise ConfigError(f"{where}.normal", raw["normal"], "normal or slope_deg, not both")
            slope = math.radians(finite_float(f"{where}.slope_deg", raw.pop("slope_deg", 0.0)))
            azimuth = math.radians(
                finite_float(f"{where}.azimuth_deg", raw.pop("azimuth_deg", 0.0))
            )
            if not 0.0 <= slope < math.pi / 2:
                raise ConfigError(f"{where}.slope_deg", math.degrees(slope), "0 <= slope < 90")
            raw["normal"] = (
                math.sin(slope) * math.cos(azimuth),
                math.sin(slope) * math.sin(azimuth),
                math.cos(slope),
            )
        try:
            return cls(**raw)
        except ConfigError as e:
            field_name = e.field.removeprefix("ground.")
            raise ConfigError(f"{where}.{field_name}", e.value, e.expected) from None


def ground_params(value: Any, where: str = "ground") -> tuple[FootGround, ...] | FootGround | None:
    """A :class:`FootGround` for every foot (one value), one per foot (a list), or None."""
    if value is None or isinstance(value, FootGround):
        return value
    if isinstance(value, Mapping):
        return FootGround.from_mapping(value, where)
    if isinstance(value, list | tuple) and value:
        return tuple(
            g if isinstance(g, FootGround) else FootGround.from_mapping(g, f"{where}[{i}]")
            for i, g in enumerate(value)
        )
    raise ConfigError(where, value, "a ground mapping for every foot, or a list of one per foot")


@dataclass(frozen=True)
class StanceParams:
    """What the base evaluator [0038] assumes of the stance and the ground.

    Attributes:
        friction: Coulomb coefficient of the feet on the ground [-], > 0.
        min_normal_force: Normal force every foot keeps [N], >= 0.
        friction_sides: Edges of the friction pyramid inscribed in the Coulomb cone [-], >= 3.
        min_force_model: ``"exact"``: each foot force in its pyramid with normal component
            >= ``min_normal_force``; ``"reserved"``: ``min_normal_force`` is a preload on top of
            a force in the pyramid (carries no friction; smaller set, cheaper). Above four
            feet ``"exact"`` gives the inner set certified within 2 %.
        foot_tolerance: Foot movement relative to the other feet below which the stance's
            contact set is reused [m], >= 0.
        ground_tolerance: Largest height of a configured foot above the lowest one [m], > 0:
            the flat-ground model needs every foot on the ground; a foot higher (lifted, on a
            step) makes the model refuse the stance (``InfeasibleBaseError``, reason
            ``foot_off_ground``; the ``no_allowable_set`` fault in the ticks). 3 cm: feet that
            all touch a soft floor differ by up to 1.4 cm while spot-arm rocks in a 2 Hz swing
            (loaded feet sink deeper); at 1 cm the swing's base ticks were refused and the arm
            held still mid-swing.
        max_base_displacement: Claim 2's metric: largest base translation [m] and rotation
            [rad] per world axis an external wrench may cause; None: the robot config's (none
            when it has none). Needs a stiffness (``leg_joint_stiffness`` or ``leg_stiffness``).
        leg_joint_stiffness: Stiffness of the leg joints (their position gains), one number
            for every leg joint, a mapping from leg joint name to number [N m/rad], or
            ``"actuators"`` (the kp of an MJCF description's position actuators); the
            stance compliance follows from it and the leg Jacobians at the pose
            (:mod:`steadyarm.stabilizer.stance_compliance`). None: the robot config's.
        leg_stiffness: Explicit override: the stiffness of every leg at its foot along world
            x, y, z [N/m], in place of the one derived from ``leg_joint_stiffness``; None: the
            robot config's.
        load_sharing: How the feet share an external load once a stiffness is known:
            ``"stiffness"`` (each foot's force as the springs share it must stay in its
            pyramid with ``min_normal_force``) or ``"best"`` (any sharing the feet can reach,
            the rigid quasi-static set). None: ``"stiffness"`` when a stiffness is known.
    """

    friction: float
    min_normal_force: float
    friction_sides: int = 8
    min_force_model: str = "exact"
    foot_tolerance: float = 1e-3
    ground_tolerance: float = 0.03
    max_base_displacement: tuple[float, float] | None = None
    leg_stiffness: tuple[float, float, float] | None = None
    leg_joint_stiffness: float | Mapping[str, float] | str | None = None
    load_sharing: str | None = None
    ground: tuple[FootGround, ...] | FootGround | None = None

    def __post_init__(self) -> None:
        """Check every field.

        Raises:
            ConfigError: A field is out of range; the message names it.
        """
        _set(self, "friction", finite_float("friction", self.friction, positive=True))
        _set(
            self,
            "min_normal_force",
            finite_float("min_normal_force", self.min_normal_force, nonneg=True),
        )
        _set(self, "friction_sides", integer("friction_sides", self.friction_sides, minimum=3))
        choice("min_force_model", self.min_force_model, MIN_FORCE_MODELS)
        _set(
            self, "foot_tolerance", finite_float("foot_tolerance", self.foot_tolerance, nonneg=True)
        )
        _set(
            self,
            "ground_tolerance",
            finite_float("ground_tolerance", self.ground_tolerance, positive=True),
        )
        if self.leg_stiffness is not None:
            k = vector("leg_stiffness", self.leg_stiffness, 3, positive=True)
            _set(self, "leg_stiffness", k)
        if self.max_base_displacement is not None:
            d = vector("max_base_displacement", self.max_base_displacement, 2, positive=True)
            _set(self, "max_base_displacement", d)
        if self.leg_joint_stiffness is not None:
            _set(self, "leg_joint_stiffness", joint_stiffness(self.leg_joint_stiffness))
        if self.load_sharing is not None:
            choice("load_sharing", self.load_sharing, LOAD_SHARINGS)
        _set(self, "ground", ground_params(self.ground))

    @classmethod
    def from_mapping(cls, raw: Any, where: str = "") -> StanceParams:
        """Read from a YAML mapping (keys = field names); errors name ``where.field``."""
        return _from_mapping(cls, raw, where)

    def __reduce__(self) -> tuple[Any, ...]:
        # MappingProxyType does not pickle; the real-time runner sends params to its process
        values = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        if isinstance(self.leg_joint_stiffness, Mapping):
            values["leg_joint_stiffness"] = dict(self.leg_joint_stiffness)
        return (_rebuild, (type(self), values))


@dataclass(frozen=True)
class LimiterParams:
    """How the arm controller limits the arm's torques.

    Attributes:
        enabled: False: the controller sends the request clipped to the actuator limits (the
            base stabilizer still builds models, for comparison); its commands say ``"off"``.
        projection: ``"task"`` (keeps the end-effector wrench direction) or ``"euclidean"``
            (the nearest allowable torque, the patent's projection).
        limit_fraction: Share of the quasi-static base limit the arm may use, in (0, 1].
        rest_limit_fraction: Share it may use once the limiter has limited, on one stance with
            the base at rest, for ``rest_time``, in [``limit_fraction``, 1]; it rises to it over
            ``rest_time`` more and drops back at once when the rest ends, until the contact
            ends if the stance changed under it (:mod:`steadyarm.limiter.rest_margin`).
            None: :func:`default_rest_fraction` where the base limit is claim 2's (a stiffness
            and ``max_base_displacement`` known, the stance's or the robot config's), else
            always ``limit_fraction``; set it to ``limit_fraction`` to keep that share always.
            Claim 2's limit models a compliant stance, whose margin is for the sway of a load
            that changes (the README's "Which metric when").
        rest_time: How long the base must rest before the fraction rises, and how long it then
            takes to rise [s], > 0.
        rest_speed: Base speed under which it rests: linear [m/s], angular [rad/s], both > 0;
            above the noise of the base's velocity estimate, or it never rests, and above how
            fast the rise itself moves a compliant base (on stock kp 500 legs spot-arm's up to
            0.006 m/s and 0.013 rad/s, anymal-kinova's 0.011 m/s), or the rise undoes itself;
            a shove or an impact's sway is ten times faster.
        kind: Torque model kind, ``"polytope"`` or ``"ellipsoid"``.
        optimizer: Low-speed method of the Euclidean projection, ``"exact"`` or ``"sqp"``.
        observer: External torque observer by registry name (``"momentum"``, ``"expected"``).
        observer_options: Keyword arguments of the observer (e.g. ``{"gain": 50.0}``).
        thresholds: Contact detector levels: a :class:`ContactThresholds` (every joint's,
            used as given), a :class:`ContactLevels` (some joints' by name, the others derived)
            or None: derived from the robot (its torque limits, torque-limit model and observer
            noise, :mod:`steadyarm.limiter.observers.contact_levels`; the robot YAML's
            ``contact_levels`` on top), release at half the level, 3 ticks on, 50 ticks off.
        stale_after: Age of the newest base tick beyond which the arm limiter goes
            conservative [s], > 0.
        stale_fraction: Extra factor on ``limit_fraction`` while stale, in (0, 1].
        storage_capacity: Base ticks kept in storage [-], >= 1.
        max_iterations: Fine-step iterations of the Euclidean adjuster [-], >= 1.
        free_motion_limit: In free motion, scale requests whose arm accelerations would push
            the base out of its allowable set (the optional limiter of [0054]).
        backend: The 1 kHz steps: ``"compiled"`` (the C kernels; an error where they are not
            built), ``"numpy"`` (the reference code) or ``"auto"`` (compiled where built, unless
            ``STEADYARM_NO_KERNELS`` is set).
    """

    enabled: bool = True
    projection: str = "task"
    limit_fraction: float = DEFAULT_LIMIT_FRACTION
    rest_limit_fraction: float | None = None
    rest_time: float = 1.0
    rest_speed: tuple[float, float] = (0.02, 0.05)
    kind: str = "polytope"
    optimizer: str = "exact"
    observer: str = "momentum"
    observer_options: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    thresholds: ContactThresholds | ContactLevels | None = None
    stale_after: float = 0.025
    stale_fraction: float = 0.5
    storage_capacity: int = 8
    max_iterations: int = 8
    free_motion_limit: bool = True
    backend: str = "auto"

    def __post_init__(self) -> None:
        """Check every field (the observer's name and options are checked when it is built).

        Raises:
            ConfigError: A field is out of range; the message names it.
        """
        boolean("enabled", self.enabled)
        choice("projection", self.projection, PROJECTIONS)
        _set(self, "limit_fraction", fraction("limit_fraction", self.limit_fraction))
        if self.rest_limit_fraction is not None:
            rest = fraction("rest_limit_fraction", self.rest_limit_fraction)
            if rest < self.limit_fraction:
                raise ConfigError(
                    "rest_limit_fraction",
                    rest,
                    f"a fraction in [limit_fraction {self.limit_fraction:g}, 1], or None",
                )
            _set(self, "rest_limit_fraction", rest)
        _set(self, "rest_time", finite_float("rest_time", self.rest_time, positive=True))
        _set(self, "rest_speed", _rest_speed(self.rest_speed))
        choice("kind", self.kind, KINDS)
        choice("optimizer", self.optimizer, OPTIMIZERS)
        if not isinstance(self.observer, str):
            raise ConfigError("observer", self.observer, "an observer name, e.g. momentum")
        options = mapping("observer_options", self.observer_options)
        _set(self, "observer_options", MappingProxyType(dict(options)))
        if self.thresholds is not None and not isinstance(
            self.thresholds, ContactThresholds | ContactLevels
        ):
            raise ConfigError(
                "thresholds", self.thresholds, "a ContactThresholds, a ContactLevels or None"
            )
        _set(self, "stale_after", finite_float("stale_after", self.stale_after, positive=True))
        _set(self, "stale_fraction", fraction("stale_fraction", self.stale_fraction))
        _set(
            self,
            "storage_capacity",
            integer("storage_capacity", self.storage_capacity, minimum=1, unit="entries"),
        )
        _set(self, "max_iterations", integer("max_iterations", self.max_iterations, minimum=1))
        boolean("free_motion_limit", self.free_motion_limit)
        choice("backend", self.backend, BACKENDS)

    @classmethod
    def from_mapping(cls, raw: Any, where: str = "") -> LimiterParams:
        """Read from a YAML mapping (keys = field names but ``thresholds``)."""
        return _from_mapping(cls, raw, where)

    def __reduce__(self) -> tuple[Any, ...]:
        # MappingProxyType does not pickle; the real-time runner sends params to its process
        values = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        values["observer_options"] = dict(self.observer_options)
        return (_rebuild, (type(self), values))


def _rest_speed(value: Any) -> tuple[float, float]:
    """``rest_speed`` as (linear [m/s], angular [rad/s]), both finite and > 0."""
    expected = "two speeds > 0: [linear m/s, angular rad/s]"
    if isinstance(value, str) or not isinstance(value, Sequence) or len(value) != 2:
        raise ConfigError("rest_speed", value, expected)
    linear, angular = value
    return (
        finite_float("rest_speed[0]", linear, positive=True),
        finite_float("rest_speed[1]", angular, positive=True),
    )


def _rebuild(cls: Any, values: dict[str, Any]) -> Any:
    return cls(**values)


def split_fields(
    stance: StanceParams | None = None,
    limiter: LimiterParams | None = None,
    fields: Mapping[str, Any] | None = None,
) -> tuple[StanceParams, LimiterParams]:
    """Both parameter objects, with ``fields`` (named after their fields) applied on top.

    Raises:
        ConfigError: A field name belongs to neither type, a stance is missing its required
            fields, or a value is out of range.
    """
    fields = dict(fields or {})
    stance_names = {f.name for f in dataclasses.fields(StanceParams)}
    limiter_names = {f.name for f in dataclasses.fields(LimiterParams)}
    for name in fields:
        if name not in stance_names | limiter_names:
            known = sorted(stance_names | limiter_names)
            raise ConfigError(name, fields[name], f"a parameter name: {', '.join(known)}")
    for given, cls in ((stance, StanceParams), (limiter, LimiterParams)):
        if given is not None and not isinstance(given, cls):
            raise ConfigError(cls.__name__, given, f"a {cls.__name__}")
    s_fields = {k: v for k, v in fields.items() if k in stance_names}
    l_fields = {k: v for k, v in fields.items() if k in limiter_names}
    if stance is None:
        for required in ("friction", "min_normal_force"):
            if required not in s_fields:
                raise ConfigError(required, None, "a value (or a StanceParams)")
        stance = StanceParams(**s_fields)
    elif s_fields:
        stance = dataclasses.replace(stance, **s_fields)
    if limiter is None:
        limiter = LimiterParams(**l_fields)
    elif l_fields:
        limiter = dataclasses.replace(limiter, **l_fields)
    return stance, limiter


STANCE_FIELDS = tuple(f.name for f in dataclasses.fields(StanceParams))
"""Every :class:`StanceParams` field, in declaration order: what each entry point accepts."""


def stance_params(stance: StanceParams | None, fields: Mapping[str, Any]) -> StanceParams:
    """``stance`` with ``fields`` (named after its fields) on top.

    Raises:
        ConfigError: A field that is not a stance parameter, or a bad value.
    """
    names = {f.name for f in dataclasses.fields(StanceParams)}
    for name in fields:
        if name not in names:
            raise ConfigError(name, fields[name], f"a stance parameter: {', '.join(sorted(names))}")
    return split_fields(stance, None, fields)[0]


def _set(obj: Any, name: str, value: Any) -> None:
    object.__setattr__(obj, name, value)


def _from_mapping(cls: Any, raw: Any, where: str) -> Any:
    raw = mapping(where or cls.__name__, raw)
    names = [f.name for f in dataclasses.fields(cls) if f.name != "thresholds"]
    check_keys(where, raw, names)
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in raw.items()}
    try:
        return cls(**values)
    except TypeError as e:  # a required field missing
        missing = [
            f.name
            for f in dataclasses.fields(cls)
            if f.default is dataclasses.MISSING
            and f.default_factory is dataclasses.MISSING
            and f.name not in values
        ]
        field_name = missing[0] if missing else "?"
        raise renamed(where, ConfigError(field_name, None, "this key (it is required)")) from e
    except ConfigError as e:
        raise renamed(where, e) from e
