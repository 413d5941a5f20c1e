r"""Real-time runner: the base stabilizer (~200 Hz) and the arm limiter (~1 kHz) as two loops.

The arm limiter runs in the calling thread against an :class:`ArmInterface` backend (the MuJoCo
scene of :mod:`steadyarm.realtime.mujoco_backend` or :class:`LogBackend`). The base stabilizer
runs beside it at its own rate, with its own :class:`~steadyarm.controller.ArmController` (and
its own Pinocchio data: the two loops never share a ``pin.Data``), either

* ``base_mode="process"`` (default): a ``spawn``-ed process. The two processes exchange data
  through two :class:`SeqlockChannel`\ s in shared memory: arm state and request towards the
  base, pickled :class:`~steadyarm.stabilizer.storage.StoredModel`\ s (or fault notices) back;
  or
* ``base_mode="thread"``: a thread that publishes into the arm limiter's
  :class:`~steadyarm.stabilizer.storage.TorqueStorage` directly (its reference swap).

Why a process by default (measured, ``benchmarks/realtime_60s.py``, spot-arm, 2-core VM shared
with other jobs, load average 1-4): a base tick is 1-2 ms (p99 up to 7 ms) of mostly
Python-level work that holds the GIL. In a thread it delays the 1 kHz loop whenever it holds the
interpreter when the fast loop wakes (up to the switch interval, 5 ms by default): 60 s with the
contact path every tick gave 26 % arm deadline misses and 1,680 base misses in a thread, 24 %
with a 0.1 ms switch interval, 22 % and 957 in a process; the misses left in a process come from
the machine's other load, and with SCHED_FIFO (``priority``) the process split gave 0.9 % arm
misses (p99 0.99 ms, p99.9 1.32 ms) and no base miss. A process costs the fast loop the
unpickling of one entry (about 90 kB) every 5 ms, about 0.1 ms.

Handoff without blocking: the fast loop reads the channel with a seqlock. The writer makes the
slot's sequence number odd, writes the payload and its CRC-32, makes the sequence even, then
publishes the slot's message number; the reader takes the published slot, copies it and keeps
the copy only when the sequence was even and unchanged across the copy and the CRC matches. A
torn read is thrown away (and counted) and the previous entry stays in use, so the fast loop
never waits and never unpickles a half-written entry. Two slots alternate, so the writer is
almost never in the slot the reader wants. 8-byte aligned stores are atomic and stay in order
on x86-64 (total store order); the CRC also catches a reordered read on a weaker CPU.

Pacing (:func:`sleep_until`): each tick has a slot ``t0 + k / rate`` on
``time.perf_counter`` (CLOCK_MONOTONIC on Linux, shared by all processes). The loop sleeps
with ``time.sleep`` until ``spin`` before the slot (Linux wakes up 50-100 us late, more under
load) and busy-waits on ``perf_counter`` for the rest; by default the fast loop does not sleep
at all (see :class:`RealtimeConfig`), the base stabilizer does. A tick that ends more than a
period after its next slot drops the slots it cannot make (counted as ``skipped``) instead of
running a burst of late ticks.

Priority (``priority``): the fast loop can run at SCHED_FIFO (Linux, with the right to set it);
the base process then runs one priority below it, so that other work on the machine delays
neither. Without it both share the CPU with everything else (the benchmark measures both).

A deadline miss is a tick whose compute (read state, poll storage, request, ``arm_tick``, send)
took longer than the period, or that started more than a period after its slot; skipped slots are
counted on their own.
"""

from __future__ import annotations

import gc
import math
import multiprocessing as mp
import os
import pickle
import sys
import threading
import time
import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from steadyarm.controller import ArmController, BaseUpdate
from steadyarm.errors import ConfigError, SteadyArmError
from steadyarm.limiter.torque_instructor import EndEffectorTarget, ImpedanceInstructor
from steadyarm.limiter.torque_transmitter import ArmInterface, ArmState
from steadyarm.robot import Robot, load_robot
from steadyarm.robot.config import finite_float
from steadyarm.stabilizer.storage import StoredModel

BASE_MODES = ("process", "thread")
PERCENTILES = (50.0, 99.0, 99.9)
_HEADER = 64  # bytes per header: published count, or a slot's seq, length, crc
_READY_TIMEOUT = 120.0  # [s] for the base process to import, load the robot and warm up


# -- configuration ------------------------------------------------------------------------------


@dataclass(frozen=True)
class ControllerSpec:
    """How to build the robot and an :class:`ArmController`, in this process or another one.

    Both loops build their own controller from the same spec, so both use the same parameters.

    Attributes:
        robot: Built-in robot name or path of a URDF/MJCF description.
        config: YAML configuration path (required for a description path).
        controller: Keyword arguments of :class:`ArmController` (``friction`` and
            ``min_normal_force`` are required).
    """

    robot: str = "spot-arm"
    config: str | None = None
    controller: Mapping[str, Any] = field(
        default_factory=lambda: {"friction": 0.6, "min_normal_force": 15.0}
    )

    def load_robot(self) -> Robot:
        """Load the robot (a fresh Pinocchio model and data)."""
        return load_robot(self.robot, self.config)

    def build(self, robot: Robot | None = None) -> ArmController:
        """Build a controller on ``robot`` (a freshly loaded one when None).

        Raises:
            ConfigError: A controller argument is wrong.
        """
        return ArmController(robot if robot is not None else self.load_robot(), **self.controller)


