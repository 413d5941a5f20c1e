"""Foot creep under a constant side push, MuJoCo's default contact settings against the recommended.

spot-arm stands with its arm turned to the left and the hand low beside the front-left leg
(:data:`ARM_POSE`; the simulation's scene and stance controller,
:class:`~steadyarm.sim.physics.PhysicsStep`). After 0.5 s of standing the hand pushes sideways
(+y, outwards) on the world with a force that rises over 0.2 s to a share of the friction limit
``mu m g`` and is then held; the arm gets ``J^T F`` so it holds its pose and the load goes into
the feet. The pose is chosen so that 0.4 ``mu m g`` is well inside what the base can hold
(the quasi-static model's limit for this push is printed): at ``reach`` the hand is 0.9 m in
front of the centre of gravity, and the yaw moment of a side push caps the base at 0.3
``mu m g``.

The creep speed of a foot is the horizontal distance its contact point (the lowest point of the
foot sphere) moved from 1 s after the ramp to the end, divided by that time: the steady sliding,
not the soft contacts' first give. Printed for each
settings case: the mean and largest creep speed of the four feet [cm/s] and the base tilt [deg].

The contact options are written to the compiled scene model (``ContactSettings.apply``); the
rest of the scene is as the simulation builds it (friction 0.6, sphere feet of ``condim`` 3).

Run: ``.venv/bin/python benchmarks/mujoco_creep.py [--seconds 4] [--fractions 0.25 0.4]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import mujoco
import numpy as np

import steadyarm
from steadyarm.robot import Robot
from steadyarm.sim import Scene, build_scene, settle
from steadyarm.sim.contact_settings import MUJOCO_DEFAULTS, RECOMMENDED, ContactSettings
from steadyarm.sim.force_ramp import apply_ee_force
from steadyarm.sim.physics import PhysicsStep

STAND = 0.5  # [s] standing before the push
RAMP = 0.2  # [s] force rise
SKIP = 1.0  # [s] after the ramp, before the creep is measured
ARM_POSE = {"arm_sh0": 1.57, "arm_sh1": -0.5, "arm_el0": 2.0, "arm_wr0": 0.5}
"""Arm joints changed from ``reach`` [rad]: hand at about (0.29, 0.32, 0.23) m."""
PUSH = np.array([0.0, 1.0, 0.0])
"""World direction of the force the hand exerts on the world (the robot gets the opposite)."""

CASES: dict[str, ContactSettings] = {
    "MuJoCo defaults": MUJOCO_DEFAULTS,
    "recommended": RECOMMENDED,
    "noslip only": dataclasses.replace(MUJOCO_DEFAULTS, noslip_iterations=10),
    "elliptic + impratio only": dataclasses.replace(RECOMMENDED, noslip_iterations=0),
    "elliptic only": dataclasses.replace(MUJOCO_DEFAULTS, elliptic_cone=True),
}


def side_pose(robot: Robot) -> np.ndarray:
    """``reach`` with the arm turned left and the hand low (:data:`ARM_POSE`)."""
    q = robot.pose("reach")
    for name, value in ARM_POSE.items():
        q[robot.model.joints[robot.model.getJointId(name)].idx_q] = value
    return q


def creep(scene: Scene, settings: ContactSettings, force: float, hold: float) -> dict[str, float]:
    """Push with ``force`` [N] for ``hold`` [s]; the feet's creep speed [cm/s] and tilt [deg]."""
    settings.apply(scene.model)
    m, d = scene.model, scene.data
    q = settle(scene, side_pose(scene.robot))
    dt = m.opt.timestep
    arm_dofs = scene.joints.mj_dof_idx[scene.arm_joint_idx]
    jacp = np.zeros((3, m.nv))
    with PhysicsStep(scene, q, hold_arm=True) as physics:
        for _ in range(round(STAND / dt)):
            physics.step()
        physics.mark_reference()
        n_ramp, n_skip, n_hold = (round(s / dt) for s in (RAMP, SKIP, hold))
        feet_start = scene.foot_points_world()[:, :2]
        for k in range(n_ramp + n_hold):
            F = min(1.0, (k + 1) / n_ramp) * force * PUSH  # the hand on the world
            apply_ee_force(scene, -F)
            mujoco.mj_jac(m, d, jacp, None, scene.ee_point_world(), scene.ee_body_id)
            physics.step(jacp[:, arm_dofs].T @ F)  # J^T F: the arm holds its pose
            if k + 1 == n_ramp + n_skip:
                feet_start = scene.foot_points_world()[:, :2]
        travel = np.linalg.norm(scene.foot_points_world()[:, :2] - feet_start, axis=1)
        speed = travel / ((n_hold - n_skip) * dt)
        d.xfrc_applied[:] = 0.0
        return {
            "mean": 100 * float(np.mean(speed)),
            "max": 100 * float(np.max(speed)),
            "tilt": physics.tilt_deg(),
            "unstable": float(physics.unstable),
        }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=4.0, help="push held this long [s]")
    ap.add_argument("--fractions", type=float, nargs="+", default=[0.25, 0.4])
    args = ap.parse_args()
    if args.seconds <= SKIP:
        ap.error(f"--seconds must exceed the {SKIP} s skipped after the ramp")
    robot = steadyarm.load_robot("spot-arm")
    scene = build_scene(robot)
    mu = scene.options.friction
    limit_mu_w = mu * robot.mass * 9.81
    stance = steadyarm.StanceParams(friction=mu, min_normal_force=0.0)
    model = steadyarm.torque_limit_model(robot, side_pose(robot), stance)
    limit_base = model.max_base_force(PUSH)
    print(
        f"spot-arm, arm left and low: m = {robot.mass:.2f} kg, mu = {mu}, "
        f"mu m g = {limit_mu_w:.1f} N; quasi-static limit of this push {limit_base:.1f} N"
    )
    print(f"push held {args.seconds} s, creep over its last {args.seconds - SKIP:.1f} s")
    print(f"{'settings':<26}{'push [mu m g]':>16}{'mean':>12}{'max':>12}{'tilt':>9}")
    for fraction in args.fractions:
        force = fraction * limit_mu_w
        for name, settings in CASES.items():
            t0 = time.perf_counter()
            r = creep(scene, settings, force, args.seconds)
            flag = "  UNSTABLE" if r["unstable"] else ""
            print(
                f"{name:<26}{fraction:>6.2f} ({force:5.1f} N){r['mean']:>8.4f} cm/s"
                f"{r['max']:>8.4f} cm/s{r['tilt']:>6.2f} deg  ({time.perf_counter() - t0:.1f} s)"
                f"{flag}"
            )


if __name__ == "__main__":
    main()
