"""Free-motion sweeps: fast swings and unplanned impacts, limiter on against off.

Two families of runs of the shipped scenarios, each case limiter on and off on the same scene:

* **swings** (``fast-swing``): the hand swings side to side (world y, +-A) and up and down at
  twice the rate (+-A/3, ``rise`` 1/3) at a given frequency; nothing is touched, so every tick
  that reports contact is a false one;
* **bumps** (``surprise-bump``): the planned swing's frequency is set so that the hand would meet
  the obstacle at a given speed (``v = A w cos(asin(d / A))``, d the distance to the touch).

Criteria (issue 12): a run *holds* when tilt < 5 deg, slip < 2 cm and lift < 1 cm; a limiter-on
run is *worse* than off when it exceeds it by more than 10 % plus 0.5 deg (tilt) or 2 mm (slip,
lift). Used by ``benchmarks/swing.py``, ``benchmarks/bump_speed.py`` and ``steadyarm demo``.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from steadyarm.sim.runner import Runner
from steadyarm.sim.scenario import scenario_dir, scenario_from_dict
from steadyarm.sim.scenario_extends import read_scenario_file
from steadyarm.sim.tasks.task import GRIPPER_SPHERE_RADIUS

RISE = 1.0 / 3.0
"""Vertical half swing at twice the frequency, as a share of the amplitude [-]."""
HOLD_TILT_DEG, HOLD_SLIP_M, HOLD_LIFT_M = 5.0, 0.02, 0.01
"""A run holds below these: tilt [deg], slip [m], lift [m]."""
WORSE_TILT_DEG, WORSE_M = 0.5, 0.002
"""On is worse than off beyond 10 % plus these: tilt [deg], slip and lift [m]."""


@dataclass(frozen=True)
class FreeMotionRun:
    """One run of a sweep.

    Attributes:
        family: ``"swing"`` or ``"bump"``.
        robot: Built-in robot name.
        limiter: Limiter on.
        frequency_hz: Swing frequency [Hz].
        amplitude_m: Half swing along world y [m].
        planned_speed_m_s: Planned hand speed at the obstacle [m/s]; None for swings.
        touch_speed_m_s: Measured hand speed on the tick before the first touch [m/s]; None
            when nothing was touched.
        tilt_deg: Largest base tilt [deg].
        slip_m: Largest foot slip [m].
        lift_m: Largest foot lift [m].
        peak_force_n: Peak force on the task's objects [N].
        limit_n: Quasi-static limit along the task's direction at the start [N].
        contact_ticks: Ticks the controller reported contact [-].
        scaled_share: Share of ticks the controller limited [-].
        clock_lag_s: How far the task clock fell behind: the slowing [s].
    """

    family: str
    robot: str
    limiter: bool
    frequency_hz: float
    amplitude_m: float
    planned_speed_m_s: float | None
    touch_speed_m_s: float | None
    tilt_deg: float
    slip_m: float
    lift_m: float
    peak_force_n: float
    limit_n: float
    contact_ticks: int
    scaled_share: float
    clock_lag_s: float

    @property
    def holds(self) -> bool:
        """Tilt, slip and lift under the hold criteria."""
        return (
            self.tilt_deg < HOLD_TILT_DEG
            and self.slip_m < HOLD_SLIP_M
            and self.lift_m < HOLD_LIFT_M
        )

    def worse_than(self, other: FreeMotionRun) -> list[str]:
        """The metrics (``tilt``, ``slip``, ``lift``) in which this run is worse than ``other``."""
        out = []
        if self.tilt_deg > 1.1 * other.tilt_deg + WORSE_TILT_DEG:
            out.append("tilt")
        if self.slip_m > 1.1 * other.slip_m + WORSE_M:
            out.append("slip")
        if self.lift_m > 1.1 * other.lift_m + WORSE_M:
            out.append("lift")
        return out

    def to_json(self) -> dict[str, Any]:
        """The run as a JSON object: the attribute names and values."""
        return asdict(self)


def _run(family: str, raw: dict[str, Any], planned: float | None) -> FreeMotionRun:
    runner = Runner(scenario_from_dict(raw))
    result = runner.run()
    m, tr = result.metrics, result.trace
    touched = np.flatnonzero(tr.true_contact)
    touch = None
    if touched.size and touched[0] >= 2:
        k = int(touched[0])
        touch = float(
            np.linalg.norm(tr.ee_xyz[k - 1] - tr.ee_xyz[k - 2]) / (tr.t[k - 1] - tr.t[k - 2])
        )
    task = raw["task"]
    return FreeMotionRun(
        family=family,
        robot=str(raw["robot"]),
        limiter=bool(raw["limiter"]["enabled"]),
        frequency_hz=float(task["frequency"]),
        amplitude_m=float(task["amplitude"]),
        planned_speed_m_s=planned,
        touch_speed_m_s=touch,
        tilt_deg=m.max_tilt_deg,
        slip_m=m.max_foot_slip_m,
        lift_m=m.max_foot_lift_m,
        peak_force_n=m.peak_ee_force_N,
        limit_n=m.quasi_static_limit_N,
        contact_ticks=int(tr.detected_contact.sum()),
        scaled_share=float(tr.adjusted.mean()),
        clock_lag_s=runner.clock.lag,
    )


def _shipped(name: str, robot: str, limiter: bool) -> dict[str, Any]:
    raw = read_scenario_file(scenario_dir() / f"{name}.yaml")
    raw["robot"] = robot
    raw["limiter"] = {**raw["limiter"], "enabled": limiter}
    return raw


def run_swing(robot: str, frequency: float, amplitude: float, limiter: bool) -> FreeMotionRun:
    """One ``fast-swing`` run at ``frequency`` [Hz] and half swing ``amplitude`` [m]."""
    raw = _shipped("fast-swing", robot, limiter)
    raw["task"] = {**raw["task"], "frequency": frequency, "amplitude": amplitude, "rise": RISE}
    return _run("swing", raw, None)


def bump_frequency(task: dict[str, Any], speed: float) -> float:
    """Swing frequency [Hz] at which the planned hand speed at the obstacle is ``speed`` [m/s].

    The touch is where the gripper sphere meets the obstacle's near face along the swing axis.
    """
    a = float(task["amplitude"])
    axis = np.asarray(task.get("axis", (0.0, 1.0, 0.0)), dtype=float)
    offset = float(np.asarray(task["obstacle_offset"], dtype=float) @ axis)
    half = float(np.abs(np.asarray(task["obstacle_size"], dtype=float) @ axis))
    d = min(max(offset - half - GRIPPER_SPHERE_RADIUS, 0.0), a)
    return speed / (a * 2.0 * math.pi * math.cos(math.asin(d / a)))


def run_bump(robot: str, speed: float, limiter: bool) -> FreeMotionRun:
    """One ``surprise-bump`` run with the planned speed at the obstacle ``speed`` [m/s]."""
    raw = _shipped("surprise-bump", robot, limiter)
    raw["task"] = {**raw["task"], "frequency": bump_frequency(raw["task"], speed)}
    return _run("bump", raw, speed)


DEMO_SWINGS = ((1.5, 1.75, 2.0), (0.175, 0.22))
"""The demo's swings: frequencies [Hz] by half swings [m]."""
DEMO_BUMP_SPEEDS = (0.3, 0.5, 0.7)
"""The demo's planned speeds at the obstacle [m/s]."""


