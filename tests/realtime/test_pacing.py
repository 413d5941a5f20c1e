"""Pacing: waits never end early, late ticks drop slots instead of bunching."""

from __future__ import annotations

import time

from steadyarm.realtime import sleep_until
from steadyarm.realtime.pacing import Slots


def test_sleep_until_returns_at_or_after_the_deadline() -> None:
    """sleep_until never returns before its deadline (sleep, then spin)."""
    for spin in (0.0, 2e-4):
        deadline = time.perf_counter() + 2e-3
        assert sleep_until(deadline, spin) >= deadline


def test_slots_drop_what_a_long_tick_cannot_make() -> None:
    """A tick ending 2.5 periods after the next slot skips two slots; t_end stops the slots."""
    t0 = time.perf_counter()
    slots = Slots(t0, t0 + 0.01, 1000.0)
    first = slots.wait(0.0)
    assert first is not None and first[0] == t0 and first[1] >= t0
    slots.advance(t0 + 0.0002)  # on time
    assert slots.k == 1 and slots.skipped == 0
    slots.advance(t0 + 0.0045)  # 2.5 periods after the next slot (t0 + 2 ms)
    assert slots.k == 4 and slots.skipped == 2
    slots.k = 10
    assert slots.wait(0.0) is None
