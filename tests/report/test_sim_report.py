"""The simulation report: page, sim.json, a run's summary line, the demo's intro."""

from __future__ import annotations

import json
from pathlib import Path

from steadyarm.report.sim_report import demo_intro, run_summary, write_sim_report
from steadyarm.sim.runner import RunResult


def test_report_pairs_the_runs_and_writes_their_json(
    wall_runs: tuple[RunResult, RunResult], tmp_path: Path
) -> None:
    """One section for the on/off pair, both runs in sim.json (schema steadyarm.sim/1)."""
    on, off = wall_runs
    index = write_sim_report([on, off], tmp_path, title="t & u", pictures=False)
    page = index.read_text()
    assert page.count("<h2>push-wall on spot-arm</h2>") == 1
    assert "<title>t &amp; u</title>" in page and "<h2>Summary</h2>" in page
    data = json.loads((tmp_path / "sim.json").read_text())
    assert [r["limiter"] for r in data["runs"]] == ["on", "off"]
    assert all(r["schema"] == "steadyarm.sim/1" for r in data["runs"])
    assert "fault_runs" not in data
    for plot in ("tilt", "feet", "force", "support", "torques", "residual"):
        assert f"push-wall_spot-arm_{plot}.png" in page
        assert (tmp_path / f"push-wall_spot-arm_{plot}.png").is_file()


def test_summary_line_says_what_happened(wall_runs: tuple[RunResult, RunResult]) -> None:
    """Name, robot, limiter, held or failed, and the real-time factor, on one line."""
    on, off = wall_runs
    line = run_summary(on)
    assert line.startswith("push-wall [spot-arm, limiter on]: ")
    assert "\n" not in line and "real-time factor" in line
    assert run_summary(off).startswith("push-wall [spot-arm, limiter off]: ")


def test_demo_intro_counts_per_robot(wall_runs: tuple[RunResult, RunResult]) -> None:
    """The intro has a line per robot and the wall time; fault runs only when there are some."""
    intro = demo_intro(list(wall_runs), 12.4)
    assert "<li><b>spot-arm</b>: limiter on, " in intro and "of 1 runs held" in intro
    assert intro.endswith("<p>Total wall time 12 s.</p>")
    with_faults = demo_intro(list(wall_runs), 12.4, [wall_runs[0]], 3.0, "b1-z1")
    assert "; then 1 fault-injection runs on b1-z1, " in with_faults
