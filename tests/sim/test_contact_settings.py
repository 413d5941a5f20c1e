"""Recommended contact settings: a loaded box stops creeping, and the simulation uses them."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from steadyarm import ConfigError
from steadyarm.robot import load_robot
from steadyarm.sim import SceneOptions, build_scene
from steadyarm.sim.contact_settings import (
    MUJOCO_DEFAULTS,
    RECOMMENDED,
    ContactSettings,
    apply_recommended,
)

FOOT = 'type="sphere" size="0.02" mass="0" friction="0.6 0.005 0.0001"'
BOX = f"""<mujoco>
  <option timestep="0.001"/>
  <default><geom solref="0.004 1" solimp="0.015 1 0.036"/></default>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.05" friction="0.6 0.005 0.0001"/>
    <body name="box" pos="0 0 0.12">
      <freejoint/>
      <geom type="box" size="0.2 0.1 0.05" mass="10" contype="0" conaffinity="0"/>
      <geom {FOOT} pos=" 0.2  0.1 -0.1"/><geom {FOOT} pos=" 0.2 -0.1 -0.1"/>
      <geom {FOOT} pos="-0.2  0.1 -0.1"/><geom {FOOT} pos="-0.2 -0.1 -0.1"/>
    </body>
  </worldbody>
</mujoco>"""
"""A 10 kg box on four sphere feet with the Spot MJCF's soft foot contact (solref, solimp)."""


def _creep(settings: ContactSettings | None, share: float, direction: tuple[float, ...]) -> float:
    """Speed [cm/s] of the box pushed by ``share`` of ``mu m g`` along ``direction``, 1 s."""
    m = mujoco.MjModel.from_xml_string(BOX)
    if settings is None:
        apply_recommended(m)
    else:
        settings.apply(m)
    d = mujoco.MjData(m)
    for _ in range(300):  # settle on the floor
        mujoco.mj_step(m, d)
    u = np.asarray(direction) / np.linalg.norm(direction)
    d.xfrc_applied[1, :3] = share * 0.6 * 10.0 * 9.81 * u
    for _ in range(300):  # the contacts' first give
        mujoco.mj_step(m, d)
    x0 = d.qpos[:2].copy()
    for _ in range(1000):
        mujoco.mj_step(m, d)
    return 100 * float(np.linalg.norm(d.qpos[:2] - x0))


def test_defaults_creep_below_the_friction_limit_and_recommended_do_not() -> None:
    """A quarter of the friction limit: MuJoCo's defaults creep, the recommended hold still."""
    assert _creep(MUJOCO_DEFAULTS, 0.25, (1.0, 0.0, 0.0)) > 0.1
    assert _creep(None, 0.25, (1.0, 0.0, 0.0)) < 1e-4


def test_pyramidal_cones_slide_on_the_diagonal() -> None:
    """0.8 of the limit on a diagonal: the pyramid (mu / sqrt 2 there) slides, even with noslip."""
    with_noslip = dataclasses.replace(MUJOCO_DEFAULTS, noslip_iterations=10)
    assert _creep(with_noslip, 0.8, (1.0, 1.0, 0.0)) > 10.0
    assert _creep(None, 0.8, (1.0, 1.0, 0.0)) < 1e-4
    assert _creep(with_noslip, 0.6, (1.0, 1.0, 0.0)) < 1e-3  # below mu / sqrt 2: holds


def test_spec_and_model_get_the_same_options() -> None:
    """Applied to a spec before compiling or to the compiled model: the same options."""
    spec = mujoco.MjSpec.from_string(BOX)
    apply_recommended(spec, noslip_iterations=4)
    from_spec = spec.compile().opt
    model = mujoco.MjModel.from_xml_string(BOX)
    apply_recommended(model, noslip_iterations=4)
    for name in ("noslip_iterations", "cone", "impratio"):
        assert getattr(from_spec, name) == getattr(model.opt, name), name
    assert model.opt.noslip_iterations == 4
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert model.opt.impratio == RECOMMENDED.impratio == 100.0


@pytest.mark.parametrize("robot", ["spot-arm", "b1-z1"])
def test_scene_uses_the_recommended_settings(robot: str) -> None:
    """build_scene's model has the recommended options, its noslip from SceneOptions."""
    opt = build_scene(load_robot(robot)).model.opt
    assert (opt.noslip_iterations, opt.cone, opt.impratio) == (
        10,
        mujoco.mjtCone.mjCONE_ELLIPTIC,
        100.0,
    )
    assert opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt = build_scene(load_robot(robot), SceneOptions(noslip_iterations=3)).model.opt
    assert opt.noslip_iterations == 3


def test_bad_settings_are_refused() -> None:
    """Negative noslip iterations and a non-positive impratio are ConfigErrors."""
    with pytest.raises(ConfigError) as e:
        apply_recommended(mujoco.MjModel.from_xml_string(BOX), noslip_iterations=-1)
    assert e.value.field == "noslip_iterations"
    with pytest.raises(ConfigError) as e:
        ContactSettings(impratio=0.0)
    assert e.value.field == "impratio"
