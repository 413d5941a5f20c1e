"""What the operating system grants a real-time run: CPU affinity and locked memory.

Asked for in :class:`~steadyarm.realtime.config.RealtimeConfig` (``cpus``, ``base_cpus``,
``lock_memory``; the SCHED_FIFO ``priority`` is in :mod:`steadyarm.realtime.pacing`). Each is
tried and, where the OS refuses (no CAP_SYS_NICE or CAP_IPC_LOCK, a CPU the process may not use,
not Linux), the run goes on without it; :class:`Grants` in the report says what was granted and
why not.

* Affinity: the fast loop's thread on ``cpus``; the base stabilizer (its process or thread) and
  every other thread of the fast loop's process (Zenoh's, BLAS's) on ``base_cpus``, by default
  the usable CPUs not in ``cpus``.
* ``mlockall(MCL_CURRENT | MCL_FUTURE)``: every page of the process kept in RAM for the run (no
  page fault on code or data the kernel dropped or paged out), undone after it.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import threading
from dataclasses import dataclass

MCL_CURRENT, MCL_FUTURE = 1, 2
"""``mlockall`` flags (Linux)."""


@dataclass(frozen=True)
class Grants:
    """What a run asked of the OS and got.

    Attributes:
        priority: The fast loop ran at the SCHED_FIFO priority asked for.
        cpus: The fast loop's CPUs during the run, None when none were asked for or the OS
            refused.
        base_cpus: The CPUs given to the base stabilizer and the process's other threads,
            None when not set.
        memory_locked: ``mlockall`` held the process's memory in RAM for the run.
        refused: What was asked and not granted, each with the OS's reason.
        base_priority: The base side runs at SCHED_FIFO one below the fast loop (its process
            or thread; with ``base_mode="zenoh"`` the Zenoh threads of this process).
    """

    priority: bool = False
    cpus: tuple[int, ...] | None = None
    base_cpus: tuple[int, ...] | None = None
    memory_locked: bool = False
    refused: tuple[str, ...] = ()
    base_priority: bool = False

    def summary(self) -> str:
        """One line: what was granted, and what was refused."""
        parts = [
            f"SCHED_FIFO {'on' if self.priority else 'off'} (base "
            f"{'on' if self.base_priority else 'off'})",
            f"cpus {list(self.cpus) if self.cpus is not None else 'any'}",
            f"base cpus {list(self.base_cpus) if self.base_cpus is not None else 'any'}",
            f"memory {'locked' if self.memory_locked else 'not locked'}",
        ]
        if self.refused:
            parts.append("refused: " + "; ".join(self.refused))
        return ", ".join(parts)


def usable_cpus() -> tuple[int, ...] | None:
    """The CPUs this process may run on, None where the OS does not say."""
    try:
        return tuple(sorted(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return None


def resolve_cpus(
    cpus: tuple[int, ...] | None, base_cpus: tuple[int, ...] | None
) -> tuple[int, ...] | None:
    """The base side's CPUs: ``base_cpus``, else the usable CPUs not in ``cpus`` (if any)."""
    if base_cpus is not None or cpus is None:
        return base_cpus
    rest = tuple(c for c in usable_cpus() or () if c not in cpus)
    return rest or None


def set_affinity(cpus: tuple[int, ...], tid: int = 0) -> str:
    """Put thread ``tid`` (0: the calling one) on ``cpus``; "" when done, else the OS's reason."""
    try:
        os.sched_setaffinity(tid, cpus)
    except AttributeError:
        return "not supported here"
    except OSError as e:
        return e.strerror or str(e)
    return ""


def get_affinity(tid: int = 0) -> tuple[int, ...] | None:
    """Thread ``tid``'s CPUs (0: the calling one), None where the OS does not say."""
    try:
        return tuple(sorted(os.sched_getaffinity(tid)))
    except (AttributeError, OSError):
        return None


def other_threads() -> list[int]:
    """Native ids of this process's threads other than the calling one (Linux; else none)."""
    me = threading.get_native_id()
    try:
        return [int(t) for t in os.listdir("/proc/self/task") if int(t) != me]
    except OSError:
        return []


def _libc() -> ctypes.CDLL | None:
    try:
        return ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
    except OSError:
        return None


def lock_memory() -> str:
    """``mlockall(MCL_CURRENT | MCL_FUTURE)``; "" when done, else the OS's reason."""
    libc = _libc()
    if libc is None or not hasattr(libc, "mlockall"):
        return "mlockall not available"
    if libc.mlockall(MCL_CURRENT | MCL_FUTURE) != 0:
        return os.strerror(ctypes.get_errno())
    return ""


def unlock_memory() -> None:
    """``munlockall`` (quietly, where it is not available)."""
    libc = _libc()
    if libc is not None and hasattr(libc, "munlockall"):
        libc.munlockall()
