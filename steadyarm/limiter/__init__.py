"""Arm limiter 300, high rate [0045]-[0058] (FIG. 3A).

- ``observers/``: external torque observer 310 and the contact detector;
- ``torque_selector``: torque selector 320; ``torque_instructor``: torque instructor 322;
- ``free_motion_limiter``: the optional free-motion adjuster of [0054];
- ``torque_rows``: the model's rows at the current pose; ``torque_adjuster``: high-speed
  torque adjuster 330; ``torque_transmitter``: torque transmitter 340;
- ``arm_limiter``: :class:`~steadyarm.limiter.arm_limiter.ArmLimiter`, one tick of all of them.

Only the observers are re-exported here (the parameter types import them); import the rest
from their modules.
"""

from __future__ import annotations

from steadyarm.limiter import observers
from steadyarm.limiter.observers import *  # noqa: F403

__all__ = list(observers.__all__)
