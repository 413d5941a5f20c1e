"""Compliance versus physics: the model's limit, told only the leg gains, against first failure.

For leg gains from 500 to 5000 N m/rad (the Menagerie's stock Spot gains to today's stiff
stance), spot-arm at its named poses (and ``fwd_075``, the arm forward with the end effector
0.75 m ahead of the base origin), and six world directions, the end effector pushes the world
with a force rising from 0 to twice the rigid quasi-static limit over 5 s (after 1 s of
settling) until the base first fails: a foot lifts more than 1 cm, slips more than 2 cm, or
the base tilts more than 5 deg (the thresholds a run must stay within to "hold").

The model (``torque_limit_model(...).ee_force_limits()`` base limit) is told what a user knows:
the friction, the leg joints' gain (``leg_joint_stiffness = kp``) and the displacement bound
``max_base_displacement = (0.02 m, 5 deg)``, the same thresholds the physics is judged by. No
foot stiffness, no contact compliance. Printed per run: first failure, the model's limit, the
rigid limit (no compliance), their ratios; then per gain and overall min / median / max of
model / failure (1: exact, above 1: the model allows more than the base holds).

The limit above is the model's at the start pose. The limiter re-evaluates the model where the
base is (every base tick, on the stance it set): so each ramp also gives the *tracked* limit,
the force at which the ramp first reaches the model evaluated at the ramp's current state
(:func:`tracked_limit`, as a limiter would stop it), over the first failure.

Run: ``.venv/bin/python benchmarks/compliance_vs_physics.py [--quick] [--gains 500 5000]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time

import numpy as np
from tqdm import tqdm

from steadyarm import StanceParams, torque_limit_model
from steadyarm.errors import InfeasibleBaseError
from steadyarm.robot import Robot, load_robot
from steadyarm.sim import SceneOptions, build_scene, settle
from steadyarm.sim.force_ramp import FailureCriteria, ForceRamp, RampResult, run_force_ramp
from steadyarm.sim.stance import StanceGains
from steadyarm.stabilizer.base_evaluator import BaseEvaluator
from steadyarm.stabilizer.torque_modeler import AXES, TorqueModeler

DIRECTIONS = AXES
"""The six world directions, from the model's own table."""
FRICTION = 0.6
MIN_NORMAL_FORCE = 0.0
CRITERIA = FailureCriteria(lift=0.01, slip=0.02, tilt_deg=5.0)
BOUND = (CRITERIA.slip, math.radians(CRITERIA.tilt_deg))
"""The displacement bound the library is told: the physics' slip [m] and tilt [rad]."""
GAINS = (500.0, 1000.0, 2000.0, 5000.0)
FWD_075 = {"arm_sh1": -1.85, "arm_el0": 2.58, "arm_wr0": -0.73}
"""``reach`` with the end effector 0.75 m ahead of the base origin, gripper level."""


def leg_damping(kp: float) -> float:
    """Leg kv [N m s/rad] for a kp: 40 at 500 (Menagerie), 150 at 5000 (stiff), geometric."""
    return 40.0 * (kp / 500.0) ** (math.log(150.0 / 40.0) / math.log(10.0))


def poses(robot: Robot) -> dict[str, np.ndarray]:
    """The robot's named poses and ``fwd_075``."""
    out = {name: robot.pose(name) for name in robot.pose_names}
    q = robot.pose("reach")
    for joint, value in FWD_075.items():
        q[robot.model.joints[robot.model.getJointId(joint)].idx_q] = value
    out["fwd_075"] = q
    return out


def stance_of(kp: float | None) -> StanceParams:
    """What the model is told: friction, f_min and, with a gain ``kp``, the compliance."""
    stance = StanceParams(friction=FRICTION, min_normal_force=MIN_NORMAL_FORCE)
    if kp is not None:
        stance = dataclasses.replace(stance, leg_joint_stiffness=kp, max_base_displacement=BOUND)
    return stance


def limits(robot: Robot, q: np.ndarray, kp: float | None) -> dict[str, float]:
    """Base limit per direction [N]: with the compliance of gain ``kp``, or rigid (None)."""
    model = torque_limit_model(robot, q, stance_of(kp))
    return {k: float(v["base_limit_N"]) for k, v in model.ee_force_limits().items()}


TRACK_FROM = 0.5
"""Tracked limits are evaluated once the force passes this fraction of the start limit [-]."""


