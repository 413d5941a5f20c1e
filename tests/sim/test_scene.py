"""MuJoCo scenes of the built-in robots: compile, state maps, masses, standing, statics."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from steadyarm.robot import Robot, RobotConfig, load_robot
from steadyarm.robot.builtin import builtin_paths
from steadyarm.sim import (
    Scene,
    SceneOptions,
    build_scene,
    mj_to_pin_q,
    mj_to_pin_v,
    pin_to_mj_q,
    pin_to_mj_v,
    settle,
)
from steadyarm.sim.force_ramp import ForceRamp, apply_ee_force, run_force_ramp
from steadyarm.sim.physics import PhysicsStep
from steadyarm.sim.scene import ARM_ARMATURE, SOLE_SOLREF, SOLE_THICKNESS
from steadyarm.sim.stance import StanceController
from tests.fixtures import BOX_CONFIG, box_robot_urdf

ROBOTS = ("spot-arm", "b1-z1", "anymal-kinova", "g1")


@pytest.fixture(scope="module", params=ROBOTS)
def scene(request: pytest.FixtureRequest) -> Scene:
    return build_scene(load_robot(request.param))


def _random_state(robot: Robot, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q = robot.pose()
    q[:3] += rng.normal(scale=0.1, size=3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    q[7:] += rng.normal(scale=0.2, size=robot.model.nq - 7)
    v = rng.normal(size=robot.model.nv)
    return q, v


def test_scene_compiles_with_motors_feet_and_floor(scene: Scene) -> None:
    """Each built-in robot compiles at 1 kHz with one motor per joint, sphere or sole feet."""
    m = scene.model
    assert m.opt.timestep == pytest.approx(0.001)
    assert m.nu == scene.robot.model.nv - 6
    for foot, g in zip(scene.robot.feet, scene.foot_geom_ids, strict=True):
        if foot.sole is None:
            assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE
        else:  # a box of the sole's length and width
            assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
            assert np.allclose(2 * m.geom_size[g, :2], foot.sole)
    assert np.allclose(m.geom_friction[scene.foot_geom_ids, 0], scene.options.friction)
    assert any(m.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE for g in range(m.ngeom))


def test_joint_maps_round_trip(scene: Scene) -> None:
    """Pinocchio -> MuJoCo -> Pinocchio returns q and v (quaternion, base velocity converted)."""
    q, v = _random_state(scene.robot, 0)
    qpos = pin_to_mj_q(scene, q)
    qvel = pin_to_mj_v(scene, q, v)
    assert np.allclose(mj_to_pin_q(scene, qpos), q, atol=1e-12)
    assert np.allclose(mj_to_pin_v(scene, qpos, qvel), v, atol=1e-12)
    a = scene.joints.free_qpos_adr
    assert np.allclose(qpos[a + 3 : a + 7], [q[6], q[3], q[4], q[5]])


def test_mass_matches_pinocchio(scene: Scene) -> None:
    """The MuJoCo model weighs what the Pinocchio model weighs, within 1%."""
    assert float(np.sum(scene.model.body_mass)) == pytest.approx(scene.robot.mass, rel=0.01)


def test_feet_and_end_effector_match_pinocchio(scene: Scene) -> None:
    """Foot contact points and the end-effector point agree with robot.evaluate."""
    q, _ = _random_state(scene.robot, 1)
    d = scene.data
    d.qpos[:] = pin_to_mj_q(scene, q)
    mujoco.mj_kinematics(scene.model, d)
    state = scene.robot.evaluate(q)
    assert state.foot_rotations is not None
    for i, foot in enumerate(scene.robot.feet):
        if foot.sole is None:
            assert np.allclose(scene.foot_points_world()[i], state.foot_points[i], atol=1e-9)
        else:  # the box sits on the sole, in the foot frame's axes
            centre = state.foot_points[i] + state.foot_rotations[i][:, 2] * SOLE_THICKNESS / 2
            assert np.allclose(scene.foot_centres_world()[i], centre, atol=1e-9)
            R = d.geom_xmat[scene.foot_geom_ids[i]].reshape(3, 3)
            assert np.allclose(R, state.foot_rotations[i], atol=1e-9)
    assert np.allclose(scene.ee_point_world(), state.ee_point, atol=1e-9)


def test_settle_puts_the_lowest_foot_on_the_floor(scene: Scene) -> None:
    """After settle the lowest foot point is at z = 0."""
    settle(scene)
    assert float(np.min(scene.foot_points_world()[:, 2])) == pytest.approx(0.0, abs=1e-12)


def test_gravity_torques_equal_qfrc_bias_at_rest(scene: Scene) -> None:
    """At rest (any base pose) Pinocchio's arm gravity torques equal MuJoCo's qfrc_bias."""
    robot = scene.robot
    q, _ = _random_state(robot, 2)
    d = scene.data
    mujoco.mj_resetData(scene.model, d)
    d.qpos[:] = pin_to_mj_q(scene, q)
    mujoco.mj_forward(scene.model, d)
    arm_dofs = scene.joints.mj_dof_idx[scene.arm_joint_idx]
    assert np.allclose(d.qfrc_bias[arm_dofs], robot.evaluate(q).gravity_torques, atol=1e-8)


def test_bias_forces_match_in_motion(scene: Scene) -> None:
    """With velocities, MuJoCo's joint bias forces equal RNEA at its zero acceleration.

    MuJoCo's qacc = 0 is a Pinocchio base acceleration of (-omega x v_lin, 0) (NOTES.md).
    """
    robot = scene.robot
    q, v = _random_state(robot, 3)
    d = scene.data
    mujoco.mj_resetData(scene.model, d)
    d.qpos[:] = pin_to_mj_q(scene, q)
    d.qvel[:] = pin_to_mj_v(scene, q, v)
    mujoco.mj_forward(scene.model, d)
    a0 = np.zeros(robot.model.nv)
    a0[:3] = -np.cross(v[3:6], v[:3])
    tau = pin.rnea(robot.model, robot.data, q, v, a0)
    jm = scene.joints
    assert np.allclose(d.qfrc_bias[jm.mj_dof_idx], tau[jm.pin_v_idx], atol=1e-7)


def test_stands_for_one_second(scene: Scene) -> None:
    """Under the stance controller the robot stands: height drift < 2 cm, tilt < 1 deg."""
    m, d = scene.model, scene.data
    q = settle(scene)
    ctl = StanceController(scene, q)
    z0 = float(d.xpos[scene.root_body_id, 2])
    axis0 = scene.base_rotation()[:, 2]
    try:
        for _ in range(round(1.0 / m.opt.timestep)):
            ctl.apply()
            mujoco.mj_step(m, d)
    finally:
        ctl.release()
    tilt = math.degrees(math.acos(min(1.0, float(scene.base_rotation()[:, 2] @ axis0))))
    assert abs(float(d.xpos[scene.root_body_id, 2]) - z0) < 0.02
    assert tilt < 1.0
    assert np.all(np.isfinite(d.qpos))


def test_ee_force_is_applied_at_the_ee_point(scene: Scene) -> None:
    """xfrc_applied from apply_ee_force acts like the same force at the EE point (mj_applyFT)."""
    m, d = scene.model, scene.data
    settle(scene)
    f = np.array([30.0, -20.0, 10.0])
    qfrc = np.zeros(m.nv)
    mujoco.mj_applyFT(m, d, f, np.zeros(3), scene.ee_point_world(), scene.ee_body_id, qfrc)
    d.qfrc_applied[:] = qfrc
    mujoco.mj_forward(m, d)
    qacc_ft = d.qacc.copy()
    d.qfrc_applied[:] = 0.0
    apply_ee_force(scene, f)
    mujoco.mj_forward(m, d)
    d.xfrc_applied[:] = 0.0
    assert np.allclose(d.qacc, qacc_ft, atol=1e-6)


def test_force_ramp_tips_spot_near_the_quasi_static_limit() -> None:
    """Pulling Spot's gripper backwards (-x) lifts a hind foot within 20% of the static limit."""
    robot = load_robot("spot-arm")
    scene = build_scene(robot, SceneOptions(actuator_limits=False))
    q = settle(scene, robot.pose("reach"))
    predicted = 163.2  # [N] LP/torque_limit_model at friction 0.6, f_min 0 (physics_vs_model.py)
    res = run_force_ramp(scene, q, ForceRamp(np.array([-1.0, 0, 0]), 2 * predicted, 0.3, 2.0))
    assert res.failed and res.reason == "lift"
    assert 0.8 < res.failure_force / predicted < 1.2
    assert res.ee_deflection < 0.02  # the arm exerted the force and held its pose


