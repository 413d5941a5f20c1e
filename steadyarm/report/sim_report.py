"""HTML report of simulation runs: plots (PNG), pictures from MuJoCo and the metrics (JSON).

For every scenario the report pairs the run with the limiter on and the run with it off (either
may be missing) and shows: body tilt, the end-effector force against its quasi-static limit,
requested and sent torques per joint, the filtered residual with the contact threshold
(FIG. 3B), the support polygon with the centre-of-gravity track, a 2-D slice of the torque model
with the coarse and fine steps (FIG. 3C), and pictures of the robot.

Fault-injection runs (scenarios with ``faults``, :mod:`steadyarm.sim.faults`) get their own
section: a table with, for each run, whether the base held, its tilt, lift and slip, the force
used, the faults the controller flagged and a one-line reason (:func:`explain_fault_run`),
next to the same task without a fault; and one plot per task comparing the runs.
"""

from __future__ import annotations

import html
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from steadyarm.report.model_plot import slice_outline
from steadyarm.report.render import render_frames
from steadyarm.sim.faults import (
    BaseUpdatesFault,
    FrictionFault,
    PayloadFault,
    TorqueSensorFault,
)
from steadyarm.sim.metrics import MAX_LIFT, MAX_SLIP, TIP_TILT_DEG
from steadyarm.sim.runner import RunResult

DEFAULT_CONTACT_THRESHOLD = 8.0
"""Contact level drawn on the residual plot when the run does not give one [N m]."""


def _key(r: RunResult) -> tuple[str, str]:
    return (r.scenario.name, r.scenario.robot.label)


def _pairs(results: Sequence[RunResult]) -> list[tuple[RunResult | None, RunResult | None]]:
    """(limiter on, limiter off) per scenario and robot, in first-seen order."""
    order: list[tuple[str, str]] = []
    table: dict[tuple[str, str], dict[bool, RunResult]] = {}
    for r in results:
        k = _key(r)
        if k not in table:
            order.append(k)
            table[k] = {}
        table[k][r.scenario.limiter.enabled] = r
    return [(table[k].get(True), table[k].get(False)) for k in order]


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return "-" if not math.isfinite(v) else f"{v:.3g}"
    if isinstance(v, list | tuple):
        return ", ".join(_fmt(x) for x in v) or "-"
    return html.escape(str(v))


def _label(r: RunResult) -> str:
    return "limiter on" if r.scenario.limiter.enabled else "limiter off"


def _style(r: RunResult) -> dict[str, Any]:
    return {"color": "tab:green" if r.scenario.limiter.enabled else "tab:red"}


def plot_tilt(runs: Sequence[RunResult], path: Path) -> Path:
    """Body tilt against time, one line per run."""
    fig, ax = plt.subplots(figsize=(6, 3.2))
    for r in runs:
        ax.plot(r.trace.t, r.trace.tilt_deg, label=_label(r), **_style(r))
    ax.axhline(TIP_TILT_DEG, ls=":", color="k", label=f"tipped ({TIP_TILT_DEG:g} deg)")
    ax.set_xlabel("time since the task started [s]")
    ax.set_ylabel("body tilt [deg]")
    ax.set_title("body tilt")
    ax.legend(fontsize=7)
    return _save(fig, path)


