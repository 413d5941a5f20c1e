"""The fault-injection part of the simulation report: one line of why per run, table, plots.

Fault-injection runs are scenarios with ``faults`` (:mod:`steadyarm.sim.faults`). Each is
compared with the same task without a fault (:func:`nominal_run`): whether the base held, its
tilt, lift and slip, the force used, the faults the controller flagged and a one-line reason
(:func:`explain_fault_run`), drawn from the measurements.
"""

from __future__ import annotations

import html
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from steadyarm.report.figures import plt, save_figure
from steadyarm.report.html_page import header_cells, images
from steadyarm.sim.faults import (
    BaseUpdatesFault,
    Fault,
    FrictionFault,
    PayloadFault,
    ShoveFault,
    TorqueSensorFault,
)
from steadyarm.sim.metrics import MAX_SLIP
from steadyarm.sim.runner import RunResult

FAULT_COLUMNS = (
    "scenario",
    "fault",
    "base",
    "tilt [deg]",
    "lift [cm]",
    "slip [cm]",
    "force used [N]",
    "friction used [-]",
    "flagged by the controller (ticks)",
    "why",
)


def nominal_run(r: RunResult, results: Sequence[RunResult]) -> RunResult | None:
    """The run of the same task on the same robot, limiter on, without faults, or None.

    The shipped scenario named after the task kind is preferred (the fault scenarios copy its
    parameters).
    """
    s = r.scenario
    same = [
        x
        for x in results
        if not x.scenario.faults
        and x.scenario.limiter.enabled
        and x.scenario.task.kind == s.task.kind
        and x.scenario.robot.label == s.robot.label
    ]
    named = [x for x in same if x.scenario.name == s.task.kind]
    pick = named or same
    return pick[0] if pick else None


def explain_fault_run(r: RunResult, nominal: RunResult | None = None) -> str:
    """One line: did the base hold under the run's faults, and why (from the measurements).

    Args:
        r: A run with faults.
        nominal: The same task without faults (limiter on), for comparison; None if unknown.

    Returns:
        ``"held: ..."`` or ``"FAILED (...): ..."`` with a clause per fault.
    """
    clauses = []
    for fault in r.scenario.faults:
        for kind, explain in _CLAUSES:
            if isinstance(fault, kind):
                clauses.append(explain(fault, r, nominal))
                break
    if r.scenario.task.kind == "lift-payload":
        clauses.append(_hand_height(r, nominal))
    head = "held" if not r.metrics.failed else f"FAILED ({_failure_text(r)})"
    return head + ": " + "; ".join(clauses) if clauses else head


def _friction_clause(f: FrictionFault, r: RunResult, nominal: RunResult | None) -> str:
    """A floor more slippery than assumed: did the task need more friction than it had?"""
    m = r.metrics
    tf, assumed = f.true_friction, r.scenario.friction
    need = nominal.metrics.max_friction_used if nominal is not None else math.nan
    need_txt = f"; the nominal run's feet use up to {need:.2f}" if math.isfinite(need) else ""
    slip = f"slip {100 * m.max_foot_slip_m:.1f} cm"
    if tf >= assumed:
        return f"friction {tf:g} >= assumed {assumed:g}: the model is conservative"
    if "slip" in m.failure:
        return (
            f"friction {tf:g} < assumed {assumed:g}: the model allows forces the floor "
            f"cannot hold{need_txt}; {slip}"
        )
    if math.isfinite(need) and need <= tf:
        return (
            f"friction {tf:g} < assumed {assumed:g}, but this task's force needs only "
            f"{need:.2f} (the nominal run's feet); {slip}"
        )
    return (
        f"friction {tf:g} < assumed {assumed:g}{need_txt}: the feet slid, but "
        f"less than {100 * MAX_SLIP:g} cm; {slip}"
    )


