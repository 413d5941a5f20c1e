"""Checks for configuration values: every one raises :class:`ConfigError` naming the field.

One set of helpers for the robot YAML, the scenario YAML, the parameter types and the CLI, so a
field is checked the same way wherever it is read. ``where`` is the dotted field name as the
user wrote it (``limiter.limit_fraction``, ``feet[2].radius``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from steadyarm.errors import ConfigError


def finite_float(where: str, value: Any, *, positive: bool = False, nonneg: bool = False) -> float:
    """Return ``value`` as a finite float or raise :class:`ConfigError` naming ``where``."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise ConfigError(where, value, "a number")
    x = float(value)
    if not math.isfinite(x):
        raise ConfigError(where, value, "a finite number")
    if positive and x <= 0:
        raise ConfigError(where, value, "a number > 0")
    if nonneg and x < 0:
        raise ConfigError(where, value, "a number >= 0")
    return x


def fraction(where: str, value: Any) -> float:
    """A share in (0, 1]."""
    x = finite_float(where, value)
    if not 0.0 < x <= 1.0:
        raise ConfigError(where, value, "a fraction in (0, 1]")
    return x


def integer(where: str, value: Any, *, minimum: int, unit: str = "") -> int:
    """An int (not a bool) >= ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise ConfigError(where, value, f"an integer >= {minimum}{f' [{unit}]' if unit else ''}")
    return int(value)


def choice(where: str, value: Any, options: Sequence[str]) -> str:
    """One of ``options``."""
    if not isinstance(value, str) or value not in options:
        raise ConfigError(where, value, f"one of {', '.join(options)}")
    return value


def boolean(where: str, value: Any) -> bool:
    """True or False (not 0/1)."""
    if not isinstance(value, bool):
        raise ConfigError(where, value, "true or false")
    return value


def mapping(where: str, value: Any) -> Mapping[str, Any]:
    """A mapping with string keys."""
    if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
        raise ConfigError(where, value, "a mapping")
    return value


def check_keys(
    where: str, data: Mapping[str, Any], allowed: Sequence[str], required: Sequence[str] = ()
) -> None:
    """Every key of ``data`` is in ``allowed`` and every ``required`` key is there."""
    prefix = f"{where}." if where else ""
    for key in data:
        if key not in allowed:
            raise ConfigError(f"{prefix}{key}", data[key], f"a known key: {', '.join(allowed)}")
    for key in required:
        if key not in data:
            raise ConfigError(f"{prefix}{key}", None, "this key (it is required)")


def vector(where: str, value: Any, size: int, *, positive: bool = False) -> tuple[float, ...]:
    """A list of ``size`` finite numbers (each > 0 with ``positive``)."""
    if not isinstance(value, Sequence | np.ndarray) or isinstance(value, str) or len(value) != size:
        raise ConfigError(where, value, f"a list of {size} numbers")
    return tuple(finite_float(f"{where}[{i}]", v, positive=positive) for i, v in enumerate(value))


def vector3(where: str, value: Any, *, positive: bool = False) -> tuple[float, float, float]:
    """Three finite numbers (each > 0 with ``positive``)."""
    x, y, z = vector(where, value, 3, positive=positive)
    return (x, y, z)


def unit_vector3(where: str, value: Any) -> tuple[float, float, float]:
    """Three numbers, normalised; a zero vector is refused."""
    x, y, z = vector3(where, value)
    n = math.sqrt(x * x + y * y + z * z)
    if n < 1e-9:
        raise ConfigError(where, value, "a non-zero direction")
    return (x / n, y / n, z / n)


def joint_numbers(
    where: str, value: Any, *, positive: bool = False, what: str = "joint"
) -> dict[str, float]:
    """A mapping of ``what`` names (strings) to finite numbers (> 0 with ``positive``).

    Raises:
        ConfigError: Not a mapping, a key not a string, or a bad value (named
            ``where.<name>``).
    """
    if not isinstance(value, Mapping):
        raise ConfigError(where, value, f"a mapping from {what} name to number")
    out: dict[str, float] = {}
    for k, v in value.items():
        if not isinstance(k, str):
            raise ConfigError(where, k, f"{what} names as keys")
        out[k] = finite_float(f"{where}.{k}", v, positive=positive)
    return out


def renamed(prefix: str, error: ConfigError) -> ConfigError:
    """The same error with its field placed under ``prefix`` (``limiter`` -> ``limiter.x``)."""
    if not prefix:
        return error
    return type(error)(f"{prefix}.{error.field}", error.value, error.expected)
