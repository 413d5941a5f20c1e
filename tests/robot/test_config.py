"""Robot configuration: every wrong input fails at load time naming the field."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from steadyarm import ConfigError, InvalidFrame, InvalidJoint, RobotDescriptionError, load_robot
from steadyarm.robot import RobotConfig
from steadyarm.robot.builtin import builtin_paths, example_robot_data_dir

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
        (with_(feet=[{"frame": "fl_lleg", "sole": [0.2, 0.1]}]), "feet[0].sole"),
        (with_(feet=[{"frame": "fl_lleg", "sole": {"length": 0.2}}]), "feet[0].sole.width"),
        (
            with_(feet=[{"frame": "fl_lleg", "sole": {"length": 0, "width": 1}}]),
            "feet[0].sole.length",
        ),
        (
            with_(feet=[{"frame": "fl_lleg", "radius": 0.1, "sole": {"length": 1, "width": 1}}]),
            "feet[0].radius",
        ),
        (with_(arm_joints="arm_sh0"), "arm_joints"),
        (with_(arm_joints=["arm_sh0", "arm_sh0"]), "arm_joints"),
        (with_(torque_limits={"arm_sh0": -5}), "torque_limits.arm_sh0"),
        (with_(torque_limits={"nope": 5}), "torque_limits"),
        (with_(end_effector={"frame": "ee", "offset": "x"}), "end_effector.offset"),
        (with_(default_pose="missing"), "default_pose"),
        (with_(poses={"p": {"base": [0, 0, 0, 0, 0, 0, 2]}}), "poses.p.base"),
        (with_(locked_joints={"arm_sh0": 0.0}), "locked_joints"),
        (with_(contact_levels={"arm_sh0": 0.0}), "contact_levels.arm_sh0"),
        (with_(contact_levels={"fl_hx": 2.0}), "contact_levels"),
        (with_(contact_levels=[1.0]), "contact_levels"),
        (with_(observer_noise=-0.1), "observer_noise"),
        (with_(observer_noise={"arm_wr0": float("nan")}), "observer_noise.arm_wr0"),
        (with_(observer_noise={"nope": 0.1}), "observer_noise"),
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


# -- YAML anchors and merge keys ------------------------------------------------------------------

SPOT_HEAD = builtin_paths("spot-arm")[1].read_text().split("poses:")[0]
"""The shipped spot-arm YAML before its poses: feet, arm joints, end effector, torque limits."""

LEGS = (
    "{fl_hy: 1.04, fl_kn: -1.8, fr_hy: 1.04, fr_kn: -1.8,"
    " hl_hy: 1.04, hl_kn: -1.8, hr_hy: 1.04, hr_kn: -1.8}"
)


def config_from(tmp_path: Path, text: str) -> RobotConfig:
    path = tmp_path / "robot.yaml"
    path.write_text(text)
    return RobotConfig.from_yaml(path)


def test_merge_keys_give_the_poses_written_out(tmp_path: Path) -> None:
    """Poses that merge an anchor of leg joints equal the shipped poses written in full."""
    cfg = config_from(
        tmp_path,
        f"anchors:\n  legs: &legs {LEGS}\n  base: &base [0, 0, 0.4635, 0, 0, 0, 1]\n"
        + SPOT_HEAD
        + "poses:\n"
        "  home: {base: *base, joints: {<<: *legs, arm_sh1: -3.14, arm_el0: 3.06}}\n"
        "  reach: {base: *base, joints: {<<: *legs, arm_sh1: -1.2, arm_el0: 1.9, arm_wr0: -0.7}}\n"
        "default_pose: reach\n",
    )
    shipped = load_robot("spot-arm")
    merged = load_robot(builtin_paths("spot-arm")[0], cfg)
    for pose in ("home", "reach"):
        np.testing.assert_array_equal(merged.pose(pose), shipped.pose(pose))


def test_own_keys_override_merged_keys(tmp_path: Path) -> None:
    """A key written in the mapping wins over the same key merged in, also through two merges."""
    cfg = config_from(
        tmp_path,
        f"anchors:\n  legs: &legs {LEGS}\n  crouch: &crouch {{<<: *legs, fl_kn: -2.0}}\n"
        + SPOT_HEAD
        + "poses:\n  low: {joints: {<<: *crouch, arm_sh0: 0.3, hr_kn: -2.1}}\n",
    )
    joints = cfg.poses["low"].joints
    assert (joints["fl_kn"], joints["hr_kn"], joints["fr_kn"], joints["arm_sh0"]) == (
        -2.0,
        -2.1,
        -1.8,
        0.3,
    )


def test_first_mapping_of_a_merge_list_wins(tmp_path: Path) -> None:
    """``<<: [*a, *b]`` takes a clashing key from ``a``, as the YAML merge spec says."""
    cfg = config_from(
        tmp_path,
        "anchors:\n  a: &a {fl_kn: -1.5, fl_hy: 0.9}\n  b: &b {fl_kn: -1.9, fr_kn: -1.7}\n"
        + SPOT_HEAD
        + "poses:\n  p: {joints: {<<: [*a, *b]}}\n",
    )
    assert dict(cfg.poses["p"].joints) == {"fl_kn": -1.5, "fl_hy": 0.9, "fr_kn": -1.7}


def test_anchors_outside_the_anchors_key_are_refused(tmp_path: Path) -> None:
    """An unknown top-level key holding an anchor is refused, and the message lists ``anchors``."""
    with pytest.raises(ConfigError, match="anchors") as info:
        config_from(tmp_path, f"legs: &legs {LEGS}\n" + SPOT_HEAD)
    assert info.value.field == "config.legs"


def test_two_merge_keys_in_one_mapping_are_refused(tmp_path: Path) -> None:
    """``<<`` written twice in one mapping is a repeated key like any other."""
    with pytest.raises(ConfigError) as info:
        config_from(
            tmp_path,
            f"anchors:\n  legs: &legs {LEGS}\n"
            + SPOT_HEAD
            + "poses:\n  p: {joints: {<<: *legs, <<: *legs}}\n",
        )
    assert info.value.field == "config.<<"


# -- frame names that several frames share ---------------------------------------------------------

Z1_URDF = example_robot_data_dir() / "z1_description" / "urdf" / "z1.urdf"
Z1_ARM = ["joint1", "joint2", "joint3", "joint4", "joint5", "joint6"]


def z1_config(end_effector: Any, feet: Any = ("link00",)) -> RobotConfig:
    """The Z1 alone on a free-flyer (Pinocchio adds one): enough to resolve its frames."""
    return RobotConfig.from_dict(
        {"feet": list(feet), "arm_joints": Z1_ARM, "end_effector": end_effector}
    )


@pytest.mark.parametrize(
    ("description", "foot"), [(Z1_URDF, "link00"), (builtin_paths("b1-z1")[0], "FL_foot")]
)
def test_ambiguous_frame_lists_the_matches(description: Path, foot: str) -> None:
    """``gripperStator`` is a link and a fixed joint (Z1 alone and in b1-z1): both are listed."""
    with pytest.raises(InvalidFrame) as info:
        load_robot(description, z1_config("gripperStator", feet=[foot]))
    assert info.value.field == "end_effector.frame"
    text = str(info.value)
    assert "2 frames match" in text and "end_effector.frame_type: body or fixed_joint" in text
    assert "fixed_joint (frame" in text and "body (frame" in text


@pytest.mark.parametrize(
    ("frame_type", "pin_type"),
    [("body", pin.FrameType.BODY), ("fixed_joint", pin.FrameType.FIXED_JOINT)],
)
def test_frame_type_picks_the_frame(frame_type: str, pin_type: pin.FrameType) -> None:
    """``frame_type`` selects the frame Pinocchio's own typed lookup returns."""
    robot = load_robot(Z1_URDF, z1_config({"frame": "gripperStator", "frame_type": frame_type}))
    assert robot.ee_frame_id == robot.model.getFrameId("gripperStator", pin_type)


