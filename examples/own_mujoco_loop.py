"""Your own MuJoCo loop around steadyarm: a Unitree Go2 with a Z1 arm pushes its hand into a wall.

Nothing here uses steadyarm's simulation runner: the MuJoCo model is built from the composed URDF
(``go2_z1.py`` beside this file), the legs stand on a plain joint PD, the hand follows a Cartesian
impedance (steadyarm's :class:`~steadyarm.limiter.torque_instructor.ImpedanceInstructor`) whose
target lies behind the wall, and the loop calls

* ``ctrl.base_tick(q, tau_request, t)`` every 5th step (200 Hz), and
* ``ctrl.arm_tick(q, dq, tau_request, tau_measured, t=t)`` every step (1 kHz),

sending ``cmd.tau`` to the arm. With ``--limiter off`` the request goes to the arm as it is
(clipped to the actuators). Two library helpers do what is easy to get wrong:
:class:`steadyarm.sim.MujocoState` reads ``q``, ``dq`` in Pinocchio's conventions from MuJoCo's
``data`` (quaternion order, base velocity frame, joints by name), and
:func:`steadyarm.sim.apply_recommended` sets the contact options under which feet do not creep.
Run::

    python examples/own_mujoco_loop.py --limiter on --duration 4
    python examples/own_mujoco_loop.py --limiter off --duration 4

It prints one JSON object: the base's largest tilt, foot slip and foot lift after settling, the
hand's sustained force on the wall, the model's limit along the push, and the controller's
diagnostics.

Why a forward push: at this pose the Z1's actuators could push 212 N forward, the base holds
64.5 N of it (``steadyarm model --robot go2_z1.urdf --config go2_z1.yaml --json``:
``ee_force_limits["+x"]`` says ``"binding": "base"``). Pushed harder, the 21 kg Go2 tips back
onto its hind feet. The impedance asks for 140 N.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import go2_z1  # beside this script: Python puts the script's folder first on sys.path
import mujoco
import numpy as np

import steadyarm
from steadyarm.limiter.torque_instructor import EndEffectorTarget, ImpedanceInstructor
from steadyarm.sim import MujocoState, apply_recommended
from steadyarm.sim.scene import leg_joint_names

DT = 0.001
"""Physics step and arm-tick period [s] (1 kHz)."""
BASE_EVERY = 5
"""Arm ticks per base tick: 200 Hz."""
SETTLE = 0.5
"""The robot stands and the hand holds still before the push [s]."""
RAMP = 1.5
"""The impedance target moves from the hand to behind the wall in this time [s]."""
GAP = 0.03
"""Free space between the hand sphere and the wall at the start [m]."""
PUSH_DEPTH = 0.12
"""Final target behind the wall's face [m]: with the stiffness below the impedance asks for
``STIFFNESS * (PUSH_DEPTH + HAND_RADIUS)`` = 140 N."""
STIFFNESS = 1000.0
"""Cartesian stiffness of the impedance, each axis [N/m]."""
LEG_KP, LEG_KD = 300.0, 5.0
"""Leg joint PD gains [N m/rad], [N m s/rad]. The push unloads the front feet; at kp 150 they
slid 2.1 cm at 46 N (0.72 of the limit), at 300 they slide 0.9 cm at 50 N."""
LEG_ARMATURE, ARM_ARMATURE = 0.01, 0.02
"""Reflected rotor inertia the URDF leaves out [kg m^2]: the Go2 legs as in MuJoCo Menagerie's
``unitree_go2``; 0.02 on the Z1's geared joints keeps its light wrist stable at 1 kHz."""
FRICTION = 0.6
"""Floor and foot friction in MuJoCo, and what the controller assumes [-]."""
HELD = {"max_tilt_deg": 5.0, "max_foot_slip_cm": 2.0, "max_foot_lift_cm": 1.0}
"""The base held when each of these stayed below its bound (tilt [deg], slip and lift [cm])."""
TOUCH_FORCE = 2.0
"""Hand force above which the hand truly touches the wall, for the detection delay [N]."""
MIN_NORMAL_FORCE = 5.0
"""Least normal force the controller keeps on each foot [N], about a tenth of a foot's share of
the weight (52 N). The forward limit at ``stand`` is 69.3 N with 0 N, 64.5 N with 5 N and
54.9 N with 15 N."""


