"""Scenario YAML: the shipped files load, and every wrong key or value names its field."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import pytest
import yaml

from steadyarm.errors import ConfigError
from steadyarm.limiter.observers.contact_detector import ContactLevels
from steadyarm.params import FootGround, LimiterParams, StanceParams
from steadyarm.sim.scenario import (
    TASK_KINDS,
    TASK_PARAMETERS,
    load_scenario,
    scenario_from_dict,
    shipped_scenarios,
)

BASE: dict[str, Any] = {
    "name": "t",
    "robot": "spot-arm",
    "task": {"kind": "push-wall"},
}


def _with(**changes: Any) -> dict[str, Any]:
    raw = dict(BASE)
    raw.update(changes)
    return raw


def test_every_task_kind_is_shipped() -> None:
    """Each task kind has a shipped scenario file that loads."""
    kinds = {load_scenario(p).task.kind for p in shipped_scenarios()}
    assert kinds == set(TASK_KINDS)


def test_defaults_are_filled_in() -> None:
    """A minimal scenario gets every task parameter's default and the limiter on."""
    s = scenario_from_dict(BASE)
    assert set(s.task.params) == set(TASK_PARAMETERS["push-wall"])
    assert s.limiter.enabled and s.limiter.limit_fraction == 0.85
    assert (s.rates.physics_hz, s.rates.arm_hz, s.rates.base_hz) == (1000, 1000, 200)


def test_limiter_on_off_shorthand(tmp_path: Path) -> None:
    """`limiter: off` in YAML (a boolean in YAML 1.1) switches the limiter off."""
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(BASE) + "limiter: off\n")
    assert not load_scenario(path).limiter.enabled


def test_direction_is_normalised() -> None:
    """A push direction is stored as a unit vector."""
    s = scenario_from_dict(_with(task={"kind": "push-wall", "direction": [2, 0, 0]}))
    assert s.task.params["direction"] == (1.0, 0.0, 0.0)


@pytest.mark.parametrize(
    ("raw", "field"),
    [
        (_with(colour="red"), "colour"),
        (_with(robot="no-such-robot"), "robot"),
        (_with(robot={"description": "x.urdf"}), "robot.config"),
        (_with(task={"kind": "dance"}), "task.kind"),
        (_with(task={"kind": "push-wall", "wall_distanse": 0.1}), "task.wall_distanse"),
        (_with(task={"kind": "push-wall", "wall_distance": -0.1}), "task.wall_distance"),
        (_with(task={"kind": "push-wall", "direction": [0, 0, 0]}), "task.direction"),
        (_with(task={"kind": "lift-payload", "payload_mass": "heavy"}), "task.payload_mass"),
        (_with(friction=0), "friction"),
        (_with(duration=float("nan")), "duration"),
        (_with(settle_time=5.0, duration=1.0), "settle_time"),
        (_with(seed=-1), "seed"),
        (_with(limiter={"limit_fraction": 1.5}), "limiter.limit_fraction"),
        (_with(limiter={"projection": "nearest"}), "limiter.projection"),
        (_with(limiter={"enabled": "yes please"}), "limiter.enabled"),
        (_with(rates={"physics_hz": 500}), "rates.physics_hz"),
        (_with(rates={"arm_khz": 1}), "rates.arm_khz"),
        (_with(impedance={"stiffness": [1, 2]}), "impedance.stiffness"),
        (_with(start_pose={"pose": 3}), "start_pose.pose"),
        (_with(faults=[{"kind": "sensor_dropout"}]), "faults[0].kind"),
    ],
)
def test_errors_name_the_field(raw: dict[str, Any], field: str) -> None:
    """A wrong key or value raises ConfigError naming the field."""
    with pytest.raises(ConfigError) as info:
        scenario_from_dict(raw)
    assert info.value.field == field


def test_missing_required_key() -> None:
    """A scenario without a task names `task` as missing."""
    raw = dict(BASE)
    del raw["task"]
    with pytest.raises(ConfigError) as info:
        scenario_from_dict(raw)
    assert info.value.field == "task"