def _base_updates_clause(f: BaseUpdatesFault, r: RunResult, nominal: RunResult | None) -> str:
    """Late or lost base updates: how many, and whether the stale-model mode took over."""
    stale = r.controller_faults.get("stale_model", 0)
    inj = r.injected
    lost = f"{inj.get('updates_dropped', 0)} of {inj.get('updates_sent', 0)} updates lost"
    age = 1e3 * float(inj.get("max_update_age_s", 0.0))
    if age > 0:
        lost += f", the rest {age:.0f} ms old"
    if stale:
        return f"{lost}: {stale} ticks in the stale-model mode" + _while_flagged(r, nominal)
    used = f"{r.metrics.limit_fraction_used:.2f} of the limit used"
    if nominal is not None:
        used += f" (nominal {nominal.metrics.limit_fraction_used:.2f})"
    return (
        f"{lost}, never stale: the arm limiter refreshes the last model at the "
        f"current pose every tick; {used}"
    )


def _torque_sensor_clause(f: TorqueSensorFault, r: RunResult, nominal: RunResult | None) -> str:
    """Sensor noise or bias: how much of the contact the observer still saw."""
    m = r.metrics
    seen = _contact_seen(r)
    seen_nom = _contact_seen(nominal) if nominal is not None else math.nan
    txt = f"contact seen on {100 * seen:.0f} % of the contact ticks"
    if math.isfinite(seen_nom):
        txt += f" (nominal {100 * seen_nom:.0f} %)"
    txt += f", {m.false_contact_detections} false detections"
    nm = nominal.metrics if nominal is not None else None
    if nm is not None and m.limit_fraction_used > nm.limit_fraction_used + 0.03:
        return txt + (
            ": with the contact hidden the free-motion path let "
            f"{m.limit_fraction_used:.2f} of the limit through (nominal "
            f"{nm.limit_fraction_used:.2f})"
        )
    return txt + "; " + _force_text(r, nominal)


def _payload_clause(f: PayloadFault, r: RunResult, nominal: RunResult | None) -> str:
    """An unknown payload: the controller sees it only as an end-effector load."""
    m = r.metrics
    weight = f.mass * 9.81
    return (
        f"the unknown {f.mass:g} kg ({weight:.0f} N) reaches the controller only as an "
        "external torque, which its model takes as an end-effector load; "
        f"{_force_text(r, nominal)} along its mean direction, {m.limit_fraction_used:.2f} of "
        f"that direction's {m.quasi_static_limit_N:.0f} N limit"
        + (", bound by the arm's actuators" if r.limit_bound_by() == "actuators" else "")
    )


def _shove_clause(f: ShoveFault, r: RunResult, nominal: RunResult | None) -> str:
    """A push on the base: how far it moved the base, against the nominal run."""
    m = r.metrics
    impulse = float(np.linalg.norm(f.force)) * f.duration
    base = f"a {impulse:.0f} N s shove at {f.start:g} s; slip {100 * m.max_foot_slip_m:.1f} cm"
    if nominal is not None:
        base += f" (nominal {100 * nominal.metrics.max_foot_slip_m:.1f} cm)"
    return base + f", tilt {m.max_tilt_deg:.1f} deg; " + _force_text(r, nominal)


_CLAUSES: tuple[tuple[type[Fault], Callable[[Any, RunResult, RunResult | None], str]], ...] = (
    (FrictionFault, _friction_clause),
    (BaseUpdatesFault, _base_updates_clause),
    (TorqueSensorFault, _torque_sensor_clause),
    (PayloadFault, _payload_clause),
    (ShoveFault, _shove_clause),
)
"""The clause of each fault kind, tried in this order."""


def _force_text(r: RunResult, nominal: RunResult | None) -> str:
    """The sustained end-effector force [N], and the nominal run's."""
    txt = f"force {r.metrics.sustained_ee_force_N:.0f} N"
    if nominal is not None:
        txt += f" (nominal {nominal.metrics.sustained_ee_force_N:.0f} N)"
    return txt


def _hand_height(r: RunResult, nominal: RunResult | None) -> str:
    """How far the hand rose while lifting [cm], and whether the arm could hold the load."""
    rise = _rise(r)
    txt = f"hand height {100 * rise:+.1f} cm"
    if nominal is not None:
        txt += f" (nominal {100 * _rise(nominal):+.1f} cm)"
    if rise < -0.05:
        txt = "the arm cannot hold the load within its limits and sinks: " + txt
    return txt


