"""The sweep report's plot: every outcome draws, 0 failures of many included."""

from __future__ import annotations

from pathlib import Path

from steadyarm.report.sweep_report import plot_sweep
from steadyarm.sim.sweep_summary import summarize


def _outcome(failed: bool) -> dict[str, object]:
    return {"failed": failed, "failure": ["tip"] if failed else [], "max_tilt_deg": 1.0,
            "max_foot_slip_m": 0.0, "max_foot_lift_m": 0.0, "limit_fraction_used": 0.82,
            "limit_bound_by": "base"}  # fmt: skip


def test_no_failure_in_200_runs_is_plotted(tmp_path: Path) -> None:
    """0 of 200: the Wilson bound lies a rounding error past the rate; the plot still draws."""
    records = [
        {"index": i, "params": {"friction": 0.4 + i / 400}, "on": _outcome(False),
         "off": _outcome(i % 50 != 0)}
        for i in range(200)
    ]  # fmt: skip
    summary = summarize(records)
    assert summary.failed_on == 0
    out = plot_sweep(records, summary, tmp_path / "sweep.png")
    assert out.read_bytes()[:4] == b"\x89PNG"
