"""The demo report: the torque-limit model of every built-in robot at its poses.

Until the simulation lands this is the main job: model JSON, plots and a short HTML page.
"""

from __future__ import annotations

import html
import json
from pathlib import Path

from tqdm import tqdm

from steadyarm.errors import InfeasibleBaseError
from steadyarm.report.model_json import model_to_json
from steadyarm.report.model_plot import plot_model
from steadyarm.robot import BUILTIN_ROBOTS, load_robot
from steadyarm.stabilizer.torque_modeler import torque_limit_model

FRICTION = 0.6
MIN_NORMAL_FORCE = 15.0


def write_demo_report(folder: Path) -> Path:
    """Write ``index.html``, ``models.json`` and one PNG per robot and pose into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    jobs = []
    for name in BUILTIN_ROBOTS:
        robot = load_robot(name)
        jobs += [(robot, pose) for pose in robot.pose_names]
    rows, models = [], []
    params = {"friction": FRICTION, "min_normal_force_N": MIN_NORMAL_FORCE, "friction_sides": 8}
    for robot, pose in tqdm(jobs, desc="torque-limit models", unit="pose"):
        try:
            model = torque_limit_model(
                robot, robot.pose(pose), friction=FRICTION, min_normal_force=MIN_NORMAL_FORCE
            )
        except InfeasibleBaseError as e:
            rows.append(f"<h3>{robot.name} / {pose}</h3><p>infeasible: {html.escape(str(e))}</p>")
            continue
        png = folder / f"model_{robot.name}_{pose}.png"
        plot_model(model, png, list(robot.arm_joints))
        data = model_to_json(robot, model, params)
        data["pose"] = pose
        models.append(data)
        limits = "".join(
            f"<tr><td>{axis}</td><td>{v['force_N']:.1f}</td><td>{v['base_limit_N']:.1f}</td>"
            f"<td>{v['binding']}</td></tr>"
            for axis, v in model.ee_force_limits().items()
        )
        rows.append(
            f"<h3>{robot.name} / {pose}</h3><img src='{png.name}' width='100%'>"
            "<table border=1 cellpadding=3><tr><th>end-effector force along</th>"
            "<th>limit [N]</th><th>base alone [N]</th><th>bound by</th></tr>"
            f"{limits}</table>"
        )
    (folder / "models.json").write_text(json.dumps({"models": models}))
    page = (
        "<html><head><meta charset='utf-8'><title>steadyarm demo</title></head><body>"
        "<h1>steadyarm: joint-torque-limit models</h1>"
        f"<p>Friction {FRICTION}, every foot keeps {MIN_NORMAL_FORCE} N. For each robot and pose: "
        "the support polygon with the centre of gravity, slices of the allowable arm-torque set "
        "through the torques that hold the arm against gravity (solid: exact polytope; dashed: "
        "inscribed ellipsoid; dotted: actuator limits), and the largest force the end effector "
        "may exert along each world axis, with what binds it. The MuJoCo simulation part of the "
        "demo is not built yet.</p>" + "".join(rows) + "</body></html>"
    )
    index = folder / "index.html"
    index.write_text(page)
    return index
