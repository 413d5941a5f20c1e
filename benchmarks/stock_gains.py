"""The stock-gain stance (claim 2): what the limiter holds against the base's first failure.

spot-arm on the MuJoCo Menagerie's stock leg gains (kp 500 N m/rad, kv 40), the arm forward at
``fwd_075`` (the end effector 0.75 m ahead of the base origin), the library told only the leg
joints' gain (``leg_joint_stiffness: 500``) and a displacement bound (2 cm, 0.087 rad), f_min
15 N, k 8. Three tasks: a wall push (+x), a handle pull (-x) and a wall push sideways (+y).

For each floor friction and the friction the limiter is told, and each ``limit_fraction`` kept
always (and the default: 0.85 rising to ``rest_limit_fraction`` 1.0, the whole limit once the
base has settled, :mod:`steadyarm.limiter.rest_margin`): the scenario run (6 s) with the
limiter on (held?, tilt, slip, the sustained force and the model's limit along it). Two first
failures on the same stance and floor, neither from the library's model:

- the ramp's: the end effector's force rising from 0 to 516 N over 5 s after 1 s (applied at
  the hand, the arm holding its pose), until a foot lifts 1 cm, slips 2 cm or the base tilts
  5 deg;
- the task's: the same task with the limiter off and its force held constant (the wall push's
  impedance target at the wall, the pull's at the handle, each with a feed-forward force F),
  judged as a run is (held: tilt < 5 deg, slip < 2 cm, lift < 1 cm over the run); F bisected
  between a force that holds and one that fails, to :data:`TASK_RESOLUTION`.

Printed: the sustained force over each first failure, and over the model's limit. Then shoves:
the push and side push on the 0.8 floor told 0.6, a 60 N push on the base along +-x and +-y for
0.2 s at 4 s (the rest fraction has risen by then), 7 s runs, with and without the rest
fraction: does the fraction drop, and is the base worse off with it?

Run: ``MUJOCO_GL=osmesa .venv/bin/python benchmarks/stock_gains.py [--quick]`` (36 runs, 6 ramps,
about 40 bisection runs and 16 shoves, about 3 minutes on 2 cores; ``--quick``: told = floor =
0.6 and 0.8, limit_fraction 0.85 with and without the rest fraction).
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
LIMITS: tuple[tuple[float, float | None], ...] = (
    (0.85, 0.85),
    (0.95, 0.95),
    (1.0, 1.0),
    (0.85, None),
)
"""(limit_fraction, rest_limit_fraction) of the limiter runs [-]: a rest fraction equal to
limit_fraction keeps that share always; None is the library's default under claim 2's bound
(:func:`steadyarm.params.default_rest_fraction`: 1.0 on top of 0.85)."""
DURATION = 6.0
"""Length of a run after settling [s]: the rest fraction has risen by about 3 s."""
SHOVES = ((60.0, 0.0), (-60.0, 0.0), (0.0, 60.0), (0.0, -60.0))
"""Shoves on the base, world (x, y) [N], for :data:`SHOVE_TIME` at :data:`SHOVE_START`."""
SHOVE_START, SHOVE_TIME, SHOVE_DURATION = 4.0, 0.2, 7.0
"""When a shove begins [s], how long it lasts [s], and the length of those runs [s]."""
TASK_BRACKET = (0.5, 1.1)
"""The task's bisection starts between these fractions of the ramp's first failure [-]."""
TASK_RESOLUTION = 2.0
"""Width the task's first-failure bracket is bisected down to [N]."""


def scenario(
    case: str, told: float, floor: float, limits: tuple[float, float | None]
) -> dict[str, Any]:
    """The scenario mapping of one run (as a YAML file would give it)."""
    kind, direction = CASES[case]
    task: dict[str, Any] = {"kind": kind, "direction": list(direction), "ramp_time": 1.5}
    if kind == "push-wall":
        task.update(wall_distance=0.08, target_depth=0.25, push_force=150.0)
    else:
        task.update(pull_distance=0.3, pull_force=100.0)
    out: dict[str, Any] = {
        "name": f"stock-gains-{case}",
        "robot": "spot-arm",
        "task": task,
        "friction": told,
        "min_normal_force": 15.0,
        "duration": DURATION,
        "settle_time": 0.5,
        "seed": 0,
        "limiter": {"enabled": True, "limit_fraction": limits[0], "projection": "task"},
        "start_pose": {"pose": "reach", "joints": dict(FWD_075)},
        "stance_gains": "menagerie",
        "leg_joint_stiffness": 500,
        "max_base_displacement": [0.02, 0.087],
        "faults": [{"kind": "friction", "true_friction": floor}],
    }
    if limits[1] is not None:
        out["limiter"]["rest_limit_fraction"] = limits[1]
    return out


def constant_task(case: str, floor: float, force: float) -> dict[str, Any]:
    """The task with the limiter off and a constant force ``force`` [N] (the task's failure)."""
    s = scenario(case, FRICTION_TOLD_OFF, floor, (1.0, 1.0))
    s["limiter"] = {"enabled": False}
    if "push_force" in s["task"]:
        s["task"].update(push_force=force, target_depth=0.0)
    else:
        s["task"].update(pull_force=force, pull_distance=0.0)
    return s


FRICTION_TOLD_OFF = 0.6
"""Friction the model of a limiter-off run is told: it serves the metrics only [-]."""


