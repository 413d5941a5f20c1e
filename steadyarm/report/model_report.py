"""The model report: the torque-limit model of every built-in robot at each of its poses.

:func:`write_model_report` writes ``index.html`` (per robot and pose, the plot of
:mod:`steadyarm.report.model_plot` and the largest end-effector force along each world axis)
and ``models.json`` (the models, schema ``steadyarm.model/1`` with a ``pose`` field);
:func:`model_summary` is one model's force limits as the text the model command prints.
"""

from __future__ import annotations

import html
import json
from pathlib import Path
from typing import Any

from tqdm import tqdm

from steadyarm.errors import InfeasibleBaseError
from steadyarm.params import StanceParams
from steadyarm.report.html_page import images, write_page
from steadyarm.report.model_json import model_parameters, model_to_json
from steadyarm.report.model_plot import plot_model
from steadyarm.robot import BUILTIN_ROBOTS, load_robot
from steadyarm.robot.robot import Robot
from steadyarm.stabilizer.torque_modeler import TorqueLimitModel, torque_limit_model

STANCE = StanceParams(friction=0.6, min_normal_force=15.0)
"""The stance every model of the report assumes."""

SIM_LINK = (
    "<p><a href='{href}'>MuJoCo simulation report: the limiter on and off in every shipped "
    "scenario</a></p>"
)


def write_model_report(folder: Path, sim_report: str | None = None) -> Path:
    """Write ``index.html``, ``models.json`` and one PNG per robot and pose into ``folder``.

    Args:
        folder: Output folder (created).
        sim_report: Address of the simulation report relative to ``folder``; when given, the
            page opens with a link to it.

    Returns:
        The path of ``index.html``.
    """
    folder.mkdir(parents=True, exist_ok=True)
    jobs = []
    for name in BUILTIN_ROBOTS:
        robot = load_robot(name)
        jobs += [(robot, pose) for pose in robot.pose_names]
    sections, models = [], []
    for robot, pose in tqdm(jobs, desc="torque-limit models", unit="pose"):
        section, data = _pose_section(robot, pose, folder)
        sections.append(section)
        if data is not None:
            models.append(data)
    (folder / "models.json").write_text(json.dumps({"models": models}))
    link = SIM_LINK.format(href=sim_report) if sim_report is not None else ""
    intro = (
        "<h1>steadyarm: joint-torque-limit models</h1>"
        f"<p>Friction {STANCE.friction}, every foot keeps {STANCE.min_normal_force} N. For each "
        "robot and pose: the support polygon with the centre of gravity, slices of the allowable "
        "arm-torque set through the torques that hold the arm against gravity (solid: exact "
        "polytope; dashed: inscribed ellipsoid; dotted: actuator limits), and the largest force "
        "the end effector may exert along each world axis, with what binds it.</p>"
    )
    return write_page(folder / "index.html", "steadyarm demo", link + intro + "".join(sections))


def _pose_section(robot: Robot, pose: str, folder: Path) -> tuple[str, dict[str, Any] | None]:
    """One robot at one pose: its HTML (plot and force table) and its JSON (None: infeasible)."""
    title = f"<h3>{robot.name} / {pose}</h3>"
    try:
        model = torque_limit_model(robot, robot.pose(pose), STANCE)
    except InfeasibleBaseError as e:
        return f"{title}<p>infeasible: {html.escape(str(e))}</p>", None
    png = plot_model(
        model,
        folder / f"model_{robot.name}_{pose}.png",
        list(robot.arm_joints),
        robot=robot.name,
        pose=pose,
    )
    data = model_to_json(robot, model, model_parameters(STANCE))
    data["pose"] = pose
    return title + images([png], "width='100%'") + _force_table(model), data


def _force_table(model: TorqueLimitModel) -> str:
    """The largest end-effector force along each world axis, the base's alone, what binds."""
    limits = "".join(
        f"<tr><td>{axis}</td><td>{v['force_N']:.1f}</td><td>{v['base_limit_N']:.1f}</td>"
        f"<td>{v['binding']}</td></tr>"
        for axis, v in model.ee_force_limits().items()
    )
    return (
        "<table border=1 cellpadding=3><tr><th>end-effector force along</th>"
        "<th>limit [N]</th><th>base alone [N]</th><th>bound by</th></tr>"
        f"{limits}</table>"
    )


def model_summary(robot: Robot, model: TorqueLimitModel) -> str:
    """The model's size and the largest end-effector force along each world axis [N]."""
    lines = [f"{robot.name}: {model.polytope.n_rows} rows; largest end-effector force [N]:"]
    for axis, v in model.ee_force_limits().items():
        lines.append(f"  {axis}: {v['force_N']:8.1f}  (bound by {v['binding']})")
    return "\n".join(lines)
