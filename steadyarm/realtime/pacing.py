"""Pacing of the two loops: tick slots on a shared clock, sleep-then-spin waits, SCHED_FIFO.

Each tick has a slot ``t0 + k / rate`` on ``time.perf_counter`` (CLOCK_MONOTONIC on Linux,
shared by all processes). A loop waits with :func:`sleep_until`: ``time.sleep`` until ``spin``
before the slot (Linux wakes up 50-100 us late, more under load), then a busy-wait on
``perf_counter`` for the rest. A tick that ends more than a period after its next slot drops the
slots it cannot make (:class:`Slots`, counted as ``skipped``) instead of running a burst of late
ticks.

Priority: the fast loop can run at SCHED_FIFO (Linux, with the right to set it) inside
:func:`realtime_section`; the base process then runs one priority below it, so that other work
on the machine delays neither. The same section pins the loops to CPUs and locks the memory when
asked (:mod:`steadyarm.realtime.os_grants`).
"""

from __future__ import annotations

import gc
import os
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager

from steadyarm.realtime.os_grants import (
    Grants,
    get_affinity,
    lock_memory,
    other_threads,
    set_affinity,
    unlock_memory,
)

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


class Slots:
    """The tick slots ``t0 + k / rate`` before ``t_end`` on ``time.perf_counter`` [s]."""

    def __init__(self, t0: float, t_end: float, rate: float) -> None:
        """Slots from ``t0`` [s] to ``t_end`` [s] at ``rate`` [Hz]."""
        self.t0, self.t_end = t0, t_end
        self.period = 1.0 / rate
        self.k = 0  # slot index
        self.skipped = 0  # slots dropped

    def wait(self, spin: float) -> tuple[float, float] | None:
        """Wait for the current slot (:func:`sleep_until` with ``spin`` [s]).

        Returns:
            The slot's time and the time the wait ended [s]; None, without waiting, once the
            slot is at or after ``t_end``.
        """
        scheduled = self.t0 + self.k * self.period
        if scheduled >= self.t_end:
            return None
        return scheduled, sleep_until(scheduled, spin)

    def advance(self, end: float) -> None:
        """Move past the current slot after a tick that ended at ``end`` [s].

        The slots the loop is more than a period behind are dropped, not run late in a burst.
        """
        period = self.period
        self.k += 1
        behind = end - (self.t0 + self.k * period)
        if behind > period:
            drop = int(behind // period)
            self.k += drop
            self.skipped += drop


def get_sched(tid: int = 0) -> tuple[int, int] | None:
    """Thread ``tid``'s (0: this one's) policy and priority, None where the OS does not say."""
    try:
        return os.sched_getscheduler(tid), os.sched_getparam(tid).sched_priority
    except (AttributeError, OSError):
        return None


def is_fifo(sched: tuple[int, int] | None) -> bool:
    """Whether ``sched`` (from :func:`get_sched`) is SCHED_FIFO."""
    return sched is not None and sched[0] == getattr(os, "SCHED_FIFO", -1)


def set_fifo(priority: int, tid: int = 0) -> bool:
    """Move thread ``tid`` (0: this one) to SCHED_FIFO at ``priority`` (1-99); False if refused."""
    try:
        os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))
    except (AttributeError, OSError, PermissionError):
        return False
    return True


def restore_sched(old: tuple[int, int] | None, tid: int = 0) -> None:
    """Put back a policy read by :func:`get_sched` (quietly, where that is not possible)."""
    if old is not None:
        try:
            os.sched_setscheduler(tid, old[0], os.sched_param(old[1]))
        except (AttributeError, OSError):
            pass


@contextmanager
def realtime_section(
    switch_interval: float | None,
    priority: int | None,
    cpus: tuple[int, ...] | None = None,
    base_cpus: tuple[int, ...] | None = None,
    lock: bool = False,
    others_priority: int | None = None,
) -> Iterator[Grants]:
    """Run the block as a real-time loop; yields what the OS granted (:class:`Grants`).

    Inside: the interpreter's switch interval [s] (None keeps it), SCHED_FIFO at ``priority``
    (None keeps the scheduler), the calling thread on ``cpus`` and the process's other threads
    on ``base_cpus`` (None: unchanged) and at SCHED_FIFO ``others_priority`` (None: unchanged;
    for the Zenoh threads, whose subscriber callback takes the interpreter lock: preempted
    while holding it, it would hold up the fast loop), ``mlockall`` with ``lock``, and the
    start-up objects frozen out of the garbage collector's way (shorter pauses). Whatever the OS
    refuses is left out and named in ``Grants.refused``; everything is put back on the way out.
    """
    old_switch = sys.getswitchinterval()
    old_sched = get_sched()
    old_cpus = get_affinity()
    old_others: list[tuple[int, tuple[int, ...]]] = []
    old_policies: list[tuple[int, tuple[int, int]]] = []
    granted, others_fifo, locked, refused = False, False, False, []
    got_cpus: tuple[int, ...] | None = None
    got_base: tuple[int, ...] | None = None
    gc.collect()
    gc.freeze()
    try:
        if switch_interval is not None:
            sys.setswitchinterval(switch_interval)
        if priority is not None:
            granted = set_fifo(priority)
            if not granted:
                refused.append(f"priority {priority}: not permitted (needs CAP_SYS_NICE)")
        if cpus is not None:
            why = set_affinity(cpus)
            got_cpus = get_affinity() if not why else None
            if why:
                refused.append(f"cpus {list(cpus)}: {why}")
        if base_cpus is not None:
            got_base, old_others = _move_others(base_cpus, refused)
        if others_priority is not None:
            others_fifo, old_policies = _others_fifo(others_priority, refused)
        if lock:
            why = lock_memory()
            locked = not why
            if why:
                refused.append(f"lock_memory: {why} (needs CAP_IPC_LOCK or RLIMIT_MEMLOCK)")
        yield Grants(granted, got_cpus, got_base, locked, tuple(refused), others_fifo)
    finally:
        sys.setswitchinterval(old_switch)
        if locked:
            unlock_memory()
        for tid, was in old_others:
            set_affinity(was, tid)
        for tid, policy in old_policies:
            restore_sched(policy, tid)
        if got_cpus is not None and old_cpus is not None:
            set_affinity(old_cpus)
        if granted:
            restore_sched(old_sched)
        gc.unfreeze()


def _others_fifo(
    priority: int, refused: list[str]
) -> tuple[bool, list[tuple[int, tuple[int, int]]]]:
    """Put the process's other threads at SCHED_FIFO ``priority``; their old policies."""
    old: list[tuple[int, tuple[int, int]]] = []
    for tid in other_threads():
        was = get_sched(tid)
        if was is not None and set_fifo(priority, tid):
            old.append((tid, was))
        elif was is not None:
            refused.append(f"SCHED_FIFO {priority} for thread {tid}: not permitted")
            for t, policy in old:
                restore_sched(policy, t)
            return False, []
    return bool(old), old


def _move_others(
    base_cpus: tuple[int, ...], refused: list[str]
) -> tuple[tuple[int, ...] | None, list[tuple[int, tuple[int, ...]]]]:
    """Put the process's other threads on ``base_cpus``; their old CPUs to put back."""
    moved: list[tuple[int, tuple[int, ...]]] = []
    for tid in other_threads():
        was = get_affinity(tid)
        why = set_affinity(base_cpus, tid)
        if not why and was is not None:
            moved.append((tid, was))
        elif why and "No such process" not in why:  # a thread that ended meanwhile is fine
            refused.append(f"base_cpus {list(base_cpus)} for thread {tid}: {why}")
            return None, moved
    return base_cpus, moved
