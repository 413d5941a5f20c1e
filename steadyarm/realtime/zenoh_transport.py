r"""Models over the network: the robot's side of a base stabilizer on another computer [0033].

``steadyarm serve-base`` (:mod:`steadyarm.realtime.remote_base`) runs the base stabilizer on
another computer and publishes each update on Zenoh (``eclipse-zenoh``); :class:`ZenohBase` is
the robot's side of it, a :class:`~steadyarm.realtime.base_loop.BaseSide` like the other two.
Its subscriber copies every received message into an in-process
:class:`~steadyarm.realtime.channel.SeqlockChannel`; the fast loop's ``poll`` reads the newest one
from there and decodes it (:class:`~steadyarm.realtime.wire.WireDecoder`: a message that fails a
check is dropped and counted, never raised), so the fast loop never waits on the network and its
code path is that of the process mode. Every ``arm_hz / base_hz``-th tick the fast loop publishes
its state (q, the latest request and, once the application gave one, the newest terrain
estimate) for the remote stabilizer.

Key expressions: ``steadyarm/<robot>/model`` (remote -> robot) and ``steadyarm/<robot>/state``
(robot -> remote). Sessions are Zenoh peers with multicast scouting off: each side is told the
endpoint (the remote side listens on it, the robot connects to it). Messages are sent "express"
(not batched) at the real-time priority, dropped rather than queued under congestion: a late
model is worth less than the next one.
"""

from __future__ import annotations

import json
import threading
import time
from typing import Any

import numpy as np

from steadyarm.controller import ArmController
from steadyarm.errors import SteadyArmError
from steadyarm.limiter.torque_transmitter import ArmState
from steadyarm.realtime.base_loop import READY_TIMEOUT, BaseSide, take_update
from steadyarm.realtime.channel import MODEL_CAPACITY, SeqlockChannel
from steadyarm.realtime.config import ControllerSpec, RealtimeConfig
from steadyarm.realtime.ground import Grounds, ground_rows
from steadyarm.realtime.stats import LoopStats
from steadyarm.realtime.wire import (
    KIND_FAULT,
    KIND_MODEL,
    WireDecoder,
    WireEncoder,
    drop_counts,
    stance_id,
)
from steadyarm.stabilizer.storage import StoredModel

RETRY = {"period_init_ms": 50, "period_max_ms": 500, "period_increase_factor": 2}
"""How the robot side retries the connection to the remote side."""


def model_key(robot: str) -> str:
    """The key expression a robot's models are published on."""
    return f"steadyarm/{robot}/model"


def state_key(robot: str) -> str:
    """The key expression a robot's state is published on."""
    return f"steadyarm/{robot}/state"


def open_session(listen: str | None = None, connect: str | None = None) -> Any:
    """A Zenoh peer session listening on and/or connecting to the given endpoints.

    Raises:
        SteadyArmError: Zenoh is not installed or the session cannot be opened (e.g. the
            endpoint is taken or cannot be reached).
    """
    try:
        import zenoh
    except ImportError as e:
        raise SteadyArmError(
            "the zenoh transport needs eclipse-zenoh: pip install 'steadyarm[remote]'"
        ) from e
    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps("peer"))
    conf.insert_json5("scouting/multicast/enabled", "false")
    if listen is not None:
        conf.insert_json5("listen/endpoints", json.dumps([listen]))
    if connect is not None:
        conf.insert_json5("connect/endpoints", json.dumps([connect]))
        # keep trying the remote side (it may start after the robot, or restart) every 50 ms
        # at first, backing off to 0.5 s; Zenoh's default backs off to 4 s
        conf.insert_json5("connect/retry", json.dumps(RETRY))
    try:
        return zenoh.open(conf)
    except Exception as e:  # zenoh raises its own ZError
        raise SteadyArmError(f"zenoh session on {listen or connect} did not open: {e}") from e


def declare_fast_publisher(session: Any, key: str) -> Any:
    """A publisher on ``key``: express, real-time priority, dropping under congestion."""
    import zenoh

    return session.declare_publisher(
        key,
        congestion_control=zenoh.CongestionControl.DROP,
        priority=zenoh.Priority.REAL_TIME,
        express=True,
    )


