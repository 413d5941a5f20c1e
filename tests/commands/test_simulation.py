"""The simulation commands: one scenario, and the demo's scenario lists."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from steadyarm.commands.exit_codes import ERROR, OK, RUN_FAILED

sim = pytest.importorskip("steadyarm.commands.simulation", reason="needs the sim extra")


def _short_scenario(folder: Path, text: str) -> Path:
    path = folder / "short.yaml"
    path.write_text(text)
    return path


def test_run_sim_writes_json_and_report(tmp_path: Path) -> None:
    """`steadyarm sim` writes the run's JSON and an HTML report; a held run exits 0."""
    path = _short_scenario(
        tmp_path,
        "name: short-swing\nrobot: spot-arm\ntask: {kind: fast-swing, amplitude: 0.05}\n"
        "duration: 0.4\nsettle_time: 0.2\n",
    )
    out = tmp_path / "run.json"
    assert sim.run_sim(path, "off", out, tmp_path / "report") == OK
    data = json.loads(out.read_text())
    assert data["schema"] == "steadyarm.sim/1"
    assert data["limiter"] == "off"
    assert not data["metrics"]["failed"]
    assert (tmp_path / "report" / "index.html").is_file()
    assert (tmp_path / "report" / "sim.json").is_file()


def test_run_sim_that_never_reaches_its_contact_is_exit_3(tmp_path: Path) -> None:
    """A push whose wall is out of reach showed nothing: "no contact", exit 3 with the limiter."""
    path = _short_scenario(
        tmp_path,
        "name: far-wall\nrobot: spot-arm\ntask: {kind: push-wall, wall_distance: 1.0, "
        "target_depth: 0.0, ramp_time: 0.2}\nduration: 0.5\nsettle_time: 0.2\n",
    )
    out = tmp_path / "run.json"
    assert sim.run_sim(path, "on", out) == RUN_FAILED
    assert json.loads(out.read_text())["metrics"]["verdict"] == "no contact"


def test_run_sim_bad_scenario_is_exit_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A scenario with an unknown key exits 1 with the field named on stderr."""
    path = _short_scenario(
        tmp_path, "name: b\nrobot: spot-arm\ntask: {kind: push-wall}\ncolour: red\n"
    )
    assert sim.run_sim(path, None, None, None) == ERROR
    assert "colour" in capsys.readouterr().err


def test_run_sim_bad_limiter_is_exit_1(capsys: pytest.CaptureFixture[str]) -> None:
    """A limiter override other than on/off is a ConfigError naming --limiter."""
    assert sim.run_sim("push-wall", "maybe") == ERROR
    assert "--limiter" in capsys.readouterr().err


def test_demo_scenarios_pair_every_shipped_scenario() -> None:
    """Each shipped scenario on each robot, limiter on then off."""
    from steadyarm.sim.scenario import shipped_scenarios

    scenarios = sim.demo_scenarios(("spot-arm", "b1-z1"))
    assert len(scenarios) == 2 * 2 * len(shipped_scenarios())
    assert [s.limiter.enabled for s in scenarios[:2]] == [True, False]
    assert [s.robot.label for s in scenarios].count("b1-z1") == len(scenarios) // 2


def test_fault_scenarios_have_nominal_runs() -> None:
    """Every fault scenario has faults, and each of their tasks a shipped nominal scenario."""
    faulty = sim.fault_scenarios("spot-arm")
    assert faulty and all(s.faults for s in faulty)
    nominal = sim.nominal_scenarios(faulty)
    assert {s.task.kind for s in nominal} == {s.task.kind for s in faulty}
    assert all(s.limiter.enabled and not s.faults for s in nominal)
