"""The model JSON's parameters object."""

from __future__ import annotations

from steadyarm.params import StanceParams
from steadyarm.report.model_json import model_parameters


def test_parameters_of_the_default_model_keep_their_fields() -> None:
    """friction, min_normal_force_N, friction_sides and the kind; no min_force_model if exact."""
    stance = StanceParams(friction=0.6, min_normal_force=15.0)
    assert model_parameters(stance, "polytope") == {
        "friction": 0.6,
        "min_normal_force_N": 15.0,
        "friction_sides": 8,
        "kind": "polytope",
    }
    assert "kind" not in model_parameters(stance)


def test_reserved_min_force_model_is_recorded() -> None:
    """A non-default min_force_model is written, so the JSON says what was computed."""
    stance = StanceParams(friction=0.6, min_normal_force=15.0, min_force_model="reserved")
    assert model_parameters(stance)["min_force_model"] == "reserved"


def test_ground_is_recorded() -> None:
    """A given ground is written per foot (or once for all), as plain numbers."""
    import json

    from steadyarm.params import FootGround

    stance = StanceParams(
        friction=0.6, min_normal_force=15.0, ground=(FootGround(height=0.15), FootGround())
    )
    ground = json.loads(json.dumps(model_parameters(stance)))["ground"]
    assert ground[0] == {"height": 0.15, "normal": [0.0, 0.0, 1.0], "friction": None,
                         "in_contact": True}  # fmt: skip
    assert len(ground) == 2


def test_g1_model_json_says_its_soles_give_an_exact_set() -> None:
    """contact_set: exact, shortfall 0 and the facet count, for the G1 on two soles."""
    from steadyarm import load_robot, torque_limit_model
    from steadyarm.report.model_json import model_to_json

    robot = load_robot("g1")
    stance = StanceParams(friction=0.6, min_normal_force=15.0)
    model = torque_limit_model(robot, robot.pose(), stance)
    contact = model_to_json(robot, model, model_parameters(stance))["contact_set"]
    assert contact["exact"] is True and contact["shortfall"] == 0.0
    assert contact["facets"] == len(model.base_set.contact_set.h) > 100