@dataclass(frozen=True)
class Sim:
    """The MuJoCo model and the indices the loop reads and writes.

    Attributes:
        model: The compiled model.
        data: Its data.
        state: Reads Pinocchio's ``q``, ``dq`` from ``data`` (and writes them).
        arm_act: Actuator index of each arm joint, in ``robot.arm_joints`` order.
        leg_act: Actuator index of each leg joint.
        foot_geoms: Foot sphere geoms, in the YAML's foot order.
        wall_geom: The wall.
        base_body: The Go2 trunk.
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    state: MujocoState
    arm_act: np.ndarray
    leg_act: np.ndarray
    foot_geoms: np.ndarray
    wall_geom: int
    base_body: int


def build_sim(urdf: Path, robot: steadyarm.Robot, wall: tuple[float, float, float]) -> Sim:
    """MuJoCo model of the composed robot on a floor, with a wall whose face is at ``wall``.

    One torque motor per joint (actuator ``k`` drives Pinocchio joint ``k + 2``, limited to
    the URDF's effort); the robot's geoms touch the floor and the wall, never each other; the
    feet are point contacts with Coulomb friction, what steadyarm's model assumes.
    """
    spec = mujoco.MjSpec.from_file(str(urdf))
    spec.compiler.fusestatic = False  # keep the foot links: their spheres are found by body name
    spec.body("base").add_freejoint()
    floor = spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05])
    box = spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, name="wall")
    box.size, box.pos = [0.05, 0.5, 0.5], [wall[0] + 0.05, wall[1], wall[2]]
    for g in (floor, box):
        g.contype, g.conaffinity, g.friction = 1, 2, [FRICTION, 0.005, 0.0001]
    names = [str(n) for n in robot.model.names[2:]]
    legs = leg_joint_names(robot)  # the joints between the trunk and a foot
    for name in names:
        j = spec.joint(name)
        j.armature = LEG_ARMATURE if name in legs else ARM_ARMATURE
        effort = float(j.actfrcrange[1]) if j.actfrclimited else 1e3
        act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.gainprm[0] = 1.0
        act.ctrllimited, act.ctrlrange = mujoco.mjtLimited.mjLIMITED_TRUE, [-effort, effort]
    feet = [f.frame for f in robot.config.feet]
    for body in spec.worldbody.find_all(mujoco.mjtObj.mjOBJ_BODY):
        for g in body.geoms:
            g.contype, g.conaffinity = 2, 0
            if body.name in feet:
                g.name, g.priority, g.condim = body.name, 1, 3
                g.friction = [FRICTION, 0.005, 0.0001]
            elif body.name == "gripperMover" and g.type == mujoco.mjtGeom.mjGEOM_SPHERE:
                g.name = "hand"
    spec.option.timestep = DT
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    # noslip solver, elliptic cones, impratio 100. With MuJoCo's defaults the feet crept
    # 11.2 cm during the 4 s push with the limiter on, at 47 N: well inside friction.
    apply_recommended(spec)
    m = spec.compile()
    return Sim(
        model=m,
        data=mujoco.MjData(m),
        # joints matched by name, quaternion and base velocity converted; the two models'
        # kinematics are compared once here, so a wrong joint axis or description is refused
        state=MujocoState(robot, m),
        arm_act=np.array([names.index(n) for n in robot.arm_joints]),
        leg_act=np.array([k for k, n in enumerate(names) if n in legs]),
        foot_geoms=np.array([m.geom(f).id for f in feet]),
        wall_geom=m.geom("wall").id,
        base_body=m.body("base").id,
    )


def wall_force(sim: Sim) -> np.ndarray:
    """Force the robot exerts on the wall, world axes [N]."""
    m, d = sim.model, sim.data
    total, f6 = np.zeros(3), np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        if sim.wall_geom not in (c.geom1, c.geom2):
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        f = c.frame.reshape(3, 3).T @ f6[:3]  # on geom2 from geom1, world axes
        total += f if c.geom2 == sim.wall_geom else -f
    return total


class Outcome:
    """What the push does to the base and the hand, from the end of settling on.

    Read after each ``mj_step``: MuJoCo's positions and contacts are then those of the state the
    step started from, all of one instant.
    """

    def __init__(self, sim: Sim) -> None:
        """Take the reference: trunk orientation and foot positions now."""
        self.sim = sim
        d = sim.data
        self.z0 = d.xmat[sim.base_body].reshape(3, 3)[:, 2].copy()
        self.feet0 = d.geom_xpos[sim.foot_geoms].copy()
        self.radius = sim.model.geom_size[sim.foot_geoms, 0].copy()
        self.tilt = self.slip = self.lift = 0.0
        self.forces: list[np.ndarray] = []
        self.detected: list[bool] = []

    def update(self, contact: bool) -> None:
        """Record one step and the contact state the controller reported on it.

        Tilt: angle of the trunk's z axis from the reference [rad]; slip: horizontal travel of
        each foot sphere's centre [m]; lift: height of a sphere's lowest point above the floor
        [m] (it sinks a few mm into MuJoCo's soft floor while loaded).
        """
        d, sim = self.sim.data, self.sim
        z = d.xmat[sim.base_body].reshape(3, 3)[:, 2]
        self.tilt = max(self.tilt, float(np.arccos(np.clip(z @ self.z0, -1.0, 1.0))))
        feet = d.geom_xpos[sim.foot_geoms]
        slip = np.linalg.norm(feet[:, :2] - self.feet0[:, :2], axis=1)
        self.slip = max(self.slip, float(slip.max()))
        self.lift = max(self.lift, float((feet[:, 2] - self.radius).max()))
        self.forces.append(wall_force(sim))
        self.detected.append(contact)

    def summary(self, hold_window: int) -> dict[str, Any]:
        """Largest tilt [deg], slip and lift [cm]; hand force on the wall [N]; contact timing."""
        fx = np.array(self.forces)[:, 0]
        touching, detected = fx > TOUCH_FORCE, np.array(self.detected)
        first = int(np.argmax(touching)) if touching.any() else len(fx)
        seen = np.flatnonzero(detected[first:])
        return {
            "max_tilt_deg": round(float(np.degrees(self.tilt)), 3),
            "max_foot_slip_cm": round(100 * self.slip, 3),
            "max_foot_lift_cm": round(100 * self.lift, 3),
            "sustained_hand_force_N": round(float(fx[-hold_window:].mean()), 2),
            "peak_hand_force_N": round(float(fx.max()), 2),
            "contact_detection_delay_ms": float(seen[0] * DT * 1e3) if len(seen) else None,
            "false_contact_ticks": int(detected[:first].sum()),
        }


class LegPD:
    """The legs' stance: a joint PD about the standing pose, clipped by the actuators."""

    def __init__(self, sim: Sim, q_stand: np.ndarray) -> None:
        """Hold the leg joints of ``q_stand`` (Pinocchio configuration)."""
        self.sim = sim
        self.q_ref = q_stand[7:][sim.leg_act]

    def torques(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Leg joint torques [N m], ``sim.leg_act`` order."""
        act = self.sim.leg_act
        return LEG_KP * (self.q_ref - q[7:][act]) - LEG_KD * dq[6:][act]


def standing(robot: steadyarm.Robot) -> np.ndarray:
    """The YAML's ``stand`` pose, lowered until the lowest foot touches z = 0."""
    q = robot.pose("stand").copy()
    q[2] -= float(robot.evaluate(q).foot_points[:, 2].min())
    return q


def push(
    sim: Sim,
    ctrl: steadyarm.ArmController,
    q0: np.ndarray,
    wall_x: float,
    duration: float,
) -> tuple[Outcome, dict[str, int]]:
    """Run the loop: settle, then push the hand into the wall.

    Returns:
        What the base and the hand did, and how many arm ticks ran in each of the
        controller's modes (``free``, ``contact``, ``off``, ...).
    """
    robot = ctrl.robot
    impedance = ImpedanceInstructor(robot, stiffness=(STIFFNESS, STIFFNESS, STIFFNESS))
    legs = LegPD(sim, q0)
    p0 = robot.arm_terms(q0).ee_point.copy()
    R0 = robot.data.oMf[robot.ee_point_frame_id].rotation.copy()  # hold the hand level
    p_end = p0 + np.array([wall_x + PUSH_DEPTH - p0[0], 0.0, 0.0])
    # no joint torque sensors here: tau_measured is what the loop sent on the tick before,
    # what the actuators were told to apply during the step that just ran
    tau_sent = np.zeros(robot.n_arm)
    outcome: Outcome | None = None
    modes: dict[str, int] = {}
    for k in range(round((SETTLE + duration) / DT)):
        t = k * DT
        if outcome is None and t >= SETTLE:
            outcome = Outcome(sim)
        s = float(np.clip((t - SETTLE) / RAMP, 0.0, 1.0))
        target = EndEffectorTarget(position=(1 - s) * p0 + s * p_end, rotation=R0)
        q, dq = sim.state.q(sim.data), sim.state.dq(sim.data)
        tau_request = impedance.request(q, dq, target)
        if k % BASE_EVERY == 0:
            ctrl.base_tick(q, tau_request, t)
        cmd = ctrl.arm_tick(q, dq, tau_request, tau_sent, t=t)
        tau_sent = cmd.tau
        modes[cmd.mode] = modes.get(cmd.mode, 0) + 1
        sim.data.ctrl[sim.arm_act] = cmd.tau
        sim.data.ctrl[sim.leg_act] = legs.torques(q, dq)
        mujoco.mj_step(sim.model, sim.data)
        if outcome is not None:
            outcome.update(cmd.contact)
    assert outcome is not None
    return outcome, modes


def run(limiter: bool, duration: float, folder: Path) -> dict[str, Any]:
    """Compose the robot into ``folder``, push for ``duration`` [s], return the JSON summary."""
    urdf, config = go2_z1.compose(folder)
    robot = steadyarm.load_robot(urdf, config)
    q0 = standing(robot)
    p0 = robot.arm_terms(q0).ee_point.copy()
    wall_x = float(p0[0]) + go2_z1.HAND_RADIUS + GAP
    sim = build_sim(urdf, robot, (wall_x, float(p0[1]), float(p0[2])))
    sim.state.write(sim.data, q0)
    mujoco.mj_forward(sim.model, sim.data)
    stance = steadyarm.StanceParams(friction=FRICTION, min_normal_force=MIN_NORMAL_FORCE)
    # the contact levels are derived from the robot (its torque limits and torque-limit model):
    # on the 30 N m Z1 they see the wall 8 ms after the touch, with no false detection
    limiter_params = steadyarm.LimiterParams(enabled=limiter)
    ctrl = steadyarm.ArmController(robot, stance, limiter_params)
    ctrl.hold_at(q0)  # a bad first tick then holds the arm against gravity, not limp
    limit = steadyarm.torque_limit_model(robot, q0, stance).max_ee_force(np.array([1.0, 0, 0]))
    started = time.perf_counter()
    outcome, modes = push(sim, ctrl, q0, wall_x, duration)
    out = outcome.summary(hold_window=int(0.5 / DT))
    held = all(out[k] < bound for k, bound in HELD.items())
    return {
        "robot": "go2-z1 (examples/go2_z1.py)",
        "limiter": "on" if limiter else "off",
        "duration_s": duration,
        "held": held,
        **out,
        "requested_hand_force_N": round(STIFFNESS * (PUSH_DEPTH + go2_z1.HAND_RADIUS), 1),
        "quasi_static_limit_N": round(limit, 2),
        "limit_fraction": ctrl.limit_fraction,
        "tick_modes": modes,
        "diagnostics": asdict(ctrl.diagnostics),
        "wall_time_s": round(time.perf_counter() - started, 2),
    }


def main(argv: list[str] | None = None) -> int:
    """Parse the options, run the loop, print the JSON summary; exit code 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limiter", choices=("on", "off"), default="on")
    parser.add_argument("--duration", type=float, default=4.0, help="push time after settling [s]")
    parser.add_argument("--out", type=Path, help="folder for the composed URDF and YAML")
    args = parser.parse_args(argv)
    if args.out is not None:
        summary = run(args.limiter == "on", args.duration, args.out)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            summary = run(args.limiter == "on", args.duration, Path(tmp))
    print(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