def test_the_ramp_s_trace_keeps_the_configuration_its_tilt_was_measured_on() -> None:
    """trace_q: one Pinocchio q per sample, whose base tilt since settling is trace_tilt_deg."""
    robot = load_robot("spot-arm")
    scene = build_scene(robot, SceneOptions(actuator_limits=False))
    q = settle(scene, robot.pose("reach"))
    ramp = ForceRamp(np.array([0.0, 1.0, 0.0]), 120.0, 0.2, 0.6)
    res = run_force_ramp(scene, q, ramp, stop_on_failure=False)
    assert res.trace_q.shape == (len(res.trace_time), robot.model.nq)
    assert not res.trace_q.flags.writeable

    def z_axis(qi: np.ndarray) -> np.ndarray:
        x, y, z, w = qi[3:7]  # Pinocchio's (x, y, z, w)
        return np.array([2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)])

    after = np.flatnonzero(res.trace_time >= ramp.settle_time - 1e-9)
    z0 = z_axis(res.trace_q[after[0]])
    tilt = [np.degrees(np.arccos(np.clip(z_axis(res.trace_q[i]) @ z0, -1, 1))) for i in after]
    # MuJoCo's step leaves xmat (the tilt's) one physics step behind qpos: 1 ms of motion
    assert np.allclose(tilt, res.trace_tilt_deg[after], atol=0.01)
    assert max(tilt) > 0.5  # the push tilted the base: the check compared moving states