def plot_feet(runs: Sequence[RunResult], path: Path) -> Path:
    """Largest foot lift and slip against time."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
    for r in runs:
        axes[0].plot(r.trace.t, 100 * r.trace.foot_gap.max(axis=1), label=_label(r), **_style(r))
        axes[1].plot(r.trace.t, 100 * r.trace.foot_slip.max(axis=1), label=_label(r), **_style(r))
    axes[0].axhline(100 * MAX_LIFT, ls=":", color="k", label="limit")
    axes[1].axhline(100 * MAX_SLIP, ls=":", color="k", label="limit")
    axes[0].set_ylabel("largest gap under a foot [cm]")
    axes[1].set_ylabel("largest foot slip [cm]")
    for ax in axes:
        ax.set_xlabel("time [s]")
        ax.legend(fontsize=7)
    return _save(fig, path)


def plot_force(runs: Sequence[RunResult], path: Path) -> Path:
    """End-effector force along its direction against the quasi-static limit."""
    fig, ax = plt.subplots(figsize=(6, 3.2))
    for r in runs:
        d = np.asarray(r.metrics.ee_force_direction)
        ax.plot(r.trace.t, r.trace.ee_force @ d, label=f"{_label(r)}: force along d", **_style(r))
        lim = r.metrics.quasi_static_limit_N
        if math.isfinite(lim):
            ax.axhline(lim, ls="--", lw=1, **_style(r), label=f"{_label(r)}: limit {lim:.0f} N")
        if r.scenario.limiter.enabled and math.isfinite(lim):
            frac = r.scenario.limiter.limit_fraction
            ax.axhline(frac * lim, ls=":", color="k", label=f"{frac:g} x limit (margin)")
    d0 = runs[0].metrics.ee_force_direction
    ax.set_title(
        f"end-effector force on the world along d = ({d0[0]:.2f}, {d0[1]:.2f}, {d0[2]:.2f})"
    )
    ax.set_xlabel("time [s]")
    ax.set_ylabel("[N]")
    ax.legend(fontsize=6)
    return _save(fig, path)


def plot_torques(r: RunResult, path: Path) -> Path:
    """Requested and sent torque per arm joint."""
    names = list(r.robot.arm_joints)
    n = len(names)
    cols = 3
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(11, 2.6 * rows), squeeze=False)
    lim = r.robot.torque_limits
    for k in range(rows * cols):
        ax = axes[k // cols][k % cols]
        if k >= n:
            ax.axis("off")
            continue
        ax.plot(r.trace.t, r.trace.tau_requested[:, k], lw=1, label="requested")
        ax.plot(r.trace.t, r.trace.tau_sent[:, k], lw=1, label="sent")
        ax.axhline(lim[k], ls=":", color="gray")
        ax.axhline(-lim[k], ls=":", color="gray")
        ax.set_title(names[k], fontsize=8)
        ax.set_ylabel("[N m]")
        if k == 0:
            ax.legend(fontsize=7)
    fig.suptitle(f"requested vs sent torques ({_label(r)})")
    return _save(fig, path)


def plot_residual(r: RunResult, path: Path) -> Path:
    """Filtered external torque per joint with the contact threshold (like FIG. 3B)."""
    fig, ax = plt.subplots(figsize=(6, 3.2))
    for k, name in enumerate(r.robot.arm_joints):
        ax.plot(r.trace.t, r.trace.residual[:, k], lw=1, label=name)
    thr = r.contact_threshold if r.contact_threshold is not None else None
    level = float(np.min(thr)) if thr is not None else DEFAULT_CONTACT_THRESHOLD
    ax.axhline(level, ls="--", color="k", label=f"contact level {level:g} N m")
    ax.axhline(-level, ls="--", color="k")
    true = r.trace.true_contact
    det = r.trace.detected_contact
    y0, y1 = ax.get_ylim()
    ax.fill_between(
        r.trace.t, y0, y1, where=true, color="tab:orange", alpha=0.15, label="true contact"
    )
    ax.fill_between(
        r.trace.t,
        y0,
        y0 + 0.08 * (y1 - y0),
        where=det,
        color="tab:blue",
        alpha=0.5,
        label="detected",
    )
    ax.set_xlabel("time [s]")
    ax.set_ylabel("filtered residual [N m]")
    ax.set_title("external torque observer (FIG. 3B)")
    ax.legend(fontsize=6, ncol=2)
    return _save(fig, path)


def plot_support(runs: Sequence[RunResult], path: Path) -> Path:
    """Support polygon at the start with the centre-of-gravity track of each run."""
    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    drawn = False
    for r in runs:
        if r.start_model is not None and not drawn:
            poly = r.start_model.base_set.support_polygon
            poly = np.vstack([poly, poly[:1]])
            ax.fill(poly[:, 0], poly[:, 1], alpha=0.2, label="support polygon (start)")
            drawn = True
        ax.plot(
            r.trace.com_xy[:, 0],
            r.trace.com_xy[:, 1],
            lw=1.5,
            label=f"CoG, {_label(r)}",
            **_style(r),
        )
        ax.plot(
            r.trace.ee_xyz[:, 0],
            r.trace.ee_xyz[:, 1],
            ls=":",
            lw=1,
            label=f"end effector, {_label(r)}",
            **_style(r),
        )
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("top view")
    ax.legend(fontsize=6)
    return _save(fig, path)


def plot_torque_slice(r: RunResult, path: Path) -> Path | None:
    """Slice of the torque model with requested, coarse and sent torques (like FIG. 3C).

    The slice is through g(q) at the start pose, in the two joints whose requests strayed
    farthest from g; the points are the adjusted ticks' torques projected onto that plane
    (their other components are not shown). The dashed outline is the set shrunk to the
    configured share of the limit about g (the set the limiter keeps to, exactly for the
    base rows when the actuator rows do not bind).
    """
    model = r.start_model
    adjusted = r.trace.adjusted
    if model is None or not adjusted.any():
        return None
    g = model.gravity_torques
    dev = np.abs(r.trace.tau_requested[adjusted] - g).max(axis=0)
    i, j = (int(x) for x in np.argsort(dev)[::-1][:2])
    fig, ax = plt.subplots(figsize=(5, 4.5))
    o = slice_outline(model.polytope, g, i, j)
    o = np.vstack([o, o[:1]])
    ax.plot(o[:, 0], o[:, 1], "-", color="k", label="torque model (quasi-static)")
    frac = r.scenario.limiter.limit_fraction
    o2 = slice_outline(model.limited(frac), g, i, j)  # base rows scaled about g, actuators not
    o2 = np.vstack([o2, o2[:1]])
    ax.plot(o2[:, 0], o2[:, 1], "--", color="gray", label=f"limited set ({frac:g} of the base)")
    idx = np.flatnonzero(adjusted)
    pick = idx[np.linspace(0, len(idx) - 1, min(12, len(idx))).astype(int)]
    req, crs, snt = (r.trace.tau_requested[pick], r.trace.tau_coarse[pick], r.trace.tau_sent[pick])
    ax.plot(req[:, i], req[:, j], "rx", label="requested")
    ax.plot(crs[:, i], crs[:, j], "b.", label="coarse (hyperplane) step")
    ax.plot(snt[:, i], snt[:, j], "g^", ms=5, label="sent (fine step)")
    for a, b, c in zip(req, crs, snt, strict=True):
        ax.plot([a[i], b[i], c[i]], [a[j], b[j], c[j]], color="gray", lw=0.5)
    ax.plot(g[i], g[j], "k+", ms=12, label="g(q)")
    names = r.robot.arm_joints
    ax.set_xlabel(f"{names[i]} [N m]")
    ax.set_ylabel(f"{names[j]} [N m]")
    ax.set_title("adjustment in the torque model (FIG. 3C)")
    ax.legend(fontsize=6)
    return _save(fig, path)


def _save(fig: Any, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _pictures(r: RunResult, folder: Path, stem: str) -> tuple[list[Path], str | None]:
    """Start, middle and end (or worst tilt) of the run."""
    if r.snapshot_qpos.shape[0] == 0:
        return [], "no states were kept"
    t = r.snapshot_t
    k_start = int(np.argmin(np.abs(t)))
    k_end = len(t) - 1
    times = [t[k_start], 0.5 * (t[k_start] + t[k_end]), t[k_end]]
    ks = [int(np.argmin(np.abs(t - x))) for x in times]
    frames = [r.snapshot_qpos[k] for k in ks]
    paths = [folder / f"{stem}_frame{n}.png" for n in range(len(frames))]
    ee = r.trace.ee_xyz[0] if len(r.trace.ee_xyz) else None
    base = r.snapshot_qpos[0][:3]
    look = 0.5 * (base + ee) if ee is not None else None
    res = render_frames(r.scene.model, frames, paths, look_at=look, azimuth=60.0)
    return list(res.paths), res.error


def write_sim_report(
    results: Sequence[RunResult],
    folder: str | Path,
    *,
    title: str = "steadyarm: simulation",
    intro: str = "",
    pictures: bool = True,
    fault_results: Sequence[RunResult] = (),
) -> Path:
    """Write ``index.html``, ``sim.json`` and the PNGs for ``results`` into ``folder``.

    Args:
        results: Finished runs (pairs with the limiter on and off are shown together).
        folder: Output folder (created).
        title: Page title.
        intro: HTML paragraph(s) placed after the title.
        pictures: Render pictures with MuJoCo (failures are reported in the page).
        fault_results: Fault-injection runs, shown in their own section with the table (their
            nominal runs are looked up in ``results``; no pictures are rendered for them).

    Returns:
        The path of ``index.html``.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    runs_json = [r.to_json() for r in results]
    data: dict[str, Any] = {"runs": runs_json}
    if fault_results:
        data["fault_runs"] = [
            dict(r.to_json(), held=not r.metrics.failed, why=explain_fault_run(r, nominal))
            for r, nominal in ((r, nominal_run(r, results)) for r in fault_results)
        ]
    (folder / "sim.json").write_text(json.dumps(data, indent=1))
    sections = [_summary_table(results)] if results else []
    if fault_results:
        sections.append(fault_section(fault_results, results, folder))
    render_errors: set[str] = set()
    for on, off in _pairs(results):
        runs = [r for r in (on, off) if r is not None]
        first = runs[0]
        stem = f"{first.scenario.name}_{first.scenario.robot.label}".replace("/", "_")
        imgs = [
            plot_tilt(runs, folder / f"{stem}_tilt.png"),
            plot_feet(runs, folder / f"{stem}_feet.png"),
            plot_force(runs, folder / f"{stem}_force.png"),
            plot_support(runs, folder / f"{stem}_support.png"),
        ]
        main = on or off
        assert main is not None
        imgs.append(plot_torques(main, folder / f"{stem}_torques.png"))
        if on is not None:
            imgs.append(plot_residual(on, folder / f"{stem}_residual.png"))
            s = plot_torque_slice(on, folder / f"{stem}_slice.png")
            if s is not None:
                imgs.append(s)
        pics: list[Path] = []
        if pictures:
            for r in runs:
                tag = "on" if r.scenario.limiter.enabled else "off"
                p, err = _pictures(r, folder, f"{stem}_{tag}")
                pics += p
                if err:
                    render_errors.add(err)
        notes = "".join(f"<li>{_label(r)}: {html.escape(n)}</li>" for r in runs for n in r.notes)
        desc = html.escape(_describe(first))
        sections.append(
            f"<h2>{html.escape(first.scenario.name)} on {html.escape(first.scenario.robot.label)}"
            f"</h2><p>{desc}</p>"
            + (f"<ul>{notes}</ul>" if notes else "")
            + "".join(f"<img src='{p.name}' style='max-width:100%'>" for p in imgs)
            + (
                "<div>" + "".join(f"<img src='{p.name}' width='32%'>" for p in pics) + "</div>"
                if pics
                else ""
            )
        )
    if pictures and render_errors:
        sections.insert(
            0,
            "<p><b>Pictures are missing:</b> "
            + "; ".join(html.escape(e) for e in sorted(render_errors))
            + ". Install Debian's <code>libosmesa6</code> and run with "
            "<code>MUJOCO_GL=osmesa</code> (or use EGL).</p>",
        )
    page = (
        "<html><head><meta charset='utf-8'><title>" + html.escape(title) + "</title>"
        "<style>body{font-family:sans-serif;max-width:1200px;margin:auto}"
        "table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #aaa;"
        "padding:2px 5px}.bad{background:#fcc}.good{background:#cfc}</style></head><body>"
        f"<h1>{html.escape(title)}</h1>{intro}" + "".join(sections) + "</body></html>"
    )
    index = folder / "index.html"
    index.write_text(page)
    return index


