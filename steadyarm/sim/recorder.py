"""The recorder of a simulation run: one :class:`~steadyarm.sim.metrics.Trace` sample per arm tick.

The runner hands it, after each arm tick's physics steps, what MuJoCo measured (through the
:class:`~steadyarm.sim.physics.PhysicsStep`: tilt, foot gaps, slips and forces) and what the
controller did (its :class:`~steadyarm.controller.ArmCommand` and the model it holds); the
recorder keeps them as arrays, plus ``qpos`` snapshots at :data:`SNAPSHOT_HZ` for pictures.
"""

from __future__ import annotations

import math

import numpy as np

from steadyarm.controller import ArmCommand
from steadyarm.sim.metrics import CONTACT_FORCE, Trace
from steadyarm.sim.physics import PhysicsStep
from steadyarm.stabilizer.torque_modeler import TorqueLimitModel

SNAPSHOT_HZ = 50.0
"""Rate at which ``qpos`` is kept for pictures [Hz]."""


class Recorder:
    """Collects the samples of one run into a :class:`~steadyarm.sim.metrics.Trace`."""

    def __init__(
        self, n_samples: int, n_feet: int, n_arm: int, direction: np.ndarray, timestep: float
    ) -> None:
        """Allocate the arrays.

        Args:
            n_samples: Arm ticks in the run (the most samples kept) [-].
            n_feet: Feet of the robot [-].
            n_arm: Arm joints [-].
            direction: The task's nominal direction, world axes [-], (3,): the model's limit
                along it is recorded.
            timestep: Physics step [s] (for the snapshot period).
        """
        self.n_samples = n_samples
        self.direction = np.asarray(direction, dtype=float)
        self.arrays: dict[str, np.ndarray] = {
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
            "tau_requested": np.zeros((n_samples, n_arm)),
            "tau_sent": np.zeros((n_samples, n_arm)),
            "tau_coarse": np.full((n_samples, n_arm), np.nan),
            "residual": np.zeros((n_samples, n_arm)),
            "model_margin": np.full(n_samples, np.nan),
            "com_xy": np.zeros((n_samples, 2)),
            "ee_xyz": np.zeros((n_samples, 3)),
            "flagged": np.zeros(n_samples, dtype=bool),
            "limit_scale": np.ones(n_samples),
            "limit_fraction": np.full(n_samples, np.nan),
        }
        self.samples = 0
        self.snap_every = max(1, round(1.0 / (SNAPSHOT_HZ * timestep)))
        self.snapshot_t: list[float] = []
        self.snapshot_qpos: list[np.ndarray] = []
        self._limit: tuple[int, float] = (-1, math.nan)  # (id of the model, its limit)

    @property
    def full(self) -> bool:
        """Every sample is taken."""
        return self.samples >= self.n_samples

    def snapshot(self, k: int, t: float, qpos: np.ndarray) -> None:
        """Keep ``qpos`` of physics step ``k`` at task time ``t`` [s] every :attr:`snap_every`."""
        if k % self.snap_every == 0:
            self.snapshot_t.append(t)
            self.snapshot_qpos.append(qpos.copy())

    def sample(
        self,
        t: float,
        physics: PhysicsStep,
        ee_force: np.ndarray,
        cmd: ArmCommand,
        model: TorqueLimitModel | None,
    ) -> float:
        """Record one arm tick.

        Args:
            t: Task time at the end of the tick [s].
            physics: The physics step (tilt, feet, base state of ``physics.scene``).
            ee_force: Force the end effector exerts on the world, world axes [N], (3,).
            cmd: The tick's command.
            model: The torque-limit model the controller holds, or None.

        Returns:
            The base tilt [deg].
        """
        a, i = self.arrays, self.samples
        self.samples += 1
        scene = physics.scene
        a["t"][i] = t
        tilt = physics.tilt_deg()
        a["tilt_deg"][i] = tilt
        a["foot_gap"][i] = physics.foot_gap()
        a["foot_slip"][i] = physics.foot_slip()
        a["foot_normal"][i], a["foot_tangential"][i] = physics.foot_forces()
        a["ee_force"][i] = ee_force
        a["true_contact"][i] = float(np.linalg.norm(ee_force)) > CONTACT_FORCE
        a["com_xy"][i] = scene.data.subtree_com[scene.root_body_id, :2]
        a["ee_xyz"][i] = scene.ee_point_world()
        self._command(i, cmd)
        if math.isfinite(cmd.margin):  # the controller's margin in its model at this pose
            a["model_margin"][i] = cmd.margin
        elif model is not None:
            a["model_margin"][i] = model.polytope.margin(cmd.tau)
        if model is not None:
            if self._limit[0] != id(model):
                self._limit = (id(model), model.max_ee_force(self.direction))
            a["limit_along_task"][i] = self._limit[1]
        return tilt

    def _command(self, i: int, cmd: ArmCommand) -> None:
        a = self.arrays
        a["tau_requested"][i] = cmd.requested
        a["tau_sent"][i] = cmd.tau
        if cmd.adjusted:
            a["tau_coarse"][i] = cmd.coarse
        a["residual"][i] = cmd.residual
        a["detected_contact"][i] = bool(cmd.contact)
        a["adjusted"][i] = bool(cmd.adjusted)
        a["flagged"][i] = cmd.fault is not None
        a["limit_scale"][i] = cmd.scale
        a["limit_fraction"][i] = cmd.fraction

    def trace(self, *, unstable: bool, sim_time: float, wall_time: float) -> Trace:
        """The samples taken, as a trace.

        Args:
            unstable: MuJoCo reported a bad acceleration.
            sim_time: Simulated time, settling included [s].
            wall_time: Wall-clock time of the run [s].
        """
        kept = {key: value[: self.samples] for key, value in self.arrays.items()}
        return Trace(**kept, unstable=unstable, sim_time=sim_time, wall_time=wall_time)

    def snapshots(self, nq: int) -> tuple[np.ndarray, np.ndarray]:
        """Task times [s], (m,), and MuJoCo ``qpos``, (m, nq), of the snapshots."""
        t = np.array(self.snapshot_t)
        return t, np.array(self.snapshot_qpos).reshape(len(self.snapshot_qpos), nq)
