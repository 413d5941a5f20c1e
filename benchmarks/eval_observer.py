"""Compare the external torque observers on a standing Spot with its arm torque-controlled.

MuJoCo simulates the whole robot on its legs (floating base, stiff leg servos, see NOTES.md); the
arm follows a fast multi-sine in free motion with a PD scaled by the arm's mass matrix plus
MuJoCo's bias forces. Then, while it keeps moving more slowly, step forces act on the end
effector (``xfrc_applied``). Every observer, each with its own :class:`ContactDetector`, sees the
same run and is timed in it. Printed per observer: detection delay [ms], false contacts in free
motion, missed contacts, and the time per ``update`` (median and 99th percentile) [us].

Run: ``.venv/bin/python benchmarks/eval_observer.py``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

import steadyarm.robot
from steadyarm.limiter import (
    ContactDetector,
    ContactThresholds,
    ExpectedTorqueObserver,
    MomentumObserver,
    TorqueObserver,
)
from steadyarm.robot import Robot, load_robot

SCENE = Path(steadyarm.robot.__file__).parent / "data" / "spot_arm" / "scene.xml"
CONTROL_DT = 0.001  # control and observer period [s]
SUBSTEPS = 2  # physics steps per control tick
SETTLE = 1.0  # stance settling before anything is observed [s]
FREE = 4.0  # free motion, fast [s]
EVENTS = 8  # contact events after the free motion
EVENT_PERIOD = 1.0  # one event per period [s]
EVENT_LENGTH = 0.4  # force held for [s]
GRACE = 0.3  # after a force ends, a detection still counts as that event's [s]
ARM_KP, ARM_KD = 400.0, 40.0  # PD gains scaled by the arm mass matrix [1/s^2], [1/s]
LEG_KP, LEG_KV, LEG_ARMATURE = 5000.0, 150.0, 0.05  # stiff stance (NOTES.md) [N m/rad, N m s/rad]
# Free-motion multi-sine on the arm joints: amplitude [rad] and frequency [Hz]; peak joint speeds
# reach about 4 rad/s. During the contact phase the amplitudes are halved.
SINE_AMPLITUDE = np.array([0.5, 0.3, 0.3, 0.8, 0.5, 1.0])
SINE_FREQUENCY = np.array([1.1, 0.9, 1.3, 1.5, 1.2, 1.7])
# Per-joint levels [N m]: the residual in free motion stays below about a third of these.
THRESHOLDS = ContactThresholds(
    contact_on=np.array([3.0, 3.0, 3.0, 1.5, 1.5, 1.0]),
    contact_off=np.array([1.5, 1.5, 1.5, 0.75, 0.75, 0.5]),
    on_ticks=3,
    off_ticks=50,
)


@dataclass
class Subject:
    """One observer under test with its detector and its records."""

    label: str
    observer: TorqueObserver
    base_still: bool = False  # feed a zero base velocity (the "base does not move" shortcut)
    detector: ContactDetector = field(default_factory=lambda: ContactDetector(THRESHOLDS))
    times_ns: list[int] = field(default_factory=list)
    contact: list[bool] = field(default_factory=list)
    peak_free_residual: np.ndarray = field(default_factory=lambda: np.zeros(6))


def build_sim(robot: Robot) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The standing Spot: stiff leg servos, arm servos off (the arm gets torques), no-slip feet."""
    spec = mujoco.MjSpec.from_file(str(SCENE))
    spec.option.timestep = CONTROL_DT / SUBSTEPS
    spec.option.noslip_iterations = 10  # no creep of the feet under sustained load
    m = spec.compile()
    names = [m.joint(i).name for i in range(1, m.njnt)]
    assert names == [str(n) for n in robot.model.names[2:]], "joint orders differ"
    for i in range(m.nu):
        name = m.actuator(i).name
        if name.startswith("arm_") and name != "arm_f1x":
            m.actuator_gainprm[i, :] = 0.0
            m.actuator_biasprm[i, :] = 0.0
        elif not name.startswith("arm_"):
            m.actuator_gainprm[i, 0] = LEG_KP
            m.actuator_biasprm[i, 1:3] = (-LEG_KP, -LEG_KV)
            m.dof_armature[m.jnt_dofadr[m.actuator_trnid[i, 0]]] = LEG_ARMATURE
    d = mujoco.MjData(m)
    q = robot.pose("reach")
    d.qpos[:3] = q[:3]
    d.qpos[3:7] = (q[6], q[3], q[4], q[5])  # Pinocchio (x, y, z, w) -> MuJoCo (w, x, y, z)
    d.qpos[7:] = q[7:]
    for i in range(m.nu):
        d.ctrl[i] = d.qpos[m.jnt_qposadr[m.actuator_trnid[i, 0]]]
    mujoco.mj_forward(m, d)
    return m, d


