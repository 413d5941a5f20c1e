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
