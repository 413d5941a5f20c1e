"""A payload the robot model does not know: its mass on the body and its force on the hand."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from steadyarm.sim.payload import PayloadForce, attach_point_mass

BODY = """
<mujoco>
  <worldbody>
    <body name="b" pos="0 0 1">
      <freejoint/>
      <geom type="box" pos="0.05 0 0" size="0.1 0.1 0.1" mass="2.0"/>
    </body>
  </worldbody>
</mujoco>
"""


def test_attach_point_mass_adds_mass_and_moves_the_com() -> None:
    """3 kg at 0.2 m along x on 2 kg at 0.05 m: 5 kg, centre of mass 0.14 m along x."""
    model = mujoco.MjModel.from_xml_string(BODY)
    attach_point_mass(model, 1, 3.0, np.array([0.2, 0.0, 0.0]))
    assert model.body_mass[1] == pytest.approx(5.0)
    assert np.allclose(model.body_ipos[1], [0.14, 0.0, 0.0])


def test_payload_force_in_free_fall_is_zero_and_held_is_its_weight() -> None:
    """The force m (g + a) is zero for a falling body and m g for one held still."""
    model = mujoco.MjModel.from_xml_string(BODY)
    data = mujoco.MjData(model)
    falling = PayloadForce(3.0, 1, np.zeros(3))
    for _ in range(5):
        mujoco.mj_step(model, data)
        falling.update(model, data)
    assert np.allclose(falling.force, 0.0, atol=1e-6)
    held = PayloadForce(3.0, 1, np.zeros(3))
    mujoco.mj_forward(model, data)
    data.qvel[:] = 0.0
    held.update(model, data)
    held.update(model, data)
    assert np.allclose(held.force, [0.0, 0.0, 3.0 * 9.81])
