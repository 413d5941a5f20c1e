"""The scenario tasks, one module each; all derive from :class:`~steadyarm.sim.tasks.task.Task`.

:data:`TASKS` maps each kind of :data:`~steadyarm.sim.scenario.TASK_KINDS` to its class and
:func:`make_task` builds the task of a scenario.
"""

from __future__ import annotations

from collections.abc import Mapping

from steadyarm.sim.scenario import Scenario
from steadyarm.sim.tasks.fast_swing import FastSwing
from steadyarm.sim.tasks.lift_payload import LiftPayload
from steadyarm.sim.tasks.press_table import PressTable
from steadyarm.sim.tasks.pull_handle import PullHandle
from steadyarm.sim.tasks.push_wall import PushWall
from steadyarm.sim.tasks.surprise_bump import SurpriseBump
from steadyarm.sim.tasks.task import (
    GRIPPER_SPHERE_RADIUS,
    TASK_GEOM_PREFIX,
    Task,
    TaskContext,
    smooth_ramp,
)

TASKS: Mapping[str, type[Task]] = {
    "push-wall": PushWall,
    "pull-handle": PullHandle,
    "press-table": PressTable,
    "fast-swing": FastSwing,
    "surprise-bump": SurpriseBump,
    "lift-payload": LiftPayload,
}
"""Task class of each kind."""


def make_task(scenario: Scenario) -> Task:
    """The task object of a scenario, seeded with the scenario's seed."""
    return TASKS[scenario.task.kind](scenario.task, scenario.seed)


__all__ = [
    "GRIPPER_SPHERE_RADIUS",
    "TASKS",
    "TASK_GEOM_PREFIX",
    "FastSwing",
    "LiftPayload",
    "PressTable",
    "PullHandle",
    "PushWall",
    "SurpriseBump",
    "Task",
    "TaskContext",
    "make_task",
    "smooth_ramp",
]
