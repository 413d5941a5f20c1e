"""Free-motion sweeps: the bump speed's geometry, hold and worse criteria, on/off pairing."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import pytest

from steadyarm.report.free_motion_section import free_motion_section
from steadyarm.sim.free_motion_sweep import (
    FreeMotionRun,
    bump_frequency,
    free_motion_cases,
    pairs,
    run_bump,
    run_swing,
)
from steadyarm.sim.tasks.task import GRIPPER_SPHERE_RADIUS

BASE = FreeMotionRun(
    family="swing", robot="spot-arm", limiter=True, frequency_hz=1.75, amplitude_m=0.175,
    planned_speed_m_s=None, touch_speed_m_s=None, tilt_deg=2.0, slip_m=0.01, lift_m=0.0,
    peak_force_n=0.0, limit_n=99.0, contact_ticks=0, scaled_share=0.2, clock_lag_s=0.4,
)  # fmt: skip


def test_bump_frequency_puts_the_planned_speed_at_the_touch() -> None:
    """At the touch point (sphere on the obstacle's near face) the hand moves at the speed asked."""
    task = {"amplitude": 0.25, "axis": [0, 1, 0], "obstacle_offset": [0, 0.14, 0],
            "obstacle_size": [0.1, 0.02, 0.3]}  # fmt: skip
    f = bump_frequency(task, 0.5)
    w, d = 2 * math.pi * f, 0.14 - 0.02 - GRIPPER_SPHERE_RADIUS
    t_touch = math.asin(d / 0.25) / w  # y(t) = A sin(w t) reaches d
    assert 0.25 * w * math.cos(w * t_touch) == pytest.approx(0.5)


@pytest.mark.parametrize(
    ("changes", "holds"),
    [({}, True), ({"tilt_deg": 5.0}, False), ({"slip_m": 0.02}, False), ({"lift_m": 0.01}, False)],
)
def test_holds_below_5_deg_2_cm_1_cm(changes: dict[str, Any], holds: bool) -> None:
    assert dataclasses.replace(BASE, **changes).holds is holds


def test_worse_is_beyond_10_percent_plus_the_absolute_tolerance() -> None:
    off = dataclasses.replace(BASE, limiter=False)
    assert BASE.worse_than(off) == []
    assert dataclasses.replace(BASE, tilt_deg=2.0 * 1.1 + 0.51).worse_than(off) == ["tilt"]
    assert dataclasses.replace(BASE, slip_m=0.01 * 1.1 + 0.0021).worse_than(off) == ["slip"]
    assert dataclasses.replace(BASE, lift_m=0.0021).worse_than(off) == ["lift"]


def test_pairs_match_each_on_run_with_its_off_run(tmp_path: Path) -> None:
    """Swings and bumps of several cases pair up by case; the section renders them."""
    runs = []
    for f in (1.5, 1.75):
        for on in (True, False):
            runs.append(dataclasses.replace(BASE, frequency_hz=f, limiter=on, slip_m=0.01 + on))
    bump = dataclasses.replace(BASE, family="bump", planned_speed_m_s=0.5, touch_speed_m_s=0.55)
    runs += [bump, dataclasses.replace(bump, limiter=False)]
    got = pairs(runs)
    assert [(on.frequency_hz, on.family) for on, _ in got] == [
        (1.5, "swing"), (1.75, "swing"), (1.75, "bump")]  # fmt: skip
    assert all(on.limiter and not off.limiter for on, off in got)
    assert all(on.frequency_hz == off.frequency_hz for on, off in got)
    page = free_motion_section(runs, tmp_path)
    assert "touch at 0.55 m/s" in page and (tmp_path / "free_motion.png").is_file()


def test_the_demo_sweep_runs_every_case_on_and_off() -> None:
    cases = free_motion_cases("spot-arm")
    assert {fn for fn, _ in cases} == {run_swing, run_bump}
    assert sum(args[-1] for _, args in cases) * 2 == len(cases)
