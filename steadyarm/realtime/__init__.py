"""Real-time runner: base stabilizer and arm limiter as separate loops at their own rates.

- :mod:`~steadyarm.realtime.config`: what to build (:class:`ControllerSpec`) and the rates
  (:class:`RealtimeConfig`);
- :mod:`~steadyarm.realtime.pacing`: tick slots, :func:`sleep_until`, SCHED_FIFO;
- :mod:`~steadyarm.realtime.os_grants`: CPU affinity and locked memory, what the OS granted;
- :mod:`~steadyarm.realtime.miss_probe`: the cause of each missed deadline;
- :mod:`~steadyarm.realtime.channel`: the seqlock shared-memory channel and the state messages;
- :mod:`~steadyarm.realtime.wire`: the checked wire format of the models (no pickle);
- :mod:`~steadyarm.realtime.base_loop`: the base stabilizer in a process or a thread;
- :mod:`~steadyarm.realtime.ground`: the application's terrain estimate (a ground source);
- :mod:`~steadyarm.realtime.request_source`: the application's requests;
- :mod:`~steadyarm.realtime.log_backend`: a recorded log as the arm;
- :mod:`~steadyarm.realtime.stats`: timing and the run's report;
- :mod:`~steadyarm.realtime.runner`: :class:`RealtimeRunner`, the fast loop.

The MuJoCo backend (:mod:`steadyarm.realtime.mujoco_backend`) needs the ``sim`` extra, and the
base stabilizer on another computer (:mod:`steadyarm.realtime.zenoh_transport`, the robot's side;
:mod:`steadyarm.realtime.remote_base`, ``steadyarm serve-base``) the ``remote`` extra; neither is
imported here.
"""

from steadyarm.realtime.channel import SeqlockChannel
from steadyarm.realtime.config import ControllerSpec, RealtimeConfig
from steadyarm.realtime.log_backend import LogBackend, save_log
from steadyarm.realtime.pacing import sleep_until
from steadyarm.realtime.request_source import ImpedanceRequest, RequestSource
from steadyarm.realtime.runner import RealtimeRunner
from steadyarm.realtime.stats import LoopStats, RealtimeReport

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
