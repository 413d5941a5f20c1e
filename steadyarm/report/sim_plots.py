"""The plots of one scenario's runs (PNG): limiter on in green, limiter off in red.

Body tilt, foot lift and slip, the end-effector force against its quasi-static limit,
requested and sent torques per joint, the filtered residual with the contact level (FIG. 3B),
the support polygon with the centre-of-gravity track, and the adjustment in a slice of the
torque model (FIG. 3C).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from steadyarm.report.figures import closed, plt, save_figure
from steadyarm.report.model_plot import slice_outline
from steadyarm.sim.metrics import MAX_LIFT, MAX_SLIP, TIP_TILT_DEG
from steadyarm.sim.runner import RunResult

DEFAULT_CONTACT_THRESHOLD = 8.0
"""Contact level drawn on the residual plot when the run does not give one [N m]."""


def run_label(r: RunResult) -> str:
    """``"limiter on"`` or ``"limiter off"``."""
    return "limiter on" if r.scenario.limiter.enabled else "limiter off"


def run_style(r: RunResult) -> dict[str, Any]:
    """Line style of a run: green with the limiter, red without."""
    return {"color": "tab:green" if r.scenario.limiter.enabled else "tab:red"}


def plot_tilt(runs: Sequence[RunResult], path: Path) -> Path:
    """Body tilt against time, one line per run."""
    fig, ax = plt.subplots(figsize=(6, 3.2))
    for r in runs:
        ax.plot(r.trace.t, r.trace.tilt_deg, label=run_label(r), **run_style(r))
    ax.axhline(TIP_TILT_DEG, ls=":", color="k", label=f"tipped ({TIP_TILT_DEG:g} deg)")
    ax.set_xlabel("time since the task started [s]")
    ax.set_ylabel("body tilt [deg]")
    ax.set_title("body tilt")
    ax.legend(fontsize=7)
    return save_figure(fig, path)


def plot_limit_scale(r: RunResult, path: Path) -> Path | None:
    """Share of the request the limiter kept (``ArmCommand.scale``) against time; None if unused.

    Free-motion ticks and contact ticks in their own colours: the free-motion scale slows the
    task's clock (:mod:`steadyarm.sim.task_clock`), the contact scale is the task ray's.
    """
    tr = r.trace
    if tr.limit_scale is None or not np.any(tr.limit_scale < 1.0):
        return None
    fig, ax = plt.subplots(figsize=(6, 2.8))
    contact = tr.detected_contact
    ax.plot(tr.t, np.where(contact, np.nan, tr.limit_scale), lw=0.8, label="free motion")
    ax.plot(tr.t, np.where(contact, tr.limit_scale, np.nan), lw=0.8, label="contact")
    ax.set_ylim(-0.05, 1.05)
    ax.set_xlabel("time since the task started [s]")
    ax.set_ylabel("request kept [-]")
    ax.set_title(f"how much the limiter kept ({run_label(r)})", fontsize=9)
    ax.legend(fontsize=7)
    return save_figure(fig, path)


def plot_feet(runs: Sequence[RunResult], path: Path) -> Path:
    """Largest foot lift and slip against time [cm]."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
    panels = (
        (axes[0], "foot_gap", MAX_LIFT, "largest foot lift [cm]"),
        (axes[1], "foot_slip", MAX_SLIP, "largest foot slip [cm]"),
    )
    axes[0].set_title("foot lift (below 0: the foot sinks into the soft floor)", fontsize=9)
    axes[1].set_title("foot slip on the floor", fontsize=9)
    for r in runs:
        for ax, series, _, _ in panels:
            worst = 100 * getattr(r.trace, series).max(axis=1)
            ax.plot(r.trace.t, worst, label=run_label(r), **run_style(r))
    for ax, _, limit, ylabel in panels:
        ax.axhline(100 * limit, ls=":", color="k", label="limit")
        ax.set_ylabel(ylabel)
        ax.set_xlabel("time [s]")
        ax.legend(fontsize=7)
    return save_figure(fig, path)


