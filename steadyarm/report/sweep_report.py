"""The report of a randomized sweep: failure rates with their intervals, force used, worst runs."""

from __future__ import annotations

import html
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from steadyarm.report.figures import plt, save_figure
from steadyarm.report.html_page import TABLE_STYLE, images, write_page
from steadyarm.sim.sweep_summary import SweepSummary


def plot_sweep(records: Sequence[dict[str, Any]], summary: SweepSummary, path: Path) -> Path:
    """Failure rates on and off with 95 % intervals; force used against the told friction."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4))
    rates = (summary.rate_on, summary.rate_off)
    for x, (r, colour) in enumerate(zip(rates, ("tab:green", "tab:red"), strict=True)):
        axes[0].bar(x, 100 * r[0], color=colour, width=0.6)
        # a Wilson bound can land a rounding error past the rate itself (0 of 200: -1e-17)
        low, high = max(r[0] - r[1], 0.0), max(r[2] - r[0], 0.0)
        axes[0].errorbar(x, 100 * r[0], yerr=[[100 * low], [100 * high]], color="k", capsize=6)
    axes[0].set_xticks([0, 1], ["limiter on", "limiter off"])
    axes[0].set_ylabel("runs that failed [%]")
    axes[0].set_title(f"failure rate, {summary.runs} runs (95 % intervals)", fontsize=9)
    for key, marker, label in (("on", "o", "limiter on"), ("off", "x", "limiter off")):
        ok = [r for r in records if not r[key]["failed"]]
        bad = [r for r in records if r[key]["failed"]]
        for group, colour, what in ((ok, "tab:green", "held"), (bad, "tab:red", "failed")):
            axes[1].scatter(
                [r["params"]["friction"] for r in group],
                [r[key]["limit_fraction_used"] for r in group],
                marker=marker, color=colour, s=18, label=f"{label}, {what}",
            )  # fmt: skip
    axes[1].set_xlabel("friction the controller is told [-]")
    axes[1].set_ylabel("sustained force / quasi-static limit [-]")
    axes[1].set_title("force used", fontsize=9)
    axes[1].legend(fontsize=6)
    return save_figure(fig, path)


def _worst_table(records: Sequence[dict[str, Any]], summary: SweepSummary) -> str:
    by_index = {int(r["index"]): r for r in records}
    rows = ""
    for i in summary.worst:
        r = by_index[i]
        p = r["params"]
        d = p.get("direction")
        params = (
            f"friction {p['friction']:.2f} (floor {p['true_friction']:.2f}), payload "
            f"{p['payload']:.1f} kg, stance {p.get('stance') or 'scenario'}"
            + ("" if d is None else f", direction ({d[0]:.2f}, {d[1]:.2f}, {d[2]:.2f})")
        )
        cells = ""
        for key in ("on", "off"):
            o = r[key]
            why = ", ".join(o["failure"]) or "held"
            cells += (
                f"<td>{html.escape(why)}</td><td class='n'>{o['max_tilt_deg']:.1f}</td>"
                f"<td class='n'>{100 * o['max_foot_slip_m']:.1f}</td>"
                f"<td class='n'>{o['limit_fraction_used']:.2f}</td>"
            )
        rows += f"<tr><td class='n'>{i}</td><td>{html.escape(params)}</td>{cells}</tr>"
    head = (
        "<tr><th rowspan=2>run</th><th rowspan=2>parameters</th><th colspan=4>limiter on</th>"
        "<th colspan=4>limiter off</th></tr><tr>"
        + "<th>result</th><th>tilt [deg]</th><th>slip [cm]</th><th>force / limit</th>" * 2
        + "</tr>"
    )
    return f"<table>{head}{rows}</table>"


def write_sweep_report(
    records: Sequence[dict[str, Any]], summary: SweepSummary, title: str, folder: Path
) -> Path:
    """Write ``index.html``, ``sweep.png`` and ``summary.json`` into ``folder``; the page."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "summary.json").write_text(json.dumps(summary.to_json(), indent=1))
    figure = plot_sweep(records, summary, folder / "sweep.png")
    lines = "".join(f"<p>{html.escape(t)}</p>" for t in summary.text().splitlines())
    body = (
        f"<h1>{html.escape(title)}</h1>{lines}{images([figure])}"
        "<h2>The worst limiter-on runs (those that failed, then by tilt)</h2>"
        + _worst_table(records, summary)
    )
    return write_page(folder / "index.html", title, body, TABLE_STYLE + "td.n{text-align:right}")
