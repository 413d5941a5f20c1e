"""``fast-swing``: free motion, the hand swings side to side fast; nothing is touched."""

from __future__ import annotations

import math

import numpy as np

from steadyarm.limiter.torque_instructor import EndEffectorTarget
from steadyarm.sim.tasks.task import Task, smooth_ramp


class FastSwing(Task):
    """Free motion: the hand swings side to side fast; nothing is touched."""

    contact_task = False

    @property
    def direction(self) -> np.ndarray:  # noqa: D102
        return np.asarray(self.p["axis"])

    def target(self, t: float) -> EndEffectorTarget:  # noqa: D102
        if t <= 0:
            return EndEffectorTarget(position=self.ee0.copy())
        a, w = self.p["amplitude"], 2 * math.pi * self.p["frequency"]
        env = smooth_ramp(t, self.p["ramp_time"])  # the amplitude grows smoothly
        axis = self.direction
        return EndEffectorTarget(
            position=self.ee0 + env * a * math.sin(w * t) * axis,
            velocity=env * a * w * math.cos(w * t) * axis,
        )
