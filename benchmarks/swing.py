"""Free-motion swings, limiter on against off: is the base ever worse with the limiter?

For each built-in robot, swing frequency and amplitude, the shipped ``fast-swing`` scenario runs
twice on the same scene, limiter on and off: the hand swings side to side (world y, +-A) and up
and down at twice the rate (+-A/3: ``rise`` 1/3), nothing touched. Printed per case: tilt
[deg], slip [cm], lift [cm] on and off; the ticks that reported contact (each one false: nothing
is touched); the share of ticks the free-motion limiter scaled; how far the task's clock fell
behind (the swing the limiter allowed was slower than planned).

Criteria (issue 12): *holds* = tilt < 5 deg, slip < 2 cm, lift < 1 cm; *worse* = on exceeds off
by more than 10 % + 0.5 deg (tilt) or 10 % + 2 mm (slip, lift).

Run: ``.venv/bin/python benchmarks/swing.py [--quick] [--robots spot-arm ...] [--json F]``.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import itertools
import json
import os
import sys
from pathlib import Path
from typing import Any

from tqdm import tqdm

from steadyarm.robot.builtin import BUILTIN_ROBOTS
from steadyarm.sim.runner import Runner
from steadyarm.sim.scenario import scenario_dir, scenario_from_dict
from steadyarm.yaml_file import read_yaml

FREQUENCIES = (1.25, 1.5, 1.75, 2.0)
"""Swing frequencies [Hz]."""
AMPLITUDES = (0.12, 0.175, 0.22)
"""Half swings along world y [m]."""
RISE = 1.0 / 3.0
"""Vertical half swing at twice the frequency, as a share of the amplitude [-]."""
HOLD = {"tilt": 5.0, "slip": 2.0, "lift": 1.0}
"""Holds below these: tilt [deg], slip [cm], lift [cm]."""
WORSE_ABS = {"tilt": 0.5, "slip": 0.2, "lift": 0.2}
"""Worse beyond 10 % plus these: tilt [deg], slip [cm], lift [cm]."""


def run_case(robot: str, frequency: float, amplitude: float, limiter: bool) -> dict[str, Any]:
    """One swing run; the base metrics, the false contacts and the limiter's work."""
    raw = read_yaml(scenario_dir() / "fast-swing.yaml", "scenario")
    raw["robot"] = robot
    raw["task"] = {**raw["task"], "frequency": frequency, "amplitude": amplitude, "rise": RISE}
    raw["limiter"] = {**raw["limiter"], "enabled": limiter}
    runner = Runner(scenario_from_dict(raw))
    result = runner.run()
    m, tr = result.metrics, result.trace
    return {
        "robot": robot,
        "frequency_hz": frequency,
        "amplitude_m": amplitude,
        "limiter": "on" if limiter else "off",
        "tilt": m.max_tilt_deg,
        "slip": 100 * m.max_foot_slip_m,
        "lift": 100 * m.max_foot_lift_m,
        "contact_ticks": int(tr.detected_contact.sum()),
        "scaled_share": float(tr.adjusted.mean()) if limiter else 0.0,
        "clock_lag_s": runner.clock.lag,
    }


def holds(r: dict[str, Any]) -> bool:
    """Tilt, slip and lift under :data:`HOLD`."""
    return all(r[k] < v for k, v in HOLD.items())


def worse(on: dict[str, Any], off: dict[str, Any]) -> list[str]:
    """The metrics in which the limiter-on run is worse than off beyond the tolerance."""
    return [k for k, a in WORSE_ABS.items() if on[k] > 1.1 * off[k] + a]


def main() -> int:
    """Run the grid in parallel processes, print the table; exit 1 where on is worse."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robots", nargs="+", default=list(BUILTIN_ROBOTS))
    ap.add_argument("--quick", action="store_true", help="spot-arm at 1.75 Hz only")
    ap.add_argument("--json", type=Path, help="write every run as JSON here")
    ap.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    args = ap.parse_args()
    robots = ["spot-arm"] if args.quick else args.robots
    freqs = (1.75,) if args.quick else FREQUENCIES
    cases = list(itertools.product(robots, freqs, AMPLITUDES, (True, False)))
    results: dict[tuple[str, float, float, bool], dict[str, Any]] = {}
    with cf.ProcessPoolExecutor(args.workers) as pool:
        futures = {pool.submit(run_case, *c): c for c in cases}
        for f in tqdm(cf.as_completed(futures), total=len(cases), desc="swings", unit="run"):
            results[futures[f]] = f.result()
    if args.json:
        args.json.write_text(json.dumps(list(results.values()), indent=1))
    print(
        "| robot | Hz | A [m] | off: tilt / slip / lift | on: tilt / slip / lift | "
        "contact ticks on | scaled | clock lag [s] | verdict |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    bad = 0
    for robot, fr, amp in itertools.product(robots, freqs, AMPLITUDES):
        on, off = results[(robot, fr, amp, True)], results[(robot, fr, amp, False)]
        w = worse(on, off)
        verdict = "on holds" if holds(on) else "on fails"
        verdict += ", off holds" if holds(off) else ", off fails"
        if w:
            verdict += f", **on worse: {'/'.join(w)}**"
        if w or (holds(off) and not holds(on)) or on["contact_ticks"]:
            bad += 1

        def fmt(r: dict[str, Any]) -> str:
            return f"{r['tilt']:.1f} deg / {r['slip']:.1f} / {r['lift']:.1f} cm"

        print(
            f"| {robot} | {fr} | {amp} | {fmt(off)} | {fmt(on)} | {on['contact_ticks']} | "
            f"{100 * on['scaled_share']:.0f} % | {on['clock_lag_s']:.2f} | {verdict} |"
        )
    print(f"\n{bad} case(s) where the limiter is worse, fails where off holds, or sees contact")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
