"""Terrain estimates for the real-time tests: a foot in swing, bad grounds, a ground script."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from steadyarm.limiter.torque_transmitter import ArmState
from steadyarm.params import FootGround
from tests.realtime.logs import ROBOT

N_FEET = len(ROBOT.feet)
SWING = [FootGround()] * (N_FEET - 1) + [FootGround(in_contact=False)]  # the last foot lifted
NAN_GROUND = {"height": math.nan}
OFF_GROUND = FootGround(height=0.3)  # the floor 0.3 m above the feet: not standing


def ground_script(*steps: tuple[float, Any]) -> Callable[[ArmState, float], Any]:
    """A ground source giving each ``(time [s], ground)`` once, at the first tick from then on."""
    pending = list(steps)

    def source(state: ArmState, t: float) -> Any:
        if pending and t >= pending[0][0]:
            return pending.pop(0)[1]
        return None

    return source
