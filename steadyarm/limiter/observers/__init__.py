"""External torque observer 310 [0046]-[0050]: observers by name, and the contact detector.

All observers derive from :class:`TorqueObserver`; :func:`make_observer` builds one from the
registry (``"momentum"``, ``"expected"``). The :class:`ContactDetector` turns an observer's
residual into the contact state the torque selector uses.
"""

from __future__ import annotations

from steadyarm.limiter.observers.contact_detector import ContactDetector, ContactThresholds
from steadyarm.limiter.observers.expected_torque_observer import (
    ExpectedTorqueObserver,
    TorqueHistory,
)
from steadyarm.limiter.observers.momentum_observer import MomentumObserver
from steadyarm.limiter.observers.torque_observer import (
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
