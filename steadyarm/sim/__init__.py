"""MuJoCo simulation beside the core (dm_control's split: physics, task, runner apart).

* :mod:`~steadyarm.sim.scene`: the MuJoCo scene of a robot and the state maps to Pinocchio;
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

from steadyarm.sim.scene import (
    JointMap,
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
    "JointMap",
    "Scene",
    "SceneOptions",
    "build_scene",
    "mj_to_pin_q",
    "mj_to_pin_v",
    "pin_to_mj_q",
    "pin_to_mj_v",
    "settle",
]
