"""CLI: the model command's JSON and plot, its stance options, and clear errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from steadyarm.cli import main


def _model_json(capsys: pytest.CaptureFixture[str], *args: str) -> dict:
    assert main(["model", "--json", *args]) == 0
    return json.loads(capsys.readouterr().out)


def test_model_json_has_the_documented_fields(capsys: pytest.CaptureFixture[str]) -> None:
    """--json prints schema steadyarm.model/1 with a polytope that contains g(q)."""
    data = _model_json(capsys, "--pose", "reach")
    assert data["schema"] == "steadyarm.model/1"
    A, b = np.array(data["polytope"]["A"]), np.array(data["polytope"]["b"])
    assert np.all(A @ np.array(data["gravity_torques_Nm"]) <= b)
    assert set(data["ee_force_limits"]) == {"+x", "-x", "+y", "-y", "+z", "-z"}
    for key in ("support_polygon_m", "center_of_gravity_m", "ellipsoid", "ee_wrench_set"):
        assert key in data


def test_model_text_names_every_axis(capsys: pytest.CaptureFixture[str]) -> None:
    """Without --json the model command prints its rows and one force line per axis."""
    assert main(["model"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("spot-arm: ") and "rows" in out[0]
    assert [line.split(":")[0].strip() for line in out[1:]] == ["+x", "-x", "+y", "-y", "+z", "-z"]


def test_stance_options_reach_the_model(capsys: pytest.CaptureFixture[str]) -> None:
    """--friction, --min-normal-force and --friction-sides are the parameters of the model."""
    data = _model_json(
        capsys, "--friction", "0.5", "--min-normal-force", "10", "--friction-sides", "6"
    )
    assert data["parameters"] == {
        "friction": 0.5,
        "min_normal_force_N": 10.0,
        "friction_sides": 6,
        "kind": "polytope",
    }
    default = _model_json(capsys)
    assert data["ee_force_limits"]["+y"]["force_N"] != default["ee_force_limits"]["+y"]["force_N"]


def test_min_force_model_reserved_is_the_smaller_set(capsys: pytest.CaptureFixture[str]) -> None:
    """--min-force-model reserved: said in the parameters, sideways limit no larger (README)."""
    exact = _model_json(capsys, "--pose", "reach")
    reserved = _model_json(capsys, "--pose", "reach", "--min-force-model", "reserved")
    assert "min_force_model" not in exact["parameters"]
    assert reserved["parameters"]["min_force_model"] == "reserved"
    for axis in ("+y", "-y"):
        limit = exact["ee_force_limits"][axis]["force_N"]
        assert reserved["ee_force_limits"][axis]["force_N"] <= limit + 1e-9


def test_model_plot_is_written(tmp_path: Path) -> None:
    """--plot writes a PNG."""
    out = tmp_path / "m.png"
    assert main(["model", "--robot", "b1-z1", "--plot", str(out)]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"


def test_unknown_robot_exits_1(capsys: pytest.CaptureFixture[str]) -> None:
    """An unknown robot is an error message listing the built-ins, exit code 1."""
    assert main(["model", "--robot", "nope"]) == 1
    assert "spot-arm" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "option"),
    [
        (["--friction", "-1"], "--friction"),
        (["--friction", "0"], "--friction"),
        (["--friction", "nan"], "--friction"),
        (["--min-normal-force", "inf"], "--min-normal-force"),
        (["--min-normal-force", "-3"], "--min-normal-force"),
        (["--friction-sides", "2"], "--friction-sides"),
    ],
)
def test_bad_stance_value_is_a_one_line_usage_error(
    args: list[str], option: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """A stance value StanceParams refuses: one line on stderr naming the option, exit code 2."""
    assert main(["model", *args]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.count("\n") == 1
    assert captured.err.startswith(f"steadyarm: {option}: got ")


def test_bad_q_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    """--q that is not a JSON list of numbers: exit code 2, the option named."""
    assert main(["model", "--q", "nope"]) == 2
    assert capsys.readouterr().err.startswith("steadyarm: --q: expected a JSON list")


@pytest.mark.parametrize(
    "args",
    [
        ["--friction", "abc"],
        ["--friction-sides", "2.5"],
        ["--min-force-model", "loose"],
        ["--kind", "box"],
    ],
)
def test_unparsable_option_is_refused_by_the_parser(args: list[str]) -> None:
    """A value of the wrong type or not among the choices: argparse's usage error, code 2."""
    with pytest.raises(SystemExit) as info:
        main(["model", *args])
    assert info.value.code == 2


def test_sim_command_runs_a_short_scenario(tmp_path: Path) -> None:
    """The sim command runs a scenario file and writes its JSON."""
    from steadyarm.sim.scenario import scenario_dir

    text = (scenario_dir() / "push-wall.yaml").read_text()
    text = text.replace("duration: 4.0", "duration: 0.4").replace(
        "settle_time: 0.5", "settle_time: 0.2"
    )
    # close enough to touch within 0.2 s: a run that never reaches the wall exits 3
    text = text.replace("wall_distance: 0.08", "wall_distance: 0.01").replace(
        "ramp_time: 1.5", "ramp_time: 0.2"
    )
    path = tmp_path / "short.yaml"
    path.write_text(text)
    out = tmp_path / "run.json"
    assert main(["sim", str(path), "--limiter", "on", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["schema"] == "steadyarm.sim/1" and data["limiter"] == "on"