@dataclass(frozen=True)
class RealtimeConfig:
    """Rates and pacing of :class:`RealtimeRunner`.

    Attributes:
        arm_hz: Arm limiter rate [Hz].
        base_hz: Base stabilizer rate [Hz], at most ``arm_hz``.
        duration: Length of the run [s].
        base_mode: ``"process"`` or ``"thread"`` (see the module docstring).
        spin: Busy-wait before each arm slot after the sleep [s], 0 <= spin < one arm
            period; None (the default): the fast loop never sleeps, except with
            ``base_mode="thread"`` (the base thread would starve) or a ``priority`` (Linux
            throttles a SCHED_FIFO task that never sleeps: 50 ms of every second), where it
            sleeps as with 0.3 ms. Measured on a 2-core VM,
            sleeping between ticks let the core go cold: ``arm_tick`` took 70 us median
            instead of 41 us and 12% of the deadlines were missed instead of 0.3%. The
            base stabilizer always sleeps until 0.3 ms before its slot.
        switch_interval: Interpreter switch interval while running (``sys.setswitchinterval``)
            [s]; None keeps Python's (5 ms). Matters for ``base_mode="thread"``.
        priority: SCHED_FIFO priority for the fast loop (1-99), None to keep the normal
            scheduler; needs the right to set it (the report says whether it was granted).
        warmup_ticks: Arm ticks run before the clock starts (caches, first model) [-].
        record: Keep every arm tick's torque and timing in the report.
    """

    arm_hz: float = 1000.0
    base_hz: float = 200.0
    duration: float = 1.0
    base_mode: str = "process"
    spin: float | None = None
    switch_interval: float | None = None
    priority: int | None = None
    warmup_ticks: int = 20
    record: bool = False

    def __post_init__(self) -> None:
        arm_hz = finite_float("arm_hz", self.arm_hz, positive=True)
        base_hz = finite_float("base_hz", self.base_hz, positive=True)
        if base_hz > arm_hz:
            raise ConfigError("base_hz", self.base_hz, f"a rate <= arm_hz = {arm_hz:g} Hz")
        finite_float("duration", self.duration, positive=True)
        if self.base_mode not in BASE_MODES:
            raise ConfigError("base_mode", self.base_mode, f"one of {BASE_MODES}")
        if self.spin is not None:
            spin = finite_float("spin", self.spin, nonneg=True)
            if spin >= 1.0 / arm_hz:
                raise ConfigError(
                    "spin", self.spin, f"None or a time < one arm period {1.0 / arm_hz:g} s"
                )
        if self.switch_interval is not None:
            finite_float("switch_interval", self.switch_interval, positive=True)
        if self.priority is not None and (
            isinstance(self.priority, bool)
            or not isinstance(self.priority, int)
            or not 1 <= self.priority <= 99
        ):
            raise ConfigError("priority", self.priority, "None or an int in 1..99")
        if (
            isinstance(self.warmup_ticks, bool)
            or not isinstance(self.warmup_ticks, int)
            or self.warmup_ticks < 0
        ):
            raise ConfigError("warmup_ticks", self.warmup_ticks, "an int >= 0")


# -- results ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LoopStats:
    """Timing of one loop.

    Attributes:
        name: ``"arm"`` or ``"base"``.
        rate_hz: Target rate [Hz].
        ticks: Ticks run [-].
        deadline_misses: Ticks whose compute exceeded the period or that started more than a
            period late [-].
        overruns: Ticks whose compute exceeded the period [-].
        late_starts: Ticks that started more than a period after their slot [-].
        skipped: Slots dropped to catch up after a long tick [-].
        compute_s: Tick compute time percentiles p50, p99, p99.9 [s].
        compute_max_s: Longest tick [s].
        lateness_s: Start lateness percentiles p50, p99, p99.9 [s].
        lateness_max_s: Largest start lateness [s].
        mean_rate_hz: Ticks per second actually run [Hz].
    """

    name: str
    rate_hz: float
    ticks: int
    deadline_misses: int
    overruns: int
    late_starts: int
    skipped: int
    compute_s: tuple[float, float, float]
    compute_max_s: float
    lateness_s: tuple[float, float, float]
    lateness_max_s: float
    mean_rate_hz: float

    @classmethod
    def from_samples(
        cls,
        name: str,
        rate_hz: float,
        compute: np.ndarray,
        lateness: np.ndarray,
        skipped: int,
        wall: float,
    ) -> LoopStats:
        """Summarise per-tick compute times and start lateness [s] over ``wall`` seconds."""
        period = 1.0 / rate_hz
        n = len(compute)
        over = compute > period
        late = lateness > period

        def pct(x: np.ndarray) -> tuple[float, float, float]:
            if len(x) == 0:
                return (math.nan, math.nan, math.nan)
            p = np.percentile(x, PERCENTILES)
            return (float(p[0]), float(p[1]), float(p[2]))

        return cls(
            name=name,
            rate_hz=rate_hz,
            ticks=n,
            deadline_misses=int(np.sum(over | late)),
            overruns=int(np.sum(over)),
            late_starts=int(np.sum(late)),
            skipped=int(skipped),
            compute_s=pct(compute),
            compute_max_s=float(np.max(compute)) if n else math.nan,
            lateness_s=pct(lateness),
            lateness_max_s=float(np.max(lateness)) if n else math.nan,
            mean_rate_hz=n / wall if wall > 0 else math.nan,
        )

    def summary(self) -> str:
        """One line: ticks, misses and the p50 / p99 / p99.9 / max tick times [ms]."""
        c = [1e3 * x for x in (*self.compute_s, self.compute_max_s)]
        s = [1e3 * x for x in (*self.lateness_s, self.lateness_max_s)]
        return (
            f"{self.name:4s} {self.rate_hz:6.0f} Hz: {self.ticks} ticks ({self.mean_rate_hz:.1f} "
            f"Hz), misses {self.deadline_misses} (overrun {self.overruns}, late {self.late_starts})"
            f", skipped {self.skipped}; compute p50/p99/p99.9/max {c[0]:.3f}/{c[1]:.3f}/"
            f"{c[2]:.3f}/{c[3]:.3f} ms; start lateness {s[0]:.3f}/{s[1]:.3f}/{s[2]:.3f}/"
            f"{s[3]:.3f} ms"
        )