def test_relative_robot_paths(tmp_path: Path) -> None:
    """Robot files are looked up relative to the scenario file."""
    (tmp_path / "r.xml").write_text("<mujoco/>")
    (tmp_path / "r.yaml").write_text("{}")
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(_with(robot={"description": "r.xml", "config": "r.yaml"})))
    s = load_scenario(path)
    assert s.robot.description == tmp_path / "r.xml"
    assert s.robot.label == "r"


def test_unreadable_file(tmp_path: Path) -> None:
    """A missing file is a ConfigError naming the scenario."""
    with pytest.raises(ConfigError) as info:
        load_scenario(tmp_path / "missing.yaml")
    assert info.value.field == "scenario"


def test_stance_and_limiter_params_are_read() -> None:
    """Top-level friction keys and limiter.friction_sides make the stance; the rest the limiter."""
    s = scenario_from_dict(
        _with(
            friction=0.5,
            min_normal_force=10.0,
            limiter={"enabled": False, "limit_fraction": 0.7, "friction_sides": 6},
        )
    )
    assert s.stance == StanceParams(friction=0.5, min_normal_force=10.0, friction_sides=6)
    assert s.limiter == LimiterParams(enabled=False, limit_fraction=0.7)
    assert (s.friction, s.min_normal_force) == (0.5, 10.0)
    assert s.with_limiter(True).limiter.enabled and s.with_limiter(True).stance == s.stance


@pytest.mark.parametrize(
    ("raw", "field"),
    [
        (_with(limiter={"friction_sides": 2}), "limiter.friction_sides"),
        (_with(limiter={"kind": "ellipsoid"}), "limiter.kind"),
        (_with(min_normal_force=-1.0), "min_normal_force"),
        (_with(min_force_model="loose"), "min_force_model"),
        (_with(foot_tolerance=-0.1), "foot_tolerance"),
        (_with(ground_tolerance=0), "ground_tolerance"),
        (_with(limiter={"min_force_model": "reserved"}), "limiter.min_force_model"),
        (_with(limiter="maybe"), "limiter"),
        (_with(limiter={"contact_levels": {"arm_wr0": -1.0}}), "limiter.contact_levels.arm_wr0"),
        (_with(limiter={"contact_levels": [1.0]}), "limiter.contact_levels"),
    ],
)
def test_params_errors_name_the_yaml_field(raw: dict[str, Any], field: str) -> None:
    """Errors from the params types name the key as the scenario file spells it."""
    with pytest.raises(ConfigError) as info:
        scenario_from_dict(raw)
    assert info.value.field == field


def test_limiter_contact_levels_are_read_by_joint_name() -> None:
    """limiter.contact_levels becomes LimiterParams.thresholds, a ContactLevels by joint name."""
    s = scenario_from_dict(_with(limiter={"contact_levels": {"arm_wr0": 1.5}}))
    assert isinstance(s.limiter.thresholds, ContactLevels)
    assert dict(s.limiter.thresholds.contact_on) == {"arm_wr0": 1.5}
    assert scenario_from_dict(BASE).limiter.thresholds is None


# every StanceParams field: a scenario that sets it, and the value StanceParams keeps
STANCE_CASES: dict[str, tuple[dict[str, Any], Any]] = {
    "friction": ({"friction": 0.5}, 0.5),
    "min_normal_force": ({"min_normal_force": 10}, 10.0),
    "friction_sides": ({"limiter": {"friction_sides": 6}}, 6),
    "min_force_model": ({"min_force_model": "reserved"}, "reserved"),
    "foot_tolerance": ({"foot_tolerance": 0.002}, 0.002),
    "ground_tolerance": ({"ground_tolerance": 0.05}, 0.05),
    "max_base_displacement": ({"max_base_displacement": [0.02, 0.1]}, (0.02, 0.1)),
    "leg_joint_stiffness": ({"leg_joint_stiffness": 500}, 500.0),
    "leg_stiffness": ({"leg_stiffness": [1e4, 1e4, 2e4]}, (1e4, 1e4, 2e4)),
    "load_sharing": ({"load_sharing": "best"}, "best"),
    "ground": (
        {"ground": [{"height": 0.15}, {"height": 0.15}, {}, {"in_contact": False}]},
        (
            FootGround(height=0.15),
            FootGround(height=0.15),
            FootGround(),
            FootGround(in_contact=False),
        ),
    ),
}
PENDING: set[str] = set()
"""StanceParams fields whose scenario key comes with their own change."""


