"""Fault injection in simulation: what goes wrong, as data (a scenario's ``faults`` list).

All fault kinds derive from :class:`Fault`. Each is a frozen dataclass validated when it is
built; :func:`parse_fault` reads one entry of the scenario YAML and names the field of a wrong
value as ``faults[i].field``. The runner applies them through a :class:`FaultInjector`, which
holds their state (random streams, updates in flight) so that the faults stay values.

The kinds (:data:`FAULT_KINDS`)::

    faults:
      - {kind: torque_sensor, noise_std: 1.0, bias: [0, 3, 0, 0, 0, 0]}  # [N m], or per joint
      - {kind: base_updates, delay: 0.05, drop_probability: 0.2,
         drop_windows: [[0.5, 1.5]]}                                   # [s], [-], task time [s]
      - {kind: friction, true_friction: 0.4}                           # [-]
      - {kind: payload, mass: 3.0}                                     # [kg]
      - {kind: shove, force: [0, 60, 0], start: 4.0, duration: 0.2}    # [N] world, [s], [s]

* ``torque_sensor``: the arm torques the controller is told were measured (the ``tau_measured``
  of :meth:`~steadyarm.controller.ArmController.arm_tick`) are the sent ones plus a bias and
  white Gaussian noise, drawn from a stream seeded by the scenario's seed. Physics is untouched.
* ``base_updates``: each base-stabilizer update is computed from the state at its own time but
  reaches the arm limiter ``delay`` later (it is stamped with the time it was computed, so its
  age is what the arm limiter sees), or never: dropped with ``drop_probability`` or inside a
  ``drop_windows`` interval. Long enough gaps put the controller into its stale-model mode.
* ``friction``: MuJoCo's floor and feet use ``true_friction`` while the controller keeps the
  scenario's ``friction``: the model may allow tangential forces the floor cannot carry.
* ``payload``: a point mass at the end-effector point that the robot model does not know (the
  controller, the impedance's gravity compensation and the base model all ignore it). Its
  force on the hand, ``m (g + a)``, is added to the measured end-effector force.
* ``shove``: a push on the base from outside (a person, a cart): ``force`` at the root body's
  centre of mass (MuJoCo's ``xfrc_applied``) from task time ``start`` for ``duration``. The
  controller is not told; it sees the base move.

The sensor and update faults start when the task starts (task time 0), so that settling is the
same as in the nominal run; friction and payload are physical and present from the start, a
shove at its own task time.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, TypeVar

import numpy as np

from steadyarm.errors import ConfigError
from steadyarm.robot.config import finite_float
from steadyarm.validation import vector3

PerJoint = float | tuple[float, ...]
"""A value for every arm joint, or one for all of them."""


@dataclass(frozen=True)
class Fault:
    """Base of the fault kinds: a kind name, the keys it reads and a one-line description."""

    kind: ClassVar[str] = ""
    keys: ClassVar[tuple[str, ...]] = ()

    def describe(self) -> str:
        """One line for reports, with units."""
        raise NotImplementedError

    def to_json(self) -> dict[str, Any]:
        """The fault as a JSON-ready dict (``kind`` first)."""
        out: dict[str, Any] = {"kind": self.kind}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            out[f.name] = _listed(v)
        return out


def _listed(v: Any) -> Any:
    return [_listed(x) for x in v] if isinstance(v, tuple) else v


def _per_joint(where: str, value: Any, *, nonneg: bool = False) -> PerJoint:
    if isinstance(value, Sequence) and not isinstance(value, str):
        if len(value) == 0:
            raise ConfigError(where, value, "a number or one number per arm joint")
        return tuple(finite_float(f"{where}[{i}]", x, nonneg=nonneg) for i, x in enumerate(value))
    return finite_float(where, value, nonneg=nonneg)


def per_joint_array(where: str, value: PerJoint, n_arm: int) -> np.ndarray:
    """``value`` as one entry per arm joint (n_arm,); read-only.

    Raises:
        ConfigError: ``value`` is a list whose length is not ``n_arm``.
    """
    if isinstance(value, tuple):
        if len(value) != n_arm:
            raise ConfigError(
                where, list(value), f"a number or {n_arm} numbers (one per arm joint)"
            )
        arr = np.array(value, dtype=float)
    else:
        arr = np.full(n_arm, float(value))
    arr.setflags(write=False)
    return arr


def _fmt_joint(value: PerJoint) -> str:
    if isinstance(value, tuple):
        return "[" + ", ".join(f"{x:g}" for x in value) + "]"
    return f"{value:g}"


@dataclass(frozen=True)
class TorqueSensorFault(Fault):
    """Bias and white noise on the arm torques the controller is told were measured.

    Attributes:
        noise_std: Standard deviation of the noise per tick [N m]; scalar or per joint, >= 0.
        bias: Constant offset [N m]; scalar or per joint.
    """

    kind: ClassVar[str] = "torque_sensor"
    keys: ClassVar[tuple[str, ...]] = ("noise_std", "bias")
    noise_std: PerJoint = 0.0
    bias: PerJoint = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "noise_std", _per_joint("noise_std", self.noise_std, nonneg=True))
        object.__setattr__(self, "bias", _per_joint("bias", self.bias))

    def describe(self) -> str:  # noqa: D102
        parts = []
        if self.noise_std != 0.0:
            parts.append(f"noise {_fmt_joint(self.noise_std)} N m")
        if self.bias != 0.0:
            parts.append(f"bias {_fmt_joint(self.bias)} N m")
        return "torque sensor " + (", ".join(parts) or "exact")


@dataclass(frozen=True)
class BaseUpdatesFault(Fault):
    """Base-stabilizer updates that reach the arm limiter late, or never.

    Attributes:
        delay: Time from an update's computation to its arrival [s], >= 0.
        drop_probability: Chance that an update is lost [-], in [0, 1].
        drop_windows: ``(start, end)`` task-time intervals in which every update is lost [s].
    """

    kind: ClassVar[str] = "base_updates"
    keys: ClassVar[tuple[str, ...]] = ("delay", "drop_probability", "drop_windows")
    delay: float = 0.0
    drop_probability: float = 0.0
    drop_windows: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "delay", finite_float("delay", self.delay, nonneg=True))
        p = finite_float("drop_probability", self.drop_probability, nonneg=True)
        if p > 1.0:
            raise ConfigError("drop_probability", self.drop_probability, "a probability in [0, 1]")
        object.__setattr__(self, "drop_probability", p)
        raw = self.drop_windows
        if not isinstance(raw, Sequence) or isinstance(raw, str):
            raise ConfigError("drop_windows", raw, "a list of [start, end] task times [s]")
        windows = []
        for i, w in enumerate(raw):
            where = f"drop_windows[{i}]"
            if not isinstance(w, Sequence) or isinstance(w, str) or len(w) != 2:
                raise ConfigError(where, w, "[start, end] task times [s]")
            a, b = (finite_float(f"{where}[{j}]", x) for j, x in enumerate(w))
            if not b > a:
                raise ConfigError(where, list(w), "[start, end] with end > start [s]")
            windows.append((a, b))
        object.__setattr__(self, "drop_windows", tuple(windows))

    def dropped_in_window(self, t_task: float) -> bool:
        """The update computed at task time ``t_task`` [s] falls in a drop window."""
        return any(a <= t_task < b for a, b in self.drop_windows)

    def describe(self) -> str:  # noqa: D102
        parts = []
        if self.delay > 0:
            parts.append(f"delayed {1e3 * self.delay:g} ms")
        if self.drop_probability > 0:
            parts.append(f"{100 * self.drop_probability:g} % dropped")
        if self.drop_windows:
            w = ", ".join(f"{a:g}-{b:g} s" for a, b in self.drop_windows)
            parts.append(f"all dropped in {w}")
        return "base updates " + (", ".join(parts) or "unchanged")


@dataclass(frozen=True)
class FrictionFault(Fault):
    """The floor's true friction differs from the ``friction`` the controller assumes.

    Attributes:
        true_friction: Coulomb coefficient of the floor and feet in MuJoCo [-], > 0.
    """

    kind: ClassVar[str] = "friction"
    keys: ClassVar[tuple[str, ...]] = ("true_friction",)
    true_friction: float = 0.6

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "true_friction", finite_float("true_friction", self.true_friction, positive=True)
        )

    def describe(self) -> str:  # noqa: D102
        return f"true friction {self.true_friction:g}"


@dataclass(frozen=True)
class PayloadFault(Fault):
    """A mass at the end-effector point that the controller does not know about.

    Attributes:
        mass: Payload mass [kg], > 0.
    """

    kind: ClassVar[str] = "payload"
    keys: ClassVar[tuple[str, ...]] = ("mass",)
    mass: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", finite_float("mass", self.mass, positive=True))

    def describe(self) -> str:  # noqa: D102
        return f"unknown payload {self.mass:g} kg"


@dataclass(frozen=True)
class ShoveFault(Fault):
    """A push on the base from outside, which the controller is not told of.

    Attributes:
        force: The push on the root body at its centre of mass, world axes (3,) [N].
        start: Task time it begins [s], >= 0.
        duration: How long it lasts [s], > 0.
    """

    kind: ClassVar[str] = "shove"
    keys: ClassVar[tuple[str, ...]] = ("force", "start", "duration")
    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    start: float = 0.0
    duration: float = 0.2

    def __post_init__(self) -> None:
        object.__setattr__(self, "force", vector3("force", self.force))
        object.__setattr__(self, "start", finite_float("start", self.start, nonneg=True))
        object.__setattr__(self, "duration", finite_float("duration", self.duration, positive=True))

    def force_at(self, t_task: float) -> tuple[float, float, float]:
        """The push at task time ``t_task`` [s]: ``force`` while it lasts, else zero [N]."""
        on = self.start <= t_task < self.start + self.duration
        return self.force if on else (0.0, 0.0, 0.0)

    def describe(self) -> str:  # noqa: D102
        fx, fy, fz = self.force
        return f"shove ({fx:g}, {fy:g}, {fz:g}) N for {self.duration:g} s at {self.start:g} s"


FAULT_TYPES: Mapping[str, type[Fault]] = {
    cls.kind: cls
    for cls in (TorqueSensorFault, BaseUpdatesFault, FrictionFault, PayloadFault, ShoveFault)
}
"""Fault class of each kind."""
FAULT_KINDS: tuple[str, ...] = tuple(FAULT_TYPES)
"""The fault kinds a scenario's ``faults`` entries may name."""


