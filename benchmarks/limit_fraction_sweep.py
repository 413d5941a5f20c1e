"""How much of the quasi-static limit the arm may use: a sweep of ``limit_fraction`` in MuJoCo.

Runs the contact scenarios on a robot with the limiter on at several fractions and prints, per
run, whether the base held, the largest body tilt, foot lift and slip, and the share of the
quasi-static limit the end effector sustained. The default fraction is the largest one at which
every run holds with margin (no lift over 5 mm, no slip over 1 cm).

Run: ``.venv/bin/python benchmarks/limit_fraction_sweep.py [--robot spot-arm] [--projection task]``.
"""

from __future__ import annotations

import argparse
import dataclasses

from tqdm import tqdm

from steadyarm.sim.runner import run_scenario
from steadyarm.sim.scenario import load_scenario, scenario_dir

SCENARIOS = ("push-wall", "pull-handle", "surprise-bump")
FRACTIONS = (1.0, 0.95, 0.9, 0.85, 0.8)


def main(argv: list[str] | None = None) -> None:
    """Run the sweep and print a table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="spot-arm")
    parser.add_argument("--projection", default="task", choices=("task", "euclidean"))
    args = parser.parse_args(argv)
    jobs = []
    for name in SCENARIOS:
        base = load_scenario(scenario_dir() / f"{name}.yaml")
        base = base.on_robot(args.robot)  # with the file's robots: entry for it
        for f in FRACTIONS:
            limiter = dataclasses.replace(
                base.limiter, enabled=True, limit_fraction=f, projection=args.projection
            )
            jobs.append((name, f, dataclasses.replace(base, limiter=limiter)))
    print(f"{args.robot}, projection {args.projection}")
    print(
        f"{'scenario':14s} {'fraction':>8s} {'held':>5s} {'tilt deg':>8s} {'lift mm':>8s} "
        f"{'slip mm':>8s} {'used':>6s}"
    )
    for name, f, scenario in tqdm(jobs, desc="sweep", unit="run"):
        m = run_scenario(scenario).metrics
        tqdm.write(
            f"{name:14s} {f:8.2f} {not m.failed!s:>5s} {m.max_tilt_deg:8.2f} "
            f"{1000 * m.max_foot_lift_m:8.1f} {1000 * m.max_foot_slip_m:8.1f} "
            f"{m.limit_fraction_used:6.2f}"
        )


if __name__ == "__main__":
    main()
