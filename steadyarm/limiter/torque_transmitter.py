"""Torque transmitter [0058]: sends the selected joint torque set to the arm.

The arm is anything with the small :class:`ArmInterface` protocol; a recording backend is here,
the MuJoCo backend lives with the simulation (:mod:`steadyarm.sim.mujoco_arm`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np


@dataclass(frozen=True)
class ArmState:
    """What the arm reports.

    Attributes:
        q: Configuration (Pinocchio order) (nq,).
        dq: Velocity (nv,).
        tau_measured: Arm joint torques that acted during the last tick (n_arm,) [N m].
        time: Time of the reading [s].
    """

    q: np.ndarray
    dq: np.ndarray
    tau_measured: np.ndarray
    time: float


class ArmInterface(Protocol):
    """An arm that takes joint torques and reports its state."""

    def send(self, tau: np.ndarray) -> None:
        """Command arm joint torques (n_arm,) [N m]."""

    def read_state(self) -> ArmState:
        """The latest state."""


@dataclass
class RecordingArm:
    """An :class:`ArmInterface` that records what it is sent and replays a fixed state.

    Attributes:
        state: The state it reports.
        sent: Every torque vector it was sent, in order.
    """

    state: ArmState
    sent: list[np.ndarray] = field(default_factory=list)

    def send(self, tau: np.ndarray) -> None:
        """Record a copy of ``tau``."""
        self.sent.append(np.array(tau, dtype=float))

    def read_state(self) -> ArmState:
        """The fixed state."""
        return self.state


class TorqueTransmitter:
    """Forwards the selected torque set (request or adjusted) to the arm [0058]."""

    def __init__(self, arm: ArmInterface) -> None:
        """Send to ``arm``."""
        self.arm = arm
        self.last_sent: np.ndarray | None = None

    def transmit(self, tau: np.ndarray) -> None:
        """Send ``tau`` and remember it (the observer's commanded torque for the next tick)."""
        self.arm.send(tau)
        self.last_sent = np.array(tau, dtype=float)
