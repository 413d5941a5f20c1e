"""Run a :class:`~steadyarm.sim.scenario.Scenario` in MuJoCo: physics, legs, arm controller, task.

The loops (dm_control's ``compute_n_steps``: integer sub-steps, checked when built):

* physics at ``rates.physics_hz`` (MuJoCo timestep ``1 / physics_hz``, 1 kHz by default);
* arm limiter (:meth:`ArmController.arm_tick`) at ``rates.arm_hz`` (1 kHz);
* base stabilizer (:meth:`ArmController.base_tick`) at ``rates.base_hz`` (200 Hz);
* legs by the stiff :class:`~steadyarm.sim.stance.StanceController` at the physics rate.

The arm controller sees only what the robot measures: joint positions and velocities (the base
state as a perfect state estimate) and the arm torques it sent on the previous tick. MuJoCo's
contact and constraint forces go only to the metrics.

Faults (:mod:`steadyarm.sim.faults`) enter where a real robot would meet them: the floor's true
friction in MuJoCo's geoms, an unknown payload in MuJoCo's hand body, the torque sensors in the
``tau_measured`` the controller is given, and late or lost base updates between
:meth:`ArmController.base_tick` and the arm limiter (each update is computed from the state at
its own time and stamped with it, then handed to the controller when it arrives).

With ``limiter.enabled`` false the :class:`PassThroughController` sends the requested torques,
clipped to the arm's torque limits (the motors saturate); it still builds the torque-limit model
(at :data:`PASS_THROUGH_MODEL_HZ`) so that the metrics can say how far outside it the run went.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import mujoco
import numpy as np

import steadyarm.sim.scene as scene_module
from steadyarm.errors import ConfigError, SteadyArmError
from steadyarm.limiter.torque_instructor import EndEffectorTarget, ImpedanceInstructor
from steadyarm.robot import Robot, load_robot
from steadyarm.sim.faults import FaultInjector, physics_friction
from steadyarm.sim.metrics import CONTACT_FORCE, RunMetrics, Trace, compute_metrics
from steadyarm.sim.scenario import (
    Scenario,
    Task,
    TaskContext,
    attach_point_mass,
    make_task,
    point_velocity,
)
from steadyarm.sim.scene import Scene, SceneOptions, build_scene, settle
from steadyarm.sim.stance import StanceController, StanceGains
from steadyarm.stabilizer.torque_modeler import TorqueLimitModel, torque_limit_model

PASS_THROUGH_MODEL_HZ = 2.0
"""Rate at which the limiter-off run rebuilds the model for its metrics [Hz].

A model takes tens to hundreds of milliseconds to build; the limiter-off run needs it only to
count violations and to know the limit at the start."""
SNAPSHOT_HZ = 50.0
"""Rate at which ``qpos`` is kept for pictures [Hz]."""
ARM_ARMATURE = 0.02
"""Reflected rotor inertia of every non-leg joint, in MuJoCo and in the robot's Pinocchio model
[kg m^2]. Geared arm motors have it (a 100:1 gear turns 2e-6 kg m^2 of rotor into 0.02); without it
the wrist roll (8e-4 kg m^2 of link) is unstable at 1 kHz under the impedance's explicit damping."""
FALL_TILT_DEG = 45.0
"""A run stops early once the base has tilted this far [deg]."""


def rate_ratios(physics_hz: float, arm_hz: float, base_hz: float) -> tuple[int, int]:
    """Physics steps per arm tick and per base tick; they must be integers.

    Args:
        physics_hz: Physics rate [Hz].
        arm_hz: Arm limiter rate [Hz], at most ``physics_hz``.
        base_hz: Base stabilizer rate [Hz], at most ``arm_hz``.

    Returns:
        ``(n_arm, n_base)``: physics steps per arm tick and per base tick, ``n_base`` a
        multiple of ``n_arm``.

    Raises:
        ConfigError: A ratio is not an integer (within 1e-9) or a rate is faster than the loop
            that runs it.
    """

    def ratio(field: str, fast: float, slow: float) -> int:
        r = fast / slow
        n = round(r)
        if n < 1 or abs(r - n) > 1e-9 * max(1.0, r):
            raise ConfigError(
                field, slow, f"a rate that divides {fast:g} Hz an integer number of times"
            )
        return n

    n_arm = ratio("rates.arm_hz", physics_hz, arm_hz)
    per_base = ratio("rates.base_hz", arm_hz, base_hz)
    return n_arm, n_arm * per_base


