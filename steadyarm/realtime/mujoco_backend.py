"""A MuJoCo scene as an :class:`~steadyarm.limiter.torque_transmitter.ArmInterface`, in real time.

The scene is :func:`steadyarm.sim.build_scene` of the robot, settled on the floor, stepped by
:class:`~steadyarm.sim.physics.PhysicsStep` (the simulation's one physics step): the legs are
held by the stance controller (the stand-in for the robot's own locomotion controller), other
non-arm joints (the gripper) by a PD with gravity compensation, and the arm gets the torques it
is sent.

Real time: physics is stepped inside :meth:`MujocoBackend.send`, so it runs in the caller's
loop. Each send steps at least once, and more (up to ``max_catch_up``) while the simulated time
is behind the wall-clock time since the first send; :meth:`MujocoBackend.info` reports the
real-time factor. Needs the ``sim`` extra (``mujoco``).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from steadyarm.errors import ConfigError
from steadyarm.limiter.torque_transmitter import ArmState
from steadyarm.robot import Robot
from steadyarm.sim.mujoco_state import MujocoState
from steadyarm.sim.physics import PhysicsStep
from steadyarm.sim.scene import ARM_ARMATURE, Scene, SceneOptions, build_scene, settle


class MujocoBackend:
    """Steps a MuJoCo scene of ``robot`` in real time; the arm is driven by :meth:`send`."""

    def __init__(
        self,
        robot: Robot,
        q: np.ndarray | None = None,
        *,
        options: SceneOptions | None = None,
        description: str | Path | None = None,
        realtime: bool = True,
        max_catch_up: int = 2,
    ) -> None:
        """Build and settle the scene; hold the legs.

        Args:
            robot: The robot (only the scene's own use of it: give the backend its own
                instance when another loop runs on a different thread).
            q: Start configuration (Pinocchio order); the robot's default pose when None.
            options: Scene options; default: 1 kHz, arm armature :data:`ARM_ARMATURE`.
            description: Description file to build the scene from; default:
                ``robot.description``, the file the robot was loaded from.
            realtime: Catch up with the wall clock; False steps exactly once per send.
            max_catch_up: Most physics steps per send [-], >= 1. Small on purpose: the steps
                run in the caller's loop, so catching up after a late tick makes the next one
                later; the simulation falls behind the wall clock instead (``info()``).

        Raises:
            ConfigError: ``max_catch_up`` < 1 or a bad scene option.
        """
        if isinstance(max_catch_up, bool) or not isinstance(max_catch_up, int) or max_catch_up < 1:
            raise ConfigError("max_catch_up", max_catch_up, "an int >= 1")
        self.scene: Scene = build_scene(
            robot,
            options or SceneOptions(arm_armature=ARM_ARMATURE),
            robot.description if description is None else description,
        )
        self.q_start = settle(self.scene, q)
        self.physics = PhysicsStep(self.scene, self.q_start, track_slip=False)
        self._arm = np.asarray(self.scene.arm_joint_idx, dtype=int)
        self._state = MujocoState(robot, self.scene.model, check_kinematics=False)
        self._n_arm = robot.n_arm
        self.realtime = realtime
        self.max_catch_up = max_catch_up
        self._wall0: float | None = None
        self._sim0 = 0.0
        self.steps = 0
        self.sends = 0
        self.max_steps_per_send = 0
        self.min_tilt_cos = 1.0

    def read_state(self) -> ArmState:
        """Configuration and velocity (Pinocchio order), the arm torques that acted [N m]."""
        d = self.scene.data
        tau = d.actuator_force[self._arm].copy()  # after the actuators' force limits
        return self._state.state(d, tau)

    def send(self, tau: np.ndarray) -> None:
        """Apply arm torques ``tau`` (n_arm,) [N m] and step physics (see the module docstring).

        A torque vector of the wrong size or with non-finite entries is replaced by zeros on
        those joints (the backend never passes NaN to the physics).
        """
        m, d = self.scene.model, self.scene.data
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (self._n_arm,):
            tau = np.zeros(self._n_arm)
        tau = np.where(np.isfinite(tau), tau, 0.0)
        now = time.perf_counter()
        if self._wall0 is None:
            self._wall0, self._sim0 = now, float(d.time)
        n = 1
        if self.realtime:
            behind = (now - self._wall0) - (float(d.time) - self._sim0)
            n = int(min(self.max_catch_up, max(1, behind // m.opt.timestep)))
        for _ in range(n):
            self.physics.step(tau)
        self.steps += n
        self.sends += 1
        self.max_steps_per_send = max(self.max_steps_per_send, n)
        self.min_tilt_cos = min(self.min_tilt_cos, self.physics.tilt_cos())

    def info(self) -> dict[str, Any]:
        """Physics steps, real-time factor (simulated / wall time) and the largest base tilt."""
        wall = 0.0 if self._wall0 is None else time.perf_counter() - self._wall0
        sim = float(self.scene.data.time) - self._sim0
        tilt = float(np.degrees(np.arccos(np.clip(self.min_tilt_cos, -1.0, 1.0))))
        return {
            "physics_steps": self.steps,
            "sends": self.sends,
            "real_time_factor": round(sim / wall, 4) if wall > 0 else float("nan"),
            "max_steps_per_send": self.max_steps_per_send,
            "max_tilt_deg": round(tilt, 3),
        }
