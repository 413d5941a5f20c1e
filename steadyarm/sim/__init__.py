"""MuJoCo simulation beside the core (dm_control's split: physics, task, runner apart).

* :mod:`~steadyarm.sim.scene`: the MuJoCo scene of a robot;
* :mod:`~steadyarm.sim.mujoco_state`: Pinocchio's ``q``, ``dq`` from a MuJoCo model's data (the
  state maps, for the scenes and for a user's own model);
* :mod:`~steadyarm.sim.contact_settings`: the contact options that stop the feet creeping (the
  scenes use them; :func:`apply_recommended` for a user's own model);
* :mod:`~steadyarm.sim.stance`: the stiff stance controller that stands in for the legs' own;
* :mod:`~steadyarm.sim.physics`: the one physics step (stance, arm torques, ``mj_step``) and
  what it measures of the base (tilt, foot gap, slip, forces);
* :mod:`~steadyarm.sim.scenario`: scenarios as YAML data; :mod:`~steadyarm.sim.tasks`: the
  task of each kind; :mod:`~steadyarm.sim.faults`: fault injection; :mod:`~steadyarm.sim.payload`:
  an unknown mass at the hand;
* :mod:`~steadyarm.sim.runner`: runs a scenario with the arm controller;
  :mod:`~steadyarm.sim.recorder`: its trace; :mod:`~steadyarm.sim.metrics`: the summary;
* :mod:`~steadyarm.sim.force_ramp`: a rising end-effector force until the base fails.

Nothing in the core imports this package, and it imports nothing of :mod:`steadyarm.report` (the
commands layer runs a simulation, then its report). It needs the ``sim`` extra (``mujoco``).
"""

from steadyarm.sim.contact_settings import ContactSettings, apply_recommended
from steadyarm.sim.mujoco_state import JointMap, MujocoState, joint_map
from steadyarm.sim.scene import (
    Scene,
    SceneOptions,
    build_scene,
    mj_to_pin_q,
    mj_to_pin_v,
    pin_to_mj_q,
    pin_to_mj_v,
    settle,
)

__all__ = [
    "ContactSettings",
    "JointMap",
    "MujocoState",
    "Scene",
    "SceneOptions",
    "apply_recommended",
    "build_scene",
    "joint_map",
    "mj_to_pin_q",
    "mj_to_pin_v",
    "pin_to_mj_q",
    "pin_to_mj_v",
    "settle",
]
