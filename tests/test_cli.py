"""CLI: the model command's JSON and plot, its stance options, and clear errors."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from steadyarm import load_robot, torque_limit_model
from steadyarm.cli import main
from steadyarm.commands.model import DEFAULT_STANCE
from steadyarm.controller import ArmController
from steadyarm.errors import ConfigError
from steadyarm.params import FootGround, StanceParams
from steadyarm.sim.scenario import load_scenario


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
        (["--foot-tolerance", "-1"], "--foot-tolerance"),
        (["--ground-tolerance", "0"], "--ground-tolerance"),
        (["--max-base-displacement", "0", "0.1"], "--max-base-displacement[0]"),
        (["--leg-joint-stiffness", '{"fl_kn": -1}'], "--leg-joint-stiffness.fl_kn"),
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


@pytest.mark.parametrize("text", ["nope", "[1, true]", "[1, 'a']", "[[1, 2]]", "{}"])
def test_bad_q_is_a_usage_error(text: str, capsys: pytest.CaptureFixture[str]) -> None:
    """--q neither a JSON list of numbers nor a file holding one: exit code 2, the option named."""
    assert main(["model", "--q", text]) == 2
    err = capsys.readouterr().err
    assert err.startswith("steadyarm: --q: expected a JSON list") and err.count("\n") == 1


def test_q_from_a_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--q FILE: a JSON list, or numpy.savetxt's numbers, give the model of that configuration."""
    q = load_robot("spot-arm").pose("reach")
    as_json, as_text = tmp_path / "q.json", tmp_path / "q.txt"
    as_json.write_text(json.dumps(list(q)))
    np.savetxt(as_text, q)
    by_pose = _model_json(capsys, "--pose", "reach")
    for path in (as_json, as_text):
        data = _model_json(capsys, "--q", str(path))
        assert data["q"] == pytest.approx(list(q), abs=1e-15)
        assert data["ee_force_limits"] == by_pose["ee_force_limits"]


def test_q_file_of_text_is_a_usage_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A --q file that holds no numbers: exit code 2 naming the file and what it holds."""
    path = tmp_path / "q.txt"
    path.write_text("0 0 zero")
    assert main(["model", "--q", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("steadyarm: --q: expected a JSON list") and "'zero'" in err


# every StanceParams field: its option, an example value, the value StanceParams keeps
STANCE_CASES: dict[str, tuple[list[str], Any]] = {
    "friction": (["--friction", "0.5"], 0.5),
    "min_normal_force": (["--min-normal-force", "10"], 10.0),
    "friction_sides": (["--friction-sides", "6"], 6),
    "min_force_model": (["--min-force-model", "reserved"], "reserved"),
    "foot_tolerance": (["--foot-tolerance", "0.002"], 0.002),
    "ground_tolerance": (["--ground-tolerance", "0.05"], 0.05),
    "max_base_displacement": (["--max-base-displacement", "0.02", "0.1"], (0.02, 0.1)),
    "leg_joint_stiffness": (["--leg-joint-stiffness", "500"], 500.0),
    "leg_stiffness": (["--leg-stiffness", "1e4", "1e4", "2e4"], (1e4, 1e4, 2e4)),
    "load_sharing": (["--load-sharing", "best"], "best"),
    "ground": (
        ["--ground", '{"slope_deg": 15, "azimuth_deg": 180}'],
        FootGround.from_mapping({"slope_deg": 15, "azimuth_deg": 180}),
    ),
}
PENDING: set[str] = set()
"""StanceParams fields whose options come with their own change."""


def test_every_stance_field_has_a_case() -> None:
    """The cases cover every StanceParams field: a new field needs its option (or is pending)."""
    fields = {f.name for f in dataclasses.fields(StanceParams)}
    assert fields - PENDING <= set(STANCE_CASES)


@pytest.mark.parametrize("command", ["model", "serve-base"])
@pytest.mark.parametrize("field", sorted(STANCE_CASES))
def test_every_stance_field_is_an_option(
    command: str, field: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Each option reaches its StanceParams field; the others keep the command's defaults."""
    seen: list[StanceParams] = []

    def record(*args: Any, stance: StanceParams, **kwargs: Any) -> int:
        seen.append(stance)
        return 0

    monkeypatch.setattr("steadyarm.cli.run_model", record)
    monkeypatch.setattr("steadyarm.commands.serve_base.run_serve_base", record)
    args, value = STANCE_CASES[field]
    assert main([command, *args]) == 0
    assert seen == [dataclasses.replace(DEFAULT_STANCE, **{field: value})]


