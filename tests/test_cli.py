"""CLI: the model command's JSON and plot, and clear errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from steadyarm.cli import main


def test_model_json_has_the_documented_fields(capsys: pytest.CaptureFixture[str]) -> None:
    """--json prints schema steadyarm.model/1 with a polytope that contains g(q)."""
    assert main(["model", "--json", "--pose", "reach"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["schema"] == "steadyarm.model/1"
    A, b = np.array(data["polytope"]["A"]), np.array(data["polytope"]["b"])
    assert np.all(A @ np.array(data["gravity_torques_Nm"]) <= b)
    assert set(data["ee_force_limits"]) == {"+x", "-x", "+y", "-y", "+z", "-z"}
    for key in ("support_polygon_m", "center_of_gravity_m", "ellipsoid", "ee_wrench_set"):
        assert key in data


def test_model_plot_is_written(tmp_path: Path) -> None:
    """--plot writes a PNG."""
    out = tmp_path / "m.png"
    assert main(["model", "--robot", "b1-z1", "--plot", str(out)]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_unknown_robot_exits_1(capsys: pytest.CaptureFixture[str]) -> None:
    """An unknown robot is an error message listing the built-ins, exit code 1."""
    assert main(["model", "--robot", "nope"]) == 1
    assert "spot-arm" in capsys.readouterr().err


def test_negative_friction_is_a_usage_error() -> None:
    """A negative --friction is refused by the argument parser."""
    with pytest.raises(SystemExit) as info:
        main(["model", "--friction", "-1"])
    assert info.value.code == 2


def test_model_report_writes_every_builtin(tmp_path: Path) -> None:
    """The model part of the demo writes index.html, models.json and PNGs."""
    from steadyarm.report.demo import write_demo_report

    write_demo_report(tmp_path)
    assert (tmp_path / "index.html").exists()
    models = json.loads((tmp_path / "models.json").read_text())["models"]
    assert len(models) >= 3
    assert list(tmp_path.glob("*.png"))


def test_sim_command_runs_a_short_scenario(tmp_path: Path) -> None:
    """The sim command runs a scenario file and writes its JSON."""
    from steadyarm.sim.scenario import scenario_dir

    text = (scenario_dir() / "push-wall.yaml").read_text()
    text = text.replace("duration: 4.0", "duration: 0.4").replace(
        "settle_time: 0.5", "settle_time: 0.2"
    )
    path = tmp_path / "short.yaml"
    path.write_text(text)
    out = tmp_path / "run.json"
    assert main(["sim", str(path), "--limiter", "on", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["schema"] == "steadyarm.sim/1" and data["limiter"] == "on"
