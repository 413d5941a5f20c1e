"""Scenario tasks: one class per kind, their ramps and frames."""

from __future__ import annotations

import numpy as np
import pytest

from steadyarm.sim.scenario import TASK_KINDS, scenario_from_dict
from steadyarm.sim.tasks import TASKS, Task, make_task, smooth_ramp
from steadyarm.sim.tasks.push_wall import frame_with_x


def test_every_kind_has_a_task_class() -> None:
    """Each task kind of the schema is built by make_task as its own Task subclass."""
    assert set(TASKS) == set(TASK_KINDS)
    for kind in TASK_KINDS:
        s = scenario_from_dict({"name": kind, "robot": "spot-arm", "task": {"kind": kind}})
        task = make_task(s)
        assert isinstance(task, TASKS[kind]) and isinstance(task, Task)
        assert np.linalg.norm(task.direction) == pytest.approx(1.0)


def test_smooth_ramp_goes_from_zero_to_one() -> None:
    """The ramp is 0 before t = 0, 1/2 half way, 1 after its duration."""
    assert smooth_ramp(-1.0, 2.0) == 0.0
    assert smooth_ramp(1.0, 2.0) == pytest.approx(0.5)
    assert smooth_ramp(3.0, 2.0) == 1.0


@pytest.mark.parametrize("d", [(1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.3, -0.4, 0.5)])
def test_frame_with_x_is_a_rotation_along_d(d: tuple[float, float, float]) -> None:
    """The wall's frame is a proper rotation whose x axis is the push direction."""
    u = np.asarray(d) / np.linalg.norm(d)
    R = frame_with_x(u)
    assert np.allclose(R.T @ R, np.eye(3))
    assert np.linalg.det(R) == pytest.approx(1.0)
    assert np.allclose(R[:, 0], u)
