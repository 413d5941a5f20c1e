"""``extends:``: a scenario file that names another and gives only what changes."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import yaml

from steadyarm.errors import ConfigError
from steadyarm.sim.scenario import (
    load_scenario,
    scenario_dir,
    scenario_from_dict,
    shipped_fault_scenarios,
)
from steadyarm.sim.scenario_extends import read_scenario_file

ROBOTS = ("spot-arm", "b1-z1", "anymal-kinova", "g1")


def _write(path: Path, raw: object) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(raw))
    return path


def test_a_shipped_name_gives_its_keys_with_these_on_top(tmp_path: Path) -> None:
    """Mappings merge at every depth; lists and scalars replace."""
    path = _write(
        tmp_path / "v.yaml",
        {
            "extends": "push-wall",
            "name": "softer",
            "task": {"push_force": 80.0},  # the task's other keys stay
            "limiter": {"limit_fraction": 0.7},  # so do the limiter's
            "robots": {"g1": {"task": {"ramp_time": 4.0}}},  # and g1's start pose
            "faults": [{"kind": "friction", "true_friction": 0.4}],
        },
    )
    s, base = load_scenario(path), load_scenario(scenario_dir() / "push-wall.yaml")
    assert s.name == "softer" and s.task.params["push_force"] == 80.0
    assert s.task.params["target_depth"] == base.task.params["target_depth"] == 0.25
    assert s.limiter.limit_fraction == 0.7
    assert s.limiter.projection == base.limiter.projection == "task"
    assert s.duration == base.duration and s.stance == base.stance
    assert [f.kind for f in s.faults] == ["friction"]
    g1, base_g1 = s.on_robot("g1"), base.on_robot("g1")
    assert g1.start_pose == base_g1.start_pose and g1.start_pose.pose == "push"
    assert g1.task.params["ramp_time"] == 4.0 and g1.task.params["push_force"] == 80.0
    off = load_scenario(_write(tmp_path / "off.yaml", {"extends": "push-wall", "limiter": "off"}))
    assert not off.limiter.enabled and off.name == "push-wall"


def test_a_chain_of_files_and_relative_robot_files(tmp_path: Path) -> None:
    """A file extends a file extending another; robot files keep meaning their file's folder."""
    robots = tmp_path / "robots"
    robots.mkdir()
    (robots / "r.xml").write_text("<mujoco/>")
    (robots / "r.yaml").write_text("{}")
    base = read_scenario_file(scenario_dir() / "pull-handle.yaml")
    _write(robots / "base.yaml", base | {"robot": {"description": "r.xml", "config": "r.yaml"}})
    _write(tmp_path / "a" / "mid.yaml", {"extends": "../robots/base.yaml", "seed": 3})
    top = _write(tmp_path / "b" / "top.yaml", {"extends": "../a/mid.yaml", "duration": 2.0})
    s = load_scenario(top)
    assert s.robot.description == robots / "r.xml" and s.robot.config == robots / "r.yaml"
    assert (s.seed, s.duration, s.task.kind) == (3, 2.0, "pull-handle")
    # a mapping given in Python extends from base_dir
    raw = {"extends": "robots/base.yaml", "name": "py"}
    assert scenario_from_dict(raw, base_dir=tmp_path).robot.description == robots / "r.xml"


def test_a_cycle_or_a_missing_scenario_is_an_error_naming_extends(tmp_path: Path) -> None:
    _write(tmp_path / "a.yaml", {"extends": "b.yaml", "name": "a"})
    _write(tmp_path / "b.yaml", {"extends": "a.yaml", "name": "b"})
    with pytest.raises(ConfigError, match=r"a\.yaml -> b\.yaml -> a\.yaml") as info:
        load_scenario(tmp_path / "a.yaml")
    assert info.value.field == "extends"
    for value in ("push-wal", "nowhere.yaml", 3):
        with pytest.raises(ConfigError, match="push-wall") as info:
            load_scenario(_write(tmp_path / "c.yaml", {"extends": value}))
        assert info.value.field == "extends"


@pytest.mark.parametrize("path", shipped_fault_scenarios(), ids=lambda p: p.stem)
def test_each_fault_scenario_is_its_scenario_plus_the_fault(path: Path) -> None:
    """On every built-in robot: the extended scenario with another name and the faults."""
    raw = yaml.safe_load(path.read_text())
    base = load_scenario(scenario_dir() / f"{raw['extends']}.yaml")
    s = load_scenario(path)
    assert s.faults and set(raw) == {"extends", "name", "faults"}
    for robot in ROBOTS:
        on, base_on = s.on_robot(robot), base.on_robot(robot)
        assert on == dataclasses.replace(base_on, name=s.name, faults=s.faults, source=s.source)
