"""The spot-arm robot, loaded once, and a log of it standing still, for the real-time tests."""

from __future__ import annotations

import numpy as np

from steadyarm import load_robot

ROBOT = load_robot("spot-arm")
Q0 = ROBOT.pose()
G0 = ROBOT.evaluate(Q0).gravity_torques.copy()


def log_arrays(n: int = 50) -> dict[str, np.ndarray]:
    """A log of the robot standing still at its default pose, 1 kHz."""
    return {
        "q": np.tile(Q0, (n, 1)),
        "dq": np.zeros((n, ROBOT.model.nv)),
        "tau_measured": np.tile(G0, (n, 1)),
        "t": 0.001 * np.arange(n),
    }