def test_every_stance_field_has_a_case() -> None:
    """The cases cover every StanceParams field: a new field needs its key (or is pending)."""
    fields = {f.name for f in dataclasses.fields(StanceParams)}
    assert fields - PENDING <= set(STANCE_CASES)


@pytest.mark.parametrize("field", sorted(STANCE_CASES))
def test_every_stance_field_is_a_key(field: str) -> None:
    """Each stance key reaches its StanceParams field; the others keep their defaults."""
    keys, value = STANCE_CASES[field]
    default = scenario_from_dict(BASE).stance
    assert scenario_from_dict(_with(**keys)).stance == dataclasses.replace(
        default, **{field: value}
    )


def test_robots_entry_applies_on_its_robot_only() -> None:
    """A `robots` entry sets that robot's start pose and task parameters; others keep the file's."""
    raw = _with(
        start_pose="reach",
        task={"kind": "push-wall", "ramp_time": 1.5, "push_force": 100.0},
        robots={"g1": {"start_pose": "push", "task": {"ramp_time": 3.0}}},
    )
    spot = scenario_from_dict(raw)
    assert spot.start_pose.pose == "reach" and spot.task.params["ramp_time"] == 1.5
    g1 = spot.on_robot("g1")
    assert g1.robot.name == "g1" and g1.start_pose.pose == "push"
    assert g1.task.kind == "push-wall"
    assert (g1.task.params["ramp_time"], g1.task.params["push_force"]) == (3.0, 100.0)
    back = g1.on_robot("spot-arm")  # the file's own pose and task again
    assert (back.start_pose, back.task) == (spot.start_pose, spot.task)
    named = scenario_from_dict({**raw, "robot": "g1"})  # the file's robot is g1: applied on read
    assert (named.start_pose, named.task) == (g1.start_pose, g1.task)
    plain = scenario_from_dict(BASE).on_robot("g1")  # no `robots`: only the robot changes
    assert plain.robot.name == "g1" and plain.task == scenario_from_dict(BASE).task


@pytest.mark.parametrize(
    ("robots", "field"),
    [
        ({"no-such-robot": {}}, "robots"),
        ({"g1": {"gait": []}}, "robots.g1.gait"),
        ({"g1": {"task": {"kind": "pull-handle"}}}, "robots.g1.task.kind"),
        ({"g1": {"task": {"ramp_time": -1.0}}}, "robots.g1.task.ramp_time"),
        ({"g1": {"task": {"pull_force": 1.0}}}, "robots.g1.task.pull_force"),
        ({"g1": {"start_pose": {"pose": 3}}}, "robots.g1.start_pose.pose"),
        ({"g1": "push"}, "robots.g1"),
    ],
)
def test_robots_errors_name_the_field(robots: dict[str, Any], field: str) -> None:
    """A wrong `robots` entry names its field, under robots.NAME."""
    with pytest.raises(ConfigError) as info:
        scenario_from_dict(_with(robots=robots))
    assert info.value.field == field


def test_shipped_push_wall_has_the_g1_push_pose() -> None:
    """push-wall runs on g1 from its elbow-bent `push` pose, a pose the robot config has."""
    from steadyarm.robot import load_robot

    s = load_scenario(Path(shipped_scenarios()[0]).with_name("push-wall.yaml")).on_robot("g1")
    assert s.start_pose.pose == "push" and s.start_pose.pose in load_robot("g1").pose_names
