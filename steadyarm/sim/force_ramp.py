"""Push the end effector with a slowly rising force until the base tips or slides.

The force :math:`F = s(t) d` is the one the end effector exerts on the world (the convention of
:meth:`~steadyarm.stabilizer.TorqueLimitModel.max_ee_force`); the environment pushes the robot
with :math:`-F` at the end-effector point. The arm exerts it quasi-statically: its joints get
:math:`J^T F` on top of the stance controller's PD + gravity compensation, so the arm holds its
pose and the load goes into the base, the legs holding by their stiff PD alone.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import mujoco
import numpy as np

from steadyarm.errors import ConfigError
from steadyarm.sim.balance_stance import BalanceGains
from steadyarm.sim.physics import PhysicsStep
from steadyarm.sim.scene import Scene, settle
from steadyarm.sim.stance import StanceGains

FAILURE_REASONS = ("lift", "slip", "tilt", "unstable")
"""Values of :attr:`RampResult.reason` when the base fails."""


@dataclass(frozen=True)
class FailureCriteria:
    """When the base counts as failed, checked from the end of settling on.

    Soft contacts let a loaded foot sink into the floor (about 1.4 cm on the Spot model), so lift is
    the gap under the sphere, not the rise of its centre (which starts as the foot unloads), and
    slip is measured on the contact point itself, not the sphere centre (which also moves when
    the foot rolls as the base tilts).

    Attributes:
        lift: A foot's lowest point is more than this above the floor [m].
        slip: The material point at the bottom of a foot sphere has moved more than this
            horizontally since the end of settling (its velocity integrated) [m].
        tilt_deg: The base's z axis has turned more than this since the end of settling [deg].
    """

    lift: float = 0.005
    slip: float = 0.005
    tilt_deg: float = 3.0

    def __post_init__(self) -> None:
        for name in ("lift", "slip", "tilt_deg"):
            if not getattr(self, name) > 0:
                raise ConfigError(name, getattr(self, name), "a threshold > 0")


@dataclass(frozen=True)
class ForceRamp:
    """A force held at zero while the robot settles, then rising linearly.

    Attributes:
        direction: World direction of the force the end effector exerts on the world, unit,
            shape (3,) [-].
        peak_force: Force at the end of the ramp [N].
        settle_time: Time at zero force before the ramp [s].
        ramp_time: Duration of the ramp from 0 to ``peak_force`` [s].
    """

    direction: np.ndarray
    peak_force: float
    settle_time: float = 1.0
    ramp_time: float = 5.0

    def __post_init__(self) -> None:
        d = np.asarray(self.direction, dtype=float)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) < 1e-12:
            raise ConfigError("direction", self.direction, "a non-zero finite 3-vector")
        d = d / np.linalg.norm(d)
        d.setflags(write=False)
        object.__setattr__(self, "direction", d)
        if not (math.isfinite(self.peak_force) and self.peak_force > 0):
            raise ConfigError("peak_force", self.peak_force, "a finite force > 0 [N]")
        if self.settle_time < 0 or self.ramp_time <= 0:
            raise ConfigError(
                "settle_time, ramp_time",
                (self.settle_time, self.ramp_time),
                "settle >= 0, ramp > 0",
            )

    @property
    def duration(self) -> float:
        """Settling plus ramp [s]."""
        return self.settle_time + self.ramp_time

    def force_at(self, t: float) -> float:
        """Magnitude of the force at time ``t`` [s] from the start [N]."""
        if t <= self.settle_time:
            return 0.0
        return self.peak_force * min(1.0, (t - self.settle_time) / self.ramp_time)


@dataclass(frozen=True)
class RampResult:
    """What a force ramp did to the base.

    Attributes:
        ramp: The ramp that was run.
        failed: The base failed before the ramp ended.
        failure_force: Force magnitude along ``ramp.direction`` when it failed [N]; NaN if not.
        failure_time: Time of failure from the start [s]; NaN if not.
        contact_loss_force: Force when a foot first left the floor (gap > 0), a lower bound of
            lift-off that the 5 mm criterion lags behind [N]; NaN if none did.
        contact_loss_time: Time of that [s]; NaN if none.
        contact_loss_foot: Index of that foot, or None.
        reason: One of :data:`FAILURE_REASONS`, or None.
        foot: Index of the foot that lifted or slipped, or None.
        arm_torque_at_failure: Arm joint torques commanded at failure, shape (n_arm,) [N m].
        ee_deflection: How far the end-effector point moved relative to the base (in the base
            frame) from the end of settling to the failure or the end of the run [m]; small
            when the arm held its pose.
        trace_time: Sample times, every ``trace_period`` [s].
        trace_force: Force magnitude at those times [N].
        trace_lift: Largest gap under a foot [m] (negative: penetration).
        trace_slip: Largest horizontal slip of a foot's contact point [m].
        trace_tilt_deg: Base tilt [deg].
        trace_q: Configuration at those times (Pinocchio ordering), shape (n_samples, nq), to
            evaluate a model where the base has moved to (after the physics step: the lift,
            slip and tilt, from MuJoCo's kinematics of that step, lag it by one step).
        sim_time: Simulated time [s].
        wall_time: Wall-clock time of the loop [s].
    """

    ramp: ForceRamp
    failed: bool
    failure_force: float
    failure_time: float
    contact_loss_force: float
    contact_loss_time: float
    contact_loss_foot: int | None
    reason: str | None
    foot: int | None
    arm_torque_at_failure: np.ndarray
    ee_deflection: float
    trace_time: np.ndarray
    trace_force: np.ndarray
    trace_lift: np.ndarray
    trace_slip: np.ndarray
    trace_tilt_deg: np.ndarray
    trace_q: np.ndarray
    sim_time: float
    wall_time: float

    @property
    def real_time_factor(self) -> float:
        """Simulated time per wall-clock time [-]."""
        return self.sim_time / self.wall_time if self.wall_time > 0 else math.inf


def apply_ee_force(scene: Scene, force_on_robot: np.ndarray) -> None:
    r"""Set ``xfrc_applied`` of the end-effector body to a force at the end-effector point.

    MuJoCo applies ``xfrc_applied`` at the body's centre of mass, so the moment of the force about
    it is added: :math:`n = (p_e - c_b) \times f`.

    Args:
        scene: The scene; kinematics in ``scene.data`` must be current.
        force_on_robot: Force on the robot, world axes, shape (3,) [N].
    """
    d, b = scene.data, scene.ee_body_id
    r = scene.ee_point_world() - d.xipos[b]
    d.xfrc_applied[b, :3] = force_on_robot
    d.xfrc_applied[b, 3:] = np.cross(r, force_on_robot)


def run_force_ramp(
    scene: Scene,
    q: np.ndarray,
    ramp: ForceRamp,
    *,
    criteria: FailureCriteria | None = None,
    gains: StanceGains | None = None,
    balance: BalanceGains | None = None,
    arm_feedforward: bool = True,
    stop_on_failure: bool = True,
    trace_period: float = 0.01,
    ground: tuple[np.ndarray, np.ndarray] | None = None,
) -> RampResult:
    """Settle the robot at ``q``, ramp the end-effector force and watch the base fail.

    Args:
        scene: The scene; its ``data`` is reset (:func:`~steadyarm.sim.settle`).
        q: Standing configuration (Pinocchio ordering).
        ramp: The force profile.
        criteria: Failure thresholds; :class:`FailureCriteria` defaults when None.
        gains: Stance gains; :class:`StanceGains` defaults when None.
        balance: Stand on the balance stance with these gains instead of the PD (None).
        arm_feedforward: Add :math:`J^T F` to the arm so that it exerts the force and holds its
            pose; without it the arm's PD alone resists and the arm deflects.
        stop_on_failure: End the run at the first failure.
        trace_period: Sampling period of the trace [s].
        ground: Each foot's ground plane, unit normals (n_feet, 3) and offsets ``n . x`` [m]
            (:meth:`~steadyarm.sim.terrain.Terrain.foot_planes`): ``q`` is then used as it
            stands on that terrain and lift is measured along the normals; None: flat floor,
            the lowest foot put on it.

    Returns:
        The result, with the force at failure.
    """
    q = settle(scene, q, on_floor=ground is None)
    dt = scene.model.opt.timestep
    n_steps = round(ramp.duration / dt)
    n_settle = round(ramp.settle_time / dt)
    every = max(1, round(trace_period / dt))
    push = _EndEffectorPush(scene, ramp, arm_feedforward)
    watch = _FailureWatch(criteria or FailureCriteria(), scene.robot.n_arm)
    trace: list[tuple[float, float, float, float, float]] = []
    trace_q: list[np.ndarray] = []
    ee0 = _ee_in_base(scene)
    wall0 = time.perf_counter()
    with PhysicsStep(scene, q, gains, hold_arm=True, balance=balance, ground=ground) as physics:
        for k in range(n_steps):
            t = k * dt
            s = push.apply(t)
            tau = physics.step(push.arm_offset)
            if k == n_settle:
                physics.mark_reference()
                ee0 = _ee_in_base(scene)
            lift, slip, cz = physics.foot_gap(), physics.foot_slip(), physics.tilt_cos()
            if k % every == 0:
                trace.append((t, s, lift.max(), slip.max(), math.degrees(math.acos(cz))))
                trace_q.append(scene.joints.to_pin_q(scene.data.qpos))
            if k < n_settle or watch.failed:
                continue
            watch.check(s, t, lift, slip, cz, physics.unstable, tau[scene.arm_joint_idx])
            if watch.failed and stop_on_failure:
                break
    wall = time.perf_counter() - wall0
    ee_moved = float(np.linalg.norm(_ee_in_base(scene) - ee0))
    qs = np.array(trace_q).reshape(len(trace_q), scene.robot.model.nq)
    return _ramp_result(ramp, watch, trace, qs, ee_moved, float(scene.data.time), wall)


class _EndEffectorPush:
    """The ramp's force on the robot at the end-effector point, and the arm torques exerting it."""

    def __init__(self, scene: Scene, ramp: ForceRamp, arm_feedforward: bool) -> None:
        self.scene = scene
        self.ramp = ramp
        self.arm_feedforward = arm_feedforward
        self._arm_dofs = scene.joints.mj_dof_idx[scene.arm_joint_idx]
        self._jacp = np.zeros((3, scene.model.nv))
        self.arm_offset: np.ndarray | None = (
            np.zeros(scene.robot.n_arm) if arm_feedforward else None
        )

    def apply(self, t: float) -> float:
        """Apply the force of time ``t`` [s] (``xfrc_applied``) and update :attr:`arm_offset`.

        Returns:
            The force's magnitude [N].
        """
        s = self.ramp.force_at(t)
        F = s * self.ramp.direction  # exerted by the end effector on the world
        apply_ee_force(self.scene, -F)
        if self.arm_feedforward and s > 0:
            sc = self.scene
            mujoco.mj_jac(sc.model, sc.data, self._jacp, None, sc.ee_point_world(), sc.ee_body_id)
            self.arm_offset = self._jacp[:, self._arm_dofs].T @ F  # J^T F [N m]
        return s


class _FailureWatch:
    """The first failure of the base, and the first foot to lose contact."""

    def __init__(self, criteria: FailureCriteria, n_arm: int) -> None:
        self.cos_tilt = math.cos(math.radians(criteria.tilt_deg))
        self.criteria = criteria
        self.failed = False
        self.reason: str | None = None
        self.foot: int | None = None
        self.force, self.time = math.nan, math.nan
        self.arm_torque = np.full(n_arm, math.nan)
        self.loss_force, self.loss_time = math.nan, math.nan
        self.loss_foot: int | None = None

    def check(
        self,
        s: float,
        t: float,
        lift: np.ndarray,
        slip: np.ndarray,
        cz: float,
        unstable: bool,
        arm_torque: np.ndarray,
    ) -> None:
        """Look at one step: force ``s`` [N] at ``t`` [s], gaps and slips [m], tilt cosine."""
        if self.loss_foot is None and lift.max() > 0:
            self.loss_force, self.loss_time, self.loss_foot = s, t, int(np.argmax(lift))
        why, foot = None, None
        if unstable:
            why = "unstable"
        elif lift.max() > self.criteria.lift:
            why, foot = "lift", int(np.argmax(lift))
        elif slip.max() > self.criteria.slip:
            why, foot = "slip", int(np.argmax(slip))
        elif cz < self.cos_tilt:
            why = "tilt"
        if why is not None:
            self.failed, self.reason, self.foot = True, why, foot
            self.force, self.time = s, t
            self.arm_torque = arm_torque.copy()


def _ramp_result(
    ramp: ForceRamp,
    watch: _FailureWatch,
    trace: list[tuple[float, float, float, float, float]],
    trace_q: np.ndarray,
    ee_moved: float,
    sim_time: float,
    wall: float,
) -> RampResult:
    tr = np.array(trace, dtype=float).reshape(-1, 5)
    cols = [np.ascontiguousarray(tr[:, i]) for i in range(5)]
    tau_fail = watch.arm_torque
    for a in (*cols, tau_fail, trace_q):
        a.setflags(write=False)
    return RampResult(
        ramp=ramp,
        failed=watch.failed,
        failure_force=watch.force,
        failure_time=watch.time,
        contact_loss_force=watch.loss_force,
        contact_loss_time=watch.loss_time,
        contact_loss_foot=watch.loss_foot,
        reason=watch.reason,
        foot=watch.foot,
        arm_torque_at_failure=tau_fail,
        ee_deflection=ee_moved,
        trace_time=cols[0],
        trace_force=cols[1],
        trace_lift=cols[2],
        trace_slip=cols[3],
        trace_tilt_deg=cols[4],
        trace_q=trace_q,
        sim_time=sim_time,
        wall_time=wall,
    )


def _ee_in_base(scene: Scene) -> np.ndarray:
    """End-effector point in the root body's frame [m]."""
    b = scene.root_body_id
    return scene.base_rotation().T @ (scene.ee_point_world() - scene.data.xpos[b])
