"""The one physics step: stance held, arm driven, and what it measures of the base."""

from __future__ import annotations

import numpy as np
import pytest

from steadyarm.robot import load_robot
from steadyarm.sim import Scene, SceneOptions, build_scene, settle
from steadyarm.sim.physics import PhysicsStep
from steadyarm.sim.stance import StanceGains


@pytest.fixture(scope="module")
def scene() -> Scene:
    return build_scene(load_robot("spot-arm"), SceneOptions(arm_armature=0.02))


def test_standing_still_measures_nothing(scene: Scene) -> None:
    """Settled, then half a second of standing with the arm held: no tilt, gap or slip."""
    q = settle(scene)
    with PhysicsStep(scene, q, hold_arm=True) as physics:
        for _ in range(500):  # the soft contacts settle (a few mm of creep)
            physics.step()
        physics.mark_reference()
        for _ in range(500):
            physics.step()
        assert not physics.unstable
        assert physics.tilt_deg() < 0.1
        assert np.all(physics.foot_gap() < 1e-3)
        assert np.all(physics.foot_slip() < 1e-3)


def test_foot_forces_carry_the_weight(scene: Scene) -> None:
    """At rest the feet's normal forces add up to the weight, each inside its friction cone."""
    q = settle(scene)
    total = []
    with PhysicsStep(scene, q, hold_arm=True) as physics:
        for k in range(1000):
            physics.step()
            if k >= 500:
                total.append(physics.foot_forces()[0].sum())
        normal, tangential = physics.foot_forces()
    weight = scene.robot.mass * 9.81
    assert np.mean(total) == pytest.approx(weight, rel=0.02)
    assert np.all(tangential < scene.options.friction * normal)


def test_arm_gets_the_given_torques(scene: Scene) -> None:
    """Arm not held: the arm's actuators get exactly the torques given to the step."""
    q = settle(scene)
    tau_arm = np.linspace(-2.0, 3.0, scene.robot.n_arm)
    with PhysicsStep(scene, q) as physics:
        tau = physics.step(tau_arm)
    assert np.array_equal(tau[scene.arm_joint_idx], tau_arm)
    assert np.array_equal(scene.data.ctrl[scene.arm_joint_idx], tau_arm)


def test_damping_on_held_joints_only_and_restored(scene: Scene) -> None:
    """Legs and gripper get the stance's damping while the step lives; the arm keeps its own."""
    dofs = scene.joints.mj_dof_idx
    before = scene.model.dof_damping[dofs].copy()
    gains = StanceGains()
    settle(scene)
    with PhysicsStep(scene) as physics:
        added = scene.model.dof_damping[dofs] - before
        assert np.allclose(added[scene.leg_joint_idx], gains.leg_kv)
        assert np.allclose(added[scene.other_joint_idx], gains.arm_kv)
        assert np.allclose(added[scene.arm_joint_idx], 0.0)
        physics.step()
    assert np.array_equal(scene.model.dof_damping[dofs], before)


def test_mark_reference_zeroes_tilt_and_slip(scene: Scene) -> None:
    """After mark_reference the tilt and the slip count from the current state."""
    q = settle(scene)
    with PhysicsStep(scene, q) as physics:
        for _ in range(50):
            physics.step(np.zeros(scene.robot.n_arm))
        physics.mark_reference()
        assert physics.tilt_cos() == pytest.approx(1.0, abs=1e-12)
        assert np.all(physics.foot_slip() == 0.0)
