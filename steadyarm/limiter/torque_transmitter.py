"""Torque transmitter [0058]: sends the selected joint torque set to the arm.

The arm is anything with the small :class:`ArmInterface` protocol: :class:`HeldArm` (a torque
held over the physics steps of a simulation, :mod:`steadyarm.sim.runner`), :class:`RecordingArm`
(tests), the real-time MuJoCo backend (:mod:`steadyarm.realtime.mujoco_backend`) or a recorded
log (:mod:`steadyarm.realtime.log_backend`). Both runners send through
:class:`TorqueTransmitter`.
"""

from __future__ import annotations

from collections.abc import Callable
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


class HeldArm:
    """An :class:`ArmInterface` whose state is read from a callable; the last torque is held.

    The simulation runner steps physics several times per arm tick with the torque it was sent
    (a zero-order hold), and reads the robot's state from the simulator.

    Attributes:
        torque: The torque being applied (n_arm,) [N m]; zeros before the first send.
    """

    def __init__(self, n_arm: int, read: Callable[[np.ndarray], ArmState]) -> None:
        """Hold zeros on ``n_arm`` joints; ``read(torque)`` builds the state."""
        self.torque = np.zeros(n_arm)
        self._read = read

    def send(self, tau: np.ndarray) -> None:
        """Hold ``tau`` until the next send."""
        self.torque = np.array(tau, dtype=float)

    def read_state(self) -> ArmState:
        """The state now, with the held torque as the one that acted."""
        return self._read(self.torque)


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
