"""The task clock slows while the free-motion limiter holds the arm back, never otherwise."""

from __future__ import annotations

import numpy as np
import pytest

from steadyarm.limiter.arm_limiter import ArmCommand
from steadyarm.sim.task_clock import TaskClock


def command(mode: str, scale: float, bound: str | None) -> ArmCommand:
    z = np.zeros(6)
    return ArmCommand(z, False, scale < 1, None, z, z, z, 0.0, True, mode, scale, bound)


@pytest.mark.parametrize(
    ("cmd", "rate"),
    [
        (None, 1.0),
        (command("free", 1.0, None), 1.0),
        (command("free", 0.25, "base"), 0.25),
        (command("free", 0.0, "base_exceeded"), 0.0),
        (command("free", 0.5, "actuators"), 1.0),  # the motors' clip: not the base's limit
        (command("contact", 0.3, "model"), 1.0),  # a push held at the limit keeps its ramp
        (command("off", 0.5, "actuators"), 1.0),
    ],
)
def test_rate_follows_the_free_motion_scale(cmd: ArmCommand | None, rate: float) -> None:
    clock = TaskClock()
    for _ in range(10):
        clock.advance(0.001, cmd)
    assert clock.time == pytest.approx(0.01 * rate)
    assert clock.lag == pytest.approx(0.01 * (1.0 - rate))