class ControllerLike(Protocol):
    """What the runner needs of an arm controller (:class:`steadyarm.controller.ArmController`)."""

    def base_tick(self, q: np.ndarray, tau_request: np.ndarray | None = ..., t: float = ...) -> Any:
        """Base stabilizer tick."""
        ...

    def arm_tick(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        tau_request: np.ndarray,
        tau_measured: np.ndarray,
        contact: bool | None = ...,
        t: float = ...,
        dt: float = ...,
    ) -> Any:
        """Arm limiter tick."""
        ...


@dataclass(frozen=True)
class PassThroughCommand:
    """The limiter-off arm command, with the fields of ``ArmCommand`` the runner reads.

    Attributes:
        tau: Sent torques (the request clipped to the torque limits) [N m], (n_arm,).
        requested: The request [N m], (n_arm,).
        coarse: None (no adjustment).
        residual: Zeros (no observer runs) [N m], (n_arm,).
        contact: Always False (no observer).
        adjusted: Always False.
        fault: Always None.
    """

    tau: np.ndarray
    requested: np.ndarray
    coarse: np.ndarray | None
    residual: np.ndarray
    contact: bool = False
    adjusted: bool = False
    fault: str | None = None


@dataclass(frozen=True)
class PassThroughUpdate:
    """The limiter-off base update: only the model, for the metrics.

    Attributes:
        model: The torque-limit model at the last rebuild, or None.
    """

    model: TorqueLimitModel | None


class PassThroughController:
    """``limiter: off``: send the request, clipped to the arm's torque limits."""

    def __init__(
        self,
        robot: Robot,
        *,
        friction: float,
        min_normal_force: float,
        friction_sides: int = 8,
        model_period: float = 1.0 / PASS_THROUGH_MODEL_HZ,
    ) -> None:
        """Keep the settings the metrics model is built with.

        Args:
            robot: The robot.
            friction: Coulomb coefficient [-].
            min_normal_force: Normal force every foot keeps [N].
            friction_sides: Friction pyramid edges [-].
            model_period: Time between model rebuilds [s].
        """
        self.robot = robot
        self.friction = friction
        self.min_normal_force = min_normal_force
        self.friction_sides = friction_sides
        self._period = model_period
        self._t_model = -math.inf
        self._model: TorqueLimitModel | None = None
        self._zeros = np.zeros(robot.n_arm)
        self._zeros.setflags(write=False)

    def base_tick(
        self, q: np.ndarray, tau_request: np.ndarray | None = None, t: float = 0.0
    ) -> PassThroughUpdate:
        """Rebuild the model every ``model_period``; keep the last one if the base is lost."""
        if t - self._t_model >= self._period - 1e-12:
            self._t_model = t
            with contextlib.suppress(SteadyArmError):
                self._model = torque_limit_model(
                    self.robot,
                    q,
                    friction=self.friction,
                    min_normal_force=self.min_normal_force,
                    friction_sides=self.friction_sides,
                )
        return PassThroughUpdate(model=self._model)

    def arm_tick(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        tau_request: np.ndarray,
        tau_measured: np.ndarray,
        contact: bool | None = None,
        t: float = 0.0,
        dt: float = 0.001,
    ) -> PassThroughCommand:
        """The request clipped to the torque limits [N m]."""
        lim = self.robot.torque_limits
        return PassThroughCommand(
            tau=np.clip(tau_request, -lim, lim),
            requested=np.asarray(tau_request, dtype=float).copy(),
            coarse=None,
            residual=self._zeros,
            contact=bool(contact) if contact is not None else False,
        )


