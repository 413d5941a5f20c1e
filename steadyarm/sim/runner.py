"""Run a :class:`~steadyarm.sim.scenario.Scenario` in MuJoCo: physics, legs, arm controller, task.

The loops (dm_control's ``compute_n_steps``: integer sub-steps, checked when built):

* physics at ``rates.physics_hz`` (MuJoCo timestep ``1 / physics_hz``, 1 kHz by default), one
  :class:`~steadyarm.sim.physics.PhysicsStep` each (the legs by the stiff stance controller);
* arm limiter (:meth:`ArmController.arm_tick`) at ``rates.arm_hz`` (1 kHz);
* base stabilizer (:meth:`ArmController.base_tick`) at ``rates.base_hz`` (200 Hz).

The arm controller sees only what the robot measures: joint positions and velocities (the base
state as a perfect state estimate) and the arm torques it sent on the previous tick. MuJoCo's
contact and constraint forces go only to the metrics, through the
:class:`~steadyarm.sim.recorder.Recorder`.

Faults (:mod:`steadyarm.sim.faults`) enter where a real robot would meet them: the floor's true
friction in MuJoCo's geoms, an unknown payload in MuJoCo's hand body, the torque sensors in the
``tau_measured`` the controller is given, and late or lost base updates between
:meth:`ArmController.base_tick` and the arm limiter (each update is computed from the state at
its own time and stamped with it, then handed to the controller when it arrives).

With ``limiter.enabled`` false the controller runs in its limiter-off mode: it sends the
requested torques clipped to the arm's torque limits (the motors saturate). Its base tick still
builds the torque-limit model, so that the metrics can say how far outside it the run went; the
runner calls it only at :data:`LIMITER_OFF_MODEL_HZ`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from steadyarm.controller import ArmCommand, ArmController
from steadyarm.errors import ConfigError
from steadyarm.limiter.torque_instructor import EndEffectorTarget, ImpedanceInstructor
from steadyarm.limiter.torque_transmitter import HeldArm, TorqueTransmitter
from steadyarm.params import FootGround
from steadyarm.robot import Robot, load_robot
from steadyarm.sim.faults import FaultInjector, PendingUpdate, physics_friction
from steadyarm.sim.gait import GaitPlayer
from steadyarm.sim.metrics import SCHEMA, RunMetrics, Trace, compute_metrics
from steadyarm.sim.mujoco_state import MujocoState
from steadyarm.sim.payload import PayloadForce, attach_point_mass
from steadyarm.sim.physics import PhysicsStep
from steadyarm.sim.recorder import Recorder
from steadyarm.sim.scenario import Scenario
from steadyarm.sim.scene import (
    ARM_ARMATURE,
    Scene,
    SceneOptions,
    build_scene,
    leg_joint_names,
    settle,
)
from steadyarm.sim.task_clock import TaskClock
from steadyarm.sim.tasks import Task, TaskContext, make_task
from steadyarm.sim.terrain import Terrain, add_to_spec, stand_on_terrain, terrain_of
from steadyarm.stabilizer.torque_modeler import TorqueLimitModel

LIMITER_OFF_MODEL_HZ = 2.0
"""Rate at which the limiter-off run rebuilds the model for its metrics [Hz].