def _contact_seen(r: RunResult) -> float:
    """Share of the task's true-contact ticks on which the controller reported contact [-]."""
    keep = r.trace.t >= 0
    true = r.trace.true_contact[keep]
    if not true.any():
        return math.nan
    return float(r.trace.detected_contact[keep][true].mean())


def _rise(r: RunResult) -> float:
    """How far the end effector rose over the task [m] (negative: it sank)."""
    z = r.trace.ee_xyz[r.trace.t >= 0, 2]
    return float(z[-1] - z[0]) if z.size else math.nan


def _while_flagged(r: RunResult, nominal: RunResult | None) -> str:
    """Mean force along the run's direction on the ticks the controller flagged, vs nominal."""
    flagged = r.trace.flagged
    if flagged is None or not flagged.any():
        return ""
    d = np.asarray(r.metrics.ee_force_direction)
    mean = float(np.mean(r.trace.ee_force[flagged] @ d))
    txt = f"mean force while flagged {mean:.0f} N"
    if nominal is None or nominal.trace.t.shape != r.trace.t.shape:
        return ", which limits harder: " + txt
    nom = float(np.mean(nominal.trace.ee_force[flagged] @ d))
    txt += f" (nominal {nom:.0f} N at those times)"
    if mean < 0.9 * nom:
        return ", which limits harder: " + txt
    return "; its tighter limit did not bind: " + txt


def _flags(r: RunResult) -> str:
    """Faults the controller flagged, by reason (arm ticks, then base ticks)."""
    parts = [f"{k} {v}" for k, v in sorted(r.controller_faults.items())]
    parts += [f"base {k} {v}" for k, v in sorted(r.base_faults.items())]
    return ", ".join(parts) or "none"


def _failure_text(r: RunResult) -> str:
    """Why the run failed, with the measured values."""
    m = r.metrics
    parts = []
    if "unstable" in m.failure:
        parts.append("the simulation went unstable")
    if "tip" in m.failure:
        parts.append(f"tilt {m.max_tilt_deg:.0f} deg")
    if "slip" in m.failure:
        parts.append(f"slip {100 * m.max_foot_slip_m:.1f} cm")
    if "lift" in m.failure:
        parts.append(f"lift {100 * m.max_foot_lift_m:.1f} cm")
    return ", ".join(parts)


def _describe_faults(r: RunResult) -> str:
    return "; ".join(f.describe() for f in r.scenario.faults)


def fault_summary(fault_runs: Sequence[RunResult], results: Sequence[RunResult]) -> str:
    """A heading and one line per fault run: why it held or failed, next to its nominal run."""
    return "fault injection:\n" + "\n".join(
        f"  {r.scenario.name}: {explain_fault_run(r, nominal_run(r, results))}" for r in fault_runs
    )


def fault_runs_json(
    fault_results: Sequence[RunResult], results: Sequence[RunResult]
) -> list[dict[str, Any]]:
    """Each fault run's JSON (schema ``steadyarm.sim/1``) with ``held`` and ``why`` added."""
    return [
        dict(
            r.to_json(),
            held=not r.metrics.failed,
            why=explain_fault_run(r, nominal_run(r, results)),
        )
        for r in fault_results
    ]


def fault_rows(
    fault_results: Sequence[RunResult], results: Sequence[RunResult] = ()
) -> list[dict[str, str]]:
    """The fault-injection table as rows of text (keys: :data:`FAULT_COLUMNS`).

    Each task's nominal run (from ``results``) comes first, then its fault runs.
    """
    rows: list[dict[str, str]] = []
    shown: set[int] = set()
    for r in fault_results:
        nominal = nominal_run(r, results)
        if nominal is not None and id(nominal) not in shown:
            shown.add(id(nominal))
            rows.append(_fault_row(nominal, "none", "nominal run"))
        rows.append(_fault_row(r, _describe_faults(r), explain_fault_run(r, nominal)))
    return rows


