"""MuJoCo simulation beside the core: scene from a robot, stance controller, force-ramp runs.

Nothing in the core imports this package; it needs the ``sim`` extra (``mujoco``).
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
