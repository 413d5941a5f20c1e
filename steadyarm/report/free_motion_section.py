"""The report's free-motion section: swings and unplanned impacts, limiter on against off."""

from __future__ import annotations

import html
from collections.abc import Sequence
from pathlib import Path

from steadyarm.report.figures import plt, save_figure
from steadyarm.report.html_page import images
from steadyarm.sim.free_motion_sweep import (
    HOLD_LIFT_M,
    HOLD_SLIP_M,
    HOLD_TILT_DEG,
    FreeMotionRun,
    pairs,
)


def _cells(r: FreeMotionRun) -> str:
    verdict = "held" if r.holds else "<b>failed</b>"
    return (
        f"<td class='n'>{r.tilt_deg:.1f}</td><td class='n'>{100 * r.slip_m:.1f}</td>"
        f"<td class='n'>{100 * r.lift_m:.1f}</td><td>{verdict}</td>"
    )


def _table(rows: Sequence[tuple[FreeMotionRun, FreeMotionRun]], first: str) -> str:
    head = (
        f"<tr><th rowspan=2>{first}</th><th colspan=4>limiter off</th><th colspan=4>limiter on"
        "</th><th rowspan=2>ticks reporting contact (on; false in a swing)</th>"
        "<th rowspan=2>ticks scaled (on)</th><th rowspan=2>swing slowed by [s]</th></tr><tr>"
        + "<th>tilt [deg]</th><th>slip [cm]</th><th>lift [cm]</th><th></th>" * 2
        + "</tr>"
    )
    body = ""
    for on, off in rows:
        if on.family == "swing":
            label = f"{on.robot}, {on.frequency_hz:g} Hz, {on.amplitude_m:g} m"
        else:
            speed = "no touch" if on.touch_speed_m_s is None else f"{on.touch_speed_m_s:.2f} m/s"
            label = f"{on.robot}, planned {on.planned_speed_m_s:g} m/s (touch at {speed})"
        body += (
            f"<tr><td>{html.escape(label)}</td>{_cells(off)}{_cells(on)}"
            f"<td class='n'>{on.contact_ticks}</td><td class='n'>{100 * on.scaled_share:.0f} %"
            f"</td><td class='n'>{on.clock_lag_s:.2f}</td></tr>"
        )
    return f"<table>{head}{body}</table>"


def plot_free_motion(runs: Sequence[FreeMotionRun], path: Path) -> Path:
    """Slip and tilt of the swings against frequency, and of the bumps against speed."""
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.2))
    swings = [p for p in pairs(runs) if p[0].family == "swing"]
    bumps = [p for p in pairs(runs) if p[0].family == "bump"]
    for amp in sorted({on.amplitude_m for on, _ in swings}):
        cases = sorted(
            (p for p in swings if p[0].amplitude_m == amp), key=lambda p: p[0].frequency_hz
        )
        f = [on.frequency_hz for on, _ in cases]
        for which, style in ((1, "--"), (0, "-")):  # (on, off) pairs: 1 is off
            label = f"A {amp:g} m, {'off' if which else 'on'}"
            axes[0].plot(f, [100 * p[which].slip_m for p in cases], style, marker="o", label=label)
            axes[1].plot(f, [p[which].tilt_deg for p in cases], style, marker="o", label=label)
    axes[0].axhline(100 * HOLD_SLIP_M, ls=":", color="k", label="holds below")
    axes[1].axhline(HOLD_TILT_DEG, ls=":", color="k", label="holds below")
    axes[0].set(
        xlabel="swing frequency [Hz]", ylabel="largest foot slip [cm]", title="swings: slip"
    )
    axes[1].set(xlabel="swing frequency [Hz]", ylabel="base tilt [deg]", title="swings: tilt")
    planned = [on.planned_speed_m_s or 0.0 for on, _ in bumps]
    axes[2].plot(planned, [100 * off.slip_m for _, off in bumps], "--", marker="o", label="off")
    axes[2].plot(planned, [100 * on.slip_m for on, _ in bumps], "-", marker="o", label="on")
    axes[2].axhline(100 * HOLD_SLIP_M, ls=":", color="k", label="holds below")
    axes[2].set(xlabel="planned speed at the obstacle [m/s]", ylabel="largest foot slip [cm]",
                title="unplanned impacts: slip")  # fmt: skip
    for ax in axes:
        ax.legend(fontsize=6)
    return save_figure(fig, path)


def free_motion_section(runs: Sequence[FreeMotionRun], folder: Path) -> str:
    """HTML: what the sweeps are, the plot, and the tables of swings and bumps."""
    if not runs:
        return ""
    figure = plot_free_motion(runs, folder / "free_motion.png")
    all_pairs = pairs(runs)
    swings = [p for p in all_pairs if p[0].family == "swing"]
    bumps = [p for p in all_pairs if p[0].family == "bump"]
    return (
        "<h2 id='free-motion'>Free motion: fast swings and unplanned impacts</h2>"
        "<p>Each case ran limiter on and off on the same scene (<code>steadyarm.sim."
        "free_motion_sweep</code>). Swings: the hand swings side to side (+-A) and up and down at "
        "twice the rate (+-A/3), nothing touched, so a tick reporting contact is a false one. "
        "Bumps: <code>surprise-bump</code> with the swing's frequency set for a planned speed at "
        f"the obstacle. A run holds when tilt &lt; {HOLD_TILT_DEG:g} deg, slip &lt; "
        f"{100 * HOLD_SLIP_M:g} cm and lift &lt; {100 * HOLD_LIFT_M:g} cm. With the limiter on, "
        "the free-motion limiter counts the base's own measured motion, and the task's clock "
        'slows while it binds ("swing slowed by"). The full grids over every built-in robot: '
        "<code>benchmarks/swing.py</code> and <code>benchmarks/bump_speed.py</code>.</p>"
        + images([figure])
        + "<h3>Swings</h3>"
        + _table(swings, "robot, swing")
        + "<h3>Unplanned impacts</h3>"
        + _table(bumps, "robot, speed")
    )
