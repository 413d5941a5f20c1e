"""Torque selector [0051]-[0055]: decides whether a requested torque set goes to the adjuster.

Decision block 326: in contact (from the external torque observer's detector, or stated by the
caller) the request is adjusted onto the joint-torque-limit model; in free motion it passes
through with only the actuator limits applied (the "first limit" of [0053]). The optional
free-motion limiter of [0054], which bounds the arm's inertial reaction on the base, is
:mod:`steadyarm.limiter.free_motion_limiter`; the controller applies it after this selector.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Selection(NamedTuple):
    """The decision for one tick (a NamedTuple: it is built every tick).

    Attributes:
        adjust: True when the request must go through the high-speed adjuster.
        contact: The contact state the decision used.
        source: ``"caller"`` or ``"observer"``.
    """

    adjust: bool
    contact: bool
    source: str


class TorqueSelector:
    """Decision block 326 plus the free-motion actuator clip."""

    def __init__(self, torque_limits: np.ndarray) -> None:
        """Keep the actuator limits [N m]."""
        self.torque_limits = np.asarray(torque_limits, dtype=float)

    def select(self, observed_contact: bool, stated_contact: bool | None) -> Selection:
        """Contact as the caller states it, else as the observer says."""
        if stated_contact is not None:
            return Selection(bool(stated_contact), bool(stated_contact), "caller")
        return Selection(bool(observed_contact), bool(observed_contact), "observer")

    def free_motion(self, request: np.ndarray) -> np.ndarray:
        """The request clipped to the actuator limits."""
        # minimum/maximum: np.clip costs several times more on a 6-vector
        return np.minimum(np.maximum(request, -self.torque_limits), self.torque_limits)
