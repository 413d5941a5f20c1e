"""Configuration-time errors: each wrong input raises our exception naming field, value, expected.

Complements ``tests/robot/test_config.py`` and ``tests/test_controller.py``: the inputs here are
the ones those files do not cover, for ``ArmController(...)``, ``torque_limit_model(...)``,
``load_robot(...)`` and the YAML configuration.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from steadyarm import (
    ConfigError,
    InvalidFrame,
    InvalidJoint,
    RobotDescriptionError,
    load_robot,
    torque_limit_model,
)
from steadyarm.controller import ArmController
from steadyarm.limiter.observers.contact_detector import ContactThresholds
from steadyarm.robot import RobotConfig
from steadyarm.robot.builtin import builtin_paths

ROBOT = load_robot("spot-arm")
Q0 = ROBOT.pose()
ARM = list(ROBOT.arm_joints)
SPOT_XML, SPOT_YAML = builtin_paths("spot-arm")
GOOD: dict[str, Any] = yaml.safe_load(SPOT_YAML.read_text())


def assert_names(error: ConfigError, field: str, value_text: str | None = None) -> None:
    """The error names ``field``, shows the value and says what was expected."""
    assert error.field == field, (error.field, str(error))
    text = str(error)
    assert text.startswith(f"{field}: got ") and "; expected " in text, text
    if value_text is not None:
        assert value_text in text, text


# -- ArmController(...) -------------------------------------------------------------------------

CONTROLLER_CASES = [
    ({"friction": -0.1}, "friction", "-0.1"),
    ({"friction": 0.0}, "friction", "0.0"),
    ({"friction": math.nan}, "friction", "nan"),
    ({"friction": math.inf}, "friction", "inf"),
    ({"friction": "0.6"}, "friction", "'0.6'"),
    ({"friction": True}, "friction", "True"),
    ({"min_normal_force": -1.0}, "min_normal_force", "-1.0"),
    ({"min_normal_force": math.nan}, "min_normal_force", "nan"),
    ({"min_normal_force": None}, "min_normal_force", "None"),
    ({"friction_sides": 2}, "friction_sides", "2"),
    ({"friction_sides": 4.0}, "friction_sides", "4.0"),
    ({"friction_sides": True}, "friction_sides", "True"),
    ({"projection": "task "}, "projection", "'task '"),
    ({"limit_fraction": math.nan}, "limit_fraction", "nan"),
    ({"limit_fraction": -0.5}, "limit_fraction", "-0.5"),
    ({"limit_fraction": "0.8"}, "limit_fraction", "'0.8'"),
    ({"stale_fraction": 0.0}, "stale_fraction", "0.0"),
    ({"stale_fraction": 1.5}, "stale_fraction", "1.5"),
    ({"stale_fraction": math.nan}, "stale_fraction", "nan"),
    ({"stale_after": 0.0}, "stale_after", "0.0"),
    ({"stale_after": math.inf}, "stale_after", "inf"),
    ({"kind": "Polytope"}, "kind", "'Polytope'"),
    ({"optimizer": "newton"}, "optimizer", "'newton'"),
    ({"observer_options": {"gian": 5.0}}, "observer_options", "gian"),
    ({"observer_options": [("gain", 5.0)]}, "observer_options", "gain"),
    ({"observer_options": {"gain": -5.0}}, "observer_options.gain", "-5.0"),
    ({"observer_options": {"gain": math.nan}}, "observer_options.gain", "nan"),
    ({"thresholds": ContactThresholds.uniform(3, 8.0, 4.0)}, "thresholds", "3"),
    ({"thresholds": {"contact_on": 8.0}}, "thresholds", "contact_on"),
    ({"foot_tolerance": -1e-3}, "foot_tolerance", "-0.001"),
    ({"foot_tolerance": math.nan}, "foot_tolerance", "nan"),
    ({"min_force_model": "preload"}, "min_force_model", "'preload'"),
    ({"storage_capacity": 0}, "storage_capacity", "0"),
    ({"storage_capacity": 2.5}, "storage_capacity", "2.5"),
    ({"storage_capacity": "8"}, "storage_capacity", "'8'"),
    ({"max_iterations": 0}, "max_iterations", "0"),
    ({"max_iterations": 2.0}, "max_iterations", "2.0"),
]


@pytest.mark.parametrize(("kwargs", "field", "value"), CONTROLLER_CASES)
def test_controller_argument_errors_name_field_and_value(
    kwargs: dict[str, Any], field: str, value: str
) -> None:
    """A wrong ArmController argument raises ConfigError naming it and showing the value."""
    args: dict[str, Any] = {"friction": 0.6, "min_normal_force": 15.0}
    args.update(kwargs)
    with pytest.raises(ConfigError) as info:
        ArmController(ROBOT, **args)
    assert_names(info.value, field, value)


def test_controller_unknown_observer_lists_the_observers() -> None:
    """An unknown observer name is a ConfigError on 'observer' listing the registered ones."""
    with pytest.raises(ConfigError, match=r"observer: got 'kalman'.*momentum") as info:
        ArmController(ROBOT, friction=0.6, min_normal_force=15.0, observer="kalman")
    assert info.value.field == "observer"


def test_controller_rejects_what_is_not_a_robot() -> None:
    """Passing a robot name instead of a loaded Robot raises ConfigError on ``robot``."""
    with pytest.raises(ConfigError) as info:
        ArmController("spot-arm", friction=0.6, min_normal_force=15.0)  # type: ignore[arg-type]
    assert_names(info.value, "robot", "'spot-arm'")


# -- torque_limit_model(...) --------------------------------------------------------------------


def _bad_quaternion() -> np.ndarray:
    q = Q0.copy()
    q[3:7] = [0.0, 0.0, 0.0, 2.0]
    return q


@pytest.mark.parametrize(
    ("q", "kwargs", "field"),
    [
        (np.zeros(3), {}, "q"),
        (np.full(ROBOT.model.nq, np.nan), {}, "q"),
        (_bad_quaternion(), {}, "q"),
        (Q0, {"friction": -1.0}, "friction"),
        (Q0, {"min_normal_force": math.inf}, "min_normal_force"),
        (Q0, {"friction_sides": 1}, "friction_sides"),
        (Q0, {"kind": "box"}, "kind"),
        (Q0, {"min_force_model": "none"}, "min_force_model"),
    ],
)
def test_torque_limit_model_errors_name_the_field(
    q: np.ndarray, kwargs: dict[str, Any], field: str
) -> None:
    """torque_limit_model checks q and every parameter, naming the one at fault."""
    args: dict[str, Any] = {"friction": 0.6, "min_normal_force": 15.0}
    args.update(kwargs)
    with pytest.raises(ConfigError) as info:
        torque_limit_model(ROBOT, q, **args)
    assert_names(info.value, field)


def test_two_feet_cannot_stand() -> None:
    """A configuration with two feet loads, but a model needs three: ConfigError on ``feet``."""
    cfg = dict(GOOD)
    cfg["feet"] = GOOD["feet"][:2]
    robot = load_robot(SPOT_XML, RobotConfig.from_dict(cfg))
    with pytest.raises(ConfigError) as info:
        torque_limit_model(robot, robot.pose(), friction=0.6, min_normal_force=15.0)
    assert_names(info.value, "feet", "2")


# -- load_robot(...) ----------------------------------------------------------------------------


def test_missing_description_file(tmp_path: Path) -> None:
    """A description path that does not exist raises RobotDescriptionError naming it."""
    with pytest.raises(RobotDescriptionError, match="no such file"):
        load_robot(tmp_path / "none.urdf", RobotConfig.from_dict(GOOD))


def test_wrong_description_suffix(tmp_path: Path) -> None:
    """An existing file that is neither URDF nor MJCF is refused with the suffixes allowed."""
    path = tmp_path / "robot.txt"
    path.write_text("not a robot")
    with pytest.raises(RobotDescriptionError, match=r"\.urdf, \.xml or \.mjcf.*'\.txt'"):
        load_robot(path, RobotConfig.from_dict(GOOD))


def test_malformed_urdf(tmp_path: Path) -> None:
    """A URDF Pinocchio cannot parse raises RobotDescriptionError, not Pinocchio's error."""
    path = tmp_path / "bad.urdf"
    path.write_text("<robot name='x'><link name='a'></robot")
    with pytest.raises(RobotDescriptionError, match=r"bad\.urdf"):
        load_robot(path, RobotConfig.from_dict(GOOD))


