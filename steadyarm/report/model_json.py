"""JSON form of a joint-torque-limit model (schema ``steadyarm.model/1``, see the README)."""

from __future__ import annotations

from typing import Any

from steadyarm.robot.robot import Robot
from steadyarm.stabilizer.torque_modeler import TorqueLimitModel

SCHEMA = "steadyarm.model/1"


def model_to_json(
    robot: Robot, model: TorqueLimitModel, parameters: dict[str, Any]
) -> dict[str, Any]:
    """Everything a client needs to use or check the model, as plain lists and numbers."""
    base = model.base_set
    return {
        "schema": SCHEMA,
        "robot": robot.name,
        "arm_joints": list(robot.arm_joints),
        "q": model.state.q.tolist(),
        "parameters": parameters,
        "mass_kg": base.mass,
        "center_of_gravity_m": base.com.tolist(),
        "foot_points_m": base.foot_points.tolist(),
        "support_polygon_m": base.support_polygon.tolist(),
        "com_margin_m": base.com_margin,
        "end_effector_point_m": model.state.ee_point.tolist(),
        "gravity_torques_Nm": model.gravity_torques.tolist(),
        "torque_limits_Nm": model.torque_limits.tolist(),
        "polytope": {"A": model.polytope.A.tolist(), "b": model.polytope.b.tolist()},
        "ellipsoid": {
            "center": model.ellipsoid.center.tolist(),
            "shape": model.ellipsoid.shape.tolist(),
        },
        "ee_wrench_set": {
            "A": model.arm_set.A.tolist(),
            "b": model.arm_set.b.tolist(),
            "point_m": model.arm_set.point.tolist(),
        },
        "base_wrench_set": {"A": base.A.tolist(), "b": base.b.tolist()},
        "ee_force_limits": model.ee_force_limits(),
    }
