"""``surprise-bump``: a planned free swing meets an obstacle the plan does not know."""

from __future__ import annotations

import mujoco
import numpy as np

from steadyarm.sim.tasks.fast_swing import FastSwing
from steadyarm.sim.tasks.task import TaskContext


class SurpriseBump(FastSwing):
    """Planned free swing; an obstacle the plan does not know is in the way."""

    contact_task = True

    def _add(self, spec: mujoco.MjSpec, ctx: TaskContext) -> None:
        self._world_box(
            spec,
            "obstacle",
            ctx.ee_start + np.asarray(self.p["obstacle_offset"]),
            self.p["obstacle_size"],
        )
