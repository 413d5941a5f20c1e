"""Momentum observer: MuJoCo (base welded) and Pinocchio (floating base) simulations."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

import steadyarm.robot
from steadyarm.errors import ConfigError, SolverNotFound
from steadyarm.limiter import OBSERVERS, MomentumObserver, make_observer
from steadyarm.robot import Robot, load_robot

SCENE = Path(steadyarm.robot.__file__).parent / "data" / "spot_arm" / "scene.xml"
DT = 0.001  # [s]
BASE_Z = 0.75  # height of the welded base [m], the body's pos in the MJCF
TAU_EXT = np.array([5.0, -3.0, 2.0, 1.0, -1.0, 0.5])  # step of external torque [N m]


@pytest.fixture(scope="module")
def robot() -> Robot:
    return load_robot("spot-arm")


class WeldedArm:
    """Spot arm in MuJoCo with the base welded to the world, arm torque-controlled.

    The arm follows ``q_ref + amplitude (1 - cos(2 pi f t))`` (starting at rest) with a
    computed-torque PD (gains scaled by the arm's mass matrix, so the light wrist stays stable at
    1 kHz) plus MuJoCo's bias forces.
    """

    def __init__(self, robot: Robot) -> None:
        spec = mujoco.MjSpec.from_file(str(SCENE))
        spec.delete(spec.joint("freejoint"))  # weld the base: the body stays at its MJCF pose
        for key in list(spec.keys):
            spec.delete(key)  # keyframes have the free-flyer's qpos size
        spec.option.timestep = DT
        self.m = spec.compile()
        self.d = mujoco.MjData(self.m)
        for i in range(self.m.nu):  # arm position servos off: the arm gets qfrc_applied torques
            if self.m.actuator(i).name.startswith("arm_"):
                self.m.actuator_gainprm[i, :] = 0.0
                self.m.actuator_biasprm[i, :] = 0.0
        names = [str(n) for n in robot.model.names[2:]]  # skip universe and the free-flyer
        self.qadr = np.array([self.m.joint(n).qposadr[0] for n in names])
        self.vadr = np.array([self.m.joint(n).dofadr[0] for n in names])
        self.arm = self.vadr[np.array(robot.arm_v_idx) - 6]  # arm dofs in MuJoCo (1-DOF joints)
        q0 = robot.pose("reach")
        self.d.qpos[self.qadr] = q0[7:]
        for i in range(self.m.nu):  # legs and gripper hold their initial positions
            self.d.ctrl[i] = self.d.qpos[self.m.jnt_qposadr[self.m.actuator_trnid[i, 0]]]
        mujoco.mj_forward(self.m, self.d)
        self.q_ref = self.d.qpos[self.arm].copy()
        self.nq, self.nv = robot.model.nq, robot.model.nv
        self._M = np.zeros((self.m.nv, self.m.nv))

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Pinocchio (q, dq) of the welded robot: base at (0, 0, BASE_Z), at rest."""
        q = np.zeros(self.nq)
        q[2], q[6] = BASE_Z, 1.0
        q[7:] = self.d.qpos[self.qadr]
        dq = np.zeros(self.nv)
        dq[6:] = self.d.qvel[self.vadr]
        return q, dq

    def step(self, t: float, amplitude: float, freq: float, tau_ext: np.ndarray) -> np.ndarray:
        """Apply the controller and ``tau_ext`` [N m] for one step; return the arm torque [N m]."""
        w = 2.0 * np.pi * freq
        e = self.q_ref + amplitude * (1.0 - np.cos(w * t)) - self.d.qpos[self.arm]
        de = amplitude * w * np.sin(w * t) - self.d.qvel[self.arm]
        mujoco.mj_fullM(self.m, self.d, self._M)
        M_arm = self._M[np.ix_(self.arm, self.arm)]
        tau = M_arm @ (400.0 * e + 40.0 * de) + self.d.qfrc_bias[self.arm]
        self.d.qfrc_applied[:] = 0.0
        self.d.qfrc_applied[self.arm] = tau + tau_ext
        mujoco.mj_step(self.m, self.d)
        return tau


