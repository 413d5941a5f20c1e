"""Pacing of the two loops: tick slots on a shared clock, sleep-then-spin waits, SCHED_FIFO.

Each tick has a slot ``t0 + k / rate`` on ``time.perf_counter`` (CLOCK_MONOTONIC on Linux,
shared by all processes). A loop waits with :func:`sleep_until`: ``time.sleep`` until ``spin``
before the slot (Linux wakes up 50-100 us late, more under load), then a busy-wait on
``perf_counter`` for the rest. A tick that ends more than a period after its next slot drops the
slots it cannot make (:class:`Slots`, counted as ``skipped``) instead of running a burst of late
ticks.

Priority: the fast loop can run at SCHED_FIFO (Linux, with the right to set it) inside
:func:`realtime_section`; the base process then runs one priority below it, so that other work
on the machine delays neither.
"""

from __future__ import annotations

import gc
import os
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager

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


def get_sched() -> tuple[int, int] | None:
    """This thread's scheduling policy and priority, None where the OS does not say."""
    try:
        return os.sched_getscheduler(0), os.sched_getparam(0).sched_priority
    except (AttributeError, OSError):
        return None


def is_fifo(sched: tuple[int, int] | None) -> bool:
    """Whether ``sched`` (from :func:`get_sched`) is SCHED_FIFO."""
    return sched is not None and sched[0] == getattr(os, "SCHED_FIFO", -1)


def set_fifo(priority: int) -> bool:
    """Move this thread to SCHED_FIFO at ``priority`` (1-99); False when not allowed."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (AttributeError, OSError, PermissionError):
        return False
    return True


def restore_sched(old: tuple[int, int] | None) -> None:
    """Put back a policy read by :func:`get_sched` (quietly, where that is not possible)."""
    if old is not None:
        try:
            os.sched_setscheduler(0, old[0], os.sched_param(old[1]))
        except (AttributeError, OSError):
            pass


@contextmanager
def realtime_section(switch_interval: float | None, priority: int | None) -> Iterator[bool]:
    """Run the block as a real-time loop; yields whether the SCHED_FIFO priority was granted.

    Inside: the interpreter's switch interval [s] (None keeps it), SCHED_FIFO at ``priority``
    (None keeps the scheduler) and the start-up objects frozen out of the garbage collector's
    way (shorter pauses). Everything is put back on the way out.
    """
    old_switch = sys.getswitchinterval()
    old_sched = get_sched()
    granted = False
    gc.collect()
    gc.freeze()
    try:
        if switch_interval is not None:
            sys.setswitchinterval(switch_interval)
        granted = priority is not None and set_fifo(priority)
        yield granted
    finally:
        sys.setswitchinterval(old_switch)
        if granted:
            restore_sched(old_sched)
        gc.unfreeze()
