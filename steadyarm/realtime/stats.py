"""What a real-time run measured: per-tick samples, each loop's :class:`LoopStats`, the report.

A deadline miss is a tick whose compute (read state, poll storage, request, ``arm_tick``, send)
took longer than the period, or that started more than a period after its slot; slots dropped
to catch up are counted on their own (``skipped``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from steadyarm.realtime.config import RealtimeConfig
from steadyarm.realtime.miss_probe import MissReport
from steadyarm.realtime.os_grants import Grants

PERCENTILES = (50.0, 99.0, 99.9)
MODE_CODES = {"free": 0, "contact": 1, "stale": 2, "safe": 3, "off": 4}
"""Arm tick modes as stored per tick; an unknown mode is counted as ``"safe"``."""


def percentiles(x: np.ndarray) -> tuple[float, float, float]:
    """p50, p99 and p99.9 of ``x``; NaNs for no samples."""
    if len(x) == 0:
        return (math.nan, math.nan, math.nan)
    p = np.percentile(x, PERCENTILES)
    return (float(p[0]), float(p[1]), float(p[2]))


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
        return cls(
            name=name,
            rate_hz=rate_hz,
            ticks=n,
            deadline_misses=int(np.sum(over | late)),
            overruns=int(np.sum(over)),
            late_starts=int(np.sum(late)),
            skipped=int(skipped),
            compute_s=percentiles(compute),
            compute_max_s=float(np.max(compute)) if n else math.nan,
            lateness_s=percentiles(lateness),
            lateness_max_s=float(np.max(lateness)) if n else math.nan,
            mean_rate_hz=n / wall if wall > 0 else math.nan,
        )

    @classmethod
    def empty(cls, name: str, rate_hz: float, wall: float) -> LoopStats:
        """The stats of a loop that ran no tick (e.g. a base process that died)."""
        return cls.from_samples(name, rate_hz, np.zeros(0), np.zeros(0), 0, wall)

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


class ArmSamples:
    """Per-tick samples of the fast loop, preallocated so that a tick only writes into arrays.

    Attributes:
        compute: Tick compute time [s].
        lateness: Start lateness after the slot [s].
        arm_tick: ``arm_tick`` alone [s].
        backend: The backend's read plus send [s].
        modes: Mode code (:data:`MODE_CODES`).
        taus: Torques sent (n, n_arm) [N m], only when recording.
    """

    def __init__(self, capacity: int, n_arm: int, record: bool) -> None:
        """Room for ``capacity`` ticks of ``n_arm`` torques; torques kept with ``record``."""
        self.compute = np.zeros(capacity)
        self.lateness = np.zeros(capacity)
        self.arm_tick = np.zeros(capacity)
        self.backend = np.zeros(capacity)
        self.modes = np.zeros(capacity, dtype=np.int8)
        self.taus = np.zeros((capacity, n_arm)) if record else None
        for a in (self.compute, self.lateness, self.arm_tick, self.backend, self.modes, self.taus):
            if a is not None:
                a.fill(0)  # touch every page now: no first-write page fault inside the loop

    def __len__(self) -> int:
        """Ticks there is room for [-]."""
        return len(self.compute)

    def mode_counts(self, n: int) -> dict[str, int]:
        """Ticks per mode name among the first ``n`` (modes never seen left out)."""
        names = {v: k for k, v in MODE_CODES.items()}
        counts = np.bincount(self.modes[:n], minlength=len(MODE_CODES))
        return {names[i]: int(c) for i, c in enumerate(counts) if c}

    def trace(self, n: int) -> dict[str, np.ndarray]:
        """The first ``n`` ticks' arrays by name; empty when torques were not recorded."""
        if self.taus is None:
            return {}
        return {
            "tau": self.taus[:n],
            "compute": self.compute[:n],
            "lateness": self.lateness[:n],
            "arm_tick": self.arm_tick[:n],
            "backend": self.backend[:n],
            "mode": self.modes[:n],
        }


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
        modes: Arm ticks per mode (``"free"``, ``"contact"``, ``"stale"``, ``"safe"``,
            ``"off"``).
        adjusted: Arm ticks that limited the request [-].
        all_finite: Every torque sent was finite.
        priority_granted: The fast loop's SCHED_FIFO priority asked for was set.
        base_priority_granted: The base loop runs at SCHED_FIFO (one below the fast loop in
            a process; inherited by the thread).
        load_average: ``os.getloadavg()`` when the run started (1, 5, 15 min).
        wall_s: Length of the run [s].
        backend_info: What the backend reports about itself (e.g. real-time factor).
        base_error: The base loop's exception text if it died, else "".
        grants: What the OS granted of ``priority``, ``cpus``, ``base_cpus`` and
            ``lock_memory``, and what it refused.
        misses: The arm loop's missed deadlines by kind and cause
            (:mod:`steadyarm.realtime.miss_probe`).
        trace: With ``config.record``: per arm tick ``tau``, ``compute``, ``lateness``,
            ``arm_tick``, ``backend``, ``mode`` arrays; else empty.
        ground: With a ground source: new grounds shared with the base (``updates``, the
            warm-up's included) and grounds dropped by reason (``dropped_<reason>`` of
            :data:`~steadyarm.realtime.ground.GROUND_DROP_REASONS`) [-]; else empty.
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
    grants: Grants = field(default_factory=Grants)
    misses: MissReport = field(default_factory=lambda: MissReport(probed=False))
    trace: Mapping[str, np.ndarray] = field(default_factory=dict)
    ground: Mapping[str, int] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no per-tick trace): config, both loops, grants, misses.

        Keys: ``config`` (the :class:`RealtimeConfig` fields), ``arm`` and ``base`` (the
        :class:`LoopStats` fields), ``arm_tick_s``, ``backend_s``, ``base_updates``,
        ``torn_reads``, ``base_faults``, ``faults``, ``modes``, ``adjusted``, ``all_finite``,
        ``load_average``, ``wall_s``, ``backend_info``, ``base_error``, ``ground``, ``grants`` (the
        :class:`~steadyarm.realtime.os_grants.Grants` fields) and ``misses``
        (:meth:`~steadyarm.realtime.miss_probe.MissReport.as_dict`). Times in seconds.
        """
        out = {
            k: getattr(self, k)
            for k in (
                "arm_tick_s",
                "backend_s",
                "base_updates",
                "torn_reads",
                "adjusted",
                "all_finite",
                "load_average",
                "wall_s",
                "base_error",
            )
        }
        out.update(
            config=asdict(self.config),
            arm=asdict(self.arm),
            base=asdict(self.base),
            base_faults=dict(self.base_faults),
            faults=dict(self.faults),
            modes=dict(self.modes),
            ground=dict(self.ground),
            backend_info={k: v for k, v in self.backend_info.items()},
            grants=asdict(self.grants),
            misses=self.misses.as_dict(),
        )
        return out

    def summary(self) -> str:
        """A few lines for a terminal."""
        a = [1e3 * x for x in self.arm_tick_s]
        be = [1e3 * x for x in self.backend_s]
        la = ", ".join(f"{x:.2f}" for x in self.load_average)
        lines = [
            f"base in a {self.config.base_mode}, {self.wall_s:.1f} s, load average at start {la}"
            f", SCHED_FIFO arm {'on' if self.priority_granted else 'off'} base "
            f"{'on' if self.base_priority_granted else 'off'}",
            f"granted: {self.grants.summary()}",
            self.arm.summary(),
            f"arm {self.misses.summary()}",
            self.base.summary(),
            f"arm_tick alone p50/p99/p99.9 {a[0]:.3f}/{a[1]:.3f}/{a[2]:.3f} ms; backend (read + "
            f"send) {be[0]:.3f}/{be[1]:.3f}/{be[2]:.3f} ms; base updates "
            f"taken {self.base_updates}, torn reads {self.torn_reads}; modes {dict(self.modes)};"
            f" faults {dict(self.faults)}; base faults {dict(self.base_faults)}; all finite "
            f"{self.all_finite}",
        ]
        if self.ground:
            lines.append(f"ground {dict(self.ground)}")
        if self.backend_info:
            lines.append(f"backend {dict(self.backend_info)}")
        if self.base_error:
            lines.append(f"base loop error: {self.base_error}")
        return "\n".join(lines)