@dataclass(frozen=True)
class RealtimeReport:
    """What a run did.

    Attributes:
        config: The run's configuration.
        arm: Timing of the arm limiter loop.
        base: Timing of the base stabilizer loop.
        arm_tick_s: ``arm_tick`` alone (no backend, no request), p50, p99, p99.9 [s].
        backend_s: The backend's ``read_state`` plus ``send`` (for MuJoCo: the physics steps,
            which a real arm does not cost the loop), p50, p99, p99.9 [s].
        base_updates: Base updates the arm limiter took over (models and fault notices) [-].
        torn_reads: Seqlock reads thrown away because the writer was in the slot [-].
        base_faults: Base-tick faults by reason code.
        faults: Arm-tick faults by reason code (the fast controller's diagnostics).
        modes: Arm ticks per mode (``"free"``, ``"contact"``, ``"stale"``, ``"safe"``).
        adjusted: Arm ticks that limited the request [-].
        all_finite: Every torque sent was finite.
        priority_granted: The fast loop's SCHED_FIFO priority asked for was set.
        base_priority_granted: The base loop runs at SCHED_FIFO (one below the fast loop in
            a process; inherited by the thread).
        load_average: ``os.getloadavg()`` when the run started (1, 5, 15 min).
        wall_s: Length of the run [s].
        backend_info: What the backend reports about itself (e.g. real-time factor).
        base_error: The base loop's exception text if it died, else "".
        trace: With ``config.record``: per arm tick ``t``, ``tau``, ``compute``, ``lateness``,
            ``mode`` arrays; else empty.
    """

    config: RealtimeConfig
    arm: LoopStats
    base: LoopStats
    arm_tick_s: tuple[float, float, float]
    backend_s: tuple[float, float, float]
    base_updates: int
    torn_reads: int
    base_faults: Mapping[str, int]
    faults: Mapping[str, int]
    modes: Mapping[str, int]
    adjusted: int
    all_finite: bool
    priority_granted: bool
    base_priority_granted: bool
    load_average: tuple[float, float, float]
    wall_s: float
    backend_info: Mapping[str, Any] = field(default_factory=dict)
    base_error: str = ""
    trace: Mapping[str, np.ndarray] = field(default_factory=dict)

    def summary(self) -> str:
        """A few lines for a terminal."""
        a = [1e3 * x for x in self.arm_tick_s]
        be = [1e3 * x for x in self.backend_s]
        la = ", ".join(f"{x:.2f}" for x in self.load_average)
        lines = [
            f"base in a {self.config.base_mode}, {self.wall_s:.1f} s, load average at start {la}"
            f", SCHED_FIFO arm {'on' if self.priority_granted else 'off'} base "
            f"{'on' if self.base_priority_granted else 'off'}",
            self.arm.summary(),
            self.base.summary(),
            f"arm_tick alone p50/p99/p99.9 {a[0]:.3f}/{a[1]:.3f}/{a[2]:.3f} ms; backend (read + "
            f"send) {be[0]:.3f}/{be[1]:.3f}/{be[2]:.3f} ms; base updates "
            f"taken {self.base_updates}, torn reads {self.torn_reads}; modes {dict(self.modes)};"
            f" faults {dict(self.faults)}; base faults {dict(self.base_faults)}; all finite "
            f"{self.all_finite}",
        ]
        if self.backend_info:
            lines.append(f"backend {dict(self.backend_info)}")
        if self.base_error:
            lines.append(f"base loop error: {self.base_error}")
        return "\n".join(lines)


# -- pacing -------------------------------------------------------------------------------------


BASE_SPIN = 3e-4
"""Busy-wait of the base stabilizer before its slot [s]: at 200 Hz it can afford to sleep."""


def sleep_until(deadline: float, spin: float) -> float:
    """Wait until ``time.perf_counter() >= deadline``: sleep, then busy-wait the last ``spin``.

    Args:
        deadline: Target time on ``time.perf_counter`` [s].
        spin: Time before the deadline from which to busy-wait instead of sleeping [s].

    Returns:
        ``time.perf_counter()`` at the return [s] (>= deadline).
    """
    remaining = deadline - time.perf_counter()
    if remaining > spin:
        time.sleep(remaining - spin)
    now = time.perf_counter()
    while now < deadline:
        now = time.perf_counter()
    return now


# -- shared-memory handoff ----------------------------------------------------------------------


