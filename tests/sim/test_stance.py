"""Stance gains: presets, the scenario key, and one short check of the compliance in physics."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
import pytest

from steadyarm import ConfigError, load_robot, torque_limit_model
from steadyarm.sim import SceneOptions, build_scene, settle
from steadyarm.sim.force_ramp import apply_ee_force
from steadyarm.sim.physics import PhysicsStep
from steadyarm.sim.scenario import scenario_from_dict
from steadyarm.sim.stance import STANCE_GAIN_PRESETS, StanceGains, stance_gains
from steadyarm.spatial import shift_matrix

ROBOT = load_robot("spot-arm")


def _scenario(**extra: Any) -> dict[str, Any]:
    return {"name": "s", "robot": "spot-arm", "task": {"kind": "push-wall"}, **extra}


def test_presets_are_the_stiff_and_the_menagerie_gains() -> None:
    """``stiff`` is today's default (5000 / 150), ``menagerie`` the stock Spot (500 / 40)."""
    assert STANCE_GAIN_PRESETS["stiff"] == StanceGains()
    m = STANCE_GAIN_PRESETS["menagerie"]
    assert (m.leg_kp, m.leg_kv) == (500.0, 40.0)


@pytest.mark.parametrize(
    ("raw", "expected"),
    [
        ("menagerie", StanceGains(leg_kp=500.0, leg_kv=40.0)),
        ({"leg_kp": 500, "leg_kv": 40}, StanceGains(leg_kp=500.0, leg_kv=40.0)),
        ({"preset": "menagerie", "arm_kp": 300}, StanceGains(500.0, 40.0, 300.0)),
    ],
)
def test_scenario_stance_gains(raw: Any, expected: StanceGains) -> None:
    """A preset name, gains, or a preset with gains on top."""
    assert scenario_from_dict(_scenario(stance_gains=raw)).stance_gains == expected
    assert scenario_from_dict(_scenario()).stance_gains == StanceGains()


@pytest.mark.parametrize(
    ("raw", "field"),
    [
        ("soft", "stance_gains.preset"),
        ({"leg_kq": 5}, "stance_gains.leg_kq"),
        ({"leg_kp": -5}, "stance_gains.leg_kp"),
        ({"leg_kv": "high"}, "stance_gains.leg_kv"),
    ],
)
def test_bad_stance_gains_name_the_field(raw: Any, field: str) -> None:
    """Unknown presets or keys and negative gains are ConfigErrors naming the key."""
    with pytest.raises(ConfigError) as e:
        stance_gains(raw)
    assert e.value.field == field


def test_scenario_stance_keys_reach_stance_params() -> None:
    """max_base_displacement, leg_joint_stiffness and load_sharing are stance parameters."""
    sc = scenario_from_dict(
        _scenario(
            max_base_displacement=[0.02, 0.087],
            leg_joint_stiffness={"fl_hx": 500},
            load_sharing="best",
        )
    )
    assert sc.stance.max_base_displacement == (0.02, 0.087)
    assert dict(sc.stance.leg_joint_stiffness) == {"fl_hx": 500.0}  # type: ignore[arg-type]
    assert sc.stance.load_sharing == "best"
    with pytest.raises(ConfigError, match="leg_joint_stiffness"):
        scenario_from_dict(_scenario(leg_joint_stiffness=-1))


def test_soft_legs_share_a_push_as_the_compliance_says() -> None:
    """Legs at kp 500, 60 N push: foot normal forces change as modelled (5 %), pitch <= 1.35x.

    Measured: 43.8-46.8 N against 45.7 N modelled (41 N before the weight's shift with the
    base's translation was modelled). The model leaves out MuJoCo's soft contacts (the feet sink
    about 1.4 cm), so the simulated base pitches more than the legs explain (1.24x).
    """
    gains = STANCE_GAIN_PRESETS["menagerie"]
    scene = build_scene(ROBOT, SceneOptions(friction=0.8, actuator_limits=False))
    q = settle(scene, ROBOT.pose("reach"))
    model = torque_limit_model(
        ROBOT, q, friction=0.8, min_normal_force=0.0, leg_joint_stiffness=gains.leg_kp
    )
    c = model.base_set.compliance
    assert c is not None
    F = np.array([60.0, 0.0, 0.0])  # the end effector pushes the world along +x
    w = shift_matrix(model.state.ee_point - c.reference) @ np.concatenate([-F, np.zeros(3)])
    jac = np.zeros((3, scene.model.nv))
    dofs = scene.joints.mj_dof_idx[scene.arm_joint_idx]
    with PhysicsStep(scene, q, gains, hold_arm=True) as physics:
        assert physics.stance.kp[scene.leg_joint_idx].max() == gains.leg_kp
        for _ in range(300):
            physics.step()
        n0 = physics.foot_forces()[0]
        physics.mark_reference()
        for k in range(1200):
            apply_ee_force(scene, -F * min(1.0, k / 600))
            mujoco.mj_jac(
                scene.model, scene.data, jac, None, scene.ee_point_world(), scene.ee_body_id
            )
            physics.step(jac[:, dofs].T @ (F * min(1.0, k / 600)))
        dn = physics.foot_forces()[0] - n0
        pitch = np.radians(physics.tilt_deg())
    model_dn = c.foot_force_change(w)[:, 2]
    assert np.allclose(dn, model_dn, rtol=0.05, atol=0.02 * np.abs(model_dn).max())
    assert 1.0 <= pitch / abs(c.twist(w)[4]) <= 1.35
