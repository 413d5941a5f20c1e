"""Unplanned impacts: the surprise-bump approach speed swept, limiter on against off.

``surprise-bump`` (a planned side swing of +-0.25 m meets an obstacle the plan does not know)
runs with the swing frequency set so that the planned hand speed at the touch is 0.2 ... 0.8 m/s
(:func:`steadyarm.sim.free_motion_sweep.bump_frequency`). Printed per robot and speed, limiter
on and off: the measured hand speed on the tick before the touch [m/s], the peak force on the
obstacle [N] against the quasi-static limit, tilt [deg], slip and lift [cm], and whether the
base held (tilt < 5 deg, slip < 2 cm, lift < 1 cm).

Run: ``.venv/bin/python benchmarks/bump_speed.py [--robots spot-arm ...] [--json F]``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from pathlib import Path

from steadyarm.robot.builtin import BUILTIN_ROBOTS
from steadyarm.sim.free_motion_sweep import FreeMotionRun, pairs, run_bump, run_cases

SPEEDS = (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8)
"""Planned hand speeds at the touch [m/s]."""


def fmt(r: FreeMotionRun) -> str:
    """Touch speed, peak force against the limit, tilt / slip / lift of a run."""
    speed = "no touch" if r.touch_speed_m_s is None else f"{r.touch_speed_m_s:.2f} m/s"
    return (
        f"{speed}, {r.peak_force_n:.0f} / {r.limit_n:.0f} N, {r.tilt_deg:.1f} deg / "
        f"{100 * r.slip_m:.1f} / {100 * r.lift_m:.1f} cm"
    )


def main() -> int:
    """Run the sweep in parallel processes and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robots", nargs="+", default=list(BUILTIN_ROBOTS))
    ap.add_argument("--json", type=Path, help="write every run as JSON here")
    args = ap.parse_args()
    grid = itertools.product(args.robots, SPEEDS, (True, False))
    runs = run_cases([(run_bump, c) for c in grid], desc="bumps")
    if args.json:
        args.json.write_text(json.dumps([r.to_json() for r in runs], indent=1))
    print(
        "| robot | planned [m/s] | off: speed, peak / limit, tilt / slip / lift | "
        "on: speed, peak / limit, tilt / slip / lift | held off / on |"
    )
    print("|---|---|---|---|---|")
    for on, off in pairs(runs):
        held = f"{'yes' if off.holds else 'no'} / {'yes' if on.holds else 'no'}"
        print(f"| {on.robot} | {on.planned_speed_m_s} | {fmt(off)} | {fmt(on)} | {held} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
