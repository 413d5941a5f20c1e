"""The balance stance: it stands, gives way to a push as its gains say, keeps feet in cones."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from steadyarm import load_robot
from steadyarm.errors import ConfigError
from steadyarm.sim import SceneOptions, build_scene, settle
from steadyarm.sim.balance_stance import BalanceGains, BalanceStance, stance_controller
from steadyarm.sim.physics import PhysicsStep
from steadyarm.sim.scenario import scenario_from_dict
from steadyarm.sim.scene import Scene
from tests.fixtures import g1_on_two_points


def test_it_stands_and_gives_way_to_a_push_by_its_stiffness() -> None:
    """1 s standing: the base stays put; a 60 N side push on the body moves it F / (m w^2)."""
    robot = load_robot("spot-arm")
    scene = build_scene(robot, SceneOptions(friction=0.8))
    q0 = settle(scene, robot.pose())
    gains = BalanceGains()
    stance = BalanceStance(scene, q0, gains)
    m, d = scene.model, scene.data
    p0 = d.qpos[:3].copy()
    for k in range(1500):
        stance.apply()
        d.xfrc_applied[scene.root_body_id, :3] = [0.0, 60.0, 0.0] if k >= 500 else 0.0
        mujoco.mj_step(m, d)
        if k == 499:
            assert np.max(np.abs(d.qpos[:3] - p0)) < 1e-3  # standing still
    w = 2 * math.pi * gains.frequency
    expected = 60.0 / (robot.mass * w * w)
    assert d.qpos[1] - p0[1] == pytest.approx(expected, rel=0.25)
    f = stance.last_forces
    assert stance.failures == 0 and np.all(f[:, 2] >= gains.min_force - 1e-6)
    assert np.all(np.linalg.norm(f[:, :2], axis=1) <= gains.friction * f[:, 2] + 1e-6)
    assert f[:, 1].sum() == pytest.approx(-60.0, rel=0.05)  # the feet hold the push


@pytest.mark.parametrize(
    ("raw", "field"),
    [("wobbly", "stance_controller.kind"), ({"kind": "pd", "frequency": 3}, "stance_controller"),
     ({"kind": "balance", "frequency": -1}, "stance_controller.frequency"),
     ({"kind": "balance", "gain": 1}, "stance_controller")],
)  # fmt: skip
def test_bad_stance_controller_names_the_field(raw: object, field: str) -> None:
    with pytest.raises(ConfigError) as info:
        stance_controller(raw)
    assert info.value.field == field


def test_a_scenario_chooses_its_stance_controller() -> None:
    base = {"name": "b", "robot": "spot-arm", "task": {"kind": "fast-swing"}}
    assert scenario_from_dict(base).balance is None
    chosen = scenario_from_dict({**base, "stance_controller": {"kind": "balance", "frequency": 3}})
    assert chosen.balance == BalanceGains(frequency=3.0)


@pytest.fixture(scope="module")
def g1_scene() -> tuple[Scene, np.ndarray]:
    robot = load_robot("g1")
    scene = build_scene(robot, SceneOptions(friction=0.6))
    return scene, settle(scene, robot.pose())


def test_g1_stands_on_its_two_soles(g1_scene: tuple[Scene, np.ndarray]) -> None:
    """2 s on the balance stance: the pelvis stays put, the soles neither slide nor lift."""
    scene, q0 = g1_scene
    settle(scene, q0, on_floor=False)
    gains = BalanceGains()
    with PhysicsStep(scene, q0, hold_arm=True, balance=gains) as physics:
        stance = physics.stance
        assert isinstance(stance, BalanceStance)
        p0 = scene.data.qpos[:3].copy()
        tilt = 0.0
        for _ in range(2000):
            physics.step()
            tilt = max(tilt, physics.tilt_deg())
        assert np.max(np.abs(scene.data.qpos[:3] - p0)) < 2e-3
        assert tilt < 0.5
        assert np.max(physics.foot_slip()) < 1e-3
        assert np.max(physics.foot_gap()) < 1e-3
        assert stance.failures == 0
        f = stance.last_forces
        assert np.all(f[:, 2] >= gains.min_force)
        assert f[:, 2].sum() == pytest.approx(scene.robot.mass * 9.81, rel=0.02)
        # and MuJoCo's soles carry what the QP asked for
        normal, _ = physics.foot_forces()
        np.testing.assert_allclose(normal, f[:, 2], rtol=0.05)


def test_a_sole_keeps_its_least_force_over_its_corners(
    g1_scene: tuple[Scene, np.ndarray],
) -> None:
    """A roll answered by unloading one sole: its corners keep min_force together.

    Each corner carries less than a quarter of it, and each corner force is in its pyramid.
    """
    scene, q0 = g1_scene
    gains = BalanceGains(min_force=120.0)
    stance = BalanceStance(scene, q0, gains)
    try:
        settle(scene, q0, on_floor=False)
        # rolling at 1 rad/s about the base's x: the PD asks for a roll moment
        scene.data.qvel[scene.joints.free_dof_adr + 3] = 1.0
        stance.torques()
    finally:
        stance.release()
    assert stance.failures == 0
    f = stance.last_point_forces
    assert f.shape == (8, 3)
    sums = f[:, 2].reshape(2, 4).sum(axis=1)
    assert np.min(sums) == pytest.approx(120.0, abs=1e-4)  # the bound binds on one sole
    assert np.min(f[:, 2]) < 120.0 / 4 - 5.0  # not a bound on each corner
    np.testing.assert_allclose(stance.last_forces, f.reshape(2, 4, 3).sum(axis=1))
    assert np.all(np.linalg.norm(f[:, :2], axis=1) <= gains.friction * f[:, 2] + 1e-6)


def test_corner_jacobians_match_the_robots_point_jacobians(
    g1_scene: tuple[Scene, np.ndarray],
) -> None:
    """Each sole corner's Jacobian is the robot's foot-point Jacobian taken at that corner."""
    scene, q0 = g1_scene
    stance = BalanceStance(scene, q0)
    stance.release()
    robot = scene.robot
    data = robot.model.createData()
    q = q0.copy()
    q[7:] += 0.05  # not the standing pose: the feet tilted
    pin.computeJointJacobians(robot.model, data, q)
    pin.updateFramePlacements(robot.model, data)
    corners = stance.contact_points(data)
    np.testing.assert_allclose(corners, robot.contact_points(q), atol=1e-12)
    J = stance.contact_point_jacobians(data, corners)
    for k in range(4):
        points = corners[[k, 4 + k]]  # corner k of either sole
        np.testing.assert_allclose(
            J[[k, 4 + k]], robot.foot_point_jacobians(data, points), atol=1e-12
        )


def test_two_point_feet_are_refused() -> None:
    """Two points are a line, not a support polygon: the stance says what it needs."""
    robot = g1_on_two_points()
    scene = build_scene(robot, SceneOptions())
    damping = scene.model.dof_damping.copy()
    with pytest.raises(ConfigError, match="at least 3 point feet or a sole") as info:
        BalanceStance(scene, robot.pose())
    assert info.value.field == "feet" and info.value.value == 2
    np.testing.assert_array_equal(scene.model.dof_damping, damping)  # left as it was