def tracked_limit(
    robot: Robot, kp: float, res: RampResult, direction: str, start_limit: float
) -> float:
    """Force at which the ramp first reaches the model evaluated where the base is [N].

    One base evaluator for the ramp, as a limiter keeps it: its stance set at the first sample
    after settling and rebuilt when a foot moves more than ``foot_tolerance``. Interpolated
    between the 10 ms samples; NaN when the ramp never reaches it.
    """
    modeler = TorqueModeler(robot, BaseEvaluator(robot, stance_of(kp)))
    after = np.flatnonzero(res.trace_time >= res.ramp.settle_time)
    previous: tuple[float, float] | None = None
    for j, i in enumerate(after):
        force = float(res.trace_force[i])
        if j > 0 and force < TRACK_FROM * start_limit:
            continue
        try:
            model = modeler.build(robot.evaluate(res.trace_q[i]))
            limit = float(model.ee_force_limits()[direction]["base_limit_N"])
        except InfeasibleBaseError:
            limit = 0.0
        if j > 0 and force >= limit:
            if previous is None:
                return force
            f0, gap0 = previous  # gap = limit - force, > 0 before the crossing
            return f0 + (force - f0) * gap0 / (gap0 - (limit - force))
        previous = (force, limit - force) if j > 0 else None
    return math.nan


def main(argv: list[str] | None = None) -> None:
    """Run every case, print a line each and the summary table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gains", nargs="*", type=float, default=list(GAINS))
    parser.add_argument("--quick", action="store_true", help="0.5 s settle, 3 s ramp")
    args = parser.parse_args(argv)
    settle_time, ramp_time = (0.5, 3.0) if args.quick else (1.0, 5.0)
    robot = load_robot("spot-arm")
    scene = build_scene(robot, SceneOptions(friction=FRICTION, actuator_limits=False))
    cases = [(kp, name, q) for kp in args.gains for name, q in poses(robot).items()]
    lines: list[str] = []
    ratios: dict[float, list[float]] = {kp: [] for kp in args.gains}
    tracked_ratios: dict[float, list[float]] = {kp: [] for kp in args.gains}
    wall0 = time.perf_counter()
    with tqdm(total=len(cases) * len(DIRECTIONS), desc="ramps", unit="run") as bar:
        for kp, name, q0 in cases:
            q = settle(scene, q0)
            rigid, model = limits(robot, q, None), limits(robot, q, kp)
            gains = StanceGains(leg_kp=kp, leg_kv=leg_damping(kp))
            for dname, d in DIRECTIONS.items():
                ramp = ForceRamp(d, 2.0 * rigid[dname], settle_time, ramp_time)
                res = run_force_ramp(scene, q, ramp, criteria=CRITERIA, gains=gains)
                bar.update()
                fail = res.failure_force if res.failed else math.nan
                why = f"{res.reason} {res.foot}" if res.foot is not None else str(res.reason)
                ratio = model[dname] / fail
                tracked = tracked_limit(robot, kp, res, dname, model[dname])
                if res.failed:
                    ratios[kp].append(ratio)
                    tracked_ratios[kp].append(tracked / fail)
                lines.append(
                    f"{kp:6.0f} {name:8s} {dname:3s} {fail:8.1f} {model[dname]:9.1f} "
                    f"{rigid[dname]:9.1f} {ratio:8.3f} {rigid[dname] / fail:8.3f} "
                    f"{tracked:9.1f} {tracked / fail:9.3f}  {why}"
                )
    wall = time.perf_counter() - wall0
    print(
        f"spot-arm, friction {FRICTION} (floor and model), f_min {MIN_NORMAL_FORCE:g} N; ramp "
        f"0 -> 2 x rigid limit over {ramp_time} s after {settle_time} s; failure: lift > "
        f"{100 * CRITERIA.lift:g} cm, slip > {100 * CRITERIA.slip:g} cm, tilt > "
        f"{CRITERIA.tilt_deg:g} deg; model told leg_joint_stiffness = kp and "
        f"max_base_displacement = ({BOUND[0]:g} m, {BOUND[1]:.4f} rad)"
    )
    header = (
        f"{'kp':>6s} {'pose':8s} {'dir':3s} {'fail [N]':>8s} {'model [N]':>9s} "
        f"{'rigid [N]':>9s} {'model/f':>8s} {'rigid/f':>8s} {'track [N]':>9s} "
        f"{'tracked/f':>9s}  failure"
    )
    print(header)
    print("-" * len(header))
    print("\n".join(lines))
    for what, table in (("model/failure", ratios), ("tracked/failure", tracked_ratios)):
        summary(what, table)
    print(f"\nwall time {wall:.0f} s")


def summary(what: str, ratios: dict[float, list[float]]) -> None:
    """Per gain and overall min / median / max of ``ratios``."""
    title = f"{'kp [N m/rad]':>12s} {'runs':>5s} {'min':>6s} {'median':>6s} {'max':>6s}"
    print(f"\n{title}  {what}")
    everything: list[float] = []
    for kp, r in ratios.items():
        everything += r
        if r:
            a = np.array(r)
            print(f"{kp:12.0f} {len(a):5d} {a.min():6.3f} {np.median(a):6.3f} {a.max():6.3f}")
    if everything:
        a = np.array(everything)
        print(f"{'all':>12s} {len(a):5d} {a.min():6.3f} {np.median(a):6.3f} {a.max():6.3f}")


if __name__ == "__main__":
    main()
