"""Physics versus model: the force at which the simulated base fails against the predicted limit.

For each robot, pose and world direction, the end effector pushes on the world with a force that
rises from 0 to twice the predicted quasi-static limit over 5 s (after 1 s of settling). The base
fails when a foot lifts or slips more than 5 mm or the base tilts more than 3 deg. Printed: the
force at failure, the predicted base limit and their ratio (1 = the model is exact; below 1 the
simulated base fails earlier than predicted).

Predictions: ``torque_limit_model(...).ee_force_limits()`` base limit (the arm's actuator limits
are left out: the simulated motors are not limited) and, as a cross-check, a small LP written here
(contact forces at the foot points, 8-sided friction pyramids inscribed in the cone, every
normal force >= f_min, static balance with gravity and the reaction -F at the end-effector point).

A 5 mm slip is one foot sliding while the others hold: with ``--slip 0.02`` the same runs end
by lift-off or whole-base sliding, closer to the quasi-static limit.

``--terrain slope`` stands the robot on a 15 deg incline facing up it (the floor tilted in
MuJoCo, the model told the same ground); ``--terrain stairs`` puts its front feet (g1: its left
sole) on a 15 cm step; lift is then measured along the ground's normal.

Run: ``.venv/bin/python benchmarks/physics_vs_model.py [--quick] [--slip 0.02] [--robots ...]
[--terrain flat|slope|stairs]``.
"""

from __future__ import annotations

import argparse
import math
import time

import mujoco
import numpy as np
from scipy.optimize import linprog

from steadyarm.params import FootGround
from steadyarm.robot import GRAVITY, Robot, RobotState, load_robot
from steadyarm.sim import SceneOptions, build_scene, settle
from steadyarm.sim.balance_stance import BalanceGains
from steadyarm.sim.force_ramp import FailureCriteria, ForceRamp, run_force_ramp
from steadyarm.sim.stance import StanceGains
from steadyarm.sim.terrain import Terrain, add_to_spec, stand_on_terrain, terrain_of
from steadyarm.stabilizer.contact_surfaces import pyramid_edges, tangent_basis

DIRECTIONS = {
    "+x": np.array([1.0, 0.0, 0.0]),
    "-x": np.array([-1.0, 0.0, 0.0]),
    "+y": np.array([0.0, 1.0, 0.0]),
    "-y": np.array([0.0, -1.0, 0.0]),
    "-z": np.array([0.0, 0.0, -1.0]),
}
FRICTION = 0.6
MIN_NORMAL_FORCE = 0.0
CASES = {
    "spot-arm": ("reach", "home"),
    "b1-z1": (None,),
    "anymal-kinova": (None,),
    "g1": (None,),
}


def lp_limit(
    state: RobotState,
    points: np.ndarray,
    direction: np.ndarray,
    mu: float,
    f_min: float,
    sides: int = 8,
    normal: np.ndarray | None = None,
) -> float:
    """Largest s with the EE exerting F = s d on the world while the feet hold [N].

    Unknowns: the pyramid-edge weights at every contact point (>= 0; a sole's four corners)
    and s (>= 0). Forces on the robot: sum_i f_i + m g - F = 0,
    sum_i p_i x f_i + c x m g - p_e x F = 0.
    """
    n = len(points)
    if normal is None:
        ang = 2 * np.pi * np.arange(sides) / sides
        edges = np.stack([mu * np.cos(ang), mu * np.sin(ang), np.ones(sides)], axis=1)  # (k, 3)
    else:  # the pyramid about the ground's normal
        edges = pyramid_edges(normal, tangent_basis(normal), mu, sides)
    cols = []
    for p in points:
        for v in edges:
            cols.append(np.concatenate([v, np.cross(p, v)]))
    d = direction / np.linalg.norm(direction)
    col_s = -np.concatenate([d, np.cross(state.ee_point, d)])  # the reaction -F on the robot
    A_eq = np.column_stack([*cols, col_s])  # (6, n k + 1)
    w = state.mass * GRAVITY
    b_eq = -np.concatenate([w, np.cross(state.com, w)])
    # each foot's normal force (sum of its edge weights) >= f_min
    A_ub = np.zeros((n, n * sides + 1))
    for i in range(n):
        A_ub[i, i * sides : (i + 1) * sides] = -1.0
    b_ub = -np.full(n, f_min)
    c = np.zeros(n * sides + 1)
    c[-1] = -1.0
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=(0, None), method="highs")
    if res.status == 3:
        return math.inf
    if res.status != 0:
        return math.nan
    return float(res.x[-1])


def model_limit(
    robot: Robot, q: np.ndarray, name: str, ground: FootGround | list[FootGround] | None = None
) -> float:
    """The base limit from ``steadyarm.torque_limit_model``; NaN when it is not available."""
    try:
        from steadyarm import torque_limit_model
    except ImportError:
        return math.nan
    model = torque_limit_model(
        robot, q, friction=FRICTION, min_normal_force=MIN_NORMAL_FORCE, ground=ground
    )
    return float(model.ee_force_limits()[name]["base_limit_N"])


def terrain_ground(
    robot: Robot, q: np.ndarray, terrain: str
) -> FootGround | list[FootGround] | None:
    """The ``ground`` of ``--terrain``: None (flat), a 15 deg slope, or a 15 cm step."""
    if terrain == "flat":
        return None
    if terrain == "slope":
        return FootGround.from_mapping({"slope_deg": 15.0, "azimuth_deg": 180.0})
    # the front feet, or a biped's first sole, on the step
    x = robot.evaluate(q).foot_points[:, 0]
    raised = [0] if len(x) == 2 else [i for i in range(len(x)) if x[i] > x.mean()]
    return [FootGround(height=0.15 if i in raised else 0.0) for i in range(len(x))]


