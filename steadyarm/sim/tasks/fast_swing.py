"""``fast-swing``: free motion, the hand swings side to side fast; nothing is touched."""

from __future__ import annotations

import math

import numpy as np

from steadyarm.limiter.torque_instructor import EndEffectorTarget
from steadyarm.sim.tasks.task import Task, smooth_ramp


class FastSwing(Task):
    """Free motion: the hand swings side to side fast (optionally up and down at twice the rate).

    Nothing is touched. The amplitude ramps in smoothly (its rate of change is left out of the
    target velocity: it is small next to the swing's).
    """

    contact_task = False

    @property
    def direction(self) -> np.ndarray:  # noqa: D102
        return np.asarray(self.p["axis"])

    def target(self, t: float) -> EndEffectorTarget:  # noqa: D102
        if t <= 0:
            return EndEffectorTarget(position=self.ee0.copy())
        a, w = self.p["amplitude"], 2 * math.pi * self.p["frequency"]
        env = smooth_ramp(t, self.p["ramp_time"])  # the amplitude grows smoothly
        axis, up = self.direction, np.array([0.0, 0.0, 1.0])
        rise = a * self.p["rise"]  # up and down twice per swing: a figure of eight
        return EndEffectorTarget(
            position=self.ee0
            + env * (a * math.sin(w * t) * axis + rise * math.sin(2 * w * t) * up),
            velocity=env
            * (a * w * math.cos(w * t) * axis + 2 * rise * w * math.cos(2 * w * t) * up),
        )