def run(
    robot: Robot,
    observer: MomentumObserver,
    n_steps: int,
    tau_ext_at: Callable[[float], np.ndarray],
    amplitude: float = 0.0,
    freq: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Simulate ``n_steps``; return residuals and commanded torques, each (n_steps, n_arm)."""
    sim = WeldedArm(robot)
    observer.reset(*sim.state())
    residuals = np.empty((n_steps, robot.n_arm))
    taus = np.empty((n_steps, robot.n_arm))
    for k in range(n_steps):
        taus[k] = sim.step(k * DT, amplitude, freq, tau_ext_at(k * DT))
        residuals[k] = observer.update(*sim.state(), taus[k], DT)
    return residuals, taus


def test_residual_converges_to_constant_external_torque(robot: Robot) -> None:
    """A constant external torque on a held arm is recovered to 1% on every joint."""
    r, _ = run(robot, MomentumObserver(robot, gain=50.0), 600, lambda t: TAU_EXT * (t >= 0.1))
    np.testing.assert_allclose(r[-1], TAU_EXT, rtol=0.01, atol=0.01)


@pytest.mark.parametrize("gain", [25.0, 50.0, 100.0])
def test_step_response_has_time_constant_one_over_gain(robot: Robot, gain: float) -> None:
    """The time to reach theta of a step A is -ln(1 - theta/A)/K_O, to one tick plus 3%."""
    k_step = 100  # the step acts from the step that starts at t = k_step DT
    observer = MomentumObserver(robot, gain=gain)
    r, _ = run(robot, observer, 500, lambda t: TAU_EXT * (t >= k_step * DT))
    for fraction in (0.5, 0.8):
        expected = -np.log(1.0 - fraction) / gain  # [s]
        crossed = np.abs(r[k_step:]) >= fraction * np.abs(TAU_EXT)  # (n, n_arm)
        t_cross = (np.argmax(crossed, axis=0) + 1) * DT  # residual k is known after step k
        assert np.all(crossed.any(axis=0))
        np.testing.assert_allclose(t_cross, expected, rtol=0.03, atol=DT)


def test_free_motion_residual_is_small(robot: Robot) -> None:
    """A fast free swing (1 rad at 1.5 Hz on every joint) leaves under 2% of the peak torque."""
    r, taus = run(
        robot, MomentumObserver(robot), 1000, lambda t: np.zeros(6), amplitude=0.5, freq=1.5
    )
    # measured: at most 0.4 N m against peaks of 62 N m (discretisation of MuJoCo's integrator)
    assert np.all(np.abs(r).max(axis=0) < 0.02 * np.abs(taus).max(axis=0) + 0.05)


def test_floating_base_motion_and_leg_torques_do_not_enter_arm_residual(robot: Robot) -> None:
    """Free-floating and falling, legs driven by torques it is not told, it still sees J^T F."""
    model, data = robot.model, robot.model.createData()
    arm, legs, ee = np.array(robot.arm_v_idx), np.arange(6, 18), robot.ee_frame_id
    parent = model.frames[ee].parentJoint
    force_world = np.array([0.0, 0.0, -20.0])  # on the end-effector point, world axes [N]
    leg_wiggle = np.random.default_rng(0).normal(0.0, 3.0, 12)  # [N m]
    dt, gain = 0.0005, 100.0
    q = robot.pose("reach")
    q_hold, dq = q.copy(), np.zeros(model.nv)
    observer = MomentumObserver(robot, gain=gain)
    observer.reset(q, dq)
    target = np.zeros(robot.n_arm)  # J^T F through the observer's ideal first-order filter
    worst = 0.0
    for k in range(600):
        t = k * dt
        # joint-space computed-torque PD on legs and arm (the gripper is left free)
        e = q_hold[7:] - q[7:]
        e[arm - 6] += 0.3 * np.sin(2.0 * np.pi * 2.0 * t)
        M = pin.crba(model, data, q)
        h = pin.nonLinearEffects(model, data, q, dq)
        tau_joints = M[6:, 6:] @ (100.0 * e - 20.0 * dq[6:]) + h[6:]
        tau = np.zeros(model.nv)
        tau[legs] = tau_joints[legs - 6] + leg_wiggle * np.sin(2.0 * np.pi * 3.0 * t)
        tau[arm] = tau_joints[arm - 6]
        # the force as a spatial force on the parent joint, in its local frame
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        R = data.oMi[parent].rotation
        lever = data.oMf[ee].translation - data.oMi[parent].translation  # world axes [m]
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        fext[parent] = pin.Force(R.T @ force_world, R.T @ np.cross(lever, force_world))
        J = pin.computeFrameJacobian(model, data, q, ee, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        tau_ext = J[:3, arm].T @ force_world
        dq = dq + dt * pin.aba(model, data, q, dq, tau, fext)  # semi-implicit Euler
        q = pin.integrate(model, q, dq * dt)
        r = observer.update(q, dq, tau[arm], dt)
        target += (1.0 - np.exp(-gain * dt)) * (tau_ext - target)
        if t > 0.1:
            worst = max(worst, float(np.abs(r - target).max()))
    assert np.linalg.norm(dq[:6]) > 1.0  # the base really moved (it falls)
    assert worst < 0.2  # [N m]; 0.08 measured, shrinking with dt (integration error)


def test_nan_input_holds_last_residual_and_flags_it(robot: Robot) -> None:
    """A NaN sample returns the previous residual, sets last_input_ok False and does not raise."""
    observer = MomentumObserver(robot)
    q, dq = robot.pose("reach"), np.zeros(robot.model.nv)
    observer.reset(q, dq)
    g = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)[robot.arm_v_idx]
    before = observer.update(q, dq, g + 1.0, 0.001)
    dq_bad = dq.copy()
    dq_bad[20] = np.nan
    after = observer.update(q, dq_bad, g, 0.001)
    assert not observer.last_input_ok
    np.testing.assert_array_equal(after, before)
    observer.update(q, dq, g, 0.001)
    assert observer.last_input_ok and np.all(np.isfinite(observer.residual))


def test_skipped_sample_does_not_disturb_a_static_hold(robot: Robot) -> None:
    """After a NaN sample, the next good one spans both intervals and the residual stays put."""
    observer = MomentumObserver(robot)
    q, dq = robot.pose("reach"), np.zeros(robot.model.nv)
    g = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)[robot.arm_v_idx]
    observer.reset(q, dq)
    for _ in range(200):
        before = observer.update(q, dq, g - 1.0, 0.001)  # residual -> +1 N m on every joint
    observer.update(q, dq, np.full(robot.n_arm, np.nan), 0.001)
    after = observer.update(q, dq, g - 1.0, 0.001)
    np.testing.assert_allclose(after, before, atol=1e-3)


@pytest.mark.parametrize("gain", [0.0, -1.0, np.inf, np.ones(5)])
def test_bad_gain_raises_config_error_naming_it(robot: Robot, gain: float | np.ndarray) -> None:
    """A non-positive, infinite or wrongly shaped gain is a ConfigError on field 'gain'."""
    with pytest.raises(ConfigError) as info:
        MomentumObserver(robot, gain=gain)
    assert info.value.field == "gain"


def test_registry_builds_observers_by_name(robot: Robot) -> None:
    """make_observer builds each registered observer, passing keyword arguments on."""
    assert {"momentum", "expected"} <= set(OBSERVERS)
    observer = make_observer("momentum", robot, gain=20.0)
    assert isinstance(observer, MomentumObserver)
    np.testing.assert_array_equal(observer.gain, np.full(robot.n_arm, 20.0))


def test_unknown_observer_name_lists_valid_names(robot: Robot) -> None:
    """An unknown name raises SolverNotFound whose message lists the registered names."""
    with pytest.raises(SolverNotFound, match=r"'kalman'; observers: \['expected', 'momentum'\]"):
        make_observer("kalman", robot)
