"""The stock-gain stance (claim 2): what the limiter holds against the base's first failure.

spot-arm on the MuJoCo Menagerie's stock leg gains (kp 500 N m/rad, kv 40), the arm forward at
``fwd_075`` (the end effector 0.75 m ahead of the base origin), the library told only the leg
joints' gain (``leg_joint_stiffness: 500``) and a displacement bound (2 cm, 0.087 rad), f_min
15 N, k 8. Three tasks: a wall push (+x), a handle pull (-x) and a wall push sideways (+y).

For each floor friction and the friction the limiter is told, and each ``limit_fraction``: the
scenario run with the limiter on (held?, tilt, slip, the sustained force and the model's limit
along it), and first-failure ramps on the same stance and floor (the end effector's force rising
from 0 to 516 N over 5 s after 1 s, until a foot lifts 1 cm, slips 2 cm or the base tilts 5 deg).
Printed: the sustained force over first failure, and over the model's limit.

Run: ``MUJOCO_GL=osmesa .venv/bin/python benchmarks/stock_gains.py [--quick]`` (27 runs and 6
ramps, about 3 minutes on 2 cores; ``--quick``: told = floor = 0.6 and 0.8, limit_fraction 0.85).
"""

from __future__ import annotations

import argparse
import math
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
from compliance_vs_physics import CRITERIA, FWD_075, leg_damping, poses
from tqdm import tqdm

from steadyarm.robot import load_robot
from steadyarm.sim import SceneOptions, build_scene, settle
from steadyarm.sim.force_ramp import ForceRamp, run_force_ramp
from steadyarm.sim.runner import run_scenario
from steadyarm.sim.scenario import scenario_from_dict
from steadyarm.sim.stance import StanceGains

CASES = {
    "push": ("push-wall", (1.0, 0.0, 0.0)),
    "pull": ("pull-handle", (-1.0, 0.0, 0.0)),
    "side": ("push-wall", (0.0, 1.0, 0.0)),
}
"""Task and the end effector's force direction on the world [-]."""
RAMP_PEAK = 516.3
"""Peak of the first-failure ramps [N]: twice the rigid +x limit at this pose (friction 0.6)."""
SETTINGS = ((0.6, 0.6), (0.8, 0.8), (0.6, 0.8))
"""(told friction, floor friction) [-]."""
FRACTIONS = (0.85, 0.95, 1.0)


def scenario(case: str, told: float, floor: float, fraction: float) -> dict[str, Any]:
    """The scenario mapping of one run (as a YAML file would give it)."""
    kind, direction = CASES[case]
    task: dict[str, Any] = {"kind": kind, "direction": list(direction), "ramp_time": 1.5}
    if kind == "push-wall":
        task.update(wall_distance=0.08, target_depth=0.25, push_force=150.0)
    else:
        task.update(pull_distance=0.3, pull_force=100.0)
    return {
        "name": f"stock-gains-{case}",
        "robot": "spot-arm",
        "task": task,
        "friction": told,
        "min_normal_force": 15.0,
        "duration": 4.0,
        "settle_time": 0.5,
        "seed": 0,
        "limiter": {"enabled": True, "limit_fraction": fraction, "projection": "task"},
        "start_pose": {"pose": "reach", "joints": dict(FWD_075)},
        "stance_gains": "menagerie",
        "leg_joint_stiffness": 500,
        "max_base_displacement": [0.02, 0.087],
        "faults": [{"kind": "friction", "true_friction": floor}],
    }


def run_one(job: tuple[str, float, float, float]) -> dict[str, Any]:
    """One scenario run's metrics."""
    case, told, floor, fraction = job
    m = run_scenario(scenario_from_dict(scenario(case, told, floor, fraction))).metrics
    return {
        "failed": m.failed,
        "tilt": m.max_tilt_deg,
        "slip": m.max_foot_slip_m,
        "lift": m.max_foot_lift_m,
        "held": m.sustained_ee_force_N,
        "limit": m.quasi_static_limit_N,
    }


def first_failures(floor: float) -> dict[str, float]:
    """First-failure force per case on a floor of friction ``floor`` [N] (NaN: none)."""
    robot = load_robot("spot-arm")
    scene = build_scene(robot, SceneOptions(friction=floor, actuator_limits=False))
    q = settle(scene, poses(robot)["fwd_075"])
    gains = StanceGains(leg_kp=500.0, leg_kv=leg_damping(500.0))  # the Menagerie's kv 40
    out = {}
    for case, (_, d) in CASES.items():
        ramp = ForceRamp(np.array(d), RAMP_PEAK, 1.0, 5.0)
        r = run_force_ramp(scene, q, ramp, criteria=CRITERIA, gains=gains)
        out[case] = r.failure_force if r.failed else math.nan
    return out


def main(argv: list[str] | None = None) -> None:
    """Run the grid in parallel processes, print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="told = floor, limit_fraction 0.85")
    args = ap.parse_args(argv)
    settings = SETTINGS[:2] if args.quick else SETTINGS
    fractions = FRACTIONS[:1] if args.quick else FRACTIONS
    floors = sorted({floor for _, floor in settings})
    jobs = [(c, t, f, lf) for t, f in settings for c in CASES for lf in fractions]
    with ProcessPoolExecutor(max_workers=2) as pool:
        ramps = dict(zip(floors, pool.map(first_failures, floors), strict=True))
        runs = list(tqdm(pool.map(run_one, jobs), total=len(jobs), desc="runs", unit="run"))
    for floor in floors:
        print(
            f"first failure, floor {floor}: "
            + ", ".join(f"{c} {ramps[floor][c]:.1f} N" for c in CASES)
        )
    print()
    print("| told / floor | case | limit_fraction | verdict | held [N] | / first failure | "
          "/ model limit | tilt [deg] | slip [cm] | lift [cm] |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (case, told, floor, lf), r in zip(jobs, runs, strict=True):
        ff = ramps[floor][case]
        print(
            f"| {told} / {floor} | {case} | {lf} | {'FAILED' if r['failed'] else 'held'} | "
            f"{r['held']:.1f} | {r['held'] / ff:.3f} | {r['held'] / r['limit']:.3f} | "
            f"{r['tilt']:.1f} | {100 * r['slip']:.2f} | {100 * r['lift']:.2f} |"
        )


if __name__ == "__main__":
    main()
