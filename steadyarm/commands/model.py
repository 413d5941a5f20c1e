"""``steadyarm model``: the joint-torque-limit model of a robot at a pose, as text or JSON."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from steadyarm.commands.exit_codes import OK, exits_on_error
from steadyarm.params import StanceParams
from steadyarm.report.model_json import model_parameters, model_to_json
from steadyarm.report.model_plot import plot_model
from steadyarm.report.model_report import model_summary
from steadyarm.robot import DEFAULT_ROBOT, load_robot
from steadyarm.robot.robot import Robot
from steadyarm.stabilizer.torque_modeler import torque_limit_model

DEFAULT_STANCE = StanceParams(friction=0.6, min_normal_force=15.0)
"""The stance the model command assumes unless told otherwise."""


def pose_label(robot: Robot, pose: str | None, q: np.ndarray | None) -> str:
    """What the plot's title calls the configuration: the pose's name, or ``given q``."""
    if pose is not None:
        return pose
    if q is not None:
        return "given q"
    return robot.config.default_pose or "neutral"


@exits_on_error
def run_model(
    robot: str = DEFAULT_ROBOT,
    *,
    config: str | Path | None = None,
    q: np.ndarray | None = None,
    pose: str | None = None,
    stance: StanceParams = DEFAULT_STANCE,
    kind: str = "polytope",
    as_json: bool = False,
    plot: str | Path | None = None,
) -> int:
    """Build the model, optionally plot it, and print it (a summary, or JSON on one line).

    Args:
        robot: Built-in name or URDF/MJCF path.
        config: YAML configuration (required for a path).
        q: Configuration, Pinocchio order, shape (nq,); None: ``pose``.
        pose: A named pose of the configuration; None: its default pose.
        stance: What the base evaluator assumes of the feet and the ground.
        kind: ``"polytope"`` or ``"ellipsoid"``.
        as_json: Print the model as JSON (schema ``steadyarm.model/1``) instead of a summary.
        plot: Write a PNG plot of the model here.

    Returns:
        0, or 1 on a steadyarm error (message on stderr).
    """
    loaded = load_robot(robot, config)
    label = pose_label(loaded, pose, q)
    q = loaded.pose(pose) if q is None else q
    model = torque_limit_model(loaded, q, stance, kind=kind)
    if plot:
        plot_model(model, plot, list(loaded.arm_joints), robot=loaded.name, pose=label)
    if as_json:
        json.dump(model_to_json(loaded, model, model_parameters(stance, kind)), sys.stdout)
        print()
    else:
        print(model_summary(loaded, model))
    return OK
