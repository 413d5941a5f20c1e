"""The task's clock: a planner that slows down while the limiter holds the arm back.

An impedance that keeps chasing a target the limiter will not let the arm reach winds up: the
target runs ahead, the error and the requested torques grow, and the arm is driven hard when the
limit lets go (or into a joint stop). :attr:`ArmCommand.scale <steadyarm.limiter.arm_limiter.
ArmCommand.scale>` says how much of the request was kept; in free motion the clock that drives
the task's target advances at that rate, so the motion is slowed rather than cut. In contact the
clock runs at full rate: a ramped push that reaches the model's limit is held there by the
adjuster, and its target is a force, not a pace.
"""

from __future__ import annotations

from steadyarm.limiter.arm_limiter import ArmCommand

SLOWED_BY = frozenset({"base", "base_exceeded"})
"""The ``ArmCommand.bound`` values that slow the clock (the free-motion limiter's)."""


class TaskClock:
    """Task time that advances at the share of the request the limiter kept in free motion."""

    def __init__(self, start: float = 0.0) -> None:
        """Start at task time ``start`` [s]."""
        self.time = start
        """Task time given to the task's target [s]."""
        self.lag = 0.0
        """How far the clock is behind the wall clock of the run [s]."""

    def advance(self, dt: float, command: ArmCommand | None) -> float:
        """Advance by ``dt`` [s] at the rate the last command allows; returns the new time [s]."""
        rate = 1.0
        if command is not None and command.mode == "free" and command.bound in SLOWED_BY:
            rate = command.scale
        self.time += rate * dt
        self.lag += (1.0 - rate) * dt
        return self.time