def test_locked_joints_are_fixed_at_their_value() -> None:
    """A locked leg joint and gripper are removed from MuJoCo too, the links fixed in place."""
    config = RobotConfig.from_yaml(builtin_paths("spot-arm")[1])
    config = dataclasses.replace(config, locked_joints={"fl_hx": 0.1, "arm_f1x": -0.5})
    robot = load_robot("spot-arm", config)
    scene = build_scene(robot)
    assert scene.model.nq == robot.model.nq
    q, _ = _random_state(robot, 4)
    scene.data.qpos[:] = pin_to_mj_q(scene, q)
    mujoco.mj_kinematics(scene.model, scene.data)
    state = robot.evaluate(q)
    assert np.allclose(scene.foot_points_world(), state.foot_points, atol=1e-9)
    assert float(np.sum(scene.model.body_mass)) == pytest.approx(robot.mass, rel=1e-9)


def _weight_on_feet(scene: Scene, seconds: float = 0.5) -> tuple[float, float]:
    """Settle, stand (arm held) ``seconds`` [s]; mean summed foot normal force [N] and m g [N]."""
    m = scene.model
    q = settle(scene)
    loads = []
    with PhysicsStep(scene, q, hold_arm=True) as physics:
        n = round(seconds / m.opt.timestep)
        for k in range(n):
            physics.step()
            if k >= n - 100:
                loads.append(float(physics.foot_forces()[0].sum()))
    return float(np.mean(loads)), float(np.sum(m.body_mass)) * -float(m.opt.gravity[2])


def test_configured_feet_carry_the_weight(scene: Scene) -> None:
    """Standing, the configured feet's contacts carry the robot's weight to 1 %."""
    carried, weight = _weight_on_feet(scene)
    assert carried == pytest.approx(weight, rel=0.01)


def test_only_the_configured_feet_can_touch_the_floor(scene: Scene) -> None:
    """By the collision masks, the floor meets the foot geoms and no other geom of the robot."""
    m = scene.model
    floor = [g for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE]
    robot_geoms = np.flatnonzero(m.body_rootid[m.geom_bodyid] == scene.root_body_id)
    feet = set(scene.foot_geom_ids.tolist())
    assert floor and feet < set(robot_geoms.tolist())
    for f in floor:
        for g in robot_geoms:
            meets = bool(m.geom_contype[g] & m.geom_conaffinity[f]) or bool(
                m.geom_contype[f] & m.geom_conaffinity[g]
            )
            assert meets == (g in feet), m.geom(g).name


def test_soles_are_stiff_and_point_feet_keep_their_contacts() -> None:
    """g1's sole boxes get the stiff solref; Spot's foot spheres keep their description's.

    The time constant is >= 2 physics steps; standing, g1's soles sink < 0.1 mm (MuJoCo's
    default 0.02 s: 0.56 mm).
    """
    g1 = build_scene(load_robot("g1"))
    m = g1.model
    assert SOLE_SOLREF[0] >= 2 * m.opt.timestep
    assert np.allclose(m.geom_solref[g1.foot_geom_ids], SOLE_SOLREF)
    q = settle(g1)
    with PhysicsStep(g1, q, hold_arm=True) as physics:
        for _ in range(500):
            physics.step()
    d = g1.data
    feet = set(g1.foot_geom_ids.tolist())
    depths = [-d.contact[i].dist for i in range(d.ncon) if {*d.contact[i].geom} & feet]
    assert depths and max(depths) < 1e-4
    spot = build_scene(load_robot("spot-arm"))
    described = mujoco.MjModel.from_xml_path(str(builtin_paths("spot-arm")[0]))
    for g in spot.foot_geom_ids:  # the Menagerie feet's own (0.004 s)
        own = described.geom(spot.model.geom(g).name).solref
        assert np.allclose(spot.model.geom_solref[g], own)


SOLE = (
    '<collision><origin xyz="0.03 0 0.019"/>'  # lowest point level with the 1 mm foot sphere's
    '<geometry><sphere radius="0.02"/></geometry></collision>'
)


def test_a_sole_sphere_beside_a_foot_point_carries_nothing(tmp_path: Path) -> None:
    """Sole spheres touching the floor beside the configured point feet carry nothing.

    Like a humanoid's sole spheres beside the configured sole points: kept off the floor, so
    the configured points carry the whole weight.
    """
    text = box_robot_urdf(0.2, 0.15, 0.5)
    for name in ("fl", "fr", "hl", "hr"):
        head = f'<link name="foot_{name}">'
        start = text.index(head)
        end = text.index("</link>", start)
        text = text[:end] + SOLE + text[end:]
    path = tmp_path / "soles.urdf"
    path.write_text(text)
    robot = load_robot(path, RobotConfig.from_dict(BOX_CONFIG))
    scene = build_scene(robot, SceneOptions(arm_armature=ARM_ARMATURE), description=path)
    spheres = [
        g
        for g in range(scene.model.ngeom)
        if scene.model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE and g not in scene.foot_geom_ids
    ]
    assert len(spheres) == 4  # the soles are in the scene
    carried, weight = _weight_on_feet(scene)
    assert carried == pytest.approx(weight, rel=0.01)