def test_ground_tolerance_reaches_the_model(capsys: pytest.CaptureFixture[str]) -> None:
    """A front foot lifted 5 cm: refused at --ground-tolerance 0.01 (naming it), built at 0.1."""
    robot = load_robot("spot-arm")
    q = robot.pose("reach")
    q[robot.model.joints[robot.model.getJointId("fl_kn")].idx_q] -= 0.2
    q_text = json.dumps(list(q))
    assert main(["model", "--q", q_text, "--ground-tolerance", "0.01"]) == 1
    assert "fl_lleg" in capsys.readouterr().err
    assert main(["model", "--q", q_text, "--ground-tolerance", "0.1"]) == 0


def test_friction_0_is_one_message_in_every_entry_point(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """--friction 0, a scenario's friction: 0 and the Python API: StanceParams' one message.

    Each names the field as its user wrote it (``--friction`` on the command line); the rest,
    ``got 0; expected a number > 0``, is the dataclass's own.
    """
    expected = "friction: got 0; expected a number > 0"
    robot = load_robot("spot-arm")
    for build in (
        lambda: StanceParams(friction=0, min_normal_force=15.0),
        lambda: torque_limit_model(robot, robot.pose(), friction=0, min_normal_force=15.0),
        lambda: ArmController(robot, friction=0, min_normal_force=15.0),
    ):
        with pytest.raises(ConfigError) as info:
            build()
        assert str(info.value) == expected
    path = tmp_path / "s.yaml"
    raw = {"name": "t", "robot": "spot-arm", "task": {"kind": "push-wall"}, "friction": 0}
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    assert str(info.value) == expected
    assert main(["sim", str(path)]) == 1
    assert capsys.readouterr().err == f"steadyarm: ConfigError: {expected}\n"
    for command in ("model", "serve-base"):
        assert main([command, "--friction", "0"]) == 2
        assert capsys.readouterr().err == f"steadyarm: --{expected}\n"


@pytest.mark.parametrize(
    "args",
    [
        ["--friction", "abc"],
        ["--friction-sides", "2.5"],
        ["--min-force-model", "loose"],
        ["--ground-tolerance", "high"],
        ["--leg-joint-stiffness", "[500]"],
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


def test_serve_base_takes_a_priority_and_cpus(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """--priority and --cpus reach run_serve_base; a bad one is refused before serving."""
    seen: list[dict[str, Any]] = []

    def record(*args: Any, **kwargs: Any) -> int:
        seen.append(kwargs)
        return 0

    monkeypatch.setattr("steadyarm.commands.serve_base.run_serve_base", record)
    assert main(["serve-base", "--priority", "40", "--cpus", "0,1"]) == 0
    assert seen[-1]["priority"] == 40 and seen[-1]["cpus"] == (0, 1)
    monkeypatch.undo()
    with pytest.raises(SystemExit):
        main(["serve-base", "--cpus", "a"])
    from steadyarm.commands.serve_base import run_serve_base

    stance = StanceParams(friction=0.6, min_normal_force=15.0)
    assert run_serve_base("spot-arm", listen="tcp/127.0.0.1:7447", stance=stance, priority=0) == 1
    assert "priority: got 0" in capsys.readouterr().err