class SeqlockChannel:
    """One writer, one reader, latest value only, in shared memory; neither side ever waits.

    Layout: a header (message count), then two slots, each a header (sequence, length,
    CRC-32) and ``capacity`` payload bytes. See the module docstring for the protocol.
    """

    def __init__(self, buffer: Any, capacity: int) -> None:
        """Wrap ``buffer`` (a ``multiprocessing`` RawArray of :meth:`size` bytes).

        Args:
            buffer: The shared bytes.
            capacity: Payload bytes per slot.
        """
        self.capacity = int(capacity)
        raw = np.frombuffer(buffer, dtype=np.uint8)
        if raw.size < self.size(capacity):
            raise ConfigError("buffer", raw.size, f"at least {self.size(capacity)} bytes")
        self._raw = raw
        self._published = raw[:8].view(np.uint64)
        self._slots = []
        for i in range(2):
            off = _HEADER + i * (_HEADER + self.capacity)
            header = raw[off : off + 24].view(np.uint64)  # seq, length, crc
            payload = raw[off + _HEADER : off + _HEADER + self.capacity]
            self._slots.append((header, payload))
        self._written = int(self._published[0])
        self._read = 0
        self.torn_reads = 0

    @staticmethod
    def size(capacity: int) -> int:
        """Bytes of shared memory for ``capacity`` payload bytes per slot."""
        return _HEADER + 2 * (_HEADER + int(capacity))

    @classmethod
    def create(cls, capacity: int, ctx: Any = None) -> tuple[SeqlockChannel, Any]:
        """A new channel and its RawArray (pass the RawArray to the other process).

        Args:
            capacity: Payload bytes per slot.
            ctx: A multiprocessing context; the default one when None.
        """
        raw = (ctx or mp).RawArray("B", cls.size(capacity))
        return cls(raw, capacity), raw

    def write(self, data: bytes) -> bool:
        """Publish ``data`` (single writer). Returns False, writing nothing, when it is too big."""
        n = len(data)
        if n > self.capacity:
            return False
        k = self._written + 1
        header, payload = self._slots[k % 2]
        header[0] += 1  # odd: the slot is being written
        payload[:n] = np.frombuffer(data, dtype=np.uint8)
        header[1] = n
        header[2] = zlib.crc32(data)
        header[0] += 1  # even: the slot is complete
        self._published[0] = k
        self._written = k
        return True

    def read(self) -> bytes | None:
        """The newest complete message if it is new since the last read, else None; never waits."""
        k = int(self._published[0])
        if k == self._read:
            return None
        header, payload = self._slots[k % 2]
        s1 = int(header[0])
        if s1 % 2:
            self.torn_reads += 1
            return None
        n = min(int(header[1]), self.capacity)
        crc = int(header[2])
        data = payload[:n].tobytes()
        if int(header[0]) != s1 or zlib.crc32(data) != crc:
            self.torn_reads += 1
            return None
        self._read = k
        return data


# -- backends and requests ----------------------------------------------------------------------


class RequestSource(Protocol):
    """The application: requested arm torques for the current state."""

    def __call__(self, state: ArmState, t: float) -> tuple[np.ndarray, bool | None]:
        """Requested arm torques (n_arm,) [N m] and the contact flag (None: the observer decides).

        Args:
            state: The arm's latest state.
            t: Run time [s].
        """