def test_missing_config_file(tmp_path: Path) -> None:
    """A config path that does not exist raises ConfigError on ``config`` with the path."""
    with pytest.raises(ConfigError) as info:
        load_robot("spot-arm", tmp_path / "none.yaml")
    assert_names(info.value, "config", "none.yaml")


def test_config_of_the_wrong_type() -> None:
    """A dict (not a path or RobotConfig) as the config raises ConfigError on ``config``."""
    with pytest.raises(ConfigError) as info:
        load_robot("spot-arm", GOOD)  # type: ignore[arg-type]
    assert_names(info.value, "config")


@pytest.mark.parametrize(
    ("change", "error", "field"),
    [
        ({"end_effector": "no_such_frame"}, InvalidFrame, "end_effector.frame"),
        ({"end_effector": {"frame": "hand"}}, InvalidFrame, "end_effector.frame"),
        ({"locked_joints": {"no_such_joint": 0.0}}, InvalidJoint, "locked_joints"),
        ({"poses": {"p": {"joints": {"elbow": 1.0}}}}, InvalidJoint, "poses.p.joints"),
    ],
)
def test_names_missing_from_the_model(
    change: dict[str, Any], error: type[ConfigError], field: str
) -> None:
    """Frame and joint names missing from the model fail at load time, listing valid names."""
    cfg = dict(GOOD)
    cfg.update(change)
    cfg.pop("default_pose", None) if "poses" in change else None
    with pytest.raises(error) as info:
        load_robot(SPOT_XML, RobotConfig.from_dict(cfg))
    assert_names(info.value, field)
    assert "expected a " in str(info.value)


