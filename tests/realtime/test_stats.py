"""Loop statistics and the report: misses counted as documented, frozen values."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from steadyarm.realtime import LoopStats
from steadyarm.realtime.stats import MODE_CODES, ArmSamples


def test_loop_stats_count_misses() -> None:
    """A tick is a miss when its compute exceeds the period or it starts a period late."""
    compute = np.array([0.2e-3, 1.5e-3, 0.3e-3, 0.4e-3])
    lateness = np.array([0.0, 0.0, 2e-3, 0.1e-3])
    stats = LoopStats.from_samples("arm", 1000.0, compute, lateness, skipped=3, wall=0.004)
    assert (stats.ticks, stats.deadline_misses, stats.overruns, stats.late_starts) == (4, 2, 1, 1)
    assert stats.skipped == 3 and stats.compute_max_s == 1.5e-3
    assert stats.compute_s[0] == pytest.approx(0.35e-3)


def test_empty_loop_stats_are_nan() -> None:
    """A loop that ran no tick has no percentiles and no misses."""
    stats = LoopStats.empty("base", 200.0, 1.0)
    assert stats.ticks == 0 and stats.deadline_misses == 0
    assert all(np.isnan(stats.compute_s)) and np.isnan(stats.compute_max_s)


def test_samples_count_modes_and_trace_only_when_recording() -> None:
    """Mode counts leave out unseen modes; the trace is empty without recording."""
    samples = ArmSamples(4, 6, record=True)
    samples.modes[:3] = [MODE_CODES["contact"], MODE_CODES["contact"], MODE_CODES["safe"]]
    assert samples.mode_counts(3) == {"contact": 2, "safe": 1}
    assert samples.trace(3)["tau"].shape == (3, 6)
    assert ArmSamples(4, 6, record=False).trace(3) == {}


def test_report_is_frozen() -> None:
    """The report and its stats are frozen values."""
    stats = LoopStats.from_samples("base", 200.0, np.zeros(2), np.zeros(2), 0, 0.01)
    with pytest.raises(dataclasses.FrozenInstanceError):
        stats.ticks = 3  # type: ignore[misc]
