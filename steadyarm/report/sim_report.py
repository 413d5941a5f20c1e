"""HTML report of simulation runs: the answer first, clips from MuJoCo, plots, the metrics.

The page opens with two sentences and one figure (:mod:`steadyarm.report.sim_summary`), then,
per scenario and robot, the run with the limiter on beside the run with it off (either may be
missing): a clip (:mod:`steadyarm.report.clips`) and the plots of
:mod:`steadyarm.report.sim_plots`. Fault-injection runs get their own section
(:mod:`steadyarm.report.fault_report`); every run's numbers close the page
(:mod:`steadyarm.report.sim_table`). ``sim.json`` holds ``{"runs": [...]}`` (schema
``steadyarm.sim/1`` each, full precision) and, with fault runs, ``fault_runs`` (each with
``held`` and ``why``).
"""

from __future__ import annotations

import dataclasses
import html
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from steadyarm.report.clips import Clip, write_clip
from steadyarm.report.fault_report import fault_runs_json, fault_section
from steadyarm.report.free_motion_section import free_motion_section
from steadyarm.report.html_page import TABLE_STYLE, images, write_page
from steadyarm.report.sim_plots import (
    plot_feet,
    plot_force,
    plot_limit_scale,
    plot_residual,
    plot_support,
    plot_tilt,
    plot_torque_slice,
    plot_torques,
    run_label,
)
from steadyarm.report.sim_summary import headline, plot_summary
from steadyarm.report.sim_table import failure_words, runs_table
from steadyarm.sim.free_motion_sweep import FreeMotionRun
from steadyarm.sim.metrics import CONTACT_FORCE
from steadyarm.sim.runner import RunResult


def write_sim_report(
    results: Sequence[RunResult],
    folder: str | Path,
    *,
    title: str = "steadyarm: simulation",
    intro: str = "",
    pictures: bool = True,
    fault_results: Sequence[RunResult] = (),
    free_motion_runs: Sequence[FreeMotionRun] = (),
) -> Path:
    """Write ``index.html``, ``sim.json``, the PNGs and the WebP clips of ``results`` to ``folder``.

    Args:
        results: Finished runs (pairs with the limiter on and off are shown together).
        folder: Output folder (created).
        title: Page title.
        intro: HTML paragraph(s) placed after the opening sentences and summary figure.
        pictures: Render clips with MuJoCo (why they are missing is said in the page).
        fault_results: Fault-injection runs, shown in their own section with the table (their
            nominal runs are looked up in ``results``; no clips are rendered for them).
        free_motion_runs: Swing and bump sweep runs (:mod:`steadyarm.sim.free_motion_sweep`),
            shown in their own section and written to ``sim.json`` as ``free_motion_runs``.

    Returns:
        The path of ``index.html``.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    data: dict[str, Any] = {"runs": [r.to_json() for r in results]}
    if fault_results:
        data["fault_runs"] = fault_runs_json(fault_results, results)
    if free_motion_runs:
        data["free_motion_runs"] = [r.to_json() for r in free_motion_runs]
    (folder / "sim.json").write_text(json.dumps(data, indent=1))
    sections, render_errors, clips_wall = [], set(), 0.0
    for on, off in _pairs(results):
        section, clip = _scenario_section(on, off, folder, pictures)
        sections.append(section)
        if clip is not None:
            render_errors |= {clip.error} if clip.error else set()
            clips_wall += clip.wall_s
    if fault_results:
        sections.append(fault_section(fault_results, results, folder))
    if free_motion_runs:
        sections.append(free_motion_section(free_motion_runs, folder))
    if results:
        sections.append(runs_table(results))
    top = _opening(results, fault_results, folder) + (
        _missing_pictures(render_errors) if pictures and render_errors else ""
    )
    body = f"<h1>{html.escape(title)}</h1>{top}{intro}" + "".join(sections)
    index = folder / "index.html"
    for _ in range(2):  # the second pass states the size the first one wrote
        size = _size_note(folder, clips_wall if pictures and not render_errors else None)
        write_page(index, title, body.replace(SIZE_MARK, size), REPORT_STYLE)
    return index


SIZE_MARK = "<!--size-->"
REPORT_STYLE = (
    TABLE_STYLE + "td.n{text-align:right}.answer{font-size:17px;line-height:1.4}"
    "img.summary{display:block;max-width:100%}dt{font-weight:bold}dd{margin:0 0 4px 20px}"
)


def _opening(results: Sequence[RunResult], fault_results: Sequence[RunResult], folder: Path) -> str:
    """The answer first: two sentences from the runs, then the summary figure."""
    if not results:
        return "<p class='answer'>No runs.</p>"
    figure = plot_summary(results, folder / "summary.png")
    return (
        f"<p class='answer' id='answer'>{html.escape(headline(results, fault_results))}</p>"
        f"<img class='summary' id='summary' src='{figure.name}' alt='held or failed and the "
        "peak force against the limit, per scenario and robot, limiter on and off'>"
        f"<p>{SIZE_MARK} Below: per scenario a clip of both runs, the plots, then "
        "<a href='#runs'>every run's numbers</a>.</p>"
    )


def folder_size(folder: Path) -> tuple[float, int]:
    """The size of the files in ``folder`` and its subfolders [MB], and how many there are."""
    files = [p for p in folder.rglob("*") if p.is_file()]
    return sum(p.stat().st_size for p in files) / 1e6, len(files)


def _size_note(folder: Path, clips_wall: float | None) -> str:
    """This folder's size [MB] and, when there are clips, the time they took [s]."""
    mb, n = folder_size(folder)
    clips = f"; rendering and encoding its clips took {clips_wall:.0f} s" if clips_wall else ""
    return f"This report is {mb:.1f} MB in {n} files{clips}."


