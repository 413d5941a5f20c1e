"""MujocoBackend: the scene comes from the file the robot was loaded from."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from steadyarm import load_robot
from steadyarm.realtime.mujoco_backend import MujocoBackend
from steadyarm.robot import Robot
from steadyarm.robot.builtin import builtin_paths

SPOT_XML, SPOT_YAML = builtin_paths("spot-arm")
EXTRA_KG = 2.0
"""Mass added to the copy's trunk [kg], so a scene built from the shipped file shows."""


def heavier_copy(tmp_path: Path, name: str) -> Robot:
    """The spot-arm MJCF copied under ``name`` with a heavier trunk, and loaded from there."""
    text = SPOT_XML.read_text()
    assert text.count('mass="32.86"') == 1  # the trunk's inertial
    path = tmp_path / name
    path.write_text(text.replace('mass="32.86"', f'mass="{32.86 + EXTRA_KG}"'))
    shutil.copy(SPOT_YAML, tmp_path / "spot.yaml")
    return load_robot(path, tmp_path / "spot.yaml")


def scene_mass(backend: MujocoBackend) -> float:
    """Total body mass of the MuJoCo scene [kg], MuJoCo's own sum."""
    return float(np.sum(backend.scene.model.body_mass))


# "spot-arm.xml" has the stem of a built-in name: the file, not the name, must decide.
@pytest.mark.parametrize("name", ["my_spot.xml", "spot-arm.xml"])
def test_robot_from_a_file_needs_no_description(tmp_path: Path, name: str) -> None:
    """A robot loaded from a file gives a scene of that file, which holds it standing."""
    robot = heavier_copy(tmp_path, name)
    backend = MujocoBackend(robot, realtime=False)
    assert scene_mass(backend) == pytest.approx(robot.mass, abs=1e-9)
    assert robot.mass == pytest.approx(load_robot("spot-arm").mass + EXTRA_KG, abs=1e-9)
    q0 = backend.read_state().q
    for _ in range(200):  # 0.2 s at 1 kHz, the arm held by g(q) of the copy's model
        backend.send(robot.evaluate(backend.read_state().q).gravity_torques)
    drift = np.abs(backend.read_state().q[robot.arm_q_idx] - q0[robot.arm_q_idx]).max()
    # measured: 0.022 rad (the base still settles), 0.29 rad with zero torque; tilt 0.33 deg
    assert drift < 0.05 and backend.info()["max_tilt_deg"] < 5.0  # [rad], [deg]


def test_description_argument_overrides(tmp_path: Path) -> None:
    """``description=`` still chooses the file: the shipped one here, without the extra mass."""
    robot = heavier_copy(tmp_path, "my_spot.xml")
    backend = MujocoBackend(robot, realtime=False, description=SPOT_XML)
    assert scene_mass(backend) == pytest.approx(robot.mass - EXTRA_KG, abs=1e-9)