# -- the YAML configuration ---------------------------------------------------------------------


def with_(**changes: Any) -> dict[str, Any]:
    d = dict(GOOD)
    d.update(changes)
    return d


YAML_CASES = [
    (None, "config"),
    ([1, 2], "config"),
    ("feet: x", "config"),
    (with_(feet="fl_lleg"), "feet"),
    (with_(feet=[3]), "feet[0]"),
    (with_(feet=[{"offset": [0, 0, 0]}]), "feet[0].frame"),
    (with_(feet=[{"frame": 5}]), "feet[0].frame"),
    (with_(feet=[{"frame": "fl_lleg", "radius": math.nan}]), "feet[0].radius"),
    (with_(feet=[{"frame": "fl_lleg", "radius": "big"}]), "feet[0].radius"),
    (with_(feet=[{"frame": "fl_lleg", "radius": True}]), "feet[0].radius"),
    (with_(feet=[{"frame": "fl_lleg", "offset": [0, "a", 0]}]), "feet[0].offset[1]"),
    (with_(feet=[{"frame": "fl_lleg", "offset": "0 0 0"}]), "feet[0].offset"),
    (with_(arm_joints=[]), "arm_joints"),
    (with_(arm_joints=["arm_sh0", 1]), "arm_joints"),
    ({k: v for k, v in GOOD.items() if k != "arm_joints"}, "config.arm_joints"),
    ({k: v for k, v in GOOD.items() if k != "end_effector"}, "config.end_effector"),
    (with_(end_effector=7), "end_effector"),
    (with_(end_effector={"frame": "ee", "size": 1}), "end_effector.size"),
    (with_(end_effector={"offset": [0, 0, 0]}), "end_effector.frame"),
    (with_(end_effector={"frame": ["ee"]}), "end_effector.frame"),
    (with_(end_effector={"frame": "ee", "offset": [0, 0, math.inf]}), "end_effector.offset[2]"),
    (with_(end_effector={"frame": "ee", "frame_type": "link"}), "end_effector.frame_type"),
    (with_(feet=[{"frame": "fl_lleg", "frame_type": ["body"]}]), "feet[0].frame_type"),
    (with_(torque_limits=[90.0] * 6), "torque_limits"),
    (with_(torque_limits={j: 90.0 for j in ARM[:5]}), "torque_limits"),
    (with_(torque_limits={**dict.fromkeys(ARM, 90.0), "arm_wr1": 0.0}), "torque_limits.arm_wr1"),
    (
        with_(torque_limits={**dict.fromkeys(ARM, 90.0), "arm_wr1": math.inf}),
        "torque_limits.arm_wr1",
    ),
    (with_(torque_limits={**dict.fromkeys(ARM, 90.0), "arm_wr1": "23"}), "torque_limits.arm_wr1"),
    (with_(torque_limits={**dict.fromkeys(ARM, 90.0), 3: 1.0}), "torque_limits"),
    (with_(locked_joints=["arm_sh0"]), "locked_joints"),
    (with_(locked_joints={"fl_hx": math.nan}), "locked_joints.fl_hx"),
    (with_(poses=["home"]), "poses"),
    (with_(poses={"p": [0, 0, 0]}, default_pose=None), "poses.p"),
    (with_(poses={"p": {"speed": 1}}, default_pose=None), "poses.p.speed"),
    (with_(poses={"p": {"base": [0, 0, 0.5]}}, default_pose=None), "poses.p.base"),
    (
        with_(poses={"p": {"base": [0, 0, math.nan, 0, 0, 0, 1]}}, default_pose=None),
        "poses.p.base[2]",
    ),
    (
        with_(poses={"p": {"joints": {"arm_sh0": "up"}}}, default_pose=None),
        "poses.p.joints.arm_sh0",
    ),
    (with_(poses={"p": {"joints": ["arm_sh0"]}}, default_pose=None), "poses.p.joints"),
    (with_(default_pose=["reach"]), "default_pose"),
    (with_(poses={}, default_pose="reach"), "default_pose"),
]