class ImpedanceRequest:
    r"""Hold the end effector at its first position, moved sinusoidally, pushing with a force.

    Target :math:`p^* = p_0 + a \sin(2 \pi t / T)` along ``axis``, feed-forward force
    :math:`f = f_{max} (1 - \cos(2 \pi t / T_f)) / 2` along ``axis``; the request comes from
    :class:`~steadyarm.limiter.torque_instructor.ImpedanceInstructor`.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        amplitude: float = 0.05,
        period: float = 2.0,
        force: float = 60.0,
        force_period: float = 3.0,
        axis: tuple[float, float, float] = (1.0, 0.0, 0.0),
        contact: bool | None = True,
    ) -> None:
        """Set up the motion.

        Args:
            robot: The fast loop's robot (the instructor uses its Pinocchio data).
            amplitude: Motion amplitude [m].
            period: Motion period [s], > 0.
            force: Peak feed-forward force [N].
            force_period: Force period [s], > 0.
            axis: Direction of motion and force, world axes (normalised here).
            contact: The contact flag given with every request (True: the arm limiter limits
                every tick, its heaviest path; None: its observer decides).
        """
        self.instructor = ImpedanceInstructor(robot)
        self.robot = robot
        self.amplitude = finite_float("amplitude", amplitude)
        self.period = finite_float("period", period, positive=True)
        self.force = finite_float("force", force)
        self.force_period = finite_float("force_period", force_period, positive=True)
        a = np.array(axis, dtype=float)
        if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) == 0:
            raise ConfigError("axis", axis, "a non-zero 3-vector")
        self.axis = a / np.linalg.norm(a)
        self.contact = contact
        self._origin: np.ndarray | None = None
        self._rotation: np.ndarray | None = None

    def __call__(self, state: ArmState, t: float) -> tuple[np.ndarray, bool | None]:
        """The impedance request at ``state`` and run time ``t`` [s]."""
        if self._origin is None:
            s = self.robot.evaluate(state.q)
            self._origin = s.ee_point.copy()
            self._rotation = s.ee_rotation.copy()
        w = 2.0 * math.pi * t
        target = EndEffectorTarget(
            position=self._origin + self.amplitude * math.sin(w / self.period) * self.axis,
            rotation=self._rotation,
            force=self.force * 0.5 * (1.0 - math.cos(w / self.force_period)) * self.axis,
        )
        return self.instructor.request(state.q, state.dq, target), self.contact


class LogBackend:
    """An :class:`ArmInterface` that replays a recorded log, one sample per :meth:`send`.

    The log is an ``.npz`` with ``q`` (T, nq), ``dq`` (T, nv), ``tau_measured`` (T, n_arm) and
    ``t`` (T,) [s] (see :func:`save_log`). At the end it starts again from the first sample
    (``loop``) or holds the last one. The torques sent are counted, and kept with ``keep_sent``.
    """

    def __init__(self, log: str | Path | Mapping[str, np.ndarray], *, loop: bool = True) -> None:
        """Load and check the log.

        Args:
            log: Path of the ``.npz`` file or its arrays.
            loop: Replay from the start after the last sample.

        Raises:
            ConfigError: A field is missing, of the wrong shape or not finite.
        """
        if isinstance(log, str | Path):
            try:
                with np.load(Path(log)) as f:
                    arrays = {k: np.array(f[k], dtype=float) for k in f.files}
            except (OSError, ValueError) as e:
                raise ConfigError("log", str(log), f"a readable .npz file ({e})") from e
        else:
            arrays = {k: np.asarray(v, dtype=float) for k, v in log.items()}
        for key in ("q", "dq", "tau_measured", "t"):
            if key not in arrays:
                raise ConfigError(f"log.{key}", None, "this array (q, dq, tau_measured, t)")
        t = arrays["t"]
        n = t.shape[0] if t.ndim == 1 else -1
        if n < 1:
            raise ConfigError("log.t", t.shape, "a non-empty 1-D array of times [s]")
        for key in ("q", "dq", "tau_measured"):
            a = arrays[key]
            if a.ndim != 2 or a.shape[0] != n:
                raise ConfigError(f"log.{key}", a.shape, f"a 2-D array with {n} rows")
        for key, a in arrays.items():
            if not np.all(np.isfinite(a)):
                raise ConfigError(f"log.{key}", "non-finite values", "finite numbers")
        self.q, self.dq, self.tau_measured, self.t = (
            arrays["q"],
            arrays["dq"],
            arrays["tau_measured"],
            t,
        )
        self.loop = loop
        self.index = 0
        self.sends = 0
        self.laps = 0
        self.last_sent: np.ndarray | None = None

    def __len__(self) -> int:
        """Samples in the log [-]."""
        return len(self.t)

    def read_state(self) -> ArmState:
        """The current sample; its time grows by one log duration per lap [s]."""
        i = self.index
        span = float(self.t[-1] - self.t[0]) + (
            float(self.t[1] - self.t[0]) if len(self.t) > 1 else 1e-3
        )
        return ArmState(
            self.q[i], self.dq[i], self.tau_measured[i], float(self.t[i]) + self.laps * span
        )

    def send(self, tau: np.ndarray) -> None:
        """Take ``tau`` and move to the next sample."""
        self.last_sent = np.array(tau, dtype=float)
        self.sends += 1
        if self.index + 1 < len(self.t):
            self.index += 1
        elif self.loop:
            self.index = 0
            self.laps += 1

    def info(self) -> dict[str, Any]:
        """Samples, laps and torques received."""
        return {"samples": len(self), "laps": self.laps, "sends": self.sends}


def save_log(
    path: str | Path, q: np.ndarray, dq: np.ndarray, tau_measured: np.ndarray, t: np.ndarray
) -> Path:
    """Write a log for :class:`LogBackend` (arrays as documented there); returns the path."""
    path = Path(path)
    LogBackend({"q": q, "dq": dq, "tau_measured": tau_measured, "t": t})  # checks it
    np.savez(path, q=q, dq=dq, tau_measured=tau_measured, t=t)
    return path


# -- the runner ---------------------------------------------------------------------------------


class RealtimeRunner:
    """Runs the arm limiter against a backend and the base stabilizer beside it, in real time."""

    def __init__(
        self,
        spec: ControllerSpec,
        backend: ArmInterface,
        request: Callable[[Robot], RequestSource],
        config: RealtimeConfig | None = None,
        robot: Robot | None = None,
    ) -> None:
        """Build the fast loop's controller (the base loop's is built when the run starts).

        Args:
            spec: How to build the robot and the controllers.
            backend: The arm (MuJoCo scene, log, hardware).
            request: Factory of the request source, given the fast loop's robot (a source
                that uses Pinocchio must use that robot's data, e.g. :class:`ImpedanceRequest`
                or ``functools.partial(ImpedanceRequest, force=0.0)``).
            config: Rates and pacing; defaults when None.
            robot: The fast loop's robot; loaded from ``spec`` when None. Must not be the
                backend's or another loop's (each loop needs its own Pinocchio data).

        Raises:
            ConfigError: A bad controller argument.
        """
        self.spec = spec
        self.config = config or RealtimeConfig()
        self.backend = backend
        self.robot = robot if robot is not None else spec.load_robot()
        self.controller = spec.build(self.robot)
        self.request: RequestSource = request(self.robot)

    def run(self) -> RealtimeReport:
        """Run both loops for ``config.duration`` and report their timing."""
        cfg = self.config
        load = os.getloadavg()
        state = self.backend.read_state()
        if cfg.base_mode == "thread":
            base: _BaseSide = _ThreadBase(self.spec, self.controller, cfg)
        else:
            base = _ProcessBase(self.spec, cfg, self.robot.model.nq, self.robot.n_arm)
        try:
            base.warm_up(state, self._request(state, 0.0)[0])
            for _ in range(cfg.warmup_ticks):
                base.poll(self.controller)
                request, contact = self._request(state, 0.0)
                self.controller.arm_tick(
                    state.q, state.dq, request, state.tau_measured, contact, t=0.0
                )
            self.controller.diagnostics.faults.clear()
            self.controller.reset_episode()
            return self._run(base, load)
        finally:
            base.close()

    def _request(self, state: ArmState, t: float) -> tuple[np.ndarray, bool | None]:
        try:
            return self.request(state, t)
        except Exception:  # the application failed: the limiter makes the torque safe
            return np.full(self.robot.n_arm, np.nan), True

    def _run(self, base: _BaseSide, load: tuple[float, float, float]) -> RealtimeReport:
        cfg, ctrl, backend = self.config, self.controller, self.backend
        period = 1.0 / cfg.arm_hz
        # the fast loop sleeps between ticks where spinning would starve something: a
        # thread-mode base stabilizer (it needs the interpreter lock), or Linux's real-time
        # throttling under SCHED_FIFO (a task that never sleeps is stopped 50 ms a second)
        arm_spin = (
            cfg.spin
            if cfg.spin is not None
            else BASE_SPIN
            if cfg.base_mode == "thread" or cfg.priority is not None
            else math.inf
        )
        n_max = math.ceil(cfg.duration * cfg.arm_hz) + 1
        compute = np.zeros(n_max)
        lateness = np.zeros(n_max)
        tick_time = np.zeros(n_max)
        backend_time = np.zeros(n_max)
        modes = np.zeros(n_max, dtype=np.int8)
        taus = np.zeros((n_max, self.robot.n_arm)) if cfg.record else None
        mode_codes = {"free": 0, "contact": 1, "stale": 2, "safe": 3}
        all_finite = True
        adjusted = 0
        granted = False
        old_switch = sys.getswitchinterval()
        old_sched = _get_sched()
        gc.collect()
        gc.freeze()  # start-up objects out of the collector's way: shorter pauses
        try:
            if cfg.switch_interval is not None:
                sys.setswitchinterval(cfg.switch_interval)
            granted = cfg.priority is not None and _set_fifo(cfg.priority)
            t0 = time.perf_counter() + 0.05
            t_end = t0 + cfg.duration
            base.start(t0, t_end)
            k = 0  # slot index
            n = 0  # ticks run
            skipped = 0
            last_time = math.nan
            while n < n_max:
                scheduled = t0 + k * period
                if scheduled >= t_end:
                    break
                start = sleep_until(scheduled, arm_spin)
                t = start - t0
                state = backend.read_state()
                r1 = time.perf_counter()
                base.share(state.q, t)
                base.poll(ctrl)
                request, contact = self._request(state, t)
                base.share_request(request)
                dt = state.time - last_time
                if not dt > 0.0:
                    dt = period
                last_time = state.time
                a0 = time.perf_counter()
                cmd = ctrl.arm_tick(
                    state.q, state.dq, request, state.tau_measured, contact, t=t, dt=dt
                )
                a1 = time.perf_counter()
                backend.send(cmd.tau)
                end = time.perf_counter()
                if not np.all(np.isfinite(cmd.tau)):
                    all_finite = False
                adjusted += cmd.adjusted
                compute[n] = end - start
                lateness[n] = start - scheduled
                tick_time[n] = a1 - a0
                backend_time[n] = (r1 - start) + (end - a1)
                modes[n] = mode_codes.get(cmd.mode, 3)
                if taus is not None:
                    taus[n] = cmd.tau
                n += 1
                k += 1
                behind = end - (t0 + k * period)
                if behind > period:  # drop the slots that cannot be made
                    drop = int(behind // period)
                    k += drop
                    skipped += drop
            wall = time.perf_counter() - t0
        finally:
            sys.setswitchinterval(old_switch)
            if granted:
                _restore_sched(old_sched)
            gc.unfreeze()
        base_stats, base_faults, base_error = base.finish(wall)
        arm_stats = LoopStats.from_samples(
            "arm", cfg.arm_hz, compute[:n], lateness[:n], skipped, wall
        )
        names = {v: k for k, v in mode_codes.items()}
        counts = np.bincount(modes[:n], minlength=4)
        mode_counts = {names[i]: int(c) for i, c in enumerate(counts) if c}
        pct = np.percentile(tick_time[:n], PERCENTILES) if n else [math.nan] * 3
        pct_b = np.percentile(backend_time[:n], PERCENTILES) if n else [math.nan] * 3
        trace: dict[str, np.ndarray] = {}
        if cfg.record and taus is not None:
            trace = {
                "tau": taus[:n],
                "compute": compute[:n],
                "lateness": lateness[:n],
                "arm_tick": tick_time[:n],
                "backend": backend_time[:n],
                "mode": modes[:n],
            }
        info = getattr(backend, "info", None)
        return RealtimeReport(
            config=cfg,
            arm=arm_stats,
            base=base_stats,
            arm_tick_s=(float(pct[0]), float(pct[1]), float(pct[2])),
            backend_s=(float(pct_b[0]), float(pct_b[1]), float(pct_b[2])),
            base_updates=base.updates,
            torn_reads=base.torn_reads,
            base_faults=base_faults,
            faults=dict(ctrl.diagnostics.faults),
            modes=mode_counts,
            adjusted=adjusted,
            all_finite=all_finite,
            priority_granted=granted,
            base_priority_granted=base.priority_granted,
            load_average=(load[0], load[1], load[2]),
            wall_s=wall,
            backend_info=info() if callable(info) else {},
            base_error=base_error,
            trace=trace,
        )


def _get_sched() -> tuple[int, int] | None:
    try:
        return os.sched_getscheduler(0), os.sched_getparam(0).sched_priority
    except (AttributeError, OSError):
        return None


def _set_fifo(priority: int) -> bool:
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (AttributeError, OSError, PermissionError):
        return False
    return True


def _restore_sched(old: tuple[int, int] | None) -> None:
    if old is not None:
        try:
            os.sched_setscheduler(0, old[0], os.sched_param(old[1]))
        except (AttributeError, OSError):
            pass


def _publish(
    ctrl: ArmController, entry: StoredModel | None, fault: tuple[float, str] | None
) -> None:
    """Hand a base update to the arm limiter's controller: a stored entry or a fault notice.

    ``ArmController`` has no public entry point for an update made by another controller; this
    does what its own ``base_tick`` does after building (storage reference swap, fault flag).
    """
    ctrl.receive_base_update(entry, fault)


class _BaseSide:
    """The base stabilizer loop as the fast loop sees it."""

    updates: int = 0
    torn_reads: int = 0
    priority_granted: bool = False

    def warm_up(self, state: ArmState, request: np.ndarray) -> None:
        """Build the first model (the slow, cold build) before the clock starts."""

    def start(self, t0: float, t_end: float) -> None:
        """Start the loop with slots from ``t0`` to ``t_end`` on ``perf_counter`` [s]."""

    def share(self, q: np.ndarray, t: float) -> None:
        """Leave the newest configuration (and its run time [s]) for the base loop."""

    def share_request(self, request: np.ndarray) -> None:
        """Leave the newest request [N m] for the base loop."""

    def poll(self, ctrl: ArmController) -> None:
        """Take over a new base update, if any, without waiting."""

    def finish(self, wall: float) -> tuple[LoopStats, dict[str, int], str]:
        """Stop the loop; its stats, base faults and error text."""
        raise NotImplementedError

    def close(self) -> None:
        """Release everything (idempotent)."""


def _base_loop(
    ctrl: ArmController,
    t0: float,
    t_end: float,
    rate: float,
    spin: float,
    latest: Callable[[], tuple[np.ndarray, np.ndarray | None] | None],
    publish: Callable[[BaseUpdate, StoredModel | None], None],
    stop: Callable[[], bool],
) -> tuple[np.ndarray, np.ndarray, int]:
    """The base stabilizer at ``rate`` [Hz]: per slot, base_tick on the newest state, publish.

    Returns:
        Compute times [s], start lateness [s] and skipped slots.
    """
    period = 1.0 / rate
    compute: list[float] = []
    lateness: list[float] = []
    k, skipped = 0, 0
    while not stop():
        scheduled = t0 + k * period
        if scheduled >= t_end:
            break
        start = sleep_until(scheduled, spin)
        sample = latest()
        if sample is not None:
            q, request = sample
            update = ctrl.base_tick(q, request, t=start - t0)
            entry = ctrl.storage.latest() if update.fault is None else None
            publish(update, entry)
            end = time.perf_counter()
            compute.append(end - start)
            lateness.append(start - scheduled)
        else:
            end = time.perf_counter()
        k += 1
        behind = end - (t0 + k * period)
        if behind > period:
            drop = int(behind // period)
            k += drop
            skipped += drop
    return np.array(compute), np.array(lateness), skipped


class _ThreadBase(_BaseSide):
    """The base stabilizer in a thread, publishing straight into the fast controller's storage."""

    def __init__(self, spec: ControllerSpec, fast: ArmController, cfg: RealtimeConfig) -> None:
        self.cfg = cfg
        self.ctrl = spec.build()  # its own robot: its own Pinocchio data
        self.fast = fast
        self._latest_q: tuple[np.ndarray, float] | None = None
        self._latest_request: np.ndarray | None = None
        self._stop = False
        self._result: tuple[np.ndarray, np.ndarray, int] | None = None
        self._error = ""
        self._thread: threading.Thread | None = None
        self.updates = 0

    def warm_up(self, state: ArmState, request: np.ndarray) -> None:
        update = self.ctrl.base_tick(state.q, request, t=0.0)
        self._publish(update, self.ctrl.storage.latest() if update.fault is None else None)

    def _publish(self, update: BaseUpdate, entry: StoredModel | None) -> None:
        _publish(self.fast, entry, None if update.fault is None else (update.time, update.fault))
        self.updates += 1

    def start(self, t0: float, t_end: float) -> None:
        sched = _get_sched()  # a new thread inherits the calling thread's policy
        self.priority_granted = sched is not None and sched[0] == getattr(os, "SCHED_FIFO", -1)

        def latest() -> tuple[np.ndarray, np.ndarray | None] | None:
            s = self._latest_q
            return None if s is None else (s[0], self._latest_request)

        def target() -> None:
            try:
                self._result = _base_loop(
                    self.ctrl,
                    t0,
                    t_end,
                    self.cfg.base_hz,
                    BASE_SPIN,
                    latest,
                    self._publish,
                    lambda: self._stop,
                )
            except Exception as e:  # reported, never raised into the fast loop
                self._error = repr(e)

        self._thread = threading.Thread(target=target, name="steadyarm-base", daemon=True)
        self._thread.start()

    def share(self, q: np.ndarray, t: float) -> None:
        self._latest_q = (q, t)  # one reference swap

    def share_request(self, request: np.ndarray) -> None:
        self._latest_request = request

    def finish(self, wall: float) -> tuple[LoopStats, dict[str, int], str]:
        self._stop = True
        if self._thread is not None:
            self._thread.join(timeout=10.0)
        compute, lateness, skipped = self._result or (np.zeros(0), np.zeros(0), 0)
        stats = LoopStats.from_samples("base", self.cfg.base_hz, compute, lateness, skipped, wall)
        return stats, dict(self.ctrl.diagnostics.base_faults), self._error

    def close(self) -> None:
        self._stop = True