def parse_fault(index: int, raw: Any) -> Fault:
    """Validate one entry of a scenario's ``faults`` list.

    Args:
        index: Its position in the list (for the field names in errors).
        raw: The mapping: ``kind`` and that kind's keys.

    Returns:
        The fault.

    Raises:
        ConfigError: Not a mapping, unknown kind or key, or a bad value; the field is named
            ``faults[index].key``.
    """
    where = f"faults[{index}]"
    if not isinstance(raw, Mapping):
        raise ConfigError(where, raw, f"a mapping with a kind ({', '.join(FAULT_KINDS)})")
    kind = raw.get("kind")
    if not isinstance(kind, str) or kind not in FAULT_TYPES:
        raise ConfigError(f"{where}.kind", kind, f"a fault kind: {', '.join(FAULT_KINDS)}")
    cls = FAULT_TYPES[kind]
    for key in raw:
        if key != "kind" and key not in cls.keys:
            raise ConfigError(
                f"{where}.{key}", raw[key], f"a key of a {kind} fault: kind, {', '.join(cls.keys)}"
            )
    if len(raw) == 1:
        raise ConfigError(where, dict(raw), f"at least one of {', '.join(cls.keys)}")
    try:
        return cls(**{k: v for k, v in raw.items() if k != "kind"})
    except ConfigError as e:
        raise ConfigError(f"{where}.{e.field}", e.value, e.expected) from e


