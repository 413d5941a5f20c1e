r"""Evidence for each missed 1 kHz deadline: what the OS and the hypervisor did meanwhile.

After every fast-loop tick :class:`MissProbe` reads, outside the tick's timed compute, three
cheap per-thread counters (about 3 us together on a 2-core VM):

* the thread's CPU time (``time.thread_time``, CLOCK_THREAD_CPUTIME_ID [s]; on a guest with
  paravirtual steal accounting it leaves out the time the hypervisor ran something else);
* ``/proc/thread-self/schedstat``: time spent runnable but waiting for this guest's CPU
  ("run delay" [ns]) and the number of times the thread was put on a CPU;
* ``getrusage(RUSAGE_THREAD)``: involuntary and voluntary context switches, minor and major
  page faults.

When a tick misses its deadline, the differences since the end of the previous tick describe the
window ``[previous tick end, this tick end]``, which holds both the wait for the slot (a late
start) and the tick itself (a long tick). ``/proc/stat``'s line for the CPU the loop is on (steal,
irq and softirq time, in USER_HZ ticks of 10 ms) is read only then, against a baseline read
every :data:`STAT_EVERY` ticks: its 10 ms resolution cannot time a 2 ms event, only say that steal
was seen nearby.

The window's off-CPU time is ``window - CPU time - run delay - intended sleep``, where the
intended sleep is what a loop that sleeps before its slot asked for (``slot - spin - previous
end``; none for a busy-waiting loop). Each miss is classified (:func:`classify`, first match):

* ``"preempted"``: the thread waited >= :data:`PREEMPT_MIN` for its CPU while something else in
  this guest ran (run delay);
* ``"page_fault"``: a major page fault (a page read back from disk) in the window;
* ``"blocked"``: off-CPU >= :data:`OFF_CPU_MIN` with a voluntary context switch beyond the
  intended sleep: the thread waited for a lock (the interpreter's, held by another thread),
  for I/O or a sleep;
* ``"off_cpu"``: off-CPU >= :data:`OFF_CPU_MIN` without that: neither running, nor waiting in
  this guest, nor blocked: the hypervisor ran something else (steal), interrupts ran, or a
  sleep's timer fired late;
* ``"on_cpu"``: the thread was on its CPU for the window and the work took that long (or the
  hypervisor took the time without the guest seeing it).

Schema of :meth:`MissReport.as_dict` (JSON-ready; times in seconds, counts unitless)::

    {"probed": bool, "misses": int, "kinds": {"late": n, "long": n, "late+long": n},
     "causes": {"preempted": n, "page_fault": n, "blocked": n, "off_cpu": n, "on_cpu": n},
     "steal_seen": n,              # misses with /proc/stat steal ticks in their window
     "run_steal_s": float, "run_irq_s": float,   # steal and irq+softirq of the loop's CPU(s)
                                   # over the whole run, from /proc/stat [s]
     "off_cpu_s": float,           # off-CPU time summed over the "off_cpu" misses [s]
     "records": [{"tick", "t", "kind", "cause", "lateness", "compute", "window", "cpu_time",
                  "run_delay", "slept", "off_cpu", "involuntary", "voluntary", "minor_faults",
                  "major_faults", "steal_ticks", "irq_ticks", "cpu", "arm_tick", "backend"},
                 ...]}                     # the first RECORD_CAP misses
"""

from __future__ import annotations

import ctypes
import math
import os
import resource
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

CAUSES = ("preempted", "page_fault", "blocked", "off_cpu", "on_cpu")
KINDS = ("late", "long", "late+long")
PREEMPT_MIN = 2e-4
"""Run delay in a miss's window from which the miss counts as preempted [s]."""
OFF_CPU_MIN = 2e-4
"""Unaccounted time (not running, not waiting in the guest) from which a miss is off-CPU [s]."""
STAT_EVERY = 100
"""Ticks between baseline reads of ``/proc/stat`` (8 us each) [-]."""
RECORD_CAP = 500
"""Misses kept with their full record; the counts cover all of them [-]."""
USER_HZ = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
"""Units of ``/proc/stat`` per second [1/s]."""