def free_motion_cases(robot: str) -> list[tuple[Callable[..., FreeMotionRun], tuple[Any, ...]]]:
    """The demo's sweep on ``robot``: :data:`DEMO_SWINGS`, :data:`DEMO_BUMP_SPEEDS`, on and off."""
    freqs, amps = DEMO_SWINGS
    cases: list[tuple[Callable[..., FreeMotionRun], tuple[Any, ...]]] = []
    for f in freqs:
        for a in amps:
            cases += [(run_swing, (robot, f, a, on)) for on in (True, False)]
    for v in DEMO_BUMP_SPEEDS:
        cases += [(run_bump, (robot, v, on)) for on in (True, False)]
    return cases


def run_cases(
    cases: Sequence[tuple[Callable[..., FreeMotionRun], tuple[Any, ...]]],
    workers: int | None = None,
    desc: str = "free-motion runs",
) -> list[FreeMotionRun]:
    """Run ``(function, args)`` cases in parallel processes (a progress bar), in case order.

    Args:
        cases: :func:`run_swing` or :func:`run_bump` with their arguments.
        workers: Processes; the CPU count, at most 2, by default.
        desc: Progress bar label.
    """
    from tqdm import tqdm

    workers = workers or min(2, os.cpu_count() or 1)
    out: list[FreeMotionRun | None] = [None] * len(cases)
    with cf.ProcessPoolExecutor(workers) as pool:
        futures = {pool.submit(fn, *args): i for i, (fn, args) in enumerate(cases)}
        for f in tqdm(cf.as_completed(futures), total=len(cases), desc=desc, unit="run"):
            out[futures[f]] = f.result()
    return [r for r in out if r is not None]


def pairs(runs: Sequence[FreeMotionRun]) -> list[tuple[FreeMotionRun, FreeMotionRun]]:
    """``(on, off)`` pairs of the same case, in the order the on-runs appear."""
    key: Callable[[FreeMotionRun], tuple[Any, ...]] = lambda r: (  # noqa: E731
        r.family, r.robot, r.frequency_hz, r.amplitude_m, r.planned_speed_m_s)  # fmt: skip
    off = {key(r): r for r in runs if not r.limiter}
    return [(r, off[key(r)]) for r in runs if r.limiter and key(r) in off]