def parse_faults(raw: Any) -> tuple[Fault, ...]:
    """Validate a scenario's ``faults`` list; each kind may appear once.

    Raises:
        ConfigError: Not a list, a bad entry, or a kind given twice.
    """
    if not isinstance(raw, list):
        raise ConfigError("faults", raw, "a list of fault mappings")
    out: list[Fault] = []
    for i, entry in enumerate(raw):
        fault = parse_fault(i, entry)
        for j, other in enumerate(out):
            if other.kind == fault.kind:
                raise ConfigError(
                    f"faults[{i}].kind", fault.kind, f"each kind once (faults[{j}] is one already)"
                )
        out.append(fault)
    return tuple(out)


FaultT = TypeVar("FaultT", bound=Fault)


def find_fault(faults: Sequence[Fault], cls: type[FaultT]) -> FaultT | None:
    """The fault of class ``cls`` in ``faults``, or None."""
    for f in faults:
        if isinstance(f, cls):
            return f
    return None


def physics_friction(faults: Sequence[Fault], assumed: float) -> float:
    """Friction coefficient MuJoCo uses: the friction fault's, else ``assumed`` [-]."""
    f = find_fault(faults, FrictionFault)
    return assumed if f is None else f.true_friction


@dataclass(frozen=True)
class PendingUpdate:
    """A base-stabilizer update on its way to the arm limiter.

    Attributes:
        t: Time it was computed (its stamp) [s].
        arrival: Time it reaches the arm limiter [s].
        q: Configuration it is computed from (Pinocchio order).
        tau_request: The request it optimizes [N m], (n_arm,), or None.
        faulted: It went through the base-updates fault (task time >= 0).
    """

    t: float
    arrival: float
    q: np.ndarray
    tau_request: np.ndarray | None
    faulted: bool = False