class SlotSubscriber:
    """A subscriber that leaves each received payload in a seqlock slot, newest only."""

    def __init__(self, session: Any, key: str, capacity: int) -> None:
        """Subscribe to ``key``; payloads over ``capacity`` bytes are counted and not kept."""
        self.channel = SeqlockChannel(bytearray(SeqlockChannel.size(capacity)), capacity)
        self.received = 0
        self.too_large = 0
        self.last_arrival = 0.0  # perf_counter of the last payload [s]
        self.arrived = threading.Event()  # set on each payload, for a reader that waits
        self._lock = threading.Lock()  # the seqlock has one writer: Zenoh's threads take turns
        self._sub = session.declare_subscriber(key, self._on_sample)

    def _on_sample(self, sample: Any) -> None:
        data = sample.payload.to_bytes()
        with self._lock:
            self.last_arrival = time.perf_counter()
            self.received += 1
            if not self.channel.write(data):
                self.too_large += 1
        self.arrived.set()

    def undeclare(self) -> None:
        """Stop receiving."""
        self._sub.undeclare()


class ZenohBase(BaseSide):
    """The robot's side of a remote base stabilizer (``base_mode="zenoh"``)."""

    def __init__(self, spec: ControllerSpec, cfg: RealtimeConfig, robot: str) -> None:
        """Connect to ``cfg.endpoint``, subscribe to ``robot``'s models, publish its state.

        Raises:
            SteadyArmError: The Zenoh session did not open.
        """
        self.cfg = cfg
        sid = stance_id(spec)
        self._session = open_session(connect=cfg.endpoint)
        self._models = SlotSubscriber(self._session, model_key(robot), MODEL_CAPACITY)
        self._state_pub = declare_fast_publisher(self._session, state_key(robot))
        self._encoder = WireEncoder(robot, sid)
        self.decoder = WireDecoder(robot, sid, (KIND_MODEL, KIND_FAULT))
        self._every = max(1, round(cfg.arm_hz / cfg.base_hz))  # arm ticks per state message
        self._tick = 0
        self._q: np.ndarray | None = None
        self._t = 0.0
        self._first: tuple[StoredModel | None, tuple[float, str] | None] | None = None
        self._ground: tuple[int, np.ndarray] | None = None  # generation, rows
        self.updates = 0
        self.closed = False

    @property
    def torn_reads(self) -> int:  # type: ignore[override]
        """Seqlock reads of model messages thrown away [-]."""
        return self._models.channel.torn_reads

    def warm_up(self, state: ArmState, request: np.ndarray) -> None:
        """Send the state until the first model is back (the remote side may start later).

        Raises:
            SteadyArmError: No model after :data:`~steadyarm.realtime.base_loop.READY_TIMEOUT`.
        """
        deadline = time.perf_counter() + READY_TIMEOUT
        while self._first is None:
            self._publish_state(0.0, state.q, request)
            time.sleep(0.02)
            data = self._models.channel.read()
            if data is not None:
                self._first = self.decoder.update(data)
            if time.perf_counter() > deadline:
                raise SteadyArmError(
                    f"no model from serve-base at {self.cfg.endpoint} after {READY_TIMEOUT} s"
                )

    def _publish_state(self, t: float, q: np.ndarray, request: np.ndarray | None) -> None:
        self._state_pub.put(self._encoder.state(t, q, request, self._ground))

    def share_ground(self, grounds: Grounds) -> None:
        """Send ``grounds`` (the next generation) in every state message from now on.

        Those are :data:`~steadyarm.realtime.wire.KIND_STATE_GROUND` messages: a
        ``serve-base`` from before them drops them (``dropped {'kind': ...}``).
        """
        generation = 1 if self._ground is None else self._ground[0] + 1
        self._ground = (generation, ground_rows(grounds))

    def share(self, q: np.ndarray, t: float) -> None:
        """Keep ``q`` until :meth:`share_request` sends both."""
        self._q, self._t = q, t

    def share_request(self, request: np.ndarray) -> None:
        """Publish the newest configuration and ``request`` every base period's worth of ticks."""
        self._tick += 1
        if self._tick >= self._every and self._q is not None:
            self._tick = 0
            self._publish_state(self._t, self._q, request if request.ndim == 1 else None)

    def poll(self, ctrl: ArmController) -> None:
        """Take over the newest received model (or fault notice) that passes every check."""
        if self._first is not None:  # the warm-up's model
            ctrl.receive_base_update(*self._first)
            self._first = None
            self.updates += 1
            return
        self.updates += take_update(ctrl, self.decoder, self._models.channel.read())

    def finish(self, wall: float) -> tuple[LoopStats, dict[str, int], str]:
        """The base loop's timing is the remote side's: only the drops are known here."""
        drops = drop_counts(self.decoder)
        if self._models.too_large:
            drops["dropped_too_large"] = self._models.too_large
        return LoopStats.empty("base", self.cfg.base_hz, wall), drops, ""

    def close(self) -> None:
        """Close the Zenoh session (idempotent)."""
        if not self.closed:
            self.closed = True
            self._models.undeclare()
            self._session.close()
