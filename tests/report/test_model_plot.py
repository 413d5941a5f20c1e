"""The model plot: every arm joint on an axis, the robot and pose in the title."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from steadyarm import load_robot, torque_limit_model
from steadyarm.report import model_plot
from steadyarm.report.model_plot import joint_pairs, plot_model
from steadyarm.robot import RobotConfig
from tests.fixtures import BOX_CONFIG, box_robot_urdf, standing_q


@pytest.mark.parametrize("n", range(1, 9))
def test_joint_pairs_cover_every_joint(n: int) -> None:
    """Every joint index of an n-joint arm is in a pair; pairs are two joints unless n is 1."""
    pairs = joint_pairs(n)
    assert {k for pair in pairs for k in pair} == set(range(n))
    assert len(pairs) == max(1, (n + 1) // 2)
    assert all(i != j for i, j in pairs) or n == 1


def _drawn(monkeypatch: pytest.MonkeyPatch, *args: Any, **kwargs: Any) -> Any:
    """The figure plot_model draws, kept open instead of saved."""
    figures = []
    monkeypatch.setattr(model_plot, "save_figure", lambda fig, path, dpi: figures.append(fig))
    plot_model(*args, **kwargs)
    return figures[0]


def test_g1_plot_shows_all_seven_arm_joints(monkeypatch: pytest.MonkeyPatch) -> None:
    """g1 (7 arm joints): each joint labels an axis; the title names g1 and the pose."""
    robot = load_robot("g1")
    model = torque_limit_model(robot, robot.pose("reach"), friction=0.6, min_normal_force=15.0)
    fig = _drawn(monkeypatch, model, "x.png", list(robot.arm_joints), robot="g1", pose="reach")
    labels = {t for ax in fig.axes for t in (ax.get_xlabel(), ax.get_ylabel())}
    for joint in robot.arm_joints:
        assert f"{joint} [N m]" in labels, joint
    assert fig._suptitle.get_text().startswith("g1, pose reach:")
    assert "7 arm joints" in fig._suptitle.get_text()


def test_one_joint_arm_is_an_interval(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A one-joint arm: its torque interval about g(q) inside the actuator limits, drawn."""
    path = tmp_path / "box.urdf"
    path.write_text(box_robot_urdf(0.3, 0.2, 0.6))
    config = RobotConfig.from_dict(
        {**BOX_CONFIG, "arm_joints": ["j0"], "locked_joints": {f"j{i}": 0.0 for i in range(1, 6)}}
    )
    robot = load_robot(path, config)
    model = torque_limit_model(robot, standing_q(robot), friction=0.6, min_normal_force=1.0)
    fig = _drawn(monkeypatch, model, "x.png", ["j0"], robot="box", pose="standing")
    ax = fig.axes[1]
    assert ax.get_xlabel() == "j0 [N m]"
    lo, hi = ax.lines[0].get_xdata()
    g, lim = model.gravity_torques[0], model.torque_limits[0]
    assert -lim <= lo < g < hi <= lim
    np.testing.assert_allclose(hi - g, model.polytope.ray_limit(model.gravity_torques, np.ones(1)))
