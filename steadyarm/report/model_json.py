"""JSON form of a joint-torque-limit model (schema ``steadyarm.model/1``, see the README)."""

from __future__ import annotations

import dataclasses
from typing import Any

from steadyarm.params import StanceParams
from steadyarm.robot.robot import Robot
from steadyarm.stabilizer.torque_modeler import TorqueLimitModel

SCHEMA = "steadyarm.model/1"


def model_parameters(stance: StanceParams, kind: str | None = None) -> dict[str, Any]:
    """The ``parameters`` object of the model JSON: the stance the model assumed, and its kind.

    ``min_force_model`` is written only when it is not the default ``"exact"``, so the JSON
    of the default model keeps the fields it always had.

    Args:
        stance: The stance the model was built with.
        kind: The model kind (``"polytope"`` or ``"ellipsoid"``); omitted when None.
    """
    params: dict[str, Any] = {
        "friction": stance.friction,
        "min_normal_force_N": stance.min_normal_force,
        "friction_sides": stance.friction_sides,
    }
    if kind is not None:
        params["kind"] = kind
    if stance.min_force_model != "exact":
        params["min_force_model"] = stance.min_force_model
    if stance.ground is not None:
        grounds = stance.ground if isinstance(stance.ground, tuple) else (stance.ground,)
        params["ground"] = [dataclasses.asdict(g) for g in grounds]
    return params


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
        "contact_set": {
            "exact": bool(base.contact_set.exact),
            "shortfall": float(base.contact_set.shortfall),
            "facets": len(base.contact_set.h),
            "min_force_model": base.contact_set.min_force_model,
        },
        "ee_force_limits": model.ee_force_limits(),
    }
