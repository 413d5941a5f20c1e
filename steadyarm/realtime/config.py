"""What a real-time run builds and its pacing: :class:`ControllerSpec`, :class:`RealtimeConfig`.

Both are frozen and picklable: the spec crosses into the base stabilizer's process, where that
loop builds its own controller from it, so both loops run on the same parameters.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from steadyarm.controller import ArmController
from steadyarm.errors import ConfigError
from steadyarm.params import LimiterParams, StanceParams, split_fields
from steadyarm.robot import Robot, load_robot
from steadyarm.validation import boolean, choice, finite_float, integer

BASE_MODES = ("process", "thread", "zenoh")
DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
"""Where ``base_mode="zenoh"`` finds ``steadyarm serve-base`` by default (this computer)."""


@dataclass(frozen=True)
class ControllerSpec:
    """How to build the robot and an :class:`ArmController`, in this process or another one.

    Attributes:
        robot: Built-in robot name or path of a URDF/MJCF description.
        config: YAML configuration path (required for a description path).
        stance: What the base evaluator [0038] assumes of the feet and the ground; default
            friction 0.6 [-], minimum normal force 15 N.
        limiter: How the arm controller limits (default :class:`LimiterParams`).
    """

    robot: str | Path = "spot-arm"
    config: str | Path | None = None
    stance: StanceParams = field(default_factory=lambda: StanceParams(0.6, 15.0))
    limiter: LimiterParams = field(default_factory=LimiterParams)

    def __post_init__(self) -> None:
        """Check the parameter types (their values were checked when they were built).

        Raises:
            ConfigError: ``stance`` or ``limiter`` is not of its type.
        """
        for name, cls in (("stance", StanceParams), ("limiter", LimiterParams)):
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(name, getattr(self, name), f"a {cls.__name__}")

    @classmethod
    def from_fields(
        cls, robot: str | Path = "spot-arm", config: str | Path | None = None, **fields: Any
    ) -> ControllerSpec:
        """A spec from parameter fields given one by one (``friction=0.6, projection="task"``).

        Args:
            robot: As :attr:`robot`.
            config: As :attr:`config`.
            **fields: Fields of :class:`StanceParams` and :class:`LimiterParams`
                (``friction`` and ``min_normal_force`` are required).

        Raises:
            ConfigError: A field of neither type, a missing stance field, or a bad value.
        """
        stance, limiter = split_fields(None, None, fields)
        return cls(robot, config, stance, limiter)

    def load_robot(self) -> Robot:
        """Load the robot (a fresh Pinocchio model and data)."""
        return load_robot(self.robot, self.config)

    def build(self, robot: Robot | None = None) -> ArmController:
        """Build a controller on ``robot`` (a freshly loaded one when None)."""
        return ArmController(
            robot if robot is not None else self.load_robot(), self.stance, self.limiter
        )


@dataclass(frozen=True)
class RealtimeConfig:
    """Rates and pacing of :class:`~steadyarm.realtime.runner.RealtimeRunner`.

    Attributes:
        arm_hz: Arm limiter rate [Hz].
        base_hz: Base stabilizer rate [Hz], at most ``arm_hz``.
        duration: Length of the run [s].
        base_mode: ``"process"`` or ``"thread"`` (see :mod:`steadyarm.realtime.base_loop`),
            or ``"zenoh"``: models from ``steadyarm serve-base`` on another computer
            (:mod:`steadyarm.realtime.zenoh_transport`).
        endpoint: With ``base_mode="zenoh"``, the Zenoh endpoint ``serve-base`` listens on
            (e.g. ``tcp/192.168.1.20:7447``).
        spin: Busy-wait before each arm slot after the sleep [s], 0 <= spin < one arm
            period; None (the default): the fast loop never sleeps, except with
            ``base_mode="thread"`` (the base thread would starve) or a ``priority`` (Linux
            throttles a SCHED_FIFO task that never sleeps: 50 ms of every second), where it
            sleeps as with 0.3 ms. Measured on a 2-core VM,
            sleeping between ticks let the core go cold: ``arm_tick`` took 70 us median
            instead of 41 us and 12% of the deadlines were missed instead of 0.3%. The
            base stabilizer always sleeps until 0.3 ms before its slot.
        switch_interval: Interpreter switch interval while running (``sys.setswitchinterval``)
            [s]; None keeps Python's (5 ms), except with ``base_mode="zenoh"``: 0.2 ms (the
            subscriber's callback needs the interpreter lock the busy fast loop holds; see
            :data:`~steadyarm.realtime.runner.ZENOH_SWITCH_INTERVAL`). Matters for
            ``base_mode="thread"`` too.
        priority: SCHED_FIFO priority for the fast loop (1-99), None to keep the normal
            scheduler; needs the right to set it (CAP_SYS_NICE; the report's
            :class:`~steadyarm.realtime.os_grants.Grants` says whether it was granted).
        cpus: CPUs the fast loop's thread runs on (Linux ``sched_setaffinity``), e.g. ``(1,)``;
            None leaves it to the scheduler. Refused (a CPU this process may not use): the run
            goes on unpinned and the report says so.
        base_cpus: CPUs of the base stabilizer (its process or thread) and of the fast loop's
            process's other threads (Zenoh's, BLAS's); None: the usable CPUs not in ``cpus``
            when ``cpus`` is given, else unchanged. Must not share a CPU with ``cpus``.
        lock_memory: ``mlockall(MCL_CURRENT | MCL_FUTURE)`` for the run: no page of the
            process is dropped or paged out meanwhile (needs CAP_IPC_LOCK or a large enough
            RLIMIT_MEMLOCK; refused, the run goes on unlocked and the report says so).
        probe_misses: Read the fast loop thread's scheduler and page-fault counters after each
            tick (about 3 us, outside the tick's timed compute) and classify each missed
            deadline (:mod:`steadyarm.realtime.miss_probe`).
        warmup_ticks: Arm ticks run before the clock starts (caches, first model) [-].
        record: Keep every arm tick's torque and timing in the report.
    """

    arm_hz: float = 1000.0
    base_hz: float = 200.0
    duration: float = 1.0
    base_mode: str = "process"
    endpoint: str = DEFAULT_ENDPOINT
    spin: float | None = None
    switch_interval: float | None = None
    priority: int | None = None
    cpus: tuple[int, ...] | None = None
    base_cpus: tuple[int, ...] | None = None
    lock_memory: bool = False
    probe_misses: bool = True
    warmup_ticks: int = 20
    record: bool = False

    def __post_init__(self) -> None:
        """Check every field.

        Raises:
            ConfigError: A field is out of range; the message names it.
        """
        arm_hz = finite_float("arm_hz", self.arm_hz, positive=True)
        base_hz = finite_float("base_hz", self.base_hz, positive=True)
        if base_hz > arm_hz:
            raise ConfigError("base_hz", self.base_hz, f"a rate <= arm_hz = {arm_hz:g} Hz")
        finite_float("duration", self.duration, positive=True)
        choice("base_mode", self.base_mode, BASE_MODES)
        check_endpoint("endpoint", self.endpoint)
        if self.spin is not None:
            spin = finite_float("spin", self.spin, nonneg=True)
            if spin >= 1.0 / arm_hz:
                raise ConfigError(
                    "spin", self.spin, f"None or a time < one arm period {1.0 / arm_hz:g} s"
                )
        if self.switch_interval is not None:
            finite_float("switch_interval", self.switch_interval, positive=True)
        if self.priority is not None and integer("priority", self.priority, minimum=1) > 99:
            raise ConfigError("priority", self.priority, "None or an int in 1..99")
        for name in ("cpus", "base_cpus"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, cpu_set(name, value))
        if self.cpus is not None and self.base_cpus is not None:
            shared = sorted(set(self.cpus) & set(self.base_cpus))
            if shared:
                raise ConfigError(
                    "base_cpus", self.base_cpus, f"CPUs not in cpus (shares {shared})"
                )
        boolean("lock_memory", self.lock_memory)
        boolean("probe_misses", self.probe_misses)
        integer("warmup_ticks", self.warmup_ticks, minimum=0)


MAX_CPU = 4095
"""Highest CPU index a ``cpus`` field takes [-]."""


def cpu_set(field: str, value: object) -> tuple[int, ...]:
    """A non-empty set of distinct CPU indices 0..:data:`MAX_CPU`, as a sorted tuple.

    Raises:
        ConfigError: ``value`` is not a list or tuple of such ints.
    """
    expected = f"None or a non-empty list of distinct CPU indices 0..{MAX_CPU}"
    if not isinstance(value, list | tuple) or not value:
        raise ConfigError(field, value, expected)
    cpus = [integer(field, c, minimum=0) for c in value]
    if len(set(cpus)) != len(cpus) or max(cpus) > MAX_CPU:
        raise ConfigError(field, value, expected)
    return tuple(sorted(cpus))


def check_endpoint(field: str, value: object) -> str:
    """A Zenoh endpoint ``<protocol>/<address>:<port>`` (e.g. ``tcp/127.0.0.1:7447``).

    Raises:
        ConfigError: ``value`` is not a string of that form.
    """
    if isinstance(value, str):
        proto, _, address = value.partition("/")
        host, _, port = address.rpartition(":")
        if proto in ("tcp", "udp", "quic", "tls") and host and port.isdigit():
            return value
    raise ConfigError(field, value, "an endpoint like 'tcp/127.0.0.1:7447'")