@dataclass
class FaultCounts:
    """What the injector did during a run.

    Attributes:
        updates_sent: Base updates computed [-].
        updates_dropped: Of those, lost [-].
        updates_delivered: Delivered to the controller [-].
        max_update_age_s: Largest age of a delivered update on arrival [s].
    """

    updates_sent: int = 0
    updates_dropped: int = 0
    updates_delivered: int = 0
    max_update_age_s: float = 0.0


class FaultInjector:
    """Applies a scenario's faults inside the runner loop; holds their random streams.

    Each fault draws from its own stream, seeded from the scenario seed and the fault's position
    in the list: the same scenario gives the same run, and adding a fault does not change the
    draws of the others.
    """

    def __init__(self, faults: Sequence[Fault], *, n_arm: int, seed: int) -> None:
        """Check the faults against the robot and seed their streams.

        Args:
            faults: The scenario's faults.
            n_arm: Arm joints of the robot [-].
            seed: The scenario's seed.

        Raises:
            ConfigError: A per-joint value has the wrong length (``faults[i].bias``).
        """
        self.faults = tuple(faults)
        self.counts = FaultCounts()
        self._sensor: tuple[np.ndarray, np.ndarray, np.random.Generator] | None = None
        self._updates: BaseUpdatesFault | None = None
        self._update_rng: np.random.Generator | None = None
        self.payload_mass = 0.0
        self.shove: ShoveFault | None = None
        """The shove, applied by the runner in MuJoCo (None: none)."""
        for i, f in enumerate(self.faults):
            rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i,)))
            if isinstance(f, TorqueSensorFault):
                std = per_joint_array(f"faults[{i}].noise_std", f.noise_std, n_arm)
                bias = per_joint_array(f"faults[{i}].bias", f.bias, n_arm)
                self._sensor = (std, bias, rng)
            elif isinstance(f, BaseUpdatesFault):
                self._updates = f
                self._update_rng = rng
            elif isinstance(f, PayloadFault):
                self.payload_mass = f.mass
            elif isinstance(f, ShoveFault):
                self.shove = f
        self._pending: deque[PendingUpdate] = deque()

    def measured_torque(self, tau_sent: np.ndarray, t_task: float) -> np.ndarray:
        """What the torque sensors report for ``tau_sent`` [N m], (n_arm,), at task time [s]."""
        if self._sensor is None or t_task < 0:
            return tau_sent
        std, bias, rng = self._sensor
        return tau_sent + bias + std * rng.standard_normal(tau_sent.shape[0])

    def base_update(
        self, t: float, t_task: float, q: np.ndarray, tau_request: np.ndarray | None
    ) -> None:
        """The base stabilizer computes an update at time ``t`` [s]: send it (or lose it)."""
        f = self._updates
        if f is None or t_task < 0:
            self._pending.append(PendingUpdate(t, t, q, tau_request))
            return
        self.counts.updates_sent += 1
        assert self._update_rng is not None
        lost = self._update_rng.random() < f.drop_probability  # drawn every time: reproducible
        if lost or f.dropped_in_window(t_task):
            self.counts.updates_dropped += 1
            return
        req = None if tau_request is None else np.array(tau_request, dtype=float)
        self._pending.append(PendingUpdate(t, t + f.delay, np.array(q, dtype=float), req, True))

    def arrivals(self, now: float) -> list[PendingUpdate]:
        """Updates reaching the arm limiter by ``now`` [s], oldest first."""
        out = []
        while self._pending and self._pending[0].arrival <= now + 1e-9:
            u = self._pending.popleft()
            out.append(u)
            if u.faulted:
                self.counts.updates_delivered += 1
                self.counts.max_update_age_s = max(self.counts.max_update_age_s, now - u.t)
        return out

    def summary(self) -> dict[str, Any]:
        """The counts as a JSON-ready dict (empty without a base-updates fault)."""
        if self._updates is None:
            return {}
        c = self.counts
        return {
            "updates_sent": c.updates_sent,
            "updates_dropped": c.updates_dropped,
            "updates_delivered": c.updates_delivered,
            "max_update_age_s": c.max_update_age_s,
        }