SUMMARY_COLUMNS = (
    ("failed", "failed"),
    ("failure", "why"),
    ("max_tilt_deg", "max tilt [deg]"),
    ("max_foot_lift_m", "max lift [m]"),
    ("max_foot_slip_m", "max slip [m]"),
    ("min_foot_normal_force_N", "min foot normal [N]"),
    ("peak_ee_force_N", "peak force [N]"),
    ("sustained_ee_force_N", "sustained force [N]"),
    ("quasi_static_limit_N", "limit [N]"),
    ("limit_fraction_used", "sustained / limit"),
    ("contact_detection_delay_ms", "detection delay [ms]"),
    ("false_contact_detections", "false detections"),
    ("ticks_adjusted", "ticks adjusted"),
    ("model_violations", "model violations"),
    ("real_time_factor", "real-time factor"),
)


def _summary_table(results: Sequence[RunResult]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for _, h in SUMMARY_COLUMNS)
    rows = []
    for r in results:
        m = r.metrics.to_json()
        cls = "bad" if m["failed"] else "good"
        cells = "".join(f"<td>{_fmt(m[k])}</td>" for k, _ in SUMMARY_COLUMNS)
        cells += f"<td>{_fmt(r.limit_bound_by())}</td>"
        rows.append(
            f"<tr class='{cls}'><td>{html.escape(r.scenario.name)}</td>"
            f"<td>{html.escape(r.scenario.robot.label)}</td><td>{_label(r)}</td>{cells}</tr>"
        )
    return (
        "<h2>Summary</h2><p>Failed = tipped (tilt over "
        f"{TIP_TILT_DEG:g} deg), a foot slipped over {100 * MAX_SLIP:g} cm or lifted over "
        f"{100 * MAX_LIFT:g} cm. The limit is the quasi-static limit of the torque-limit model "
        "at the start pose along the mean direction of the force; the sustained force is the "
        "mean force along it over the last 0.5 s. "
        "<table><tr><th>scenario</th><th>robot</th><th>limiter</th>"
        + head
        + "</tr>"
        + "".join(rows)
        + "</table>"
    )