def plot_force(runs: Sequence[RunResult], path: Path) -> Path:
    """End-effector force along its direction against the quasi-static limit [N]."""
    fig, ax = plt.subplots(figsize=(6, 3.2))
    for r in runs:
        d = np.asarray(r.metrics.ee_force_direction)
        label = run_label(r)
        ax.plot(r.trace.t, r.trace.ee_force @ d, label=f"{label}: force along d", **run_style(r))
        lim = r.metrics.quasi_static_limit_N
        if math.isfinite(lim):
            ax.axhline(lim, ls="--", lw=1, **run_style(r), label=f"{label}: limit {lim:.0f} N")
        if not (r.scenario.limiter.enabled and math.isfinite(lim)):
            continue
        tr, frac = r.trace, r.scenario.limiter.limit_fraction
        allowed = None if tr.limit_fraction is None else tr.limit_fraction * tr.limit_along_task
        if allowed is not None and np.isfinite(allowed).any():
            # the model where the base is, at the fraction the tick used (contact ticks)
            ax.plot(tr.t, allowed, ":", color="k", lw=1, label="allowed (fraction x limit now)")
        else:
            ax.axhline(frac * lim, ls=":", color="k", label=f"{frac:g} x limit (margin)")
    d0 = runs[0].metrics.ee_force_direction
    ax.set_title(
        f"end-effector force on the world along d = ({d0[0]:.2f}, {d0[1]:.2f}, {d0[2]:.2f})"
    )
    ax.set_xlabel("time [s]")
    ax.set_ylabel("[N]")
    ax.legend(fontsize=6)
    return save_figure(fig, path)


def plot_torques(r: RunResult, path: Path) -> Path:
    """Requested and sent torque per arm joint [N m], with the actuator limits."""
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
    fig.suptitle(f"requested vs sent torques ({run_label(r)})")
    return save_figure(fig, path)


def plot_residual(r: RunResult, path: Path) -> Path:
    """Filtered external torque per joint with the contact threshold [N m] (like FIG. 3B)."""
    fig, ax = plt.subplots(figsize=(6, 3.2))
    for k, name in enumerate(r.robot.arm_joints):
        ax.plot(r.trace.t, r.trace.residual[:, k], lw=1, label=name)
    thr = r.contact_threshold
    level = float(np.min(thr)) if thr is not None else DEFAULT_CONTACT_THRESHOLD
    ax.axhline(level, ls="--", color="k", label=f"contact level {level:g} N m")
    ax.axhline(-level, ls="--", color="k")
    y0, y1 = ax.get_ylim()
    ax.fill_between(
        r.trace.t,
        y0,
        y1,
        where=r.trace.true_contact,
        color="tab:orange",
        alpha=0.15,
        label="true contact",
    )
    ax.fill_between(
        r.trace.t,
        y0,
        y0 + 0.08 * (y1 - y0),
        where=r.trace.detected_contact,
        color="tab:blue",
        alpha=0.5,
        label="detected",
    )
    ax.set_xlabel("time [s]")
    ax.set_ylabel("filtered residual [N m]")
    ax.set_title("external torque observer (FIG. 3B)")
    ax.legend(fontsize=6, ncol=2)
    return save_figure(fig, path)


def plot_support(runs: Sequence[RunResult], path: Path) -> Path:
    """Support polygon at the start with the centre-of-gravity track of each run [m]."""
    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    drawn = False
    for r in runs:
        if r.start_model is not None and not drawn:  # the first run's polygon stands for all
            poly = closed(r.start_model.base_set.support_polygon)
            ax.fill(poly[:, 0], poly[:, 1], alpha=0.2, label="support polygon (start)")
            drawn = True
        label, style = run_label(r), run_style(r)
        com, ee = r.trace.com_xy, r.trace.ee_xyz
        ax.plot(com[:, 0], com[:, 1], lw=1.5, label=f"CoG, {label}", **style)
        ax.plot(ee[:, 0], ee[:, 1], ls=":", lw=1, label=f"end effector, {label}", **style)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("top view")
    ax.legend(fontsize=6)
    return save_figure(fig, path)


def plot_torque_slice(r: RunResult, path: Path) -> Path | None:
    """Slice of the torque model with requested, coarse and sent torques (like FIG. 3C).

    The slice is through g(q) at the start pose, in the two joints whose requests strayed
    farthest from g; the points are the adjusted ticks' torques projected onto that plane
    (their other components are not shown). The dashed outline is the set shrunk to the
    configured share of the limit about g (the set the limiter keeps to, exactly for the
    base rows when the actuator rows do not bind).

    Returns:
        ``path``, or None (nothing written) without a start model or an adjusted tick.
    """
    model = r.start_model
    adjusted = r.trace.adjusted
    if model is None or not adjusted.any():
        return None
    g = model.gravity_torques
    dev = np.abs(r.trace.tau_requested[adjusted] - g).max(axis=0)
    i, j = (int(x) for x in np.argsort(dev)[::-1][:2])
    fig, ax = plt.subplots(figsize=(5, 4.5))
    o = closed(slice_outline(model.polytope, g, i, j))
    ax.plot(o[:, 0], o[:, 1], "-", color="k", label="torque model (quasi-static)")
    frac = r.scenario.limiter.limit_fraction
    o2 = closed(slice_outline(model.limited(frac), g, i, j))  # base rows scaled about g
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
    return save_figure(fig, path)
