"""Arm limiter, high rate [0045]-[0058]: external torque observers and contact detection."""

from __future__ import annotations

from steadyarm.limiter.contact_detector import ContactDetector, ContactThresholds
from steadyarm.limiter.expected_torque_observer import ExpectedTorqueObserver, TorqueHistory
from steadyarm.limiter.momentum_observer import MomentumObserver
from steadyarm.limiter.torque_observer import (
    OBSERVERS,
    TorqueObserver,
    make_observer,
    register_observer,
)

__all__ = [
    "OBSERVERS",
    "ContactDetector",
    "ContactThresholds",
    "ExpectedTorqueObserver",
    "MomentumObserver",
    "TorqueHistory",
    "TorqueObserver",
    "make_observer",
    "register_observer",
]