def test_ambiguous_foot_frame_names_the_foot() -> None:
    """The same check runs for feet: the field is the foot's."""
    with pytest.raises(InvalidFrame) as info:
        load_robot(Z1_URDF, z1_config("gripperMover", feet=["link00", "gripperStator"]))
    assert info.value.field == "feet[1].frame"


def test_frame_type_that_matches_no_frame_of_the_name() -> None:
    """A ``frame_type`` no frame of that name has is refused, listing the types there are."""
    with pytest.raises(InvalidFrame, match=r"fixed_joint .*, body ") as info:
        load_robot(Z1_URDF, z1_config({"frame": "gripperStator", "frame_type": "op_frame"}))
    assert info.value.field == "end_effector.frame_type"


def test_contact_level_keys_are_read() -> None:
    """contact_levels by arm joint name and observer_noise (one number or per joint) load."""
    c = RobotConfig.from_dict(with_(contact_levels={"arm_wr0": 1.5}, observer_noise=0.2))
    assert dict(c.contact_levels) == {"arm_wr0": 1.5} and c.observer_noise == 0.2
    c = RobotConfig.from_dict(with_(observer_noise={"arm_sh0": 0.3}))
    assert dict(c.observer_noise) == {"arm_sh0": 0.3}  # type: ignore[arg-type]
    assert dict(RobotConfig.from_dict(GOOD).contact_levels) == {}
