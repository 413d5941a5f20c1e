"""The user's own MuJoCo loop in examples/ runs, holds the base with the limiter and not without."""

from __future__ import annotations

import importlib
import json
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

pytest.importorskip("mujoco")
import mujoco

import steadyarm

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SHORT = "1.5"
"""Push time of the test runs [s]: the target reaches the wall's limit force within it."""


@pytest.fixture(scope="module")
def loop() -> ModuleType:
    """examples/own_mujoco_loop.py as a module (its folder on sys.path, as for a script)."""
    sys.path.insert(0, str(EXAMPLES))
    try:
        return importlib.import_module("own_mujoco_loop")
    finally:
        sys.path.remove(str(EXAMPLES))


def run_main(loop: ModuleType, capsys: pytest.CaptureFixture[str], *args: str) -> dict[str, Any]:
    assert loop.main([*args, "--duration", SHORT]) == 0
    return dict(json.loads(capsys.readouterr().out))


def test_limiter_on_holds_the_base(
    loop: ModuleType, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """With the limiter the base holds while the hand pushes near the allowed share of the limit."""
    out = run_main(loop, capsys, "--limiter", "on", "--out", str(tmp_path))
    assert out["held"]
    assert out["max_tilt_deg"] < 5.0
    assert out["max_foot_slip_cm"] < 2.0
    assert out["max_foot_lift_cm"] < 1.0
    allowed = out["limit_fraction"] * out["quasi_static_limit_N"]
    assert 0.8 * allowed < out["sustained_hand_force_N"] <= out["peak_hand_force_N"] <= allowed
    assert out["requested_hand_force_N"] > 2 * out["quasi_static_limit_N"]
    assert out["diagnostics"]["faults"] == {} and out["diagnostics"]["base_faults"] == {}
    assert out["diagnostics"]["adjusted"] > 0
    assert out["contact_detection_delay_ms"] < 20.0 and out["false_contact_ticks"] == 0
    assert (tmp_path / "go2_z1.urdf").is_file() and (tmp_path / "go2_z1.yaml").is_file()


def test_limiter_off_tips_the_base(loop: ModuleType, capsys: pytest.CaptureFixture[str]) -> None:
    """Without the limiter the same push goes past the base's limit and tips it."""
    out = run_main(loop, capsys, "--limiter", "off")
    assert not out["held"]
    assert out["max_tilt_deg"] > 5.0
    assert out["peak_hand_force_N"] > out["quasi_static_limit_N"]
    assert out["diagnostics"]["adjusted"] == 0


def test_state_matches_mujoco_while_moving(loop: ModuleType, tmp_path: Path) -> None:
    """MujocoState's q, dq put the composed robot's feet and hand where MuJoCo has them, as fast."""
    urdf, config = loop.go2_z1.compose(tmp_path)
    robot = steadyarm.load_robot(urdf, config)
    q0 = loop.standing(robot)
    sim = loop.build_sim(urdf, robot, (2.0, 0.0, 0.5))  # the wall out of reach
    assert sim.model.body_subtreemass[0] == pytest.approx(robot.mass, rel=1e-12)
    sim.state.write(sim.data, q0)
    rng = np.random.default_rng(3)
    sim.data.qvel[:] = rng.normal(0.0, 0.5, sim.model.nv)  # tumbling, every joint moving
    tilted = pin.Quaternion(pin.exp3(np.array([0.3, -0.2, 0.5]))).coeffs()  # x, y, z, w
    a = sim.state.joints.free_qpos_adr
    sim.data.qpos[a + 3 : a + 7] = tilted[[3, 0, 1, 2]]
    for _ in range(50):
        mujoco.mj_step(sim.model, sim.data)
    mujoco.mj_forward(sim.model, sim.data)  # positions and velocities of the same instant
    q, dq = sim.state.q(sim.data), sim.state.dq(sim.data)
    model, data = robot.model, robot.data
    pin.forwardKinematics(model, data, q, dq)
    pin.updateFramePlacements(model, data)
    hand = model.getFrameId("gripperMover", pin.FrameType.BODY)
    frames = [f.frame_id for f in robot.feet] + [hand]
    geoms = [*sim.foot_geoms, sim.model.geom("hand").id]
    v6 = np.zeros(6)
    for frame, geom in zip(frames, geoms, strict=True):
        placement = data.oMf[frame] * pin.SE3(np.eye(3), sim.model.geom_pos[geom])
        np.testing.assert_allclose(placement.translation, sim.data.geom_xpos[geom], atol=1e-9)
        mujoco.mj_objectVelocity(sim.model, sim.data, mujoco.mjtObj.mjOBJ_GEOM, geom, v6, 0)
        v = pin.getFrameVelocity(model, data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        r = placement.translation - data.oMf[frame].translation
        np.testing.assert_allclose(v.linear + np.cross(v.angular, r), v6[3:], atol=1e-9)
        np.testing.assert_allclose(v.angular, v6[:3], atol=1e-9)