def _fault_row(r: RunResult, fault: str, why: str) -> dict[str, str]:
    m = r.metrics
    mu = m.max_friction_used
    values = (
        r.scenario.name,
        fault,
        "FAILED" if m.failed else "held",
        f"{m.max_tilt_deg:.1f}",
        f"{100 * m.max_foot_lift_m:.2f}",
        f"{100 * m.max_foot_slip_m:.1f}",
        f"{m.sustained_ee_force_N:.0f} of {m.quasi_static_limit_N:.0f} "
        f"({m.limit_fraction_used:.2f}), peak {m.peak_ee_force_N:.0f}",
        f"{mu:.2f}" if math.isfinite(mu) else "-",
        _flags(r),
        why,
    )
    return dict(zip(FAULT_COLUMNS, values, strict=True))


def plot_fault_runs(runs: Sequence[RunResult], nominal: RunResult | None, path: Path) -> Path:
    """Tilt, largest foot slip and end-effector force of one task's fault runs and its nominal."""
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.4))
    series = ([("nominal", nominal)] if nominal is not None else []) + [
        (_describe_faults(r), r) for r in runs
    ]
    d = np.asarray((nominal or runs[0]).metrics.ee_force_direction)
    for label, r in series:
        style: dict[str, Any] = {"color": "k", "lw": 2} if r is nominal else {"lw": 1}
        axes[0].plot(r.trace.t, r.trace.tilt_deg, label=label, **style)
        axes[1].plot(r.trace.t, 100 * r.trace.foot_slip.max(axis=1), **style)
        axes[2].plot(r.trace.t, r.trace.ee_force @ d, **style)
    axes[1].axhline(100 * MAX_SLIP, ls=":", color="gray")
    axes[0].set_ylabel("body tilt [deg]")
    axes[1].set_ylabel("largest foot slip [cm]")
    axes[2].set_ylabel(f"force along ({d[0]:.1f}, {d[1]:.1f}, {d[2]:.1f}) [N]")
    for ax in axes:
        ax.set_xlabel("time since the task started [s]")
    axes[0].legend(fontsize=6)
    fig.suptitle(f"{(nominal or runs[0]).scenario.task.kind}: fault injection (limiter on)")
    return save_figure(fig, path)


FAULT_INTRO = (
    "Limiter on, every run. Each fault is "
    "a scenario option (<code>faults:</code> in "
    "<code>steadyarm/sim/scenarios/faults/*.yaml</code>): torque sensor noise and bias "
    "on the torques the observer is told were measured; base-"
    "stabilizer updates delayed (computed from the state at their own time, stamped with "
    "it, handed over later) or dropped; a floor friction below the one the model assumes; "
    "a payload the controller does not know; a shove on the base. Sensor and update faults "
    "start with the task, a shove at its own time. "
    "{held} of {runs} fault runs held the base. Friction used is the largest "
    "ratio of the feet's summed friction force to their summed normal force. Force used is "
    "the mean force along its direction over the last 0.5 s, of the quasi-static limit "
    "along it (the share in brackets), and the peak force. The flags are the controller's "
    "own diagnostics (arm-tick fault counts by reason): it can flag only what it sees (stale "
    "updates); a wrong friction, an unknown payload, a biased sensor or a shove raise no flag."
)


def fault_section(
    fault_results: Sequence[RunResult], results: Sequence[RunResult], folder: Path
) -> str:
    """HTML of the fault-injection section: the table and a plot per task (PNGs into folder)."""
    body = []
    for row in fault_rows(fault_results, results):
        cls = "bad" if row["base"] == "FAILED" else ("" if row["fault"] == "none" else "good")
        cells = "".join(f"<td>{html.escape(row[c])}</td>" for c in FAULT_COLUMNS)
        body.append(f"<tr class='{cls}'>{cells}</tr>")
    held = sum(not r.metrics.failed for r in fault_results)
    plots = []
    for kind in dict.fromkeys(r.scenario.task.kind for r in fault_results):
        runs = [r for r in fault_results if r.scenario.task.kind == kind]
        robot = runs[0].scenario.robot.label
        png = folder / f"faults_{kind}_{robot}.png"
        plots.append(plot_fault_runs(runs, nominal_run(runs[0], results), png))
    intro = FAULT_INTRO.format(held=held, runs=len(fault_results))
    return (
        f"<h2 id='fault-injection'>Fault injection</h2><p>{intro}</p>"
        f"<table><tr>{header_cells(FAULT_COLUMNS)}</tr>"
        + "".join(body)
        + "</table>"
        + images(plots)
    )
