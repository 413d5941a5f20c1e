"""Counters and the once-per-episode fault log shared by both loops of the arm controller."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

LOG = logging.getLogger("steadyarm")


@dataclass
class Diagnostics:
    """Counters since the controller was built.

    Attributes:
        arm_ticks: Arm ticks run.
        base_ticks: Base ticks run.
        adjusted: Arm ticks that limited the request.
        inexact: Adjusted ticks whose answer was certified but not exact.
        faults: Arm-tick faults by reason code.
        base_faults: Base-tick faults by reason code.
    """

    arm_ticks: int = 0
    base_ticks: int = 0
    adjusted: int = 0
    inexact: int = 0
    faults: dict[str, int] = field(default_factory=dict)
    base_faults: dict[str, int] = field(default_factory=dict)


class FaultLog:
    """Counts each fault by reason code and logs a reason once per episode."""

    def __init__(self, diagnostics: Diagnostics) -> None:
        """Count into ``diagnostics``."""
        self.diagnostics = diagnostics
        self._logged: set[str] = set()

    def count(self, table: dict[str, int], reason: str, detail: str) -> None:
        """Add one to ``table[reason]``; log it the first time in this episode."""
        table[reason] = table.get(reason, 0) + 1
        if reason not in self._logged:
            self._logged.add(reason)
            LOG.warning("steadyarm fault %s: %s (logged once per episode)", reason, detail)

    def arm(self, reason: str, detail: str) -> None:
        """Count an arm-tick fault."""
        self.count(self.diagnostics.faults, reason, detail)

    def base(self, reason: str, detail: str) -> None:
        """Count a base-tick fault."""
        self.count(self.diagnostics.base_faults, reason, detail)

    def new_episode(self) -> None:
        """Log every reason again the next time it occurs."""
        self._logged.clear()
