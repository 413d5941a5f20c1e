r"""The application's side of the fast loop: a :class:`RequestSource` and :class:`ImpedanceRequest`.

The runner asks its request source for the arm torques the application wants at every tick;
the arm limiter then limits them. A source that uses Pinocchio must use the fast loop's robot
(its own ``pin.Data``), so the runner takes a factory of sources given that robot.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from steadyarm.limiter.torque_instructor import EndEffectorTarget, ImpedanceInstructor
from steadyarm.limiter.torque_transmitter import ArmState
from steadyarm.robot import Robot
from steadyarm.validation import finite_float, unit_vector3


class RequestSource(Protocol):
    """The application: requested arm torques for the current state."""

    def __call__(self, state: ArmState, t: float) -> tuple[np.ndarray, bool | None]:
        """Requested arm torques (n_arm,) [N m] and the contact flag (None: the observer decides).

        Args:
            state: The arm's latest state.
            t: Run time [s].
        """


class ImpedanceRequest:
    r"""Hold the end effector at its first position, moved sinusoidally, pushing with a force.

    Target :math:`p^* = p_0 + a \sin(2 \pi t / T)` along ``axis``, feed-forward force
    :math:`f = f_{max} (1 - \cos(2 \pi t / T_f)) / 2` along ``axis``; the request comes from
    :class:`~steadyarm.limiter.torque_instructor.ImpedanceInstructor`.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        amplitude: float = 0.05,
        period: float = 2.0,
        force: float = 60.0,
        force_period: float = 3.0,
        axis: tuple[float, float, float] = (1.0, 0.0, 0.0),
        contact: bool | None = True,
    ) -> None:
        """Set up the motion.

        Args:
            robot: The fast loop's robot (the instructor uses its Pinocchio data).
            amplitude: Motion amplitude [m].
            period: Motion period [s], > 0.
            force: Peak feed-forward force [N].
            force_period: Force period [s], > 0.
            axis: Direction of motion and force, world axes (normalised here).
            contact: The contact flag given with every request (True: the arm limiter limits
                every tick, its heaviest path; None: its observer decides).

        Raises:
            ConfigError: A value is not finite, a period is not positive or ``axis`` is zero.
        """
        self.instructor = ImpedanceInstructor(robot)
        self.robot = robot
        self.amplitude = finite_float("amplitude", amplitude)
        self.period = finite_float("period", period, positive=True)
        self.force = finite_float("force", force)
        self.force_period = finite_float("force_period", force_period, positive=True)
        self.axis = np.array(unit_vector3("axis", axis))  # world frame, unit
        self.contact = contact
        self._origin: np.ndarray | None = None
        self._rotation: np.ndarray | None = None

    def __call__(self, state: ArmState, t: float) -> tuple[np.ndarray, bool | None]:
        """The impedance request at ``state`` and run time ``t`` [s]."""
        if self._origin is None:
            s = self.robot.evaluate(state.q)
            self._origin = s.ee_point.copy()
            self._rotation = s.ee_rotation.copy()
        w = 2.0 * math.pi * t
        target = EndEffectorTarget(
            position=self._origin + self.amplitude * math.sin(w / self.period) * self.axis,
            rotation=self._rotation,
            force=self.force * 0.5 * (1.0 - math.cos(w / self.force_period)) * self.axis,
        )
        return self.instructor.request(state.q, state.dq, target), self.contact
