r"""ArmController: the spec's arm controller 100, both loops and nothing else (FIG. 1B).

- :meth:`ArmController.base_tick` runs the base stabilizer 200 (~200 Hz,
  :class:`~steadyarm.stabilizer.base_stabilizer.BaseStabilizer`) and stores its
  :class:`~steadyarm.stabilizer.storage.StoredModel`.
- :meth:`ArmController.arm_tick` runs the arm limiter 300 (~1 kHz,
  :class:`~steadyarm.limiter.arm_limiter.ArmLimiter`) on the newest stored model and returns the
  torques to transmit; its fault codes are listed in :mod:`steadyarm.limiter.arm_limiter`.

Margin: ``limit_fraction`` scales the base's rows of the model about g(q) (the actuator rows
are hard limits and are not scaled): the arm may use that share of the quasi-static limit. Under
claim 2's limit (a stiffness and ``max_base_displacement`` known) the share rises at rest to
``rest_limit_fraction``, by default :func:`~steadyarm.params.default_rest_fraction`
(:mod:`steadyarm.limiter.rest_margin`); :attr:`ArmController.limiter_params` holds the value used.

Faults never raise in either tick. Each reason is counted in :attr:`ArmController.diagnostics`
and logged once per episode (:meth:`ArmController.reset_episode`).
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from steadyarm.diagnostics import Diagnostics, FaultLog
from steadyarm.errors import ConfigError
from steadyarm.limiter.arm_limiter import ArmCommand, ArmLimiter
from steadyarm.limiter.observers import ContactDetector, TorqueObserver
from steadyarm.params import (
    DEFAULT_LIMIT_FRACTION,
    LimiterParams,
    StanceParams,
    default_rest_fraction,
    split_fields,
)
from steadyarm.robot.robot import Robot
from steadyarm.stabilizer.base_stabilizer import BaseStabilizer, BaseUpdate
from steadyarm.stabilizer.storage import StoredModel, TorqueStorage

__all__ = [
    "DEFAULT_LIMIT_FRACTION",
    "ArmCommand",
    "ArmController",
    "BaseUpdate",
    "Diagnostics",
]


class ArmController:
    """Both loops of the spec's arm controller for one robot: stabilizer, storage, limiter."""

    def __init__(
        self,
        robot: Robot,
        stance: StanceParams | None = None,
        limiter: LimiterParams | None = None,
        **fields: Any,
    ) -> None:
        """Build both loops; every parameter is checked here, none in the ticks.

        Args:
            robot: The robot, from :func:`steadyarm.load_robot`.
            stance: What the base evaluator assumes of the feet and the ground.
            limiter: How the arm is limited (default :class:`~steadyarm.params.LimiterParams`).
            **fields: Fields of either parameter type given one by one, on top of ``stance`` and
                ``limiter`` (``friction=0.6, min_normal_force=15.0, projection="task"``).

        Raises:
            ConfigError: A parameter is out of range, unknown, or does not fit the robot.
        """
        if not isinstance(robot, Robot):
            raise ConfigError("robot", robot, "a Robot from steadyarm.load_robot")
        self.robot = robot
        self.stance, self.limiter_params = split_fields(stance, limiter, fields)
        self.diagnostics = Diagnostics()
        self._faults = FaultLog(self.diagnostics)
        self.stabilizer = BaseStabilizer(robot, self.stance, self.limiter_params)
        if (
            self.limiter_params.rest_limit_fraction is None
            and self.stabilizer.base_evaluator.max_base_displacement is not None
        ):
            rest = default_rest_fraction(self.limiter_params.limit_fraction)
            self.limiter_params = replace(self.limiter_params, rest_limit_fraction=rest)
        self.storage = TorqueStorage(self.limiter_params.storage_capacity)
        self.limiter = ArmLimiter(robot, self.limiter_params, self.storage, self._faults)
        self._clock0 = time.monotonic()

    @property
    def limit_fraction(self) -> float:
        """Share of the quasi-static base limit the arm may use [-]."""
        return self.limiter_params.limit_fraction

    @property
    def observer(self) -> TorqueObserver:
        """The external torque observer 310."""
        return self.limiter.observer

    @property
    def detector(self) -> ContactDetector:
        """The contact detector behind the observer."""
        return self.limiter.detector

    def base_tick(
        self,
        q: np.ndarray,
        tau_request: np.ndarray | None = None,
        t: float | None = None,
        ground: Any = None,
    ) -> BaseUpdate:
        """Base stabilizer tick [0035]-[0044]: model at q, request optimized, both stored.

        Never raises: a fault is returned in :attr:`BaseUpdate.fault` and remembered, so the arm
        limiter falls back to the safe torque until a good tick arrives.

        Args:
            q: Configuration (nq,), Pinocchio order.
            tau_request: The latest requested arm torques (n_arm,) [N m], or None.
            t: Time [s]; default: a monotonic clock.
            ground: The ground under the feet from this tick on: a
                :class:`~steadyarm.params.FootGround` for every foot or a list of one per foot
                (the terrain estimate; ``in_contact=False`` for a foot in swing). None keeps
                the last one given (at first the stance's ``ground``).
        """
        now = self._now(t)
        self.diagnostics.base_ticks += 1
        update, entry = self.stabilizer.tick(q, tau_request, now, ground)
        if update.fault is not None:
            self._faults.base(update.fault, update.detail)
        self.receive_base_update(entry, None if entry else (now, update.fault or ""))
        return update

    def receive_base_update(
        self, entry: StoredModel | None, fault: tuple[float, str] | None = None
    ) -> None:
        """Hand over a base-stabilizer result computed elsewhere (another thread or process).

        Args:
            entry: The stored model to publish, or None when that base tick failed.
            fault: ``(time [s], reason code)`` of a failed base tick; ignored with an entry.
        """
        if entry is not None:
            self.storage.put(entry)
            self.limiter.take_over(entry)
            self.limiter.base_fault = None
        elif fault is not None:
            self.limiter.base_fault = fault

    def arm_tick(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        tau_request: np.ndarray,
        tau_measured: np.ndarray,
        contact: bool | None = None,
        t: float | None = None,
        dt: float = 0.001,
    ) -> ArmCommand:
        """Arm limiter tick [0045]-[0058]. Never raises; always returns finite torques.

        Args:
            q: Configuration (nq,), Pinocchio order (free-flyer position, quaternion x y z w,
                then the joints).
            dq: Velocity (nv,), Pinocchio convention (free-flyer linear and angular velocity in
                the base frame, then the joints).
            tau_request: Requested arm torques (n_arm,) [N m].
            tau_measured: Arm torques that acted during the last tick (n_arm,) [N m].
            contact: The caller's contact state; None lets the observer decide.
            t: Time [s]; default: a monotonic clock.
            dt: Time since the previous arm tick [s].
        """
        self.diagnostics.arm_ticks += 1
        now = time.monotonic() - self._clock0 if t is None else t
        return self.limiter.tick(q, dq, tau_request, tau_measured, contact, now, dt)

    def hold_at(self, q: np.ndarray) -> None:
        """The safe torque before any good arm tick: g(q) clipped (else zero, a limp arm).

        Call it once at start-up with a configuration the arm is known to be near, so that a
        first tick with bad input holds the arm against gravity.

        Raises:
            ConfigError: ``q`` is not a valid configuration.
        """
        self.limiter.hold_at(q)

    def reset_episode(self) -> None:
        """Start a new episode: observer, detector and the once-per-episode log are reset."""
        self.limiter.reset_episode()
        self._faults.new_episode()

    def _now(self, t: float | None) -> float:
        return time.monotonic() - self._clock0 if t is None else float(t)