def make_controller(scenario: Scenario, robot: Robot) -> ControllerLike:
    """The arm controller the scenario asks for.

    Raises:
        ConfigError: The limiter is on but :mod:`steadyarm.controller` is not available.
    """
    lim = scenario.limiter
    if not lim.enabled:
        return PassThroughController(
            robot,
            friction=scenario.friction,
            min_normal_force=scenario.min_normal_force,
            friction_sides=lim.friction_sides,
        )
    try:
        from steadyarm.controller import ArmController
    except ImportError as e:
        raise ConfigError(
            "limiter.enabled", True, f"false: steadyarm.controller cannot be imported ({e})"
        ) from e
    ctrl: ControllerLike = ArmController(
        robot,
        friction=scenario.friction,
        min_normal_force=scenario.min_normal_force,
        friction_sides=lim.friction_sides,
        projection=lim.projection,
        limit_fraction=lim.limit_fraction,
        observer=lim.observer,
    )
    return ctrl


def load_scenario_robot(scenario: Scenario) -> Robot:
    """Load the scenario's robot."""
    spec = scenario.robot
    if spec.name is not None:
        robot = load_robot(spec.name)
    else:
        assert spec.description is not None
        robot = load_robot(spec.description, spec.config)
    # the same rotor inertia as the MuJoCo scene, so that M(q) of the observers matches
    armature = np.array(robot.model.armature, dtype=float)
    legs = set(scene_module.leg_joint_names(robot))
    for j in range(2, robot.model.njoints):
        if str(robot.model.names[j]) not in legs:
            joint = robot.model.joints[j]
            armature[joint.idx_v : joint.idx_v + joint.nv] = ARM_ARMATURE
        else:
            joint = robot.model.joints[j]
            armature[joint.idx_v : joint.idx_v + joint.nv] = SceneOptions().leg_armature
    robot.model.armature = armature
    return robot


def start_configuration(scenario: Scenario, robot: Robot) -> np.ndarray:
    """The scenario's start configuration (Pinocchio order).

    Raises:
        ConfigError: Unknown pose or joint name.
    """
    q = robot.pose(scenario.start_pose.pose)
    model = robot.model
    for name, value in scenario.start_pose.joints.items():
        if not model.existJointName(name):
            raise ConfigError(f"start_pose.joints.{name}", value, "a joint of the robot")
        j = model.joints[model.getJointId(name)]
        if j.nq != 1:
            raise ConfigError(f"start_pose.joints.{name}", value, "a 1-DOF joint")
        q[j.idx_q] = value
    return robot.check_configuration(q, "start_pose")


def build_task_scene(scenario: Scenario, robot: Robot, task: Task, q_start: np.ndarray) -> Scene:
    """Build the MuJoCo scene of the scenario: the robot, a floor and the task's geometry.

    Args:
        scenario: The scenario (friction, rates, robot files); a ``friction`` fault sets the
            floor's and feet's coefficient.
        robot: Its robot.
        task: Its task; :meth:`Task.add_geometry` edits the spec, :meth:`Task.bind` gets the ids.
        q_start: Start configuration; the geometry is placed relative to the end effector there,
            with the lowest foot on the floor.

    Returns:
        The compiled scene.
    """
    options = SceneOptions(
        timestep=1.0 / scenario.rates.physics_hz,
        friction=physics_friction(scenario.faults, scenario.friction),
        arm_armature=ARM_ARMATURE,
    )
    description = scenario.robot.description
    plain = build_scene(robot, options, description)
    q = q_start.copy()
    state = robot.evaluate(q)
    q[2] -= float(np.min(state.foot_points[:, 2]))
    state = robot.evaluate(q)
    ctx = TaskContext(
        ee_body=plain.model.body(plain.ee_body_id).name,
        ee_point_in_body=np.asarray(plain.ee_point_in_body, dtype=float).copy(),
        ee_start=np.asarray(state.ee_point, dtype=float).copy(),
        ee_rotation=np.asarray(state.ee_rotation, dtype=float).copy(),
        robot_mass=robot.mass,
    )
    scene = build_scene(
        robot, options, description, edit_spec=lambda spec: task.add_geometry(spec, ctx)
    )
    task.bind(scene.model, scene.root_body_id, scene.ee_body_id)
    return scene


