"""The answer the simulation report opens with: two sentences and one figure.

:func:`headline` says, from the runs, what was run and what happened; :func:`plot_summary`
draws every scenario on every robot, limiter on and off: held (green) or failed (red), and the
peak force of the hand against the quasi-static limit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from steadyarm.report.figures import plt, save_figure
from steadyarm.report.sim_table import failure_words
from steadyarm.sim.runner import RunResult


def _names(items: Sequence[str]) -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _count(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def _outcome(runs: Sequence[RunResult], which: str) -> str:
    """``with the limiter on, every run held`` or ``..., 2 of 6 failed (x on y tipped over; ...)``.

    Each failed run is named with its most severe reason (the table has them all); a contact
    task that never touched its object is counted apart, as no contact, not as held.
    """
    failed = [r for r in runs if r.metrics.failed]
    untouched = [r for r in runs if r.metrics.verdict == "no contact"]
    if not failed and not untouched:
        return f"with {which}, {'the run' if len(runs) == 1 else 'every run'} held"
    parts = []
    if failed:
        what = "; ".join(
            f"{r.scenario.name} on {r.scenario.robot.label} {failure_words(r, worst_only=True)}"
            for r in failed
        )
        parts.append(f"{len(failed)} of {len(runs)} failed ({what})")
    if untouched:
        what = "; ".join(f"{r.scenario.name} on {r.scenario.robot.label}" for r in untouched)
        parts.append(f"{len(untouched)} of {len(runs)} never reached their contact ({what})")
    return f"with {which}, " + " and ".join(parts)


def headline(results: Sequence[RunResult], fault_results: Sequence[RunResult] = ()) -> str:
    """Two sentences: what was run, and what happened with the limiter on and off.

    Args:
        results: The runs without injected faults.
        fault_results: The fault-injection runs (counted in the first sentence, their
            outcome added to the second).
    """
    scenarios = list(dict.fromkeys(r.scenario.name for r in results))
    robots = list(dict.fromkeys(r.scenario.robot.label for r in results))
    on = [r for r in results if r.scenario.limiter.enabled]
    off = [r for r in results if not r.scenario.limiter.enabled]
    faults = f", and {_count(len(fault_results), 'fault-injection run')}" if fault_results else ""
    first = (
        f"{_count(len(results), 'run')} in MuJoCo: {_count(len(scenarios), 'scenario')} "
        f"({_names(scenarios)}) on {_count(len(robots), 'robot')} ({_names(robots)}), "
        f"{len(on)} with the limiter on and {len(off)} with it off{faults}."
    )
    parts = [_outcome(g, w) for g, w in ((on, "the limiter on"), (off, "it off")) if g]
    if fault_results:
        held = sum(not r.metrics.failed for r in fault_results)
        parts.append(f"{held} of {len(fault_results)} fault-injection runs held")
    second = "; ".join(parts) + "."
    return f"{first} {second[0].upper()}{second[1:]}"


AXIS_CAP = 250.0
"""Longest bar drawn [% of the limit]; a longer peak is cut there and its value written."""


def plot_summary(results: Sequence[RunResult], path: Path) -> Path:
    """One panel per robot: per scenario, the peak force over the limit, limiter on and off.

    Bars are green when the run held, red when it failed (the reason written beside) and
    orange when the hand never reached its contact; the limiter-off bar is hatched. The
    dashed line is the limit (100 %).
    """
    robots = list(dict.fromkeys(r.scenario.robot.label for r in results))
    scenarios = list(dict.fromkeys(r.scenario.name for r in results))
    fig, axes = plt.subplots(
        1, len(robots), figsize=(3.6 * len(robots) + 1.2, 0.42 * len(scenarios) + 1.3)
    )
    axes = [axes] if len(robots) == 1 else list(axes)
    for ax, robot in zip(axes, robots, strict=True):
        _robot_panel(ax, [r for r in results if r.scenario.robot.label == robot], scenarios)
        ax.set_title(robot, fontsize=10)
    axes[0].set_yticks(range(len(scenarios)), scenarios, fontsize=8)
    for ax in axes[1:]:
        ax.set_yticks(range(len(scenarios)), [""] * len(scenarios))
    return save_figure(fig, path)


def _robot_panel(ax: Any, runs: Sequence[RunResult], scenarios: Sequence[str]) -> None:
    """Two bars per scenario (limiter on above, off below) of peak force / limit [%]."""
    ends = [100.0]
    for r in runs:
        y = scenarios.index(r.scenario.name) + (-0.2 if r.scenario.limiter.enabled else 0.2)
        frac = r.metrics.peak_limit_fraction
        x = max(0.0, 100 * frac) if math.isfinite(frac) else 0.0
        shown = min(x, AXIS_CAP)
        ends.append(shown)
        colour = {"held": "tab:green", "no contact": "tab:orange"}.get(r.metrics.verdict, "tab:red")
        hatch = None if r.scenario.limiter.enabled else "///"
        ax.barh(y, shown, height=0.38, color=colour, hatch=hatch, edgecolor="white")
        ax.plot(0, y, "s", color=colour, ms=7, clip_on=False)  # the state, even at no force
        text = f"{'on' if r.scenario.limiter.enabled else 'off'}: {failure_words(r, True)}"
        if x > AXIS_CAP:  # a tipping robot's impact peak would squeeze every other bar
            text = f"{text} ({x:,.0f} %, bar cut)"
        ax.text(shown + 3, y, text, va="center", fontsize=6.5, color=colour)
    ax.axvline(100, ls="--", color="k", lw=1)
    ax.set_xlim(0, 1.7 * max(ends))  # room for the words beside the longest bar
    ax.set_ylim(len(scenarios) - 0.5, -0.5)
    ax.set_xlabel("peak force / limit [%] (dashed: the limit)", fontsize=8)
    ax.tick_params(axis="x", labelsize=7)
