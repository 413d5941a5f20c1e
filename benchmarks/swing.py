"""Free-motion swings, limiter on against off: is the base ever worse with the limiter?

For each built-in robot, swing frequency and amplitude, ``fast-swing`` runs limiter on and off
(:mod:`steadyarm.sim.free_motion_sweep`: side to side +-A, up and down +-A/3 at twice the rate,
nothing touched). Printed per case: tilt [deg], slip [cm], lift [cm] on and off; the ticks that
reported contact (each a false one); the share of ticks the limiter scaled; how far the task
clock fell behind (the swing the limiter allowed was slower than planned).

Run: ``.venv/bin/python benchmarks/swing.py [--quick] [--robots spot-arm ...] [--json F]``;
exit 1 where the limiter is worse than off, fails where off holds, or sees a contact.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from pathlib import Path

from steadyarm.robot.builtin import BUILTIN_ROBOTS
from steadyarm.sim.free_motion_sweep import FreeMotionRun, pairs, run_cases, run_swing

FREQUENCIES = (1.25, 1.5, 1.75, 2.0)
"""Swing frequencies [Hz]."""
AMPLITUDES = (0.12, 0.175, 0.22)
"""Half swings along world y [m]."""


def fmt(r: FreeMotionRun) -> str:
    """Tilt / slip / lift of a run."""
    return f"{r.tilt_deg:.1f} deg / {100 * r.slip_m:.1f} / {100 * r.lift_m:.1f} cm"


def main() -> int:
    """Run the grid in parallel processes, print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robots", nargs="+", default=list(BUILTIN_ROBOTS))
    ap.add_argument("--quick", action="store_true", help="spot-arm at 1.75 Hz only")
    ap.add_argument("--json", type=Path, help="write every run as JSON here")
    args = ap.parse_args()
    robots = ["spot-arm"] if args.quick else args.robots
    freqs = (1.75,) if args.quick else FREQUENCIES
    grid = itertools.product(robots, freqs, AMPLITUDES, (True, False))
    runs = run_cases([(run_swing, c) for c in grid], desc="swings")
    if args.json:
        args.json.write_text(json.dumps([r.to_json() for r in runs], indent=1))
    print(
        "| robot | Hz | A [m] | off: tilt / slip / lift | on: tilt / slip / lift | "
        "contact ticks on | scaled | clock lag [s] | verdict |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    bad = 0
    for on, off in pairs(runs):
        w = on.worse_than(off)
        verdict = ("on holds" if on.holds else "on fails") + (
            ", off holds" if off.holds else ", off fails"
        )
        if w:
            verdict += f", **on worse: {'/'.join(w)}**"
        bad += bool(w or (off.holds and not on.holds) or on.contact_ticks)
        print(
            f"| {on.robot} | {on.frequency_hz} | {on.amplitude_m} | {fmt(off)} | {fmt(on)} | "
            f"{on.contact_ticks} | {100 * on.scaled_share:.0f} % | {on.clock_lag_s:.2f} | "
            f"{verdict} |"
        )
    print(f"\n{bad} case(s) where the limiter is worse, fails where off holds, or sees contact")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