@dataclass(frozen=True)
class MissRecord:
    """One missed deadline and what happened in its window (see the module docstring).

    Attributes:
        tick: Index of the tick in the run [-].
        t: Run time of its start [s].
        kind: ``"late"`` (started more than a period after its slot), ``"long"`` (compute over
            a period) or ``"late+long"``.
        cause: One of :data:`CAUSES`.
        lateness: Start after its slot [s].
        compute: The tick's compute [s].
        window: Wall time from the previous tick's end to this tick's end [s].
        cpu_time: The thread's CPU time in the window [s].
        run_delay: Time runnable but waiting for this guest's CPU in the window [s].
        slept: The intended sleep in the window (0 for a busy-waiting loop) [s].
        off_cpu: ``window - cpu_time - run_delay - slept``: neither running nor waiting for
            the CPU here, beyond the intended sleep [s].
        involuntary: Involuntary context switches in the window [-].
        voluntary: Voluntary context switches (sleeps) in the window [-].
        minor_faults: Minor page faults in the window [-].
        major_faults: Major page faults in the window [-].
        steal_ticks: ``/proc/stat`` steal of the loop's CPU since the last baseline (at most
            :data:`STAT_EVERY` ticks before) [1/USER_HZ s].
        irq_ticks: The same for irq + softirq [1/USER_HZ s].
        cpu: CPU the loop was on at the end of the tick (-1 unknown).
        arm_tick: The tick's ``arm_tick`` alone [s] (NaN until :meth:`MissReport.with_parts`).
        backend: The tick's backend read + send [s] (NaN until then); the rest of
            ``compute`` is the base side's part (share, poll, request, publish).
    """

    tick: int
    t: float
    kind: str
    cause: str
    lateness: float
    compute: float
    window: float
    cpu_time: float
    run_delay: float
    slept: float
    off_cpu: float
    involuntary: int
    voluntary: int
    minor_faults: int
    major_faults: int
    steal_ticks: int
    irq_ticks: int
    cpu: int
    arm_tick: float = math.nan
    backend: float = math.nan


def classify(run_delay: float, major_faults: int, off_cpu: float, blocked: bool) -> str:
    """The cause of a miss (one of :data:`CAUSES`, rules in the module docstring).

    Args:
        run_delay: Time runnable but waiting for the CPU in the window [s].
        major_faults: Major page faults in the window [-].
        off_cpu: Time neither running nor waiting for the CPU, beyond the intended sleep [s].
        blocked: A voluntary context switch beyond the intended sleep happened in the window.
    """
    if run_delay >= PREEMPT_MIN:
        return "preempted"
    if major_faults > 0:
        return "page_fault"
    if off_cpu >= OFF_CPU_MIN:
        return "blocked" if blocked else "off_cpu"
    return "on_cpu"


@dataclass(frozen=True)
class MissReport:
    """The misses of a run, counted by kind and by cause, with their first records.

    Attributes:
        probed: Whether the counters were read (False: probe off or not readable here).
        misses: Missed deadlines seen by the probe [-].
        kinds: Misses per kind (:data:`KINDS`).
        causes: Misses per cause (:data:`CAUSES`).
        steal_seen: Misses with steal in ``/proc/stat`` since the last baseline [-].
        run_steal_s: Steal time of the loop's CPU over the run (all CPUs if it moved) [s].
        run_irq_s: irq + softirq time of the same CPU(s) over the run [s].
        off_cpu_s: Off-CPU time summed over the misses classed ``"off_cpu"`` [s]: at most
            ``run_steal_s + run_irq_s`` when steal and interrupts explain them.
        records: The first :data:`RECORD_CAP` misses.
    """

    probed: bool
    misses: int = 0
    kinds: Mapping[str, int] = field(default_factory=dict)
    causes: Mapping[str, int] = field(default_factory=dict)
    steal_seen: int = 0
    run_steal_s: float = 0.0
    run_irq_s: float = 0.0
    off_cpu_s: float = 0.0
    records: tuple[MissRecord, ...] = ()

    def with_parts(self, arm_tick: np.ndarray, backend: np.ndarray) -> MissReport:
        """The report with each record's ``arm_tick`` and ``backend`` times from per-tick arrays."""
        records = tuple(
            replace(r, arm_tick=float(arm_tick[r.tick]), backend=float(backend[r.tick]))
            if r.tick < len(arm_tick)
            else r
            for r in self.records
        )
        return replace(self, records=records)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form (schema in the module docstring)."""
        out = asdict(self)
        out["kinds"], out["causes"] = dict(self.kinds), dict(self.causes)
        out["records"] = [asdict(r) for r in self.records]
        return out

    def summary(self) -> str:
        """One line: misses by kind and cause, steal seen, the run's steal and irq time."""
        if not self.probed:
            return "misses not probed"
        kinds = ", ".join(f"{k} {n}" for k, n in self.kinds.items() if n)
        causes = ", ".join(f"{k} {n}" for k, n in self.causes.items() if n)
        return (
            f"misses {self.misses}: {kinds or 'none'}; causes {causes or 'none'}; steal seen near "
            f"{self.steal_seen}; off-CPU in them {1e3 * self.off_cpu_s:.0f} ms; the loop's CPU "
            f"over the run: steal {1e3 * self.run_steal_s:.0f} ms, irq "
            f"{1e3 * self.run_irq_s:.0f} ms"
        )