@dataclass(frozen=True)
class RunResult:
    """A finished run.

    Attributes:
        scenario: What was run.
        metrics: The summary.
        trace: The time series.
        start_model: The torque-limit model at the start pose (after settling), or None.
        snapshot_t: Task times of the kept states [s], (m,).
        snapshot_qpos: MuJoCo ``qpos`` at those times, (m, nq_mj).
        scene: The scene (model with the task geometry), for pictures.
        robot: The robot.
        notes: Messages from the run (e.g. why it stopped early).
        contact_threshold: The controller's per-joint contact level [N m], or None.
        controller_faults: Arm-tick faults flagged by the controller, by reason code [-]
            (``ArmController.diagnostics.faults``; empty for the limiter-off controller).
        base_faults: Base-tick faults by reason code [-].
        injected: What the fault injector did (base updates sent, dropped, delivered, the
            oldest on arrival [s]); empty without a base-updates fault.
    """

    scenario: Scenario
    metrics: RunMetrics
    trace: Trace
    start_model: TorqueLimitModel | None
    snapshot_t: np.ndarray
    snapshot_qpos: np.ndarray
    scene: Scene
    robot: Robot
    notes: tuple[str, ...] = ()
    contact_threshold: np.ndarray | None = None
    controller_faults: Mapping[str, int] = field(default_factory=dict)
    base_faults: Mapping[str, int] = field(default_factory=dict)
    injected: Mapping[str, Any] = field(default_factory=dict)

    def limit_bound_by(self) -> str | None:
        """What binds the quasi-static limit along the force direction: ``base`` or ``actuators``.

        None without a start model. ``actuators`` means the arm is too weak to upset the base
        in that direction: its torque limits bind before the feet would lift or slide.
        """
        model = self.start_model
        if model is None:
            return None
        d = np.asarray(self.metrics.ee_force_direction, dtype=float)
        F = np.concatenate([d, np.zeros(3)])
        ad = model.arm_set.A @ F
        pos = ad > 1e-12
        base = float(np.min(model.arm_set.b[pos] / ad[pos])) if pos.any() else math.inf
        return "base" if base <= model.max_ee_force(d) + 1e-9 else "actuators"

    def to_json(self) -> dict[str, Any]:
        """The JSON object of the run (schema ``steadyarm.sim/1``)."""
        from steadyarm.sim.metrics import SCHEMA

        s = self.scenario
        return {
            "schema": SCHEMA,
            "scenario": s.name,
            "source": str(s.source) if s.source else None,
            "robot": s.robot.label,
            "task": s.task.kind,
            "limiter": "on" if s.limiter.enabled else "off",
            "limit_fraction": s.limiter.limit_fraction,
            "projection": s.limiter.projection,
            "friction": s.friction,
            "true_friction": physics_friction(s.faults, s.friction),
            "faults": [f.to_json() for f in s.faults],
            "controller_faults": dict(self.controller_faults),
            "base_faults": dict(self.base_faults),
            "injected": dict(self.injected),
            "min_normal_force_N": s.min_normal_force,
            "duration_s": s.duration,
            "seed": s.seed,
            "limit_bound_by": self.limit_bound_by(),
            "metrics": self.metrics.to_json(),
            "notes": list(self.notes),
        }


