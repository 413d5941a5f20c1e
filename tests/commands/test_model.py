"""The model command: the stance it is given, and a clean error."""

from __future__ import annotations

import json

import pytest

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