def task_failure(job: tuple[str, float, float]) -> tuple[float, float]:
    """The task's first failure: (largest force that held, smallest that failed) [N].

    ``job``: (case, floor friction, the ramp's first failure [N]). NaN in the first place when
    the bracket's low end fails too, in the second when its high end holds.
    """
    case, floor, ramp = job
    lo, hi = (f * ramp for f in TASK_BRACKET)

    def fails(force: float) -> bool:
        return bool(
            run_scenario(scenario_from_dict(constant_task(case, floor, force))).metrics.failed
        )

    if fails(lo):
        return math.nan, lo
    if not fails(hi):
        return hi, math.nan
    while hi - lo > TASK_RESOLUTION:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if fails(mid) else (mid, hi)
    return lo, hi


def shoved(job: tuple[str, tuple[float, float], float | None]) -> dict[str, Any]:
    """A run on the 0.8 floor told 0.6 shoved by ``(fx, fy)`` [N]: metrics, fractions."""
    case, (fx, fy), rest = job
    s = scenario(case, 0.6, 0.8, (0.85, rest))
    s["duration"] = SHOVE_DURATION
    s["faults"].append(
        {"kind": "shove", "force": [fx, fy, 0.0], "start": SHOVE_START, "duration": SHOVE_TIME}
    )
    r = run_scenario(scenario_from_dict(s))
    m, tr = r.metrics, r.trace
    assert tr.limit_fraction is not None
    i = int(np.searchsorted(tr.t, SHOVE_START))
    return {
        "failed": m.failed,
        "tilt": m.max_tilt_deg,
        "slip": m.max_foot_slip_m,
        "held": m.sustained_ee_force_N,
        "before": float(tr.limit_fraction[i - 1]),
        "after": float(np.nanmin(tr.limit_fraction[i : i + round(0.3 / (tr.t[1] - tr.t[0]))])),
    }


def run_one(job: tuple[str, float, float, tuple[float, float | None]]) -> dict[str, Any]:
    """One scenario run's metrics."""
    case, told, floor, limits = job
    m = run_scenario(scenario_from_dict(scenario(case, told, floor, limits))).metrics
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
    ap.add_argument("--quick", action="store_true", help="told = floor, 0.85 and 0.85 + rest")
    args = ap.parse_args(argv)
    settings = SETTINGS[:2] if args.quick else SETTINGS
    limits = (LIMITS[0], LIMITS[-1]) if args.quick else LIMITS
    floors = sorted({floor for _, floor in settings})
    jobs = [(c, t, f, lim) for t, f in settings for c in CASES for lim in limits]
    with ProcessPoolExecutor(max_workers=2) as pool:
        ramps = dict(zip(floors, pool.map(first_failures, floors), strict=True))
        bisect = [(c, f, ramps[f][c]) for f in floors for c in CASES]
        shoves = [(c, f, rest) for c in ("push", "side") for f in SHOVES for rest in (0.85, None)]
        runs_f = pool.map(run_one, jobs)
        tasks_f = pool.map(task_failure, bisect)
        shoves_f = pool.map(shoved, shoves)
        runs = list(tqdm(runs_f, total=len(jobs), desc="runs", unit="run"))
        brackets = list(tqdm(tasks_f, total=len(bisect), desc="task failures", unit="case"))
        shaken = list(tqdm(shoves_f, total=len(shoves), desc="shoves", unit="run"))
    tasks = {(c, f): b for (c, f, _), b in zip(bisect, brackets, strict=True)}
    print("| floor | case | ramp's first failure [N] | task's: held / failed [N] |")
    print("|---|---|---|---|")
    for c, f, ramp in bisect:
        held, failed = tasks[c, f]
        print(f"| {f} | {c} | {ramp:.1f} | {held:.1f} / {failed:.1f} |")
    print()
    print("| told / floor | case | limit_fraction | verdict | held [N] | / ramp's failure | "
          "/ task's failure | / model limit | tilt [deg] | slip [cm] | lift [cm] |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for (case, told, floor, (lf, rest)), r in zip(jobs, runs, strict=True):
        ff = ramps[floor][case]
        task = 0.5 * sum(tasks[case, floor])  # the bracket's middle
        lim = f"{lf}" if rest == lf else f"{lf}, {rest or 'default'} at rest"
        print(
            f"| {told} / {floor} | {case} | {lim} | {'FAILED' if r['failed'] else 'held'} | "
            f"{r['held']:.1f} | {r['held'] / ff:.3f} | {r['held'] / task:.3f} | "
            f"{r['held'] / r['limit']:.3f} | "
            f"{r['tilt']:.1f} | {100 * r['slip']:.2f} | {100 * r['lift']:.2f} |"
        )

    print()
    print("| case | shove (x, y) [N] | rest fraction | verdict | held [N] | fraction before / "
          "after | tilt [deg] | slip [cm] |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|")
    for (case, (fx, fy), rest), r in zip(shoves, shaken, strict=True):
        print(
            f"| {case} | ({fx:g}, {fy:g}) | {'-' if rest == 0.85 else rest or 'default'} | "
            f"{'FAILED' if r['failed'] else 'held'} | {r['held']:.1f} | "
            f"{r['before']:.2f} / {r['after']:.2f} | {r['tilt']:.2f} | {100 * r['slip']:.2f} |"
        )


if __name__ == "__main__":
    main()
