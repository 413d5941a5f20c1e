"""Configuration checks: each names the field, the value and what was expected."""

from __future__ import annotations

import pytest

from steadyarm import ConfigError
from steadyarm.validation import (
    check_keys,
    choice,
    finite_float,
    integer,
    renamed,
    unit_vector3,
    vector3,
)


def test_numbers() -> None:
    """Booleans and strings are not numbers; NaN is not finite; signs are checked."""
    assert finite_float("x", 2) == 2.0
    for value, expected in ((True, "a number"), ("1", "a number"), (float("inf"), "finite")):
        with pytest.raises(ConfigError, match=expected):
            finite_float("x", value)
    with pytest.raises(ConfigError, match="> 0"):
        finite_float("x", 0.0, positive=True)
    with pytest.raises(ConfigError, match=">= 3"):
        integer("sides", 2, minimum=3)


def test_vectors_and_choices() -> None:
    """Vectors name the bad element; choices list the options."""
    assert vector3("v", [1, 2, 3]) == (1.0, 2.0, 3.0)
    with pytest.raises(ConfigError, match=r"^v\[1\]: "):
        vector3("v", [1, "a", 3])
    with pytest.raises(ConfigError, match="3 numbers"):
        vector3("v", [1, 2])
    assert unit_vector3("d", [0, 3, 4]) == (0.0, 0.6, 0.8)
    with pytest.raises(ConfigError, match="non-zero"):
        unit_vector3("d", [0, 0, 0])
    with pytest.raises(ConfigError, match="one of task, euclidean"):
        choice("projection", "nearest", ("task", "euclidean"))


def test_keys_and_prefixes() -> None:
    """Unknown and missing keys are named under their block; renamed() nests a field."""
    with pytest.raises(ConfigError, match=r"^limiter\.fraction: .*a known key"):
        check_keys("limiter", {"fraction": 1}, ("enabled",))
    with pytest.raises(ConfigError, match=r"^task\.kind: .*required"):
        check_keys("task", {}, ("kind",), required=("kind",))
    e = renamed("limiter", ConfigError("limit_fraction", 2.0, "a fraction in (0, 1]"))
    assert e.field == "limiter.limit_fraction" and isinstance(e, ConfigError)
