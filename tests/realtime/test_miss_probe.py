"""Missed deadlines are classified from the thread's counters; no timing is asserted."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from steadyarm.realtime.miss_probe import (
    CAUSES,
    OFF_CPU_MIN,
    PREEMPT_MIN,
    MissProbe,
    MissReport,
    classify,
)

PERIOD = 1e-3


@pytest.mark.parametrize(
    ("run_delay", "major", "off_cpu", "blocked", "cause"),
    [
        (PREEMPT_MIN, 1, 1.0, True, "preempted"),
        (0.0, 1, 1.0, True, "page_fault"),
        (0.0, 0, OFF_CPU_MIN, True, "blocked"),
        (0.0, 0, OFF_CPU_MIN, False, "off_cpu"),
        (0.0, 0, 0.0, True, "on_cpu"),
        (PREEMPT_MIN / 2, 0, OFF_CPU_MIN / 2, False, "on_cpu"),
    ],
)
def test_classify_first_match(
    run_delay: float, major: int, off_cpu: float, blocked: bool, cause: str
) -> None:
    """Run delay first, then a major fault, then off-CPU time (blocked or not), else on-CPU."""
    assert classify(run_delay, major, off_cpu, blocked) == cause


def test_a_late_and_a_long_tick_are_recorded_and_counted() -> None:
    """Two made-up misses among good ticks: kinds, causes and records add up, JSON-ready."""
    probe = MissProbe(PERIOD)
    probe.start(0.0)
    if not probe.active:
        pytest.skip("no /proc/thread-self/schedstat here")
    probe.after_tick(0, 0.0, 0.0, 0.0, 2e-4, math.inf)  # on time
    probe.after_tick(1, 1e-3, 1e-3, 3e-3, 3.2e-3, math.inf)  # started 2 ms late
    probe.after_tick(2, 4e-3, 4e-3, 4e-3, 6e-3, 3e-4)  # ran 2 ms, a sleeping loop
    report = probe.finish()
    assert report.probed and report.misses == 2 == len(report.records)
    assert report.kinds == {"late": 1, "long": 1, "late+long": 0}
    assert sum(report.causes.values()) == 2 and set(report.causes) == set(CAUSES)
    late, long = report.records
    assert (late.tick, late.kind, long.tick, long.kind) == (1, "late", 2, "long")
    assert late.slept == 0.0 and long.slept > 0.0  # only the sleeping loop intended to sleep
    for r in report.records:
        assert r.cause in CAUSES and r.window > 0.0 and r.cpu_time >= 0.0
        assert math.isclose(r.off_cpu, r.window - r.cpu_time - r.run_delay - r.slept)
    parts = report.with_parts(np.full(3, 1e-4), np.full(3, 2e-4))
    assert [(r.arm_tick, r.backend) for r in parts.records] == [(1e-4, 2e-4)] * 2
    assert math.isnan(report.records[0].arm_tick)  # the report itself is unchanged
    data = json.loads(json.dumps(parts.as_dict()))
    assert data["misses"] == 2 and data["records"][0]["kind"] == "late"
    assert "misses 2" in report.summary()


def test_a_probe_turned_off_reports_nothing() -> None:
    """probe_misses=False: nothing is read, the report says it was not probed."""
    probe = MissProbe(PERIOD, enabled=False)
    probe.start(0.0)
    probe.after_tick(0, 0.0, 0.0, 5e-3, 6e-3, math.inf)
    report = probe.finish()
    assert report == MissReport(probed=False) and not probe.active
    assert report.summary() == "misses not probed"
