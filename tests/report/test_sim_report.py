"""The simulation report: page, sim.json, a run's summary line, the demo's intro."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from steadyarm.report.figures import plt
from steadyarm.report.sim_report import demo_intro, run_summary, write_sim_report
from steadyarm.report.sim_summary import headline
from steadyarm.report.sim_table import COLUMNS, failure_words, runs_table
from steadyarm.sim.runner import RunResult


def test_report_pairs_the_runs_and_writes_their_json(
    wall_runs: tuple[RunResult, RunResult], tmp_path: Path
) -> None:
    """One section for the on/off pair, both runs in sim.json (schema steadyarm.sim/1)."""
    on, off = wall_runs
    index = write_sim_report([on, off], tmp_path, title="t & u", pictures=False)
    page = index.read_text()
    assert page.count("<h2>push-wall on spot-arm</h2>") == 1
    assert "<title>t &amp; u</title>" in page and "<h2 id='runs'>Every run</h2>" in page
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
    rates = wall_runs[0].scenario.rates
    assert f"({rates.physics_hz:g} Hz physics, {rates.arm_hz:g} Hz arm limiter, " in intro
    with_faults = demo_intro(list(wall_runs), 12.4, [wall_runs[0]], 3.0, "b1-z1")
    assert "; then 1 fault-injection runs on b1-z1, " in with_faults


def test_page_opens_with_the_answer_and_the_summary_figure(
    wall_runs: tuple[RunResult, RunResult], tmp_path: Path
) -> None:
    """The headline then the summary figure come right after the title; the size is stated."""
    on, off = wall_runs
    page = write_sim_report([on, off], tmp_path, title="t", pictures=False).read_text()
    body = page.split("<body>", 1)[1]
    assert body.startswith("<h1>t</h1><p class='answer' id='answer'>2 runs in MuJoCo: ")
    assert body.index("id='answer'") < body.index("id='summary'") < body.index("<h2>")
    rgb = (255 * plt.imread(tmp_path / "summary.png")[..., :3]).round()
    # a bar in the run's colour: tab:red failed, tab:green held, tab:orange no contact
    colours = {"failed": (214, 39, 40), "held": (44, 160, 44), "no contact": (255, 127, 14)}
    for r in (on, off):
        colour = colours[r.metrics.verdict]
        assert (np.abs(rgb - colour).max(axis=-1) < 2).sum() > 20
    files = [p for p in tmp_path.iterdir() if p.is_file()]
    mb = sum(p.stat().st_size for p in files) / 1e6
    assert f"This report is {mb:.1f} MB in {len(files)} files." in page


def test_headline_counts_what_happened(wall_runs: tuple[RunResult, RunResult]) -> None:
    """Two sentences from the runs: counts, names, and each failure with its reason."""
    on, off = wall_runs
    text = headline([on, off])
    assert text.startswith(
        "2 runs in MuJoCo: 1 scenario (push-wall) on 1 robot (spot-arm), 1 with the limiter on "
        "and 1 with it off. With the limiter on, "
    )
    for r, which in ((on, "the limiter on"), (off, "it off")):
        if r.metrics.failed:
            worst = failure_words(r, worst_only=True)
            assert f"with {which}, 1 of 1 failed (push-wall on spot-arm {worst})" in text.lower()
        else:
            assert f"with {which}, the run held" in text.lower()
    assert text.count(". ") == 1 and text.endswith(".")
    tipped = dataclasses.replace(off.metrics, failed=True, failure=("tip", "slip"))
    text = headline([on, dataclasses.replace(off, metrics=tipped)])
    assert "; with it off, 1 of 1 failed (push-wall on spot-arm tipped over)." in text
    assert headline([on], [off]).endswith(
        f"{int(not off.metrics.failed)} of 1 fault-injection runs held."
    )


def test_table_rounds_with_units_and_explains_every_column(
    wall_runs: tuple[RunResult, RunResult],
) -> None:
    """Units in the headers, rounded cells, the reason in words, a glossary line per column."""
    on, _ = wall_runs
    table = runs_table([on])
    m = on.metrics
    assert f"<td class='n'>{m.max_tilt_deg:.1f}</td>" in table
    assert f"<td class='n'>{100 * m.max_foot_slip_m:.1f}</td>" in table
    assert f"<td class='n'>{m.peak_ee_force_N:.0f}</td>" in table
    assert f"<td>{failure_words(on)}</td>" in table
    for c in COLUMNS:
        assert f"<th>{c.heading}</th>" in table and f"<dt>{c.heading}</dt>" in table
    assert "[" in COLUMNS[0].heading and "sim.json" in table


def test_a_run_that_never_touched_says_no_contact(wall_runs: tuple[RunResult, RunResult]) -> None:
    """A contact task that never reached its contact is "no contact" in the line and the table."""
    on, _ = wall_runs
    untouched = dataclasses.replace(
        on, metrics=dataclasses.replace(on.metrics, contact_reached=False, verdict="no contact")
    )
    line = run_summary(untouched)
    assert "NO CONTACT" in line and "held" not in line and "force 0 N" not in line
    assert failure_words(untouched).startswith("no contact")
    assert "<tr class='bad'>" in runs_table([untouched])
    assert "never reached their contact (push-wall on spot-arm)" in headline([untouched])
    assert on.metrics.verdict == "held" and on.metrics.contact_reached  # the fixture touched