def run_summary(r: RunResult) -> str:
    """One line: held, failed or no contact, tilt, lift, slip, force against the limit, cost.

    A contact task whose end effector never touched its object is ``NO CONTACT`` (its force is
    not reported as a held 0 N).
    """
    m = r.metrics
    if m.failed:
        state = "FAILED (" + ", ".join(m.failure) + ")"
    elif m.verdict == "no contact":
        state = "NO CONTACT (the end effector never reached its contact)"
    else:
        state = "held"
    force = (
        f"limit {m.quasi_static_limit_N:.0f} N"
        if m.contact_reached is False
        else f"force {m.sustained_ee_force_N:.0f} N of {m.quasi_static_limit_N:.0f} N "
        f"({m.limit_fraction_used:.2f})"
    )
    return (
        f"{r.scenario.name} [{r.scenario.robot.label}, limiter "
        f"{'on' if r.scenario.limiter.enabled else 'off'}]: {state}; tilt "
        f"{m.max_tilt_deg:.1f} deg, lift {100 * m.max_foot_lift_m:.1f} cm, slip "
        f"{100 * m.max_foot_slip_m:.1f} cm, {force}; "
        f"real-time factor {m.real_time_factor:.2f}"
    )


def _pairs(results: Sequence[RunResult]) -> list[tuple[RunResult | None, RunResult | None]]:
    """(limiter on, limiter off) per scenario and robot, in first-seen order."""
    table: dict[tuple[str, str], dict[bool, RunResult]] = {}
    for r in results:
        table.setdefault((r.scenario.name, r.scenario.robot.label), {})[
            r.scenario.limiter.enabled
        ] = r
    return [(runs.get(True), runs.get(False)) for runs in table.values()]


def _scenario_section(
    on: RunResult | None, off: RunResult | None, folder: Path, pictures: bool
) -> tuple[str, Clip | None]:
    """One scenario on one robot: its HTML, and its clip (None without pictures)."""
    runs = [r for r in (on, off) if r is not None]
    first = runs[0]
    stem = f"{first.scenario.name}_{first.scenario.robot.label}".replace("/", "_")
    plots = _scenario_plots(on, off, folder, stem)
    clip, c = "", None
    if pictures:
        c = write_clip(runs, folder, f"{stem}_clip")
        if c.poster is not None:
            alt = html.escape(", ".join(f"{run_label(r)}: {failure_words(r)}" for r in runs))
            source = f"<source srcset='{c.webp.name}' type='image/webp'>" if c.webp else ""
            clip = f"<picture>{source}<img src='{c.poster.name}' alt='{alt}'></picture>"
    notes = "".join(f"<li>{run_label(r)}: {html.escape(n)}</li>" for r in runs for n in r.notes)
    outcome = "; ".join(f"{run_label(r)}: {failure_words(r)}" for r in runs)
    text = (
        f"<h2>{html.escape(first.scenario.name)} on {html.escape(first.scenario.robot.label)}"
        f"</h2><p><b>{html.escape(outcome)}.</b> {html.escape(_describe(first))}</p>"
        + (f"<ul>{notes}</ul>" if notes else "")
        + clip
        + images(plots)
    )
    return text, c


def _scenario_plots(
    on: RunResult | None, off: RunResult | None, folder: Path, stem: str
) -> list[Path]:
    """The plots of both runs, then of one (limiter on where there is one)."""
    runs = [r for r in (on, off) if r is not None]
    plots = [
        plot_tilt(runs, folder / f"{stem}_tilt.png"),
        plot_feet(runs, folder / f"{stem}_feet.png"),
        plot_force(runs, folder / f"{stem}_force.png"),
        plot_support(runs, folder / f"{stem}_support.png"),
        plot_torques(runs[0], folder / f"{stem}_torques.png"),
    ]
    if on is not None:
        scale = plot_limit_scale(on, folder / f"{stem}_scale.png")
        if scale is not None:
            plots.append(scale)
        plots.append(plot_residual(on, folder / f"{stem}_residual.png"))
        s = plot_torque_slice(on, folder / f"{stem}_slice.png")
        if s is not None:
            plots.append(s)
    return plots


