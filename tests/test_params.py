"""Parameter types: checked once, fields named, routed by name, readable from YAML, picklable."""

from __future__ import annotations

import pickle

import pytest

from steadyarm import ConfigError, LimiterParams, StanceParams
from steadyarm.params import split_fields, stance_params


@pytest.mark.parametrize(
    ("fields", "field"),
    [
        ({"friction": 0.0}, "friction"),
        ({"friction": float("nan")}, "friction"),
        ({"min_normal_force": -1.0}, "min_normal_force"),
        ({"friction_sides": 2}, "friction_sides"),
        ({"friction_sides": True}, "friction_sides"),
        ({"min_force_model": "soft"}, "min_force_model"),
        ({"leg_stiffness": (1.0, 2.0)}, "leg_stiffness"),
        ({"max_base_displacement": (0.01, -0.1)}, r"max_base_displacement\[1\]"),
    ],
)
def test_bad_stance_names_the_field(fields: dict[str, object], field: str) -> None:
    """Every stance field is checked when the object is built, and the error names it."""
    base: dict[str, object] = {"friction": 0.6, "min_normal_force": 15.0}
    with pytest.raises(ConfigError, match=f"^{field}:"):
        StanceParams(**{**base, **fields})  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("fields", "field"),
    [
        ({"limit_fraction": 0.0}, "limit_fraction"),
        ({"limit_fraction": 1.01}, "limit_fraction"),
        ({"projection": "nearest"}, "projection"),
        ({"kind": "sphere"}, "kind"),
        ({"stale_after": 0.0}, "stale_after"),
        ({"stale_fraction": 2.0}, "stale_fraction"),
        ({"storage_capacity": 0}, "storage_capacity"),
        ({"max_iterations": 1.5}, "max_iterations"),
        ({"backend": "fortran"}, "backend"),
        ({"enabled": 1}, "enabled"),
        ({"observer_options": {1: 2}}, "observer_options"),
        ({"rest_limit_fraction": 0.8}, "rest_limit_fraction"),  # below limit_fraction 0.85
        ({"rest_limit_fraction": 1.2}, "rest_limit_fraction"),
        ({"rest_time": 0.0}, "rest_time"),
        ({"rest_speed": (0.01,)}, "rest_speed"),
        ({"rest_speed": (0.01, -1.0)}, r"rest_speed\[1\]"),
    ],
)
def test_bad_limiter_names_the_field(fields: dict[str, object], field: str) -> None:
    """Every limiter field is checked when the object is built, and the error names it."""
    with pytest.raises(ConfigError, match=f"^{field}:"):
        LimiterParams(**fields)  # type: ignore[arg-type]


def test_values_are_normalised() -> None:
    """Integers become floats, lists become tuples: equal parameters compare equal."""
    a = StanceParams(friction=1, min_normal_force=15, leg_stiffness=[1e4, 1e4, 2e4])  # type: ignore[arg-type]
    b = StanceParams(friction=1.0, min_normal_force=15.0, leg_stiffness=(1e4, 1e4, 2e4))
    assert a == b and isinstance(a.friction, float) and a.leg_stiffness == (1e4, 1e4, 2e4)


def test_fields_are_routed_to_their_type() -> None:
    """split_fields sends each keyword to the type that declares it, on top of given objects."""
    stance, limiter = split_fields(
        None, None, {"friction": 0.5, "min_normal_force": 10.0, "projection": "euclidean"}
    )
    assert stance == StanceParams(0.5, 10.0)
    assert limiter == LimiterParams(projection="euclidean")
    stance2, limiter2 = split_fields(stance, limiter, {"friction_sides": 6, "limit_fraction": 0.7})
    assert stance2.friction_sides == 6 and stance2.friction == 0.5
    assert limiter2.limit_fraction == 0.7 and limiter2.projection == "euclidean"


def test_unknown_or_missing_fields_are_named() -> None:
    """A name of neither type, a missing friction, or a limiter field as a stance fails."""
    with pytest.raises(ConfigError, match=r"^frition: .*a parameter name"):
        split_fields(None, None, {"frition": 0.6, "min_normal_force": 1.0})
    with pytest.raises(ConfigError, match=r"^friction: "):
        split_fields(None, None, {"min_normal_force": 1.0})
    with pytest.raises(ConfigError, match=r"^projection: .*a stance parameter"):
        stance_params(StanceParams(0.6, 15.0), {"projection": "task"})


def test_yaml_mappings_give_dotted_field_names() -> None:
    """from_mapping reads a YAML block; errors say where in the file the value was."""
    params = LimiterParams.from_mapping({"limit_fraction": 0.8, "observer": "expected"}, "limiter")
    assert params.limit_fraction == 0.8 and params.observer == "expected"
    with pytest.raises(ConfigError, match=r"^limiter\.limit_fraction: "):
        LimiterParams.from_mapping({"limit_fraction": 3}, "limiter")
    with pytest.raises(ConfigError, match=r"^limiter\.fraction: .*a known key"):
        LimiterParams.from_mapping({"fraction": 0.5}, "limiter")
    with pytest.raises(ConfigError, match=r"^stance\.min_normal_force: .*required"):
        StanceParams.from_mapping({"friction": 0.6}, "stance")
    stance = StanceParams.from_mapping(
        {"friction": 0.6, "min_normal_force": 5, "leg_stiffness": [1, 2, 3]}
    )
    assert stance.leg_stiffness == (1.0, 2.0, 3.0)


def test_params_pickle_for_another_process() -> None:
    """Both types cross a process boundary (the real-time runner's base stabilizer)."""
    limiter = LimiterParams(observer_options={"gain": 40.0}, projection="euclidean")
    stance = StanceParams(0.6, 15.0, max_base_displacement=(0.01, 0.02), leg_stiffness=(1, 1, 1))
    assert pickle.loads(pickle.dumps(limiter)) == limiter
    assert pickle.loads(pickle.dumps(stance)) == stance
    with pytest.raises(TypeError):
        limiter.observer_options["gain"] = 1.0  # type: ignore[index]
