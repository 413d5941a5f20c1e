"""Gait: the schedule, the swing foot's IK trajectory, and a short physics run of one step."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from steadyarm.errors import ConfigError
from steadyarm.robot import load_robot
from steadyarm.sim.gait import (
    TOUCHDOWN_CLEARANCE,
    UNLOAD_SHARE,
    GaitPlayer,
    GaitStep,
    parse_gait,
    swing_offset,
)
from steadyarm.sim.leg_ik import leg_velocity_indices
from steadyarm.sim.runner import Runner
from steadyarm.sim.scenario import load_scenario, terrain_scenario_dir


def test_parse_gait_checks_steps() -> None:
    """Defaults filled in; an overlap or a bad value is a ConfigError naming the step."""
    (step,) = parse_gait([{"foot": 2, "start": 0.5, "duration": 0.6}])
    assert step == GaitStep(foot=2, start=0.5, duration=0.6, lift=0.05, move=(0.1, 0.0, 0.0))
    with pytest.raises(ConfigError, match=r"gait\[1\]\.start"):
        parse_gait(
            [{"foot": 2, "start": 0, "duration": 1}, {"foot": 3, "start": 0.5, "duration": 1}]
        )
    with pytest.raises(ConfigError, match=r"gait\[0\]\.duration"):
        parse_gait([{"foot": 2, "start": 0, "duration": 0}])
    with pytest.raises(ConfigError, match=r"gait\[0\]"):
        parse_gait([{"foot": 2, "start": 0, "duration": 1, "height": 0.1}])


def test_swing_offset_lifts_and_lands() -> None:
    """Apex ``lift`` at mid-swing, the full move at the end, at rest at both ends."""
    step = GaitStep(foot=0, start=0.0, duration=1.0, lift=0.05, move=(-0.1, 0.0, 0.0))
    assert np.allclose(swing_offset(step, 0.0), 0.0)
    assert np.allclose(swing_offset(step, 0.5), [-0.05, 0.0, 0.05])
    assert np.allclose(swing_offset(step, 1.0), [-0.1, 0.0, 0.0])
    eps = 1e-4
    assert abs(swing_offset(step, eps)[0]) < 1e-6  # smoothstep: no horizontal speed at lift-off


def test_gait_player_moves_the_swing_foot_only() -> None:
    """The swing foot follows its path (5 cm apex, 10 cm back), the other feet stay."""
    robot = load_robot("spot-arm")
    q0 = robot.put_on_ground(robot.pose())
    step = GaitStep(foot=2, start=1.0, duration=1.0, lift=0.05, move=(-0.1, 0.0, 0.0))
    gait = GaitPlayer(robot, q0, [step])
    assert gait.in_contact(0.5).all() and not gait.in_contact(1.5)[2]
    assert gait.in_contact(1.5).sum() == 3 and gait.in_contact(2.0).all()
    feet0 = robot.contact_points(q0)
    q_mid, ff = gait.targets(1.5)
    assert ff is not None
    mid = robot.contact_points(q_mid)
    assert mid[2, 2] == pytest.approx(0.05, abs=1e-4)
    assert np.allclose(np.delete(mid, 2, axis=0), np.delete(feet0, 2, axis=0), atol=1e-9)
    q_end, _ = gait.targets(2.5)
    assert np.allclose(robot.contact_points(q_end)[2] - feet0[2], [-0.1, 0, 0], atol=1e-4)
    q_unload, _ = gait.targets(1.0 + 0.5 * UNLOAD_SHARE)
    assert np.array_equal(q_unload, q0)  # the foot unloads before it lifts


def test_one_step_in_physics_rebuilds_the_model_and_never_goes_stale() -> None:
    """A hind foot steps 10 cm back in MuJoCo (0.9 s): the model follows every stance.

    Two stance changes, a model built for each stance, no stale tick, and the foot lands where
    it was sent (to 2 cm).
    """
    sc = load_scenario(terrain_scenario_dir() / "step-while-pushing.yaml")
    step = GaitStep(foot=2, start=0.1, duration=0.5, lift=0.05, move=(-0.1, 0.0, 0.0))
    sc = dataclasses.replace(sc, duration=0.9, settle_time=0.2, gait=(step,))
    runner = Runner(sc)
    foot0 = runner.robot.contact_points(runner.q_start)[2]
    result = runner.run()
    assert result.stance_changes == 2
    assert result.contact_set_builds >= 3  # the four-foot stance, three feet, the new four
    assert result.stale_ticks == 0
    assert not result.base_faults
    landed = runner.scene.foot_points_world()[2]
    assert np.allclose(landed[:2] - foot0[:2], [-0.1, 0.0], atol=0.02)
    gap = result.trace.foot_gap
    assert np.isnan(gap[:, 2]).any() and not np.isnan(gap[:, [0, 1, 3]]).any()


def test_parse_gait_reads_a_shift_and_checks_its_time() -> None:
    """`shift` and `shift_time` are read; a shift that leaves no time for the step is refused."""
    (step,) = parse_gait(
        [{"foot": 1, "start": 1.0, "duration": 4.0, "shift": [0, 0.14, 0], "shift_time": 1.2}]
    )
    assert step.shifts and step.shift == (0.0, 0.14, 0.0) and step.shift_time == 1.2
    assert not parse_gait([{"foot": 1, "start": 0, "duration": 1}])[0].shifts
    with pytest.raises(ConfigError, match=r"gait\[0\]\.shift_time"):
        parse_gait([{"foot": 1, "start": 0, "duration": 2, "shift": [0, 0.1, 0], "shift_time": 1}])


def test_shift_moves_the_g1_weight_over_its_stance_sole_first() -> None:
    """A biped's step: the base shifts (feet in place) before the foot lifts, and comes back.

    The centre of gravity ends over the left sole's centre line (y 0.1185 m) before the right
    foot lifts; the right foot is a support while the base shifts and not between; after the
    step the base is between the soles again, half the step forward.
    """
    import pinocchio as pin

    robot = load_robot("g1")
    q0 = robot.put_on_ground(robot.pose("push"))
    step = GaitStep(foot=1, start=1.0, duration=4.0, move=(0.1, 0.0, 0.0), shift=(0.0, 0.1377, 0.0))
    player = GaitPlayer(robot, q0, [step])
    data = robot.model.createData()

    def com_and_feet(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pin.framesForwardKinematics(robot.model, data, q)
        return pin.centerOfMass(robot.model, data, q), robot.foot_points(data)

    _, feet0 = com_and_feet(q0)
    q_lift, _ = player.targets(1.0 + step.shift_time)  # the shift done, the foot about to unload
    assert np.allclose(q_lift[:3], q0[:3] + np.asarray(step.shift))  # the planned base
    com, feet = com_and_feet(q_lift)
    assert np.allclose(feet, feet0, atol=1e-5)  # the shift keeps both feet in place
    assert abs(com[1] - feet0[0, 1]) < 0.005  # over the left sole (it is 0.05 m wide)
    assert player.in_contact(1.0 + 0.5 * step.shift_time).all()  # shifting: both support
    assert not player.in_contact(3.0)[1] and player.in_contact(3.0)[0]  # swing: left only
    assert player.in_contact(5.0 - 0.5 * step.shift_time).all()  # shifting back
    q_end, ff = player.targets(6.0)
    assert ff is not None
    assert np.allclose(q_end[:3], q0[:3] + np.array([0.05, 0.0, 0.0]))  # back by move / 2 - shift
    _, feet_end = com_and_feet(q_end)
    assert np.allclose(feet_end[0], feet0[0], atol=1e-5)
    assert np.allclose(feet_end[1], feet0[1] + [0.1, 0.0, 0.0], atol=1e-5)


def test_a_soft_landing_ends_the_swing_above_the_ground_then_follows_the_measured_leg() -> None:
    """``touchdown_force``: a compliant leg lands, pushed down by the force.

    The swing ends at rest 5 mm above its landing place; in the load phase the landing leg's
    targets are its measured joints and the feed-forward pushes the foot down by the force;
    over the shift back the targets return to the planned ones.
    """
    import pinocchio as pin

    robot = load_robot("g1")
    q0 = robot.put_on_ground(robot.pose("push"))
    kw = {"foot": 1, "start": 1.0, "duration": 4.8, "lift": 0.02, "shift_time": 1.4}
    hard = GaitStep(**kw, shift=(0.0, 0.1377, 0.0))  # type: ignore[arg-type]
    step = dataclasses.replace(hard, touchdown_force=30.0)
    assert step.soft and not hard.soft
    assert parse_gait([{**kw, "touchdown_force": 30}])[0].touchdown_force == 30.0
    with pytest.raises(ConfigError, match=r"gait\[0\]\.touchdown_force"):
        parse_gait([{**kw, "touchdown_force": -1}])
    assert swing_offset(step, 1.0)[2] == pytest.approx(TOUCHDOWN_CLEARANCE)
    eps = 1e-3
    for s in (0.0, 1.0 - eps):  # at rest vertically at lift-off and touchdown (parabola: 0.08)
        dz = swing_offset(step, s + eps)[2] - swing_offset(step, s)[2]
        assert abs(dz) / eps < 1e-3
    player, plain = GaitPlayer(robot, q0, [step]), GaitPlayer(robot, q0, [hard])
    span = step.duration - 2 * step.shift_time
    t_load = step.start + step.shift_time + span * (1 - 0.5 * UNLOAD_SHARE)  # mid load phase
    q_meas = player.targets(t_load)[0].copy()
    right, left = leg_velocity_indices(robot, 1) + 1, leg_velocity_indices(robot, 0) + 1  # q
    q_meas[right] += 0.01  # the leg is not where it was planned
    q, ff = player.targets(t_load, q_meas)
    assert np.allclose(q[right], q_meas[right])  # no stiffness: it follows its measured joints
    assert np.allclose(q[left], player.targets(t_load)[0][left])  # the stance leg as planned
    _, ff_plain = plain.targets(t_load)
    assert ff is not None and ff_plain is not None
    data = robot.model.createData()
    landed = player._plans[0].landed
    pin.computeJointJacobians(robot.model, data, landed)
    pin.updateFramePlacements(robot.model, data)
    Jz = robot.foot_point_jacobians(data, robot.foot_points(data))[1, 2, 6:]
    push = float(np.linalg.lstsq(-Jz[:, None], ff - _blend(player, t_load), rcond=None)[0][0])
    assert push == pytest.approx(30.0, rel=1e-6)  # the full push by mid load phase
    assert robot.contact_points(landed)[4:, 2].max() == pytest.approx(0.0, abs=1e-6)
    t_end = step.end - 1e-6  # the shift back done: the planned targets, the push gone
    q_end, ff_end = player.targets(t_end, q_meas)
    assert np.allclose(q_end, player.targets(t_end)[0], atol=1e-5)
    ff_planned = player.targets(t_end)[1]
    assert ff_end is not None and ff_planned is not None
    assert np.allclose(ff_end, ff_planned, atol=1e-3)


def _blend(player: GaitPlayer, t: float) -> np.ndarray:
    """The planned feed-forward of a step's load phase without the push [N m]."""
    _, ff, _, _ = player._planned(player._plans[0], t)
    return ff


def test_g1_steps_while_pushing_in_physics_with_a_soft_landing() -> None:
    """The shipped g1 scenario's first step in MuJoCo, with its soft landing.

    The right sole lifts, moves 10 cm and lands; the model follows each stance, never stale,
    and the base holds.
    """
    sc = load_scenario(terrain_scenario_dir() / "step-while-pushing-g1.yaml")
    first = sc.gait[0]  # after the push is built (an unloaded sole must keep min_normal_force)
    sc = dataclasses.replace(sc, duration=first.end + 0.4 + sc.settle_time, gait=(first,))
    runner = Runner(sc)
    foot0 = runner.robot.contact_points(runner.q_start)[4:].mean(axis=0)  # the right sole
    result = runner.run()
    assert result.stance_changes == 2
    assert result.contact_set_builds >= 3  # both soles, the left alone, both again
    assert result.stale_ticks == 0
    assert not result.base_faults
    m = result.metrics
    assert not m.failed and m.max_tilt_deg < 5.0
    landed = runner.scene.foot_points_world()[1]
    assert np.allclose(landed[:2] - foot0[:2], [0.1, 0.0], atol=0.01)
    assert result.trace.foot_normal[-1].min() > 50.0  # both soles carry weight again