class Runner:
    """Steps one scenario: physics, stance legs, arm controller and task hooks."""

    def __init__(self, scenario: Scenario, *, progress: bool = False) -> None:
        """Check the rates, load the robot, build the scene, the controller and the task.

        Args:
            scenario: What to run.
            progress: Show a tqdm progress bar.

        Raises:
            ConfigError: Rates that do not divide, bad start pose, a per-joint fault value of
                the wrong length, or the limiter is on but no controller is available.
        """
        r = scenario.rates
        self.n_arm, self.n_base = rate_ratios(r.physics_hz, r.arm_hz, r.base_hz)
        self.scenario = scenario
        self.progress = progress
        self.robot = load_scenario_robot(scenario)
        self.q_start = start_configuration(scenario, self.robot)
        self.task = make_task(scenario)
        self.scene = build_task_scene(scenario, self.robot, self.task, self.q_start)
        self.controller = make_controller(scenario, self.robot)
        self.faults = FaultInjector(scenario.faults, n_arm=self.robot.n_arm, seed=scenario.seed)
        if self.faults.payload_mass > 0:
            attach_point_mass(
                self.scene.model,
                self.scene.ee_body_id,
                self.faults.payload_mass,
                self.scene.ee_point_in_body,
            )
        imp = scenario.impedance
        self.instructor = ImpedanceInstructor(
            self.robot,
            stiffness=imp.stiffness,
            damping=imp.damping,
            rot_stiffness=imp.rot_stiffness,
            rot_damping=imp.rot_damping,
            joint_damping=imp.joint_damping,
        )

    def run(self) -> RunResult:
        """Run the scenario to its duration (or until the base falls) and measure it."""
        sc, scene, task, robot = self.scenario, self.scene, self.task, self.robot
        m, d = scene.model, scene.data
        jm = scene.joints
        dt = m.opt.timestep
        arm_dt = dt * self.n_arm
        n_steps = round(sc.duration / dt)
        n_settle = round(sc.settle_time / dt)
        n_samples = n_steps // self.n_arm
        q0 = settle(scene, self.q_start)
        stance = StanceController(scene, q0, hold_arm=False)
        gains = StanceGains()
        other = np.asarray(scene.other_joint_idx)
        other_dofs = jm.mj_dof_idx[other]
        damping0 = m.dof_damping[other_dofs].copy()
        m.dof_damping[other_dofs] = damping0 + gains.arm_kv  # implicit, as the stance legs
        q_other_ref = d.qpos[jm.mj_qpos_idx[other]].copy()
        arm_idx = np.asarray(scene.arm_joint_idx)
        n_arm_j = robot.n_arm
        feet = np.asarray(scene.foot_geom_ids)
        n_feet = len(feet)
        foot_index = {int(g): i for i, g in enumerate(feet)}
        radius = m.geom_size[feet, 0]
        down = np.zeros((n_feet, 3))
        down[:, 2] = -radius
        foot_bodies = m.geom_bodyid[feet]
        foot_roots = m.body_rootid[foot_bodies]
        root = scene.root_body_id

        tr: dict[str, np.ndarray] = {
            "t": np.full(n_samples, np.nan),
            "tilt_deg": np.zeros(n_samples),
            "foot_gap": np.zeros((n_samples, n_feet)),
            "foot_slip": np.zeros((n_samples, n_feet)),
            "foot_normal": np.zeros((n_samples, n_feet)),
            "foot_tangential": np.zeros((n_samples, n_feet)),
            "ee_force": np.zeros((n_samples, 3)),
            "limit_along_task": np.full(n_samples, np.nan),
            "true_contact": np.zeros(n_samples, dtype=bool),
            "detected_contact": np.zeros(n_samples, dtype=bool),
            "adjusted": np.zeros(n_samples, dtype=bool),
            "tau_requested": np.zeros((n_samples, n_arm_j)),
            "tau_sent": np.zeros((n_samples, n_arm_j)),
            "tau_coarse": np.full((n_samples, n_arm_j), np.nan),
            "residual": np.zeros((n_samples, n_arm_j)),
            "model_margin": np.full(n_samples, np.nan),
            "com_xy": np.zeros((n_samples, 2)),
            "ee_xyz": np.zeros((n_samples, 3)),
            "flagged": np.zeros(n_samples, dtype=bool),
        }
        snap_every = max(1, round(1.0 / (SNAPSHOT_HZ * dt)))
        snaps_t: list[float] = []
        snaps_q: list[np.ndarray] = []
        notes: list[str] = []
        z0 = scene.base_rotation()[:, 2]
        slip_vec = np.zeros((n_feet, 2))
        tau_sent = np.zeros(n_arm_j)
        tau_req: np.ndarray | None = None
        upd: Any = None
        cmd: Any = None
        start_model: TorqueLimitModel | None = None
        limit_cache: tuple[int, float] = (-1, math.nan)
        ee_rest = scene.ee_point_world().copy()
        R_rest = robot.evaluate(q0).ee_rotation.copy()
        direction = task.direction
        unstable = False
        f6 = np.zeros(6)
        faults = self.faults
        payload = faults.payload_mass
        gravity = -np.asarray(m.opt.gravity, dtype=float)
        v_payload: np.ndarray | None = None
        f_payload = np.zeros(3)
        bar = None
        if self.progress:
            from tqdm import tqdm

            onoff = "on" if sc.limiter.enabled else "off"

            bar = tqdm(
                total=n_steps,
                desc=f"{sc.name} ({sc.robot.label}, limiter {onoff})",
                unit="ms",
                leave=False,
            )
        wall0 = time.perf_counter()
        sample = 0
        try:
            for k in range(n_steps):
                t_task = (k - n_settle) * dt
                if k == n_settle:
                    ee_rest = scene.ee_point_world().copy()
                    task.initialize(m, d, ee_rest)
                    z0 = scene.base_rotation()[:, 2]
                    slip_vec[:] = 0.0
                    q_now = jm.to_pin_q(d.qpos)
                    R_rest = robot.evaluate(q_now).ee_rotation.copy()
                if k % self.n_arm == 0:
                    q = jm.to_pin_q(d.qpos)
                    dq = jm.to_pin_v(d.qpos, d.qvel)
                    if k % self.n_base == 0:
                        faults.base_update(float(d.time), t_task, q, tau_req)
                    for u in faults.arrivals(float(d.time)):
                        upd = self.controller.base_tick(u.q, u.tau_request, t=u.t)
                        if k >= n_settle and start_model is None:
                            start_model = getattr(upd, "model", None)
                    if k >= n_settle:
                        target = task.target(t_task)
                    else:
                        target = EndEffectorTarget(position=ee_rest.copy())
                    if target.rotation is None:
                        target = dataclasses.replace(target, rotation=R_rest)
                    tau_req = self.instructor.request(q, dq, target)
                    measured = faults.measured_torque(tau_sent, t_task)
                    cmd = self.controller.arm_tick(
                        q, dq, tau_req, measured, t=float(d.time), dt=arm_dt
                    )
                    tau_sent = np.asarray(cmd.tau, dtype=float).copy()
                task.before_step(m, d, t_task)
                tau = stance.torques()
                qo = d.qpos[jm.mj_qpos_idx[other]]
                tau[other] = gains.arm_kp * (q_other_ref - qo) + d.qfrc_bias[other_dofs]
                tau[arm_idx] = tau_sent
                d.ctrl[:] = tau
                mujoco.mj_step(m, d)
                task.after_step(m, d, t_task)
                if payload > 0:  # the unknown payload's force on the hand, m (g + a)
                    v = point_velocity(m, d, scene.ee_body_id, scene.ee_point_in_body)
                    if v_payload is not None:
                        f_payload = payload * ((v - v_payload) / dt + gravity)
                    v_payload = v
                if d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0:
                    unstable = True
                    notes.append(f"MuJoCo reported a bad acceleration at t = {d.time:.3f} s")
                    break
                # slip of the material point at the bottom of each foot sphere
                cvel = d.cvel[foot_bodies]
                rr = d.geom_xpos[feet] + down - d.subtree_com[foot_roots]
                slip_vec += (cvel[:, 3:5] + np.cross(cvel[:, :3], rr)[:, :2]) * dt
                if k % snap_every == 0:
                    snaps_t.append(t_task)
                    snaps_q.append(d.qpos.copy())
                if (k + 1) % self.n_arm != 0 or sample >= n_samples:
                    continue
                i = sample
                sample += 1
                tr["t"][i] = t_task + dt
                cz = float(np.clip(d.xmat[root].reshape(3, 3)[:, 2] @ z0, -1.0, 1.0))
                tilt = math.degrees(math.acos(cz))
                tr["tilt_deg"][i] = tilt
                tr["foot_gap"][i] = d.geom_xpos[feet, 2] - radius
                tr["foot_slip"][i] = np.linalg.norm(slip_vec, axis=1)
                normal = tr["foot_normal"][i]
                tangential = tr["foot_tangential"][i]
                for c_i in range(d.ncon):
                    c = d.contact[c_i]
                    foot = foot_index.get(int(c.geom1), foot_index.get(int(c.geom2)))
                    if foot is None:
                        continue
                    mujoco.mj_contactForce(m, d, c_i, f6)
                    normal[foot] += f6[0]
                    tangential[foot] += math.hypot(f6[1], f6[2])
                F = task.ee_force_on_world(m, d) + f_payload
                tr["ee_force"][i] = F
                tr["true_contact"][i] = float(np.linalg.norm(F)) > CONTACT_FORCE
                tr["com_xy"][i] = d.subtree_com[root, :2]
                tr["ee_xyz"][i] = scene.ee_point_world()
                tr["tau_requested"][i] = cmd.requested if cmd.requested is not None else tau_req
                tr["tau_sent"][i] = tau_sent
                if getattr(cmd, "coarse", None) is not None and cmd.adjusted:
                    tr["tau_coarse"][i] = cmd.coarse
                tr["residual"][i] = cmd.residual
                tr["detected_contact"][i] = bool(cmd.contact)
                tr["adjusted"][i] = bool(cmd.adjusted)
                tr["flagged"][i] = getattr(cmd, "fault", None) is not None
                model = getattr(upd, "model", None)
                own = float(getattr(cmd, "margin", math.nan))
                if math.isfinite(own):  # the controller's margin in its model at this pose
                    tr["model_margin"][i] = own
                elif model is not None:
                    tr["model_margin"][i] = model.polytope.margin(tau_sent)
                if model is not None:
                    if limit_cache[0] != id(model):
                        limit_cache = (id(model), model.max_ee_force(direction))
                    tr["limit_along_task"][i] = limit_cache[1]
                if bar is not None and k % 100 == 0:
                    bar.update(100)
                if tilt > FALL_TILT_DEG:
                    notes.append(f"stopped at t = {t_task:.3f} s: the base fell ({tilt:.0f} deg)")
                    break
        finally:
            stance.release()
            m.dof_damping[other_dofs] = damping0
            if bar is not None:
                bar.close()
        wall = time.perf_counter() - wall0
        for key in tr:
            tr[key] = tr[key][:sample]
        trace = Trace(**tr, unstable=unstable, sim_time=float(d.time), wall_time=wall)
        limit_along = start_model.max_ee_force if start_model is not None else None
        metrics = compute_metrics(trace, direction, limit_along)
        detector = getattr(self.controller, "detector", None)
        thresholds = getattr(detector, "thresholds", None)
        level = getattr(thresholds, "contact_on", None)
        diagnostics = getattr(self.controller, "diagnostics", None)
        return RunResult(
            controller_faults=dict(getattr(diagnostics, "faults", {})),
            base_faults=dict(getattr(diagnostics, "base_faults", {})),
            injected=faults.summary(),
            contact_threshold=None if level is None else np.asarray(level, dtype=float),
            scenario=sc,
            metrics=metrics,
            trace=trace,
            start_model=start_model,
            snapshot_t=np.array(snaps_t),
            snapshot_qpos=np.array(snaps_q).reshape(len(snaps_q), m.nq),
            scene=scene,
            robot=robot,
            notes=tuple(notes),
        )


def run_scenario(scenario: Scenario, *, progress: bool = False) -> RunResult:
    """Build a :class:`Runner` for ``scenario`` and run it."""
    return Runner(scenario, progress=progress).run()