def _describe(r: RunResult) -> str:
    s = r.scenario
    params = ", ".join(f"{k} = {_fmt(v)}" for k, v in s.task.params.items())
    return (
        f"Task {s.task.kind} ({params}); friction {s.friction:g}, every foot keeps "
        f"{s.min_normal_force:g} N in the model; the limiter may use {s.limiter.limit_fraction:g}"
        f" of the limit ({s.limiter.projection} projection, {s.limiter.observer} observer); "
        f"{s.duration:g} s with {s.settle_time:g} s of settling first."
    )


# ---------------------------------------------------------------------------------------------
# Fault injection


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


def explain_fault_run(r: RunResult, nominal: RunResult | None = None) -> str:
    """One line: did the base hold under the run's faults, and why (from the measurements).

    Args:
        r: A run with faults.
        nominal: The same task without faults (limiter on), for comparison; None if unknown.

    Returns:
        ``"held: ..."`` or ``"FAILED (...): ..."`` with a clause per fault.
    """
    m, s = r.metrics, r.scenario
    nm = nominal.metrics if nominal is not None else None
    force = f"force {m.sustained_ee_force_N:.0f} N"
    if nm is not None:
        force += f" (nominal {nm.sustained_ee_force_N:.0f} N)"
    clauses = []
    for f in s.faults:
        if isinstance(f, FrictionFault):
            tf, assumed = f.true_friction, s.friction
            need = nm.max_friction_used if nm is not None else math.nan
            need_txt = (
                f"; the nominal run's feet use up to {need:.2f}" if math.isfinite(need) else ""
            )
            slip = f"slip {100 * m.max_foot_slip_m:.1f} cm"
            if tf >= assumed:
                clauses.append(f"friction {tf:g} >= assumed {assumed:g}: the model is conservative")
            elif "slip" in m.failure:
                clauses.append(
                    f"friction {tf:g} < assumed {assumed:g}: the model allows forces the floor "
                    f"cannot hold{need_txt}; {slip}"
                )
            elif math.isfinite(need) and need <= tf:
                clauses.append(
                    f"friction {tf:g} < assumed {assumed:g}, but this task's force needs only "
                    f"{need:.2f} (the nominal run's feet); {slip}"
                )
            else:
                clauses.append(
                    f"friction {tf:g} < assumed {assumed:g}{need_txt}: the feet slid, but "
                    f"less than {100 * MAX_SLIP:g} cm; {slip}"
                )
        elif isinstance(f, BaseUpdatesFault):
            stale = r.controller_faults.get("stale_model", 0)
            inj = r.injected
            lost = f"{inj.get('updates_dropped', 0)} of {inj.get('updates_sent', 0)} updates lost"
            age = 1e3 * float(inj.get("max_update_age_s", 0.0))
            if age > 0:
                lost += f", the rest {age:.0f} ms old"
            if stale:
                clauses.append(
                    f"{lost}: {stale} ticks in the stale-model mode" + _while_flagged(r, nominal)
                )
            else:
                used = f"{m.limit_fraction_used:.2f} of the limit used"
                if nm is not None:
                    used += f" (nominal {nm.limit_fraction_used:.2f})"
                clauses.append(
                    f"{lost}, never stale: the arm limiter refreshes the last model at the "
                    f"current pose every tick; {used}"
                )
        elif isinstance(f, TorqueSensorFault):
            seen = _contact_seen(r)
            seen_nom = _contact_seen(nominal) if nominal is not None else math.nan
            txt = f"contact seen on {100 * seen:.0f} % of the contact ticks"
            if math.isfinite(seen_nom):
                txt += f" (nominal {100 * seen_nom:.0f} %)"
            txt += f", {m.false_contact_detections} false detections"
            if nm is not None and m.limit_fraction_used > nm.limit_fraction_used + 0.03:
                txt += (
                    ": with the contact hidden the free-motion path let "
                    f"{m.limit_fraction_used:.2f} of the limit through (nominal "
                    f"{nm.limit_fraction_used:.2f})"
                )
            else:
                txt += f"; {force}"
            clauses.append(txt)
        elif isinstance(f, PayloadFault):
            weight = f.mass * 9.81
            clauses.append(
                f"the unknown {f.mass:g} kg ({weight:.0f} N) reaches the controller only as an "
                "external torque, which its model takes as an end-effector load; "
                f"{force} along its mean direction, {m.limit_fraction_used:.2f} of that "
                f"direction's {m.quasi_static_limit_N:.0f} N limit"
                + (", bound by the arm's actuators" if r.limit_bound_by() == "actuators" else "")
            )
    if s.task.kind == "lift-payload":
        rise = _rise(r)
        txt = f"hand height {100 * rise:+.1f} cm"
        if nominal is not None:
            txt += f" (nominal {100 * _rise(nominal):+.1f} cm)"
        if rise < -0.05:
            txt = "the arm cannot hold the load within its limits and sinks: " + txt
        clauses.append(txt)
    head = "held" if not m.failed else f"FAILED ({_failure_text(r)})"
    return head + ": " + "; ".join(clauses) if clauses else head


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
        fault = "; ".join(f.describe() for f in r.scenario.faults)
        rows.append(_fault_row(r, fault, explain_fault_run(r, nominal)))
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
        ("; ".join(f.describe() for f in r.scenario.faults), r) for r in runs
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
    return _save(fig, path)


