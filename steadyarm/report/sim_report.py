"""HTML report of simulation runs: plots (PNG), pictures from MuJoCo and the metrics (JSON).

For every scenario the report pairs the run with the limiter on and the run with it off (either
may be missing) and shows: body tilt, the end-effector force against its quasi-static limit,
requested and sent torques per joint, the filtered residual with the contact threshold
(FIG. 3B), the support polygon with the centre-of-gravity track, a 2-D slice of the torque model
with the coarse and fine steps (FIG. 3C), and pictures of the robot.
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
    ax.plot(
        g[i] + frac * (o[:, 0] - g[i]),
        g[j] + frac * (o[:, 1] - g[j]),
        "--",
        color="gray",
        label=f"{frac:g} x about g(q)",
    )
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
) -> Path:
    """Write ``index.html``, ``sim.json`` and the PNGs for ``results`` into ``folder``.

    Args:
        results: Finished runs (pairs with the limiter on and off are shown together).
        folder: Output folder (created).
        title: Page title.
        intro: HTML paragraph(s) placed after the title.
        pictures: Render pictures with MuJoCo (failures are reported in the page).

    Returns:
        The path of ``index.html``.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    runs_json = [r.to_json() for r in results]
    (folder / "sim.json").write_text(json.dumps({"runs": runs_json}, indent=1))
    sections = [_summary_table(results)]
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