@pytest.mark.parametrize(("data", "field"), YAML_CASES)
def test_yaml_config_errors_name_the_field(data: Any, field: str) -> None:
    """Each wrong key, type or value of the YAML config raises ConfigError naming the field."""
    with pytest.raises(ConfigError) as info:
        RobotConfig.from_dict(data)
    assert_names(info.value, field)


def test_empty_yaml_file(tmp_path: Path) -> None:
    """An empty YAML file is not a configuration: ConfigError on ``config``."""
    path = tmp_path / "empty.yaml"
    path.write_text("")
    with pytest.raises(ConfigError) as info:
        RobotConfig.from_yaml(path)
    assert_names(info.value, "config", "None")


def test_duplicate_yaml_key(tmp_path: Path) -> None:
    """A key given twice in YAML (the second would silently win) raises ConfigError naming it."""
    text = SPOT_YAML.read_text() + "\ndefault_pose: home\n"
    path = tmp_path / "dup.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        RobotConfig.from_yaml(path)
    assert_names(info.value, "config.default_pose")


def test_duplicate_key_beside_a_merge(tmp_path: Path) -> None:
    """A key written twice in a mapping that also merges an anchor is still refused."""
    text = "anchors: {arm: &arm {arm_sh0: 0.1}}\n" + SPOT_YAML.read_text()
    text = text.replace("joints: {fl_hy: 1.04,", "joints: {<<: *arm, fl_hy: 1.04, fl_hy: 1.0,", 1)
    path = tmp_path / "dup.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        RobotConfig.from_yaml(path)
    assert_names(info.value, "config.fl_hy")


def test_yaml_error_names_the_file(tmp_path: Path) -> None:
    """Malformed YAML raises ConfigError with the file name and the parser's message."""
    path = tmp_path / "bad.yaml"
    path.write_text("feet: [a, b\narm_joints: [")
    with pytest.raises(ConfigError) as info:
        RobotConfig.from_yaml(path)
    assert_names(info.value, "config", "bad.yaml")
    assert "valid YAML" in str(info.value)


# -- the legs and the arm: separate chains from the base ----------------------------------------


def test_leg_joint_in_arm_joints_is_refused() -> None:
    """A knee listed among the arm joints: InvalidJoint on arm_joints naming it and its foot."""
    cfg = with_(arm_joints=[*ARM, "fl_kn"])
    cfg.pop("torque_limits")
    with pytest.raises(InvalidJoint) as info:
        load_robot(SPOT_XML, RobotConfig.from_dict(cfg))
    assert_names(info.value, "arm_joints", "'fl_kn'")
    assert "leg joint" in str(info.value) and "feet[0] ('fl_lleg')" in str(info.value)


def test_foot_on_the_arm_is_refused() -> None:
    """The gripper configured as a foot: InvalidFrame on that foot, naming the arm's joints."""
    feet = list(GOOD["feet"])
    feet[2] = {"frame": "ee"}
    with pytest.raises(InvalidFrame) as info:
        load_robot(SPOT_XML, RobotConfig.from_dict(with_(feet=feet)))
    assert_names(info.value, "feet[2].frame", "'ee'")
    assert "arm's chain" in str(info.value) and "arm_wr1" in str(info.value)


@pytest.mark.parametrize("name", ["b1-z1", "anymal-kinova", "g1"])
def test_builtin_robots_keep_legs_and_arm_apart(name: str) -> None:
    """No built-in robot's arm joint is on a foot's chain (the check refuses none of them)."""
    robot = load_robot(name)
    assert not set(robot.arm_joints) & set(robot.leg_joints())


# -- torque vectors given to the model ----------------------------------------------------------

MODEL = torque_limit_model(ROBOT, Q0, friction=0.6, min_normal_force=15.0)


@pytest.mark.parametrize("method", ["contains", "margin", "project"])
@pytest.mark.parametrize(
    ("tau", "shown"),
    [
        (np.zeros(7), "(7,)"),
        (np.zeros((6, 1)), "(6, 1)"),
        (np.zeros(5), "(5,)"),
        ([0.0] * 3, "(3,)"),
    ],
)
def test_torque_of_the_wrong_size_is_a_config_error(method: str, tau: Any, shown: str) -> None:
    """contains/margin/project of a torque vector of another size: ConfigError, not NumPy's."""
    with pytest.raises(ConfigError) as info:
        getattr(MODEL, method)(tau)
    assert_names(info.value, "x", shown)
    assert "shape (6,)" in str(info.value)


def test_torque_as_a_list_is_accepted() -> None:
    """Six numbers as a list are a torque vector: the same answer as the array."""
    tau = MODEL.gravity_torques + 1.0
    as_list: Any = list(tau)
    assert MODEL.margin(as_list) == MODEL.margin(tau)
