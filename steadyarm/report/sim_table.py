"""The simulation report's table of runs: rounded numbers, units in the headers, a glossary.

The table shows each metric rounded to what a reader compares (the JSON keeps full precision);
a failed run says why in words; :func:`glossary` explains every column.
"""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from steadyarm.report.html_page import header_cells
from steadyarm.sim.metrics import HOLD_WINDOW, MAX_LIFT, MAX_SLIP, TIP_TILT_DEG
from steadyarm.sim.runner import RunResult

FAILURE_WORDS = {
    "tip": "tipped over",
    "slip": "a foot slipped",
    "lift": "a foot lifted",
    "unstable": "the simulation went unstable",
}
"""Each failure reason of :class:`~steadyarm.sim.metrics.RunMetrics` in words."""
NO_CONTACT_WORDS = "no contact: the hand never reached its object"
"""A contact task whose end effector never touched what it was meant to (verdict ``no contact``)."""

THRESHOLDS = {
    "tip": f"tilt over {TIP_TILT_DEG:g} deg",
    "slip": f"a foot moved over {100 * MAX_SLIP:g} cm",
    "lift": f"a gap over {100 * MAX_LIFT:g} cm under a foot",
}
"""When each failure counts."""


def failure_words(r: RunResult, worst_only: bool = False) -> str:
    """``held``, ``no contact ...``, or what went wrong (``worst_only``: the most severe reason)."""
    if r.metrics.verdict == "no contact":
        return "no contact" if worst_only else NO_CONTACT_WORDS
    if not r.metrics.failed:
        return "held"
    reasons = r.metrics.failure[:1] if worst_only else r.metrics.failure
    return ", ".join(FAILURE_WORDS.get(f, f) for f in reasons)


@dataclass(frozen=True)
class Column:
    """A metric column of the table.

    Attributes:
        key: Key in the metrics JSON.
        heading: Column heading, with its unit.
        scale: Factor from the JSON's unit to the heading's.
        digits: Decimals shown.
        meaning: What the metric is (the glossary's line).
    """

    key: str
    heading: str
    scale: float
    digits: int
    meaning: str


COLUMNS = (
    Column("max_tilt_deg", "max tilt [deg]", 1.0, 1, "largest tilt of the body from level"),
    Column(
        "max_foot_lift_m",
        "max lift [cm]",
        100.0,
        1,
        "largest gap under a foot (0 while every foot touches the ground)",
    ),
    Column("max_foot_slip_m", "max slip [cm]", 100.0, 1, "largest slide of a foot on the ground"),
    Column(
        "min_foot_normal_force_N",
        "min foot load [N]",
        1.0,
        0,
        "smallest normal force on a configured foot, counting the configured contacts only "
        "(0: a foot carries nothing)",
    ),
    Column("peak_ee_force_N", "peak force [N]", 1.0, 0, "largest force of the hand on the world"),
    Column(
        "sustained_ee_force_N",
        "held force [N]",
        1.0,
        0,
        f"mean force of the hand along its direction over the last {HOLD_WINDOW:g} s",
    ),
    Column(
        "quasi_static_limit_N",
        "limit [N]",
        1.0,
        0,
        "largest force the torque-limit model allows along that direction at the start pose",
    ),
    Column("limit_fraction_used", "held / limit [%]", 100.0, 0, "held force over the limit"),
    Column(
        "contact_detection_delay_ms",
        "detection delay [ms]",
        1.0,
        0,
        "time from the first real contact to the observer's first detection",
    ),
    Column(
        "false_contact_detections",
        "false detections",
        1.0,
        0,
        "detections without a real contact shortly before",
    ),
    Column(
        "ticks_adjusted", "ticks limited", 1.0, 0, "arm ticks (1 ms) on which the request was cut"
    ),
    Column(
        "model_violations",
        "ticks outside model",
        1.0,
        0,
        "ticks on which the torque sent lay outside the model (0 expected with the limiter on)",
    ),
    Column(
        "undetected_contact_violations",
        "outside model, contact undetected",
        1.0,
        0,
        "of those, ticks in a real contact the observer had not yet detected",
    ),
    Column(
        "real_time_factor", "real-time factor", 1.0, 2, "simulated seconds per wall-clock second"
    ),
)
"""The table's metric columns, in order."""


def _cell(v: Any, c: Column) -> str:
    """A metric rounded for the table: ``-`` for none or non-finite."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{c.scale * v:.{c.digits}f}"


def runs_table(results: Sequence[RunResult]) -> str:
    """Every run, a row each: red when it failed (and why), green when it held."""
    rows = []
    for r in results:
        m = r.metrics.to_json()
        cells = "".join(f"<td class='n'>{_cell(m[c.key], c)}</td>" for c in COLUMNS)
        rows.append(
            f"<tr class='{'good' if r.metrics.verdict == 'held' else 'bad'}'>"
            f"<td>{html.escape(r.scenario.name)}</td><td>{html.escape(r.scenario.robot.label)}"
            f"</td><td>{'on' if r.scenario.limiter.enabled else 'off'}</td>"
            f"<td>{html.escape(failure_words(r))}</td>"
            f"<td>{html.escape(r.limit_bound_by() or '-')}</td>{cells}</tr>"
        )
    return (
        "<h2 id='runs'>Every run</h2><table><tr><th>scenario</th><th>robot</th><th>limiter</th>"
        "<th>result</th><th>limit bound by</th>"
        + header_cells([c.heading for c in COLUMNS])
        + "</tr>"
        + "".join(rows)
        + "</table>"
        + glossary()
    )


GLOSSARY_HEAD: tuple[tuple[str, str], ...] = (
    (
        "result",
        "held, or why the run failed: "
        + "; ".join(f"{FAILURE_WORDS[k]} ({v})" for k, v in THRESHOLDS.items())
        + f"; {NO_CONTACT_WORDS} (a task meant to touch an object never pushed on it with more "
        "than 2 N; free-motion tasks are not judged on contact)",
    ),
    (
        "limit bound by",
        "what sets the limit: the base (it would tip or slide) or the arm's actuators",
    ),
)


def glossary(columns: Sequence[Column] = COLUMNS) -> str:
    """A definition list of the table's columns (rounded here; ``sim.json`` has every digit)."""
    items: list[tuple[str, str]] = [*GLOSSARY_HEAD, *((c.heading, c.meaning) for c in columns)]
    terms = "".join(f"<dt>{html.escape(t)}</dt><dd>{html.escape(d)}</dd>" for t, d in items)
    return (
        "<h3>What the columns mean</h3><dl class='glossary'>"
        f"{terms}</dl><p>The table is rounded; <a href='sim.json'>sim.json</a> keeps every "
        "value at full precision.</p>"
    )