def _missing_pictures(errors: set[str]) -> str:
    return (
        "<p><b>Pictures are missing:</b> "
        + "; ".join(html.escape(e) for e in sorted(errors))
        + ". Install Debian's <code>libosmesa6</code> and run with "
        "<code>MUJOCO_GL=osmesa</code> (or use EGL).</p>"
    )


def _fmt(v: Any) -> str:
    """A scenario parameter as text: 3 significant digits for floats."""
    if isinstance(v, float):
        return f"{v:.3g}"
    if isinstance(v, list | tuple):
        return ", ".join(_fmt(x) for x in v) or "-"
    return html.escape(str(v))


def _describe(r: RunResult) -> str:
    """The scenario in a sentence: task, stance, limiter settings, durations."""
    s = r.scenario
    params = ", ".join(f"{k} = {_fmt(v)}" for k, v in s.task.params.items())
    return (
        f"Task {s.task.kind} ({params}); friction {s.friction:g}, every foot keeps "
        f"{s.min_normal_force:g} N in the model; the limiter may use {s.limiter.limit_fraction:g}"
        f" of the limit ({s.limiter.projection} projection, {s.limiter.observer} observer); "
        f"{s.duration:g} s with {s.settle_time:g} s of settling first."
    )


def demo_intro(
    results: Sequence[RunResult],
    wall: float,
    fault_runs: Sequence[RunResult] = (),
    fault_wall: float = 0.0,
    fault_robot: str = "spot-arm",
) -> str:
    """The demo's opening paragraphs: the setup, and per robot what held and what failed.

    Args:
        results: The demo's runs, limiter on and off.
        wall: Their wall-clock time [s].
        fault_runs: The fault-injection runs, if any.
        fault_wall: Their wall-clock time [s].
        fault_robot: The robot the fault runs used.
    """
    lines = "".join(_robot_line(results, robot) for robot in _robots(results))
    faults = (
        f"; then {len(fault_runs)} fault-injection runs on {fault_robot}, "
        f"{sum(not r.metrics.failed for r in fault_runs)} of them held, in {fault_wall:.0f} s "
        "(<a href='#fault-injection'>table</a>)"
        if fault_runs
        else ""
    )
    return f"{_setup(results)}<ul>{lines}</ul><p>Total wall time {wall:.0f} s{faults}.</p>"


def _setup(results: Sequence[RunResult]) -> str:
    """The loop rates and stance gains the runs used, and how the pairs differ."""
    rates = sorted({dataclasses.astuple(r.scenario.rates) for r in results})
    rate_text = " or ".join(
        f"{p:g} Hz physics, {a:g} Hz arm limiter, {b:g} Hz base stabilizer" for p, a, b in rates
    )
    gains = sorted(
        {(r.scenario.stance_gains.leg_kp, r.scenario.stance_gains.leg_kv) for r in results}
    )
    gain_text = " or ".join(f"kp {kp:g} N m/rad, kv {kv:g} N m s/rad" for kp, kv in gains)
    return (
        f"<p>Built-in robots in MuJoCo ({rate_text}; stance legs held at {gain_text}). "
        "Each scenario ran with the limiter (green) "
        "and with the requested torques sent as they are, clipped only to the arm's torque "
        "limits (red). A Cartesian impedance drives the arm through each task.</p>"
    )


def _robots(results: Sequence[RunResult]) -> list[str]:
    return list(dict.fromkeys(r.scenario.robot.label for r in results))


def _robot_line(results: Sequence[RunResult], robot: str) -> str:
    """One robot's line of the intro: runs held, runs failed, where its actuators bind."""
    mine = [r for r in results if r.scenario.robot.label == robot]
    on = [r for r in mine if r.scenario.limiter.enabled]
    off = [r for r in mine if not r.scenario.limiter.enabled]
    held = sum(not r.metrics.failed for r in on)
    failed_off = [r.scenario.name for r in off if r.metrics.failed]
    weak = sorted(
        {
            r.scenario.name
            for r in on
            if r.limit_bound_by() == "actuators" and r.metrics.peak_ee_force_N > CONTACT_FORCE
        }
    )
    actuators = (
        f"Actuators, not the base, bind the limit in: {', '.join(weak)} (the arm is "
        "too weak to upset the base that way)."
        if weak
        else ""
    )
    return (
        f"<li><b>{robot}</b>: limiter on, {held} of {len(on)} runs held; limiter off, "
        f"{len(failed_off)} of {len(off)} failed ({', '.join(failed_off) or 'none'}). "
        f"{actuators}</li>"
    )