A model takes tens to hundreds of milliseconds to build; the limiter-off run needs it only to
count violations and to know the limit at the start."""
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


def make_controller(scenario: Scenario, robot: Robot) -> ArmController:
    """The arm controller of the scenario: its stance and limiter parameters (on or off)."""
    return ArmController(robot, scenario.stance, scenario.limiter)


def load_scenario_robot(scenario: Scenario) -> Robot:
    """Load the scenario's robot, with the rotor inertia of the MuJoCo scene.

    The same armature as the scene (legs :attr:`SceneOptions.leg_armature`, other joints
    :data:`~steadyarm.sim.scene.ARM_ARMATURE`), so that M(q) of the observers matches.
    """
    spec = scenario.robot
    if spec.name is not None:
        robot = load_robot(spec.name)
    else:
        assert spec.description is not None
        robot = load_robot(spec.description, spec.config)
    armature = np.array(robot.model.armature, dtype=float)
    legs = leg_joint_names(robot)
    leg_armature = SceneOptions().leg_armature
    for j in range(2, robot.model.njoints):
        joint = robot.model.joints[j]
        leg = str(robot.model.names[j]) in legs
        armature[joint.idx_v : joint.idx_v + joint.nv] = leg_armature if leg else ARM_ARMATURE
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


def build_task_scene(
    scenario: Scenario,
    robot: Robot,
    task: Task,
    q_start: np.ndarray,
    terrain: Terrain | None = None,
) -> Scene:
    """Build the MuJoCo scene of the scenario: the robot, a floor and the task's geometry.

    Args:
        scenario: The scenario (friction, rates, robot files); a ``friction`` fault sets the
            floor's and feet's coefficient.
        robot: Its robot.
        task: Its task; :meth:`Task.add_geometry` edits the spec, :meth:`Task.bind` gets the ids.
        q_start: Start configuration; the geometry is placed relative to the end effector there,
            with the lowest foot on the floor (on a terrain other than the flat floor: as
            given, already standing on it, :func:`~steadyarm.sim.terrain.stand_on_terrain`).
        terrain: The scenario's ground in MuJoCo (a tilted floor, steps); None: flat.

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
    terrain = terrain or Terrain()
    q = q_start.copy()
    state = robot.evaluate(q)
    if terrain.flat:
        q[2] -= float(np.min(state.foot_points[:, 2]))
        state = robot.evaluate(q)
    ctx = TaskContext(
        ee_body=plain.model.body(plain.ee_body_id).name,
        ee_point_in_body=np.asarray(plain.ee_point_in_body, dtype=float).copy(),
        ee_start=np.asarray(state.ee_point, dtype=float).copy(),
        ee_rotation=np.asarray(state.ee_rotation, dtype=float).copy(),
        robot_mass=robot.mass,
    )

    def edit(spec: Any) -> None:
        if not terrain.flat:
            add_to_spec(spec, robot, q, terrain)
        task.add_geometry(spec, ctx)

    scene = build_scene(robot, options, description, edit_spec=edit)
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
        contact_threshold: The controller's per-joint contact level [N m], or None (limiter
            off: no observer runs).
        controller_faults: Arm-tick faults flagged by the controller, by reason code [-]
            (``ArmController.diagnostics.faults``; empty with the limiter off).
        base_faults: Base-tick faults by reason code [-]; empty with the limiter off.
        injected: What the fault injector did (base updates sent, dropped, delivered, the
            oldest on arrival [s]); empty without a base-updates fault.
        stale_ticks: Arm ticks the limiter spent in its stale mode (no base tick for longer
            than ``stale_after``) [-]; 0 with the limiter off.
        contact_set_builds: Contact wrench sets the base evaluator built (one per new stance;
            a stance within ``foot_tolerance`` of a cached one reuses it) [-].
        stance_changes: Times the feet in contact changed during the task (a gait) [-].
        rest_limit_fraction: The share the controller allowed a settled push (the scenario's,
            or the default under claim 2's bound), or None: ``limit_fraction`` always [-].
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
    stale_ticks: int = 0
    contact_set_builds: int = 0
    stance_changes: int = 0
    rest_limit_fraction: float | None = None

    def limit_bound_by(self) -> str | None:
        """What binds the quasi-static limit along the force direction: ``base`` or ``actuators``.

        None without a start model. ``actuators`` means the arm is too weak to upset the base
        in that direction: its torque limits bind before the feet would lift or slide.
        """
        model = self.start_model
        if model is None:
            return None
        d = np.asarray(self.metrics.ee_force_direction, dtype=float)
        return "base" if model.max_base_force(d) <= model.max_ee_force(d) + 1e-9 else "actuators"

    def to_json(self) -> dict[str, Any]:
        """The JSON object of the run (schema ``steadyarm.sim/1``)."""
        s = self.scenario
        return {
            "schema": SCHEMA,
            "scenario": s.name,
            "source": str(s.source) if s.source else None,
            "robot": s.robot.label,
            "task": s.task.kind,
            "limiter": "on" if s.limiter.enabled else "off",
            "limit_fraction": s.limiter.limit_fraction,
            "rest_limit_fraction": self.rest_limit_fraction,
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
            "ground": _ground_json(s.stance.ground),
            "gait_steps": len(s.gait),
            "stance_changes": self.stance_changes,
            "stale_ticks": self.stale_ticks,
            "contact_set_builds": self.contact_set_builds,
            "metrics": self.metrics.to_json(),
            "notes": list(self.notes),
        }


def _ground_json(ground: FootGround | tuple[FootGround, ...] | None) -> Any:
    if ground is None:
        return None
    if isinstance(ground, FootGround):
        return dataclasses.asdict(ground)
    return [dataclasses.asdict(g) for g in ground]


class Runner:
    """Steps one scenario: physics, stance legs, arm controller and task hooks."""

    def __init__(self, scenario: Scenario, *, progress: bool = False) -> None:
        """Check the rates, load the robot, build the scene, the controller and the task.

        Args:
            scenario: What to run.
            progress: Show a tqdm progress bar.

        Raises:
            ConfigError: Rates that do not divide, bad start pose, a per-joint fault value of
                the wrong length, or a bad controller parameter.
        """
        r = scenario.rates
        self.n_arm, self.n_base = rate_ratios(r.physics_hz, r.arm_hz, r.base_hz)
        self.scenario = scenario
        self.progress = progress
        self.robot = load_scenario_robot(scenario)
        self.q_start = start_configuration(scenario, self.robot)
        self.terrain = terrain_of(scenario.stance.ground, len(self.robot.feet), scenario.slope_pose)
        if not self.terrain.flat:
            self.q_start = stand_on_terrain(self.robot, self.q_start, self.terrain)
        self.task = make_task(scenario)
        self.scene = build_task_scene(scenario, self.robot, self.task, self.q_start, self.terrain)
        if scenario.gait and scenario.balance is not None:
            raise ConfigError("gait", "with stance_controller balance", "the pd stance")
        self.gait = GaitPlayer(self.robot, self.q_start, scenario.gait) if scenario.gait else None
        self.controller = make_controller(scenario, self.robot)
        self.faults = FaultInjector(scenario.faults, n_arm=self.robot.n_arm, seed=scenario.seed)
        self.payload: PayloadForce | None = None
        if self.faults.payload_mass > 0:
            sc = self.scene
            attach_point_mass(
                sc.model, sc.ee_body_id, self.faults.payload_mass, sc.ee_point_in_body
            )
            self.payload = PayloadForce(
                self.faults.payload_mass, sc.ee_body_id, sc.ee_point_in_body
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
        sc, scene, task = self.scenario, self.scene, self.task
        m, d = scene.model, scene.data
        dt = m.opt.timestep
        n_steps, n_settle = round(sc.duration / dt), round(sc.settle_time / dt)
        self._start_episode(settle(scene, self.q_start, on_floor=self.terrain.flat))
        rec = Recorder(
            n_steps // self.n_arm, len(scene.foot_geom_ids), self.robot.n_arm, task.direction, dt
        )
        notes: list[str] = []
        wall0 = time.perf_counter()
        gains = sc.stance_gains  # the simulated legs (the controller is told its own)
        planes = None if self.terrain.flat else self.terrain.foot_planes(len(scene.foot_geom_ids))
        physics_step = PhysicsStep(scene, self._q0, gains, balance=sc.balance, ground=planes)
        shove = self.faults.shove
        with physics_step as physics, self._progress_bar(n_steps) as bar:
            for k in range(n_steps):
                t_task = (k - n_settle) * dt
                if k == n_settle:
                    self._start_task(physics)
                if k % self.n_arm == 0:
                    if self.gait is not None:
                        self._gait_tick(physics, t_task)
                    self._control_tick(k, k >= n_settle, t_task)
                task.before_step(m, d, t_task)
                if shove is not None:
                    d.xfrc_applied[scene.root_body_id, :3] = shove.force_at(t_task)
                physics.step(self._arm.torque)
                task.after_step(m, d, t_task)
                if self.payload is not None:
                    self.payload.update(m, d)
                if physics.unstable:
                    notes.append(f"MuJoCo reported a bad acceleration at t = {d.time:.3f} s")
                    break
                rec.snapshot(k, t_task, d.qpos)
                if (k + 1) % self.n_arm != 0 or rec.full:
                    continue
                assert self._cmd is not None  # an arm tick ran at k = 0
                tilt = rec.sample(t_task + dt, physics, self._ee_force(), self._cmd, self._model)
                if bar is not None and k % 100 == 0:
                    bar.update(100)
                if tilt > FALL_TILT_DEG:
                    notes.append(f"stopped at t = {t_task:.3f} s: the base fell ({tilt:.0f} deg)")
                    break
        wall = time.perf_counter() - wall0
        trace = rec.trace(unstable=physics.unstable, sim_time=float(d.time), wall_time=wall)
        return self._result(trace, rec, notes)

    def _start_episode(self, q0: np.ndarray) -> None:
        """Reset the loop state; the robot stands at ``q0`` and holds its end effector there."""
        self._q0 = q0
        # the scene is built from the robot's own description: no kinematics check needed
        mj_state = MujocoState(self.robot, self.scene.model, check_kinematics=False)
        self._arm = HeldArm(self.robot.n_arm, lambda tau: mj_state.state(self.scene.data, tau))
        self._transmitter = TorqueTransmitter(self._arm)
        self._tau_req: np.ndarray | None = None
        self._cmd: ArmCommand | None = None
        self._model: TorqueLimitModel | None = None
        self._start_model: TorqueLimitModel | None = None
        self._t_model = -math.inf
        self._stale_ticks = 0
        self._stance_changes = 0
        self._contact: np.ndarray | None = None
        self._ee_rest = self.scene.ee_point_world().copy()
        self._R_rest = self.robot.evaluate(q0).ee_rotation.copy()
        self.clock = TaskClock()

    def _start_task(self, physics: PhysicsStep) -> None:
        """End of settling: the task starts where the end effector is; tilt and slip from here."""
        scene = self.scene
        self._ee_rest = scene.ee_point_world().copy()
        self.task.initialize(scene.model, scene.data, self._ee_rest)
        physics.mark_reference()
        q_now = scene.joints.to_pin_q(scene.data.qpos)
        self._R_rest = self.robot.evaluate(q_now).ee_rotation.copy()

    def _control_tick(self, k: int, started: bool, t_task: float) -> None:
        """Base updates that arrive, then one arm tick on the impedance request."""
        state = self._arm.read_state()
        now, q, dq = state.time, state.q, state.dq
        if k % self.n_base == 0:
            self.faults.base_update(now, t_task, q, self._tau_req)
        for update in self.faults.arrivals(now):
            self._base_tick(update)
            if started and self._start_model is None:
                self._start_model = self._model
        if started:
            # the target's own clock: it slows while the free-motion limiter holds the arm back
            target = self.task.target(self.clock.time)
        else:
            target = EndEffectorTarget(position=self._ee_rest.copy())
        if target.rotation is None:
            target = dataclasses.replace(target, rotation=self._R_rest)
        self._tau_req = self.instructor.request(q, dq, target)
        measured = self.faults.measured_torque(state.tau_measured, t_task)
        arm_dt = self.scene.model.opt.timestep * self.n_arm
        self._cmd = self.controller.arm_tick(q, dq, self._tau_req, measured, t=now, dt=arm_dt)
        self._transmitter.transmit(self._cmd.tau)  # [0058]
        if started:
            self.clock.advance(arm_dt, self._cmd)
            if self._cmd.mode == "stale":
                self._stale_ticks += 1

    def _gait_tick(self, physics: PhysicsStep, t_task: float) -> None:
        """The gait's stance targets and feed-forward for the simulated legs at ``t_task``."""
        assert self.gait is not None
        stance = physics.stance
        q_target, ff = self.gait.targets(t_task, self.scene.joints.to_pin_q(self.scene.data.qpos))
        jm = self.scene.joints
        stance.q_ref = q_target[jm.pin_q_idx]
        if ff is not None:
            full = np.zeros(self.robot.model.nv)
            full[6:] = ff
            stance.leg_feedforward = full[jm.pin_v_idx]
        contact = self.gait.in_contact(t_task)
        physics.set_swing(~contact)
        if self._contact is not None and np.any(contact != self._contact):
            self._stance_changes += 1
        self._contact = contact

    def _tick_ground(self, t: float) -> tuple[FootGround, ...] | None:
        """The ground the base tick at time ``t`` [s] is given: the gait's feet in contact."""
        if self.gait is None:
            return None
        t_task = t - self.scenario.settle_time
        contact = self.gait.in_contact(t_task)
        base = self.scenario.stance.ground
        n = len(contact)
        grounds = (base or FootGround(),) * n if not isinstance(base, tuple) else base
        return tuple(
            g if c else dataclasses.replace(g, in_contact=False)
            for g, c in zip(grounds, contact, strict=True)
        )

    def _base_tick(self, update: PendingUpdate) -> None:
        """Run the base tick of an update that arrived; keep the model it built.

        Limiter off, the model serves the metrics only: rebuilt at :data:`LIMITER_OFF_MODEL_HZ`,
        and the last one kept when a rebuild fails.
        """
        on = self.scenario.limiter.enabled
        if not on and update.t - self._t_model < 1.0 / LIMITER_OFF_MODEL_HZ - 1e-12:
            return
        self._t_model = update.t
        ground = self._tick_ground(update.t)
        result = self.controller.base_tick(update.q, update.tau_request, t=update.t, ground=ground)
        if on or result.model is not None:
            self._model = result.model

    def _ee_force(self) -> np.ndarray:
        """Force the end effector exerts on the world: the task's objects and the payload [N]."""
        F = self.task.ee_force_on_world(self.scene.model, self.scene.data)
        return F if self.payload is None else F + self.payload.force

    def _progress_bar(self, n_steps: int) -> contextlib.AbstractContextManager[Any]:
        """A tqdm bar over the physics steps, or a context of None without ``progress``."""
        if not self.progress:
            return contextlib.nullcontext(None)
        from tqdm import tqdm

        sc = self.scenario
        onoff = "on" if sc.limiter.enabled else "off"
        desc = f"{sc.name} ({sc.robot.label}, limiter {onoff})"
        return tqdm(total=n_steps, desc=desc, unit="ms", leave=False)

    def _result(self, trace: Trace, rec: Recorder, notes: list[str]) -> RunResult:
        """Metrics and the run's evidence; controller counters only with the limiter on."""
        start = self._start_model
        limit_along = start.max_ee_force if start is not None else None
        # a task with objects (wall, table, handle, obstacle, payload) is meant to touch them;
        # one without (fast-swing) is free motion, where "no contact" is no failure
        touches = bool(self.task._geoms)
        metrics = compute_metrics(trace, self.task.direction, limit_along, contact_task=touches)
        ctrl = self.controller
        on = self.scenario.limiter.enabled
        level = ctrl.detector.thresholds.contact_on if on else None
        snapshot_t, snapshot_qpos = rec.snapshots(self.scene.model.nq)
        return RunResult(
            scenario=self.scenario,
            metrics=metrics,
            trace=trace,
            start_model=start,
            snapshot_t=snapshot_t,
            snapshot_qpos=snapshot_qpos,
            scene=self.scene,
            robot=self.robot,
            notes=tuple(notes),
            contact_threshold=None if level is None else np.asarray(level, dtype=float),
            controller_faults=dict(ctrl.diagnostics.faults) if on else {},
            base_faults=dict(ctrl.diagnostics.base_faults) if on else {},
            injected=self.faults.summary(),
            stale_ticks=self._stale_ticks,
            contact_set_builds=ctrl.stabilizer.base_evaluator.contact_set_builds,
            stance_changes=self._stance_changes,
            rest_limit_fraction=ctrl.limiter_params.rest_limit_fraction,
        )


def run_scenario(scenario: Scenario, *, progress: bool = False) -> RunResult:
    """Build a :class:`Runner` for ``scenario`` and run it."""
    return Runner(scenario, progress=progress).run()
