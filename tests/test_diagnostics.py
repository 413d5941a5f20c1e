"""Fault counting: every fault counted, each reason logged once per episode."""

from __future__ import annotations

import logging

import pytest

from steadyarm.diagnostics import Diagnostics, FaultLog


def test_counts_every_fault_and_logs_each_reason_once(caplog: pytest.LogCaptureFixture) -> None:
    """Three of a reason: counted three times, logged once until the next episode."""
    faults = FaultLog(Diagnostics())
    with caplog.at_level(logging.WARNING, logger="steadyarm"):
        for _ in range(3):
            faults.arm("stale_model", "late")
        faults.base("input_invalid", "q")
        faults.new_episode()
        faults.arm("stale_model", "late")
    assert faults.diagnostics.faults == {"stale_model": 4}
    assert faults.diagnostics.base_faults == {"input_invalid": 1}
    assert sum("stale_model" in r.message for r in caplog.records) == 2
