"""All steadyarm exceptions derive from :class:`SteadyArmError`."""

from __future__ import annotations

from typing import Any


class SteadyArmError(Exception):
    """Root of every error raised by steadyarm."""


class ConfigError(SteadyArmError):
    """A configuration value is wrong; the message names field, value and expectation."""

    def __init__(self, field: str, value: Any, expected: str) -> None:
        self.field = field
        self.value = value
        self.expected = expected
        super().__init__(f"{field}: got {value!r}; expected {expected}")

    def __reduce__(self) -> tuple[Any, ...]:
        # rebuilt from its fields, so it crosses a process pool (a sweep's workers) intact
        return (type(self), (self.field, self.value, self.expected))


class InvalidFrame(ConfigError):
    """A frame or body name does not exist in the robot description."""


class InvalidJoint(ConfigError):
    """A joint name does not exist in the robot description or cannot be used as asked."""


class RobotDescriptionError(SteadyArmError):
    """A robot description (URDF, MJCF or built-in name) could not be loaded."""


class InfeasibleBaseError(SteadyArmError):
    """The base cannot balance even the unloaded arm: no allowable set around g(q).

    Attributes:
        reason: Short machine-readable code, e.g. ``"com_outside_support"``.
        details: Values that explain the failure (centre of gravity, support polygon, ...).
    """

    def __init__(self, message: str, reason: str, details: dict[str, Any] | None = None) -> None:
        self.reason = reason
        self.details = details or {}
        super().__init__(message)

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (str(self), self.reason, self.details))


class NoSolutionFound(SteadyArmError):
    """A solver failed or returned a point that does not satisfy the problem.

    Attributes:
        problem: Name of the problem that failed (e.g. ``"polytope projection"``).
        result: Whatever the solver returned, for inspection.
    """

    def __init__(self, problem: str, message: str, result: Any = None) -> None:
        self.problem = problem
        self.result = result
        self.message = message
        super().__init__(f"{problem}: {message}")

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.problem, self.message, self.result))


class SolverNotFound(SteadyArmError):
    """A backend was asked for by name but is not installed or not known."""
