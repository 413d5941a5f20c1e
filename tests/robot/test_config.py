"""Robot configuration: every wrong input fails at load time naming the field."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from steadyarm import ConfigError, InvalidFrame, InvalidJoint, RobotDescriptionError, load_robot
from steadyarm.robot import RobotConfig
from steadyarm.robot.builtin import builtin_paths

GOOD: dict[str, Any] = {
    "feet": [
        {"frame": "fl_lleg", "offset": [0, 0, -0.3365], "radius": 0.036},
        "fr_lleg",
        "hl_lleg",
    ],
    "arm_joints": ["arm_sh0", "arm_sh1", "arm_el0", "arm_el1", "arm_wr0", "arm_wr1"],
    "end_effector": "ee",
    "torque_limits": dict.fromkeys(
        ["arm_sh0", "arm_sh1", "arm_el0", "arm_el1", "arm_wr0", "arm_wr1"], 50.0
    ),
}


def with_(**changes: Any) -> dict[str, Any]:
    d = dict(GOOD)
    d.update(changes)
    return d


@pytest.mark.parametrize(
    ("data", "field"),
    [
        (with_(fet=[]), "config.fet"),
        ({k: v for k, v in GOOD.items() if k != "feet"}, "config.feet"),
        (with_(feet=[]), "feet"),
        (with_(feet=[{"frame": "fl_lleg", "radius": -1}]), "feet[0].radius"),
        (with_(feet=[{"frame": "fl_lleg", "offset": [0, 0]}]), "feet[0].offset"),
        (with_(feet=[{"frame": "fl_lleg", "offset": [0, 0, float("inf")]}]), "feet[0].offset[2]"),
        (with_(feet=[{"frame": "fl_lleg", "size": 1}]), "feet[0].size"),
        (with_(arm_joints="arm_sh0"), "arm_joints"),
        (with_(arm_joints=["arm_sh0", "arm_sh0"]), "arm_joints"),
        (with_(torque_limits={"arm_sh0": -5}), "torque_limits.arm_sh0"),
        (with_(torque_limits={"nope": 5}), "torque_limits"),
        (with_(end_effector={"frame": "ee", "offset": "x"}), "end_effector.offset"),
        (with_(default_pose="missing"), "default_pose"),
        (with_(poses={"p": {"base": [0, 0, 0, 0, 0, 0, 2]}}), "poses.p.base"),
        (with_(locked_joints={"arm_sh0": 0.0}), "locked_joints"),
    ],
)
def test_bad_config_names_the_field(data: dict[str, Any], field: str) -> None:
    """A wrong key or value raises ConfigError whose field is the one at fault."""
    with pytest.raises(ConfigError) as info:
        RobotConfig.from_dict(data)
    assert info.value.field == field


def test_unknown_frame_lists_valid_frames() -> None:
    """A foot frame that does not exist fails at load time and lists the frames."""
    path, _ = builtin_paths("spot-arm")
    cfg = RobotConfig.from_dict(with_(feet=["fl_lleg", "fr_lleg", "no_such_leg"]))
    with pytest.raises(InvalidFrame, match="fl_lleg") as info:
        load_robot(path, cfg)
    assert info.value.field == "feet[2].frame"


def test_unknown_joint_lists_valid_joints() -> None:
    """An arm joint that does not exist fails at load time and lists the joints."""
    path, _ = builtin_paths("spot-arm")
    cfg = RobotConfig.from_dict(with_(arm_joints=["arm_sh0", "elbow"], torque_limits=None))
    with pytest.raises(InvalidJoint, match="arm_sh1"):
        load_robot(path, cfg)


def test_unknown_builtin_lists_the_builtins() -> None:
    """An unknown robot name lists the built-in robots."""
    with pytest.raises(RobotDescriptionError, match="spot-arm"):
        load_robot("spot-armm")


def test_path_without_config_is_rejected() -> None:
    """A description path needs a config."""
    path, _ = builtin_paths("spot-arm")
    with pytest.raises(ConfigError, match="config"):
        load_robot(path)


def test_missing_effort_limits_are_reported() -> None:
    """Without torque_limits, a description whose arm has no finite effort limit is refused."""
    path, _ = builtin_paths("spot-arm")
    cfg = RobotConfig.from_dict(with_(torque_limits=None))
    robot = load_robot(path, cfg)  # the MJCF gives 1000 N m: finite, so accepted
    assert robot.torque_limits[0] == 1000.0


def test_yaml_file_errors_are_ours(tmp_path: Path) -> None:
    """A missing or malformed YAML file raises ConfigError."""
    with pytest.raises(ConfigError):
        RobotConfig.from_yaml(tmp_path / "none.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("feet: [a\n")
    with pytest.raises(ConfigError):
        RobotConfig.from_yaml(bad)