class _ProcessBase(_BaseSide):
    """The base stabilizer in a spawned process, talking through two seqlock channels."""

    def __init__(self, spec: ControllerSpec, cfg: RealtimeConfig, nq: int, n_arm: int) -> None:
        self.cfg = cfg
        self.nq, self.n_arm = nq, n_arm
        ctx = mp.get_context("spawn")  # no fork of a process with MuJoCo, threads and locks
        self._state_chan, state_raw = SeqlockChannel.create(8 * (1 + nq + 1 + n_arm), ctx)
        self._model_chan, model_raw = SeqlockChannel.create(MODEL_CAPACITY, ctx)
        self._stop = ctx.Event()
        self._ready = ctx.Event()
        self._go = ctx.Event()
        self._times = ctx.RawArray("d", 2)
        parent, child = ctx.Pipe()
        self._conn: Connection = parent
        self._proc = ctx.Process(
            target=_base_process_main,
            args=(
                spec,
                cfg,
                nq,
                n_arm,
                state_raw,
                model_raw,
                self._times,
                self._stop,
                self._ready,
                self._go,
                child,
            ),
            name="steadyarm-base",
            daemon=True,
        )
        self._proc.start()
        child.close()
        self._q: np.ndarray | None = None
        self._t = 0.0
        self._buf = np.zeros(1 + nq + 1 + n_arm)
        self.updates = 0

    @property
    def torn_reads(self) -> int:  # type: ignore[override]
        """Seqlock reads of model entries thrown away [-]."""
        return self._model_chan.torn_reads

    def warm_up(self, state: ArmState, request: np.ndarray) -> None:
        self.share(state.q, 0.0)
        self.share_request(request)
        deadline = time.perf_counter() + _READY_TIMEOUT
        while not self._ready.wait(0.1):
            if not self._proc.is_alive():
                raise SteadyArmError(f"base stabilizer process died (exit {self._proc.exitcode})")
            if time.perf_counter() > deadline:
                raise SteadyArmError("base stabilizer process not ready after 120 s")

    def start(self, t0: float, t_end: float) -> None:
        self._times[0], self._times[1] = t0, t_end
        self._go.set()

    def share(self, q: np.ndarray, t: float) -> None:
        self._q, self._t = q, t

    def share_request(self, request: np.ndarray) -> None:
        buf, nq = self._buf, self.nq
        buf[0] = self._t
        if self._q is not None:
            buf[1 : 1 + nq] = self._q
        if request.shape == (self.n_arm,):
            buf[1 + nq] = 1.0
            buf[2 + nq :] = request
        else:
            buf[1 + nq] = 0.0
        self._state_chan.write(buf.tobytes())

    def poll(self, ctrl: ArmController) -> None:
        data = self._model_chan.read()
        if data is None:
            return
        kind, payload = pickle.loads(data)
        if kind == "entry":
            _publish(ctrl, payload, None)
        else:
            _publish(ctrl, None, payload)
        self.updates += 1

    def finish(self, wall: float) -> tuple[LoopStats, dict[str, int], str]:
        self._stop.set()
        self._go.set()
        result: Any = None
        if self._conn.poll(30.0):
            try:
                result = self._conn.recv()
            except (EOFError, OSError):
                result = None
        self._proc.join(timeout=10.0)
        if result is None:
            stats = LoopStats.from_samples(
                "base", self.cfg.base_hz, np.zeros(0), np.zeros(0), 0, wall
            )
            return stats, {}, f"base process gave no result (exit {self._proc.exitcode})"
        compute, lateness, skipped, faults, error, self.priority_granted = result
        stats = LoopStats.from_samples("base", self.cfg.base_hz, compute, lateness, skipped, wall)
        return stats, faults, error

    def close(self) -> None:
        self._stop.set()
        self._go.set()
        if self._proc.is_alive():
            self._proc.join(timeout=5.0)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(timeout=5.0)
        self._conn.close()