def pinocchio_state(d: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo (qpos, qvel) as Pinocchio (q, dq); NOTES.md has the conventions."""
    q = np.empty(d.qpos.size)
    q[:3] = d.qpos[:3]
    q[3:6] = d.qpos[4:7]
    q[6] = d.qpos[3]
    q[7:] = d.qpos[7:]
    rotation = np.empty(9)
    mujoco.mju_quat2Mat(rotation, d.qpos[3:7])
    dq = d.qvel.copy()
    dq[:3] = rotation.reshape(3, 3).T @ d.qvel[:3]  # world-frame -> base-frame linear velocity
    return q, dq


def event_force(k: int) -> np.ndarray:
    """Force on the end effector for event ``k`` [N], world axes; directions vary, 12-30 N."""
    directions = np.array(
        [
            [0, 0, -1],
            [1, 0, 0],
            [0, 1, 0],
            [0, 0, 1],
            [-1, 0, 0],
            [0, -1, 0],
            [1, 1, -1],
            [0, 1, 1],
        ],
        dtype=float,
    )
    magnitude = (30.0, 20.0, 15.0, 25.0, 20.0, 12.0, 25.0, 15.0)[k % 8]
    u = directions[k % 8]
    return magnitude * u / np.linalg.norm(u)


def main() -> None:
    robot = load_robot("spot-arm")
    m, d = build_sim(robot)
    arm_dof = np.array(robot.arm_v_idx)  # MuJoCo and Pinocchio dof orders agree here
    arm_qpos = np.array(robot.arm_q_idx)
    ee_site = m.site("ee").id
    ee_body = m.site_bodyid[ee_site]
    subjects = [
        Subject("momentum K_O=50", MomentumObserver(robot, gain=50.0)),
        Subject("momentum K_O=50, base v=0", MomentumObserver(robot, gain=50.0), base_still=True),
        Subject("expected fc=10Hz", ExpectedTorqueObserver(robot, cutoff=10.0)),  # the default
        Subject(
            "expected fc=10Hz, base v=0",
            ExpectedTorqueObserver(robot, cutoff=10.0),
            base_still=True,
        ),
    ]
    for _ in range(int(SETTLE / CONTROL_DT) * SUBSTEPS):  # settle the stance, arm held
        d.qfrc_applied[arm_dof] = d.qfrc_bias[arm_dof]
        mujoco.mj_step(m, d)
    q_ref0 = d.qpos[arm_qpos].copy()
    q, dq = pinocchio_state(d)
    for s in subjects:
        s.observer.reset(q, np.where(np.arange(dq.size) < 6, 0.0, dq) if s.base_still else dq)
    n_free = int(FREE / CONTROL_DT)
    n_total = n_free + int(EVENTS * EVENT_PERIOD / CONTROL_DT)
    onsets = [n_free + int((e * EVENT_PERIOD + 0.3) / CONTROL_DT) for e in range(EVENTS)]
    length = int(EVENT_LENGTH / CONTROL_DT)
    M = np.zeros((m.nv, m.nv))
    jac = np.zeros((3, m.nv))
    tau_ext_at_onset: list[np.ndarray] = []
    tilt_max = speed_max = ee_speed_max = 0.0
    ee_prev = d.site_xpos[ee_site].copy()
    for k in range(n_total):
        t = k * CONTROL_DT
        ramp = 0.5 * (1.0 - np.cos(np.pi * min(t / 0.5, 1.0)))  # smooth start over 0.5 s
        scale = ramp * (1.0 if k < n_free else 0.5)
        w = 2.0 * np.pi * SINE_FREQUENCY
        ref = q_ref0 + scale * SINE_AMPLITUDE * np.sin(w * t)
        dref = scale * SINE_AMPLITUDE * w * np.cos(w * t)
        mujoco.mj_fullM(m, d, M)
        e = ref - d.qpos[arm_qpos]
        de = dref - d.qvel[arm_dof]
        tau = M[np.ix_(arm_dof, arm_dof)] @ (ARM_KP * e + ARM_KD * de) + d.qfrc_bias[arm_dof]
        event = next((i for i, k0 in enumerate(onsets) if k0 <= k < k0 + length), None)
        d.xfrc_applied[:] = 0.0
        if event is not None:
            force = event_force(event)
            lever = d.site_xpos[ee_site] - d.xipos[ee_body]  # xfrc acts at the body's CoM
            d.xfrc_applied[ee_body] = np.concatenate([force, np.cross(lever, force)])
            if k == onsets[event]:
                mujoco.mj_jacSite(m, d, jac, None, ee_site)
                tau_ext_at_onset.append(jac[:, arm_dof].T @ force)
        d.qfrc_applied[:] = 0.0
        d.qfrc_applied[arm_dof] = tau
        for _ in range(SUBSTEPS):
            mujoco.mj_step(m, d)
        z_axis = np.empty(9)
        mujoco.mju_quat2Mat(z_axis, d.qpos[3:7])
        tilt_max = max(tilt_max, float(np.degrees(np.arccos(np.clip(z_axis[8], -1.0, 1.0)))))
        if k < n_free:
            speed_max = max(speed_max, float(np.abs(d.qvel[arm_dof]).max()))
            ee_speed = float(np.linalg.norm(d.site_xpos[ee_site] - ee_prev)) / CONTROL_DT
            ee_speed_max = max(ee_speed_max, ee_speed)
        ee_prev = d.site_xpos[ee_site].copy()
        q, dq = pinocchio_state(d)
        dq_still = dq.copy()
        dq_still[:6] = 0.0
        for s in subjects:
            t0 = time.perf_counter_ns()
            r = s.observer.update(q, dq_still if s.base_still else dq, tau, CONTROL_DT)
            s.times_ns.append(time.perf_counter_ns() - t0)
            s.contact.append(s.detector.update(r))
            if k < n_free:
                s.peak_free_residual = np.maximum(s.peak_free_residual, np.abs(r))
    print(
        f"free motion: peak arm joint speed {speed_max:.1f} rad/s, peak end-effector speed "
        f"{ee_speed_max:.2f} m/s (world)"
    )
    report(subjects, onsets, length, n_free, tau_ext_at_onset, tilt_max)


def report(
    subjects: list[Subject],
    onsets: list[int],
    length: int,
    n_free: int,
    tau_ext_at_onset: list[np.ndarray],
    tilt_max: float,
) -> None:
    """Print the table; contact windows run from each onset to its end plus ``GRACE``."""
    grace = int(GRACE / CONTROL_DT)
    windows = [(k0, k0 + length + grace) for k0 in onsets]
    print(
        f"Spot arm on its legs, {FREE:.0f} s fast free motion then {EVENTS} end-effector force "
        f"steps of {EVENT_LENGTH * 1e3:.0f} ms; control {1 / CONTROL_DT:.0f} Hz; "
        f"max base tilt {tilt_max:.2f} deg"
    )
    print(
        f"detector: on {THRESHOLDS.contact_on.tolist()} N m, off {THRESHOLDS.contact_off.tolist()}"
        f" N m, debounce {THRESHOLDS.on_ticks}/{THRESHOLDS.off_ticks} ticks"
    )
    header = (
        f"{'observer':<28} {'delay mean':>10} {'delay max':>9} {'false':>5} {'missed':>6} "
        f"{'free |r| max':>12} {'t med':>6} {'t p99':>6}"
    )
    print(header)
    units = ("[ms]", "[ms]", "[-]", "[-]", "[N m]", "[us]", "[us]")
    widths = (10, 9, 5, 6, 12, 6, 6)
    print(f"{'':<28} " + " ".join(f"{u:>{w}}" for u, w in zip(units, widths, strict=True)))
    for s in subjects:
        contact = np.array(s.contact)
        rising = np.flatnonzero(contact[1:] & ~contact[:-1]) + 1
        if contact[0]:
            rising = np.concatenate([[0], rising])
        delays, missed = [], 0
        for k0, k1 in windows:
            hits = rising[(rising >= k0) & (rising < k1)]
            already = bool(contact[k0 - 1])  # still in contact from before: not a new detection
            if hits.size == 0 and not already:
                missed += 1
            elif hits.size:
                delays.append((hits[0] - k0 + 1) * CONTROL_DT * 1e3)  # sample k0 is after tick k0
        false = int(sum(not any(k0 <= k < k1 for k0, k1 in windows) for k in rising))
        times = np.array(s.times_ns) / 1e3
        delay_mean = f"{np.mean(delays):.1f}" if delays else "-"
        delay_max = f"{np.max(delays):.1f}" if delays else "-"
        print(
            f"{s.label:<28} {delay_mean:>10} {delay_max:>9} {false:>5} {missed:>6} "
            f"{s.peak_free_residual.max():>12.2f} {np.median(times):>6.1f} "
            f"{np.percentile(times, 99):>6.1f}"
        )
    # Theory for the momentum observer: the first joint to reach its level, plus the debounce.
    theory = []
    for tau_ext in tau_ext_at_onset:
        a = np.abs(tau_ext)
        over = a > THRESHOLDS.contact_on
        if np.any(over):
            t_joint = -np.log(1.0 - THRESHOLDS.contact_on[over] / a[over]) / 50.0
            theory.append((t_joint.min() + (THRESHOLDS.on_ticks - 1) * CONTROL_DT) * 1e3)
    if theory:
        print(
            f"momentum theory -ln(1 - theta/A)/K_O + debounce, per event [ms]: "
            f"{', '.join(f'{x:.1f}' for x in theory)} (mean {np.mean(theory):.1f}); "
            f"peak |J^T F| per event [N m]: "
            f"{', '.join(f'{np.abs(x).max():.1f}' for x in tau_ext_at_onset)}"
        )
    print(f"free-motion ticks: {n_free}; events: {len(onsets)}")


if __name__ == "__main__":
    main()
