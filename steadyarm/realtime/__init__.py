"""Real-time runner: base stabilizer and arm limiter as separate loops at their own rates.

The MuJoCo backend (:mod:`steadyarm.realtime.mujoco_backend`) needs the ``sim`` extra and is not
imported here.
"""

from steadyarm.realtime.runner import (
    ControllerSpec,
    ImpedanceRequest,
    LogBackend,
    LoopStats,
    RealtimeConfig,
    RealtimeReport,
    RealtimeRunner,
    RequestSource,
    SeqlockChannel,
    save_log,
    sleep_until,
)

__all__ = [
    "ControllerSpec",
    "ImpedanceRequest",
    "LogBackend",
    "LoopStats",
    "RealtimeConfig",
    "RealtimeReport",
    "RealtimeRunner",
    "RequestSource",
    "SeqlockChannel",
    "save_log",
    "sleep_until",
]
