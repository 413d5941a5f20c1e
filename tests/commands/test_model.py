"""The model command: the stance it is given, and a clean error."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from steadyarm import load_robot
from steadyarm.commands.exit_codes import ERROR, OK
from steadyarm.commands.model import run_model
from steadyarm.params import StanceParams


def test_run_model_uses_the_given_stance(capsys: pytest.CaptureFixture[str]) -> None:
    """run_model builds the model with the StanceParams it is given and prints it as JSON."""
    stance = StanceParams(friction=0.4, min_normal_force=5.0, friction_sides=4)
    assert run_model("spot-arm", stance=stance, kind="ellipsoid", as_json=True) == OK
    data = json.loads(capsys.readouterr().out)
    assert data["parameters"] == {
        "friction": 0.4,
        "min_normal_force_N": 5.0,
        "friction_sides": 4,
        "kind": "ellipsoid",
    }


def test_run_model_error_is_exit_1(capsys: pytest.CaptureFixture[str]) -> None:
    """A pose the robot does not have: one line naming it on stderr, exit 1, no traceback."""
    assert run_model("spot-arm", pose="handstand") == ERROR
    err = capsys.readouterr().err
    assert err.startswith("steadyarm: ConfigError: pose") and err.count("\n") == 1


@pytest.mark.parametrize(
    ("kwargs", "label"),
    [({}, "default pose"), ({"pose": "reach"}, "reach"), ({"q": "given"}, "given q")],
)
def test_plot_names_the_robot_and_pose(
    kwargs: dict[str, Any], label: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The plot is told the robot and the pose: a named one, the default one, or ``given q``."""
    calls: list[dict[str, Any]] = []
    monkeypatch.setattr("steadyarm.commands.model.plot_model", lambda *args, **kw: calls.append(kw))
    robot = load_robot("b1-z1")
    if kwargs.get("q") == "given":
        kwargs = {"q": robot.pose()}
    if label == "default pose":
        label = robot.config.default_pose or "neutral"
    assert run_model("b1-z1", plot=tmp_path / "m.png", **kwargs) == OK
    assert calls == [{"robot": "b1-z1", "pose": label}]