MODEL_CAPACITY = 4 * 1024 * 1024
"""Payload bytes per slot of the model channel [B]; a spot-arm entry pickles to about 90 kB."""


def _base_process_main(
    spec: ControllerSpec,
    cfg: RealtimeConfig,
    nq: int,
    n_arm: int,
    state_raw: Any,
    model_raw: Any,
    times: Any,
    stop: Any,
    ready: Any,
    go: Any,
    conn: Connection,
) -> None:
    """Entry point of the base stabilizer process (top level so that ``spawn`` can import it)."""
    error = ""
    compute, lateness, skipped = np.zeros(0), np.zeros(0), 0
    ctrl: ArmController | None = None
    granted = False
    try:
        state_chan = SeqlockChannel(state_raw, 8 * (1 + nq + 1 + n_arm))
        model_chan = SeqlockChannel(model_raw, MODEL_CAPACITY)
        ctrl = spec.build()
        cache: list[tuple[np.ndarray, np.ndarray | None]] = []

        def latest() -> tuple[np.ndarray, np.ndarray | None] | None:
            data = state_chan.read()
            if data is not None:
                v = np.frombuffer(data, dtype=float)
                request = v[2 + nq :].copy() if v[1 + nq] > 0.5 else None
                cache[:] = [(v[1 : 1 + nq].copy(), request)]
            return cache[0] if cache else None

        def publish(update: BaseUpdate, entry: StoredModel | None) -> None:
            if entry is not None:
                msg: tuple[str, Any] = ("entry", entry)
            else:
                msg = ("fault", (update.time, update.fault or "no_allowable_set"))
            data = pickle.dumps(msg, protocol=pickle.HIGHEST_PROTOCOL)
            if not model_chan.write(data):
                model_chan.write(pickle.dumps(("fault", (update.time, "payload_too_large"))))

        for _ in range(1000):  # the first state from the fast loop
            if latest() is not None:
                break
            time.sleep(0.01)
        sample = latest()
        if sample is not None:
            update = ctrl.base_tick(sample[0], sample[1], t=0.0)
            publish(update, ctrl.storage.latest() if update.fault is None else None)
        ready.set()
        go.wait()
        if cfg.priority is not None:  # below the fast loop, above everything else
            granted = _set_fifo(max(1, cfg.priority - 1))
        if not stop.is_set():
            compute, lateness, skipped = _base_loop(
                ctrl, times[0], times[1], cfg.base_hz, BASE_SPIN, latest, publish, stop.is_set
            )
    except Exception as e:  # reported to the parent
        error = repr(e)
        ready.set()
    faults = dict(ctrl.diagnostics.base_faults) if ctrl is not None else {}
    try:
        conn.send((compute, lateness, skipped, faults, error, granted))
    except (OSError, BrokenPipeError):
        pass
    conn.close()