def _getcpu() -> Any:
    """``sched_getcpu`` of libc, or None where it is not there."""
    try:
        return ctypes.CDLL(None).sched_getcpu
    except (OSError, AttributeError):
        return None


class _ProcStat:
    """``/proc/stat``'s per-CPU steal and irq + softirq columns [1/USER_HZ s]."""

    def __init__(self) -> None:
        self.fd = os.open("/proc/stat", os.O_RDONLY)

    def read(self) -> dict[int, tuple[int, int]]:
        """CPU index -> (steal, irq + softirq)."""
        out = {}
        for line in os.pread(self.fd, 1 << 16, 0).split(b"\n"):
            if line.startswith(b"cpu") and line[3:4].isdigit():
                f = line.split()
                out[int(f[0][3:])] = (int(f[8]), int(f[6]) + int(f[7]))
        return out

    def close(self) -> None:
        os.close(self.fd)


class MissProbe:
    """Per-tick counters of the fast loop's thread and per-miss records (module docstring)."""

    def __init__(self, period: float, enabled: bool = True) -> None:
        """A probe for a loop of ``period`` [s]; inert when not ``enabled`` or not on Linux.

        Must be started (:meth:`start`) in the thread it measures.
        """
        self.period = period
        self.enabled = enabled
        self.active = False
        self._sched_fd = -1
        self._stat: _ProcStat | None = None
        self._getcpu = _getcpu()
        self._records: list[MissRecord] = []
        self._kinds = dict.fromkeys(KINDS, 0)
        self._causes = dict.fromkeys(CAUSES, 0)
        self._steal_seen = 0
        self._off_cpu = 0.0
        self._cpus: set[int] = set()
        self._prev: tuple[float, float, int, Any] = (0.0, 0.0, 0, None)
        self._base: dict[int, tuple[int, int]] = {}
        self._first: dict[int, tuple[int, int]] = {}
        self._last: dict[int, tuple[int, int]] = {}
        self._since = 0

    def start(self, now: float) -> None:
        """Open the counters in the calling thread; ``now`` is ``perf_counter`` [s]."""
        if not self.enabled:
            return
        try:
            self._sched_fd = os.open("/proc/thread-self/schedstat", os.O_RDONLY)
            self._stat = _ProcStat()
            self._base = self._first = self._stat.read()
            self._prev = (now, time.thread_time(), self._run_delay(), self._rusage())
        except (OSError, AttributeError, ValueError, IndexError):
            self.close()
            return
        self.active = True

    def _run_delay(self) -> int:
        return int(os.pread(self._sched_fd, 64, 0).split()[1])

    @staticmethod
    def _rusage() -> Any:
        return resource.getrusage(resource.RUSAGE_THREAD)

    def after_tick(
        self, n: int, t: float, slot: float, start: float, end: float, spin: float
    ) -> None:
        """Read the counters after tick ``n`` (run time ``t`` [s]).

        Args:
            n: Tick index [-].
            t: Run time of the tick's start [s].
            slot: Its slot on ``perf_counter`` [s].
            start: Its start on ``perf_counter`` [s].
            end: Its end on ``perf_counter`` [s].
            spin: The loop's busy-wait before a slot (inf: it never sleeps) [s].
        """
        if not self.active:
            return
        cpu_time, run_delay, ru = time.thread_time(), self._run_delay(), self._rusage()
        lateness, compute = start - slot, end - start
        late, long = lateness > self.period, compute > self.period
        if late or long:
            slept = max(0.0, slot - spin - self._prev[0])
            self._miss(n, t, lateness, compute, end, slept, cpu_time, run_delay, ru, late, long)
        else:
            self._since += 1
            if self._since >= STAT_EVERY and self._stat is not None:
                self._since = 0
                self._base = self._stat.read()
                if self._getcpu is not None:
                    self._cpus.add(int(self._getcpu()))
        self._prev = (end, cpu_time, run_delay, ru)

    def _miss(
        self,
        n: int,
        t: float,
        lateness: float,
        compute: float,
        end: float,
        slept: float,
        cpu_time: float,
        run_delay: int,
        ru: Any,
        late: bool,
        long: bool,
    ) -> None:
        prev_end, prev_cpu, prev_delay, prev_ru = self._prev
        window = end - prev_end
        d_cpu, d_delay = cpu_time - prev_cpu, 1e-9 * (run_delay - prev_delay)
        off_cpu = window - d_cpu - d_delay - slept
        major = ru.ru_majflt - prev_ru.ru_majflt
        voluntary = ru.ru_nvcsw - prev_ru.ru_nvcsw
        cpu = int(self._getcpu()) if self._getcpu is not None else -1
        stat = self._stat.read() if self._stat is not None else {}
        now, base = stat.get(cpu, (0, 0)), self._base.get(cpu, (0, 0))
        steal, irq = now[0] - base[0], now[1] - base[1]
        self._base, self._since = stat, 0
        self._cpus.add(cpu)
        kind = "late+long" if late and long else ("late" if late else "long")
        cause = classify(d_delay, major, off_cpu, voluntary > (1 if slept > 0 else 0))
        self._kinds[kind] += 1
        self._causes[cause] += 1
        self._steal_seen += steal > 0
        if cause == "off_cpu":
            self._off_cpu += off_cpu
        if len(self._records) < RECORD_CAP:
            self._records.append(
                MissRecord(
                    tick=n,
                    t=t,
                    kind=kind,
                    cause=cause,
                    lateness=lateness,
                    compute=compute,
                    window=window,
                    cpu_time=d_cpu,
                    run_delay=d_delay,
                    slept=slept,
                    off_cpu=off_cpu,
                    involuntary=ru.ru_nivcsw - prev_ru.ru_nivcsw,
                    voluntary=voluntary,
                    minor_faults=ru.ru_minflt - prev_ru.ru_minflt,
                    major_faults=major,
                    steal_ticks=steal,
                    irq_ticks=irq,
                    cpu=cpu,
                )
            )

    def finish(self) -> MissReport:
        """Close the counters and report (an unprobed report when the probe was inert)."""
        if not self.active or self._stat is None:
            self.close()
            return MissReport(probed=False)
        last = self._stat.read()
        cpus = self._cpus or {self._getcpu() if self._getcpu is not None else -1}
        if -1 in cpus or len(cpus) > 1:
            cpus = set(last)
        steal = sum(last.get(c, (0, 0))[0] - self._first.get(c, (0, 0))[0] for c in cpus)
        irq = sum(last.get(c, (0, 0))[1] - self._first.get(c, (0, 0))[1] for c in cpus)
        self.close()
        return MissReport(
            probed=True,
            misses=sum(self._kinds.values()),
            kinds=dict(self._kinds),
            causes=dict(self._causes),
            steal_seen=self._steal_seen,
            run_steal_s=steal / USER_HZ,
            run_irq_s=irq / USER_HZ,
            off_cpu_s=self._off_cpu,
            records=tuple(self._records),
        )

    def close(self) -> None:
        """Close the files (idempotent)."""
        self.active = False
        if self._sched_fd >= 0:
            os.close(self._sched_fd)
            self._sched_fd = -1
        if self._stat is not None:
            self._stat.close()
            self._stat = None