def main(argv: list[str] | None = None) -> None:
    """Run every case and print one line each."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="*", default=list(CASES))
    parser.add_argument("--quick", action="store_true", help="0.5 s settle, 3 s ramp")
    parser.add_argument(
        "--slip", type=float, default=0.005, help="slip threshold [m] (0.02: whole-base sliding)"
    )
    parser.add_argument(
        "--soft",
        action="store_true",
        help="the stock Menagerie leg gains (kp 500, kv 40) instead of the stiff stance",
    )
    parser.add_argument(
        "--balance",
        action="store_true",
        help="the torque-controlled balance stance (steadyarm.sim.balance_stance) instead",
    )
    parser.add_argument(
        "--balance-frequency", type=float, default=None, help="its body-pose PD frequency [Hz]"
    )
    parser.add_argument(
        "--terrain",
        choices=("flat", "slope", "stairs"),
        default="flat",
        help="a 15 deg incline facing up it, or the front feet on a 15 cm step",
    )
    args = parser.parse_args(argv)
    gains = StanceGains(leg_kp=500.0, leg_kv=40.0) if args.soft else StanceGains()
    balance = None
    if args.balance:
        f = args.balance_frequency
        balance = BalanceGains() if f is None else BalanceGains(frequency=f)
    settle_time, ramp_time = (0.5, 3.0) if args.quick else (1.0, 5.0)
    print(
        f"friction {FRICTION}, f_min {MIN_NORMAL_FORCE} N, ramp 0 -> 2 x predicted over "
        f"{ramp_time} s after {settle_time} s; failure: lift > 5 mm, slip > "
        f"{1000 * args.slip:g} mm, tilt > 3 deg; legs "
        + (f"balance stance {balance}" if balance else f"kp {gains.leg_kp:g} kv {gains.leg_kv:g}")
    )
    header = (
        f"{'robot':14s} {'pose':15s} {'dir':3s} {'sim [N]':>8s} {'model [N]':>9s} "
        f"{'LP [N]':>8s} {'ratio':>6s}  {'failure':14s} {'loss ratio':>10s} {'arm tau/lim':>11s} "
        f"{'EE defl.':>8s} {'RTF':>5s}"
    )
    print(header)
    print("-" * len(header))
    ratios = []
    total_sim = total_wall = 0.0
    for name in args.robots:
        robot = load_robot(name)
        for pose in CASES.get(name, (None,)):
            pose_name = pose or robot.config.default_pose or "neutral"
            ground = terrain_ground(robot, robot.pose(pose), args.terrain)
            terrain = terrain_of(ground, len(robot.feet))
            planes = None if terrain.flat else terrain.foot_planes(len(robot.feet))
            try:
                q0 = stand_on_terrain(robot, robot.pose(pose), terrain)

                def edit(
                    spec: mujoco.MjSpec, r: Robot = robot, q0: np.ndarray = q0, t: Terrain = terrain
                ) -> None:
                    add_to_spec(spec, r, q0, t)

                # unlimited motors: the base is under test, not the arm's actuators
                scene = build_scene(
                    robot, SceneOptions(friction=FRICTION, actuator_limits=False), edit_spec=edit
                )
            except Exception as e:  # a robot whose scene does not build is reported, not fatal
                print(f"{name:14s} scene failed: {e}")
                continue
            q = settle(scene, q0, on_floor=planes is None)
            state = robot.evaluate(q)
            points = robot.contact_points(q)
            normal = None if ground is None or not terrain.tilted else np.array(terrain.normal)
            for dname, d in DIRECTIONS.items():
                lp = lp_limit(state, points, d, FRICTION, MIN_NORMAL_FORCE, normal=normal)
                predicted = model_limit(robot, q, dname, ground)
                if not math.isfinite(predicted):
                    predicted = lp
                if not (math.isfinite(predicted) and predicted > 0):
                    print(f"{name:14s} {pose_name:15s} {dname:3s} no finite prediction ({lp})")
                    continue
                ramp = ForceRamp(d, 2.0 * predicted, settle_time, ramp_time)
                t0 = time.perf_counter()
                res = run_force_ramp(
                    scene, q, ramp, criteria=FailureCriteria(slip=args.slip), gains=gains,
                    balance=balance, ground=planes,
                )  # fmt: skip
                total_wall += time.perf_counter() - t0
                total_sim += res.sim_time
                ratio = res.failure_force / predicted if res.failed else math.nan
                if res.failed:
                    ratios.append(ratio)
                why = f"{res.reason} foot {res.foot}" if res.foot is not None else str(res.reason)
                loss = res.contact_loss_force / predicted
                arm = float(np.max(np.abs(res.arm_torque_at_failure) / robot.torque_limits))
                print(
                    f"{name:14s} {pose_name:15s} {dname:3s} {res.failure_force:8.1f} "
                    f"{predicted:9.1f} {lp:8.1f} {ratio:6.3f}  {why:14s} {loss:10.3f} {arm:11.2f} "
                    f"{1000 * res.ee_deflection:5.1f} mm {res.real_time_factor:5.1f}"
                )
    if ratios:
        r = np.array(ratios)
        print(
            f"\nratio sim/model over {len(r)} runs: min {r.min():.3f}, median "
            f"{np.median(r):.3f}, max {r.max():.3f}"
        )
    if total_wall > 0:
        print(
            f"physics at 1 kHz: {total_sim:.1f} s simulated in {total_wall:.1f} s wall "
            f"(real-time factor {total_sim / total_wall:.1f})"
        )


if __name__ == "__main__":
    main()
