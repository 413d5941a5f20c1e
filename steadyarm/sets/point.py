"""The one check of a vector given to a set: its shape, so a wrong size is our error.

A torque vector of another arm given to ``contains`` / ``margin`` / ``project`` would otherwise
fail inside NumPy (``ValueError: matmul: ...``) or, worse, broadcast into a wrong answer (a
column vector against an ellipsoid's centre). The check is one shape comparison for an array of
the right shape, so the ticks that call the sets keep their cost.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from steadyarm.errors import ConfigError


def as_point(x: Any, dim: int, name: str, what: str) -> np.ndarray:
    """``x`` as a vector of shape ``(dim,)``: an array of that shape as it is, a list converted.

    Args:
        x: The vector.
        dim: The dimension of the set's space [-].
        name: The argument's name, for the error.
        what: The set, for the error (``"Polytope"``).

    Raises:
        ConfigError: ``x`` is not ``dim`` numbers; names ``name``, the shape and ``dim``.
    """
    if getattr(x, "shape", None) == (dim,):
        return x
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(name, x, f"{dim} numbers, a point of this {dim}-D {what}") from None
    if a.shape != (dim,):
        raise ConfigError(name, a.shape, f"shape ({dim},), a point of this {dim}-D {what}")
    return a
