"""The balance stance: it stands, gives way to a push as its gains say, keeps feet in cones."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from steadyarm import load_robot
from steadyarm.errors import ConfigError
from steadyarm.sim import SceneOptions, build_scene, settle
from steadyarm.sim.balance_stance import BalanceGains, BalanceStance, stance_controller
from steadyarm.sim.scenario import scenario_from_dict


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
