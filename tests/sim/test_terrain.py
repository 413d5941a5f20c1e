"""Terrain of a scenario: one ground for the model and MuJoCo, the pose on a slope or a step."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from steadyarm.errors import ConfigError
from steadyarm.params import FootGround
from steadyarm.robot import load_robot
from steadyarm.sim.runner import Runner
from steadyarm.sim.scenario import load_scenario, terrain_scenario_dir
from steadyarm.sim.terrain import (
    STEP_PREFIX,
    Terrain,
    place_on_slope,
    plane_distance,
    slope_rotation,
    stand_on_terrain,
    terrain_of,
)

SLOPE_UP = FootGround.from_mapping({"slope_deg": 15, "azimuth_deg": 180})


def test_slope_rotation_takes_z_to_the_normal() -> None:
    """The rotation is proper and maps world z onto the normal; flat ground is the identity."""
    n = np.array(SLOPE_UP.normal)
    R = slope_rotation(n)
    assert np.allclose(R @ [0, 0, 1], n)
    assert np.isclose(np.linalg.det(R), 1.0)
    assert np.allclose(slope_rotation((0, 0, 1)), np.eye(3))


@pytest.mark.parametrize("azimuth", [180.0, 90.0])
def test_spot_on_the_slope_has_every_foot_on_the_plane(azimuth: float) -> None:
    """Tilted with the ground: every foot within 1 mm of the plane, the base tilted 15 deg."""
    robot = load_robot("spot-arm")
    ground = FootGround.from_mapping({"slope_deg": 15, "azimuth_deg": azimuth})
    q = stand_on_terrain(robot, robot.pose(), terrain_of(ground, 4))
    n = np.array(ground.normal)
    assert np.all(np.abs(plane_distance(robot, q, n)) < 1e-3)
    R = pin.XYZQUATToSE3(q[:7]).rotation
    assert np.degrees(np.arccos(R[:, 2] @ [0, 0, 1])) == pytest.approx(15.0, abs=1e-6)
    assert np.allclose(q[7:], robot.pose()[7:])  # joints as on flat ground


def test_g1_stands_upright_with_its_soles_on_the_slope() -> None:
    """Soles turned onto the slope by the legs (all 8 corners within 1 mm), the base upright."""
    robot = load_robot("g1")
    q = stand_on_terrain(robot, robot.pose(), terrain_of(SLOPE_UP, 2))
    n = np.array(SLOPE_UP.normal)
    assert np.all(np.abs(robot.contact_points(q) @ n) < 1e-3)
    assert np.allclose(q[3:7], robot.pose()[3:7])


def test_g1_across_the_slope_is_out_of_its_ankle_roll_range() -> None:
    """15 deg across needs the ankle roll beyond its 0.2618 rad stop: refused, naming it."""
    robot = load_robot("g1")
    across = FootGround.from_mapping({"slope_deg": 15, "azimuth_deg": 90})
    with pytest.raises(ConfigError, match="ankle_roll"):
        stand_on_terrain(robot, robot.pose(), terrain_of(across, 2))


def test_place_on_flat_ground_changes_nothing_but_height() -> None:
    """A flat normal: the pose with its lowest contact at z = 0."""
    robot = load_robot("spot-arm")
    q = place_on_slope(robot, robot.pose(), (0.0, 0.0, 1.0))
    assert np.allclose(q, robot.put_on_ground(robot.pose()), atol=1e-12)


def test_terrain_of_steps_and_refusals() -> None:
    """Per-foot heights give steps; mixed normals, steps on a slope, a wrong count are refused."""
    t = terrain_of([FootGround(height=0.15), FootGround(height=0.0)], 2)
    assert t.has_steps and not t.tilted and t.step_heights == (0.15, 0.0)
    assert terrain_of(None, 4) == Terrain() and Terrain().flat
    assert terrain_of(SLOPE_UP, 4).tilted
    with pytest.raises(ConfigError):
        terrain_of([FootGround(), SLOPE_UP], 2)
    with pytest.raises(ConfigError):
        terrain_of([dataclasses.replace(SLOPE_UP, height=0.1), SLOPE_UP], 2)
    with pytest.raises(ConfigError):
        terrain_of([FootGround()] * 3, 4)


def test_slope_scenario_tilts_the_floor_and_stands_on_it() -> None:
    """The scenario's ground reaches MuJoCo (a tilted floor) and the model; 0.3 s of physics.

    The feet stay on the tilted floor (gap along its normal within 5 mm), the base holds.
    """
    sc = load_scenario(terrain_scenario_dir() / "slope.yaml")
    sc = dataclasses.replace(sc, duration=0.3, settle_time=0.2)
    runner = Runner(sc)
    assert runner.controller.stance.ground == sc.stance.ground  # the model's ground
    m = runner.scene.model
    floor = next(i for i in range(m.ngeom) if m.geom_type[i] == mujoco.mjtGeom.mjGEOM_PLANE)
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, m.geom_quat[floor])
    assert np.allclose(R.reshape(3, 3)[:, 2], sc.stance.ground.normal)  # type: ignore[union-attr]
    result = runner.run()
    gap = result.trace.foot_gap
    assert np.all(np.abs(gap[0]) < 1e-3)  # placed on the tilted floor
    d = runner.scene.data
    dist = {int(d.contact[i].geom2): float(d.contact[i].dist) for i in range(d.ncon)}
    dist |= {int(d.contact[i].geom1): float(d.contact[i].dist) for i in range(d.ncon)}
    feet = [int(g) for g in runner.scene.foot_geom_ids]
    # the lift is measured along the tilted floor's normal: MuJoCo's own contact distance
    assert np.allclose(gap[-1], [dist[g] for g in feet], atol=1e-4)
    assert result.metrics.max_tilt_deg < 2.0
    assert not any(n.startswith(STEP_PREFIX) for n in [m.geom(i).name for i in range(m.ngeom)])


def test_stairs_scenario_puts_a_step_under_the_front_feet() -> None:
    """Front feet on a 15 cm box, hind feet on the floor, 0.3 s of physics.

    Every foot on its own ground (gap within 2 cm, the soft floor's sink), the model told the
    same heights.
    """
    sc = load_scenario(terrain_scenario_dir() / "stairs-push.yaml")
    sc = dataclasses.replace(sc, duration=0.3, settle_time=0.2)
    runner = Runner(sc)
    heights = [g.height for g in runner.controller.stance.ground]  # type: ignore[union-attr]
    assert heights == [0.15, 0.15, 0.0, 0.0]
    m = runner.scene.model
    (box,) = [i for i in range(m.ngeom) if m.geom(i).name.startswith(STEP_PREFIX)]
    assert m.geom_pos[box][2] + m.geom_size[box][2] == pytest.approx(0.15)
    points = runner.robot.contact_points(runner.q_start)
    assert np.allclose(points[:, 2], heights, atol=1e-4)
    result = runner.run()
    assert np.all(np.abs(result.trace.foot_gap) < 0.02)
    assert result.metrics.max_tilt_deg < 2.0
    assert result.trace.foot_normal[-1].min() > 50.0  # every foot carries weight


def test_shipped_terrain_scenarios_load_and_pair_in_the_demo() -> None:
    """Every terrain scenario loads with a ground or a gait; the demo runs it on and off."""
    from steadyarm.commands.simulation import terrain_demo_scenarios
    from steadyarm.sim.scenario import shipped_terrain_scenarios

    paths = shipped_terrain_scenarios()
    names = {p.stem for p in paths}
    assert {"slope", "slope-across", "stairs-push", "stairs-pull", "step-while-pushing"} <= names
    assert {"slope-g1", "stairs-push-g1", "stairs-pull-g1", "step-while-pushing-g1"} <= names
    for p in paths:
        s = load_scenario(p)
        assert s.stance.ground is not None or s.gait
    demo = terrain_demo_scenarios(("spot-arm", "g1"))
    assert len(demo) == 2 * len(paths)
    assert [s.limiter.enabled for s in demo[:2]] == [True, False]
    assert not terrain_demo_scenarios(("b1-z1",))


def test_slope_pose_key() -> None:
    """``slope_pose`` reaches the scenario; an unknown value is refused naming the key."""
    from steadyarm.sim.scenario import scenario_from_dict

    raw = {"name": "x", "robot": "spot-arm", "task": {"kind": "push-wall"}}
    assert scenario_from_dict({**raw, "slope_pose": "upright"}).slope_pose == "upright"
    assert scenario_from_dict(raw).slope_pose is None
    with pytest.raises(ConfigError, match="slope_pose"):
        scenario_from_dict({**raw, "slope_pose": "sideways"})
    with pytest.raises(ConfigError, match="slope_pose"):
        Terrain(slope_pose="sideways")


def test_upright_spot_across_the_slope_keeps_its_base_level() -> None:
    """Upright: base orientation kept, the uphill feet raised onto the plane (within 1 mm)."""
    robot = load_robot("spot-arm")
    across = FootGround.from_mapping({"slope_deg": 15, "azimuth_deg": 90})
    q = stand_on_terrain(robot, robot.pose(), terrain_of(across, 4, "upright"))
    assert np.allclose(q[3:7], robot.pose()[3:7])
    assert np.all(np.abs(plane_distance(robot, q, np.array(across.normal))) < 1e-3)