def fault_section(
    fault_results: Sequence[RunResult], results: Sequence[RunResult], folder: Path
) -> str:
    """HTML of the fault-injection section: the table and a plot per task (PNGs into folder)."""
    rows = fault_rows(fault_results, results)
    head = "".join(f"<th>{html.escape(c)}</th>" for c in FAULT_COLUMNS)
    body = []
    for row in rows:
        cls = "bad" if row["base"] == "FAILED" else ("" if row["fault"] == "none" else "good")
        cells = "".join(f"<td>{html.escape(row[c])}</td>" for c in FAULT_COLUMNS)
        body.append(f"<tr class='{cls}'>{cells}</tr>")
    held = sum(not r.metrics.failed for r in fault_results)
    imgs = []
    kinds = list(dict.fromkeys(r.scenario.task.kind for r in fault_results))
    for kind in kinds:
        runs = [r for r in fault_results if r.scenario.task.kind == kind]
        nominal = nominal_run(runs[0], results)
        robot = runs[0].scenario.robot.label
        imgs.append(plot_fault_runs(runs, nominal, folder / f"faults_{kind}_{robot}.png"))
    return (
        "<h2 id='fault-injection'>Fault injection</h2><p>Limiter on, every run. Each fault is "
        "a scenario option (<code>faults:</code> in "
        "<code>steadyarm/sim/scenarios/faults/*.yaml</code>): torque sensor noise and bias "
        "on the torques the observer is told were measured; base-"
        "stabilizer updates delayed (computed from the state at their own time, stamped with "
        "it, handed over later) or dropped; a floor friction below the one the model assumes; "
        "a payload the controller does not know. Sensor and update faults start with the task. "
        f"{held} of {len(fault_results)} fault runs held the base. Friction used is the largest "
        "ratio of the feet's summed friction force to their summed normal force. Force used is "
        "the mean force along its direction over the last 0.5 s, of the quasi-static limit "
        "along it (the share in brackets), and the peak force. The flags are the controller's "
        "own diagnostics (arm-tick fault counts by reason): it can flag only what it sees (stale "
        "updates); a wrong friction, an unknown payload or a biased sensor raise no flag.</p>"
        f"<table><tr>{head}</tr>"
        + "".join(body)
        + "</table>"
        + "".join(f"<img src='{p.name}' style='max-width:100%'>" for p in imgs)
    )
