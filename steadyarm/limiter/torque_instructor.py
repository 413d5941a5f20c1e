r"""Torque instructor [0051]: turns an arm movement request into a requested joint torque set.

The request is an end-effector target for a Cartesian impedance law, world axes:

.. math:: F = K_p (p^* - p) - K_d \dot p + f_{ff}, \quad
          N = K_r \log(R^* R^\top) - K_\omega \omega, \qquad
          \tau_{req} = g(q) + J^\top [F; N] - d\, \dot q_{arm},

so that with no target error the arm holds itself against gravity and exerts ``force`` on the
world (``f_ff`` is the force the end effector should exert on the world).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from steadyarm.robot.robot import Robot
from steadyarm.validation import finite_float


@dataclass(frozen=True)
class EndEffectorTarget:
    """An arm movement request [0051].

    Attributes:
        position: Target end-effector point in the world [m], shape (3,).
        rotation: Target orientation of the end-effector frame (3, 3); None leaves it free.
        force: Feed-forward force the end effector should exert on the world [N], shape (3,).
        velocity: Target end-effector velocity in the world [m/s], shape (3,).
    """

    position: np.ndarray
    rotation: np.ndarray | None = None
    force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))


class ImpedanceInstructor:
    """Cartesian impedance law at the end effector, producing arm joint torques [N m]."""

    def __init__(
        self,
        robot: Robot,
        *,
        stiffness: tuple[float, float, float] = (800.0, 800.0, 800.0),
        damping: tuple[float, float, float] = (80.0, 80.0, 80.0),
        rot_stiffness: tuple[float, float, float] = (30.0, 30.0, 30.0),
        rot_damping: tuple[float, float, float] = (2.0, 2.0, 2.0),
        joint_damping: float = 0.5,
    ) -> None:
        """Check the gains.

        Args:
            robot: The robot.
            stiffness: Translational stiffness per world axis [N/m], >= 0.
            damping: Translational damping per world axis [N s/m], >= 0.
            rot_stiffness: Rotational stiffness per world axis [N m/rad], >= 0.
            rot_damping: Rotational damping per world axis [N m s/rad], >= 0.
            joint_damping: Joint-space damping on the arm joints [N m s/rad], >= 0.

        Raises:
            ConfigError: A gain is negative or not a number.
        """
        self.robot = robot

        def gains(name: str, values: tuple[float, float, float]) -> np.ndarray:
            if len(values) != 3:
                from steadyarm.errors import ConfigError

                raise ConfigError(name, values, "3 numbers (world x, y, z)")
            return np.array(
                [finite_float(f"{name}[{i}]", v, nonneg=True) for i, v in enumerate(values)]
            )

        self.Kp = gains("stiffness", stiffness)
        self.Kd = gains("damping", damping)
        self.Kr = gains("rot_stiffness", rot_stiffness)
        self.Kw = gains("rot_damping", rot_damping)
        self.joint_damping = finite_float("joint_damping", joint_damping, nonneg=True)

    def request(self, q: np.ndarray, dq: np.ndarray, target: EndEffectorTarget) -> np.ndarray:
        """Requested arm joint torques for ``target`` at state (q, dq), shape (n_arm,) [N m].

        Args:
            q: Configuration (Pinocchio order), shape (nq,).
            dq: Velocity (Pinocchio order), shape (nv,).
            target: The movement request.
        """
        robot = self.robot
        terms = robot.arm_terms(q)  # the lean 1 kHz pass: point Jacobian, point, g(q)
        J = terms.ee_jacobian  # (6, n_arm), arm columns only
        dq_arm = dq[robot.arm_v]
        # the end-effector velocity from the arm joints; the base's own motion is left out on
        # purpose: the impedance holds the hand relative to where the base carries it
        v = J @ dq_arm
        F = self.Kp * (target.position - terms.ee_point) + self.Kd * (target.velocity - v[:3])
        F += target.force
        N = -self.Kw * v[3:]
        if target.rotation is not None:
            N += self.Kr * pin.log3(target.rotation @ terms.ee_rotation.T)
        tau = terms.gravity_torques + J.T @ np.concatenate((F, N))
        tau -= self.joint_damping * dq_arm
        return tau
