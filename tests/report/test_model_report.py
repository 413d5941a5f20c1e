"""The model report of the built-in robots, and a model's text summary."""

from __future__ import annotations

import json
from pathlib import Path

from steadyarm.report.model_report import STANCE, model_summary
from steadyarm.robot import BUILTIN_ROBOTS, load_robot
from steadyarm.stabilizer.torque_modeler import torque_limit_model


def test_model_report_writes_every_builtin(model_report_dir: Path) -> None:
    """index.html, models.json and a PNG per pose; the link to the simulation opens the page."""
    tmp_path = model_report_dir
    index = tmp_path / "index.html"
    page = index.read_text()
    assert page.startswith(
        "<html><head><meta charset='utf-8'><title>steadyarm demo</title></head><body>"
        "<p><a href='sim/index.html'>"
    )
    models = json.loads((tmp_path / "models.json").read_text())["models"]
    assert {m["robot"] for m in models} == set(BUILTIN_ROBOTS)
    for m in models:
        assert (tmp_path / f"model_{m['robot']}_{m['pose']}.png").is_file()
        assert m["parameters"] == {"friction": 0.6, "min_normal_force_N": 15.0, "friction_sides": 8}


def test_model_summary_has_a_line_per_axis() -> None:
    """The first line counts the rows; then one line per world axis with what binds."""
    robot = load_robot("spot-arm")
    model = torque_limit_model(robot, robot.pose(), STANCE)
    lines = model_summary(robot, model).splitlines()
    assert lines[0] == f"spot-arm: {model.polytope.n_rows} rows; largest end-effector force [N]:"
    assert len(lines) == 7 and all("(bound by " in line for line in lines[1:])
