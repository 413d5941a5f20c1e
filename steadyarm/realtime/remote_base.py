"""The remote side of ``base_mode="zenoh"``: the base stabilizer serving models over Zenoh [0033].

:class:`RemoteBase` listens on an endpoint, and each time the robot's state arrives (q and the
latest request, and the application's newest terrain estimate if it gave one:
:mod:`steadyarm.realtime.wire` state messages) it runs a base tick on the newest
one and publishes the result (a model message, or a fault notice). The robot sends its state at
its base rate, so the robot's clock paces the base stabilizer and a model is built as soon as
its state is there (ticking on a clock of its own would add up to a base period of waiting).
When the robot stops sending, nothing is published, and the robot's fast loop goes stale on
its own. Each model carries the robot's run time of the state it was built on, so the
fast loop's ``stale_after`` is measured on the robot's clock, network delay included.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from steadyarm.controller import BaseUpdate
from steadyarm.params import FootGround
from steadyarm.realtime.base_loop import Sample, base_tick
from steadyarm.realtime.config import ControllerSpec
from steadyarm.realtime.ground import Grounds, grounds_from_rows, per_foot
from steadyarm.realtime.wire import (
    KIND_STATE,
    KIND_STATE_GROUND,
    WireDecoder,
    WireEncoder,
    WireState,
    stance_id,
)
from steadyarm.realtime.zenoh_transport import (
    SlotSubscriber,
    declare_fast_publisher,
    model_key,
    open_session,
    state_key,
)
from steadyarm.stabilizer.storage import StoredModel

STATE_CAPACITY = 64 * 1024
"""Largest state message kept [B] (spot-arm's is 512 B)."""
WAIT = 0.1
"""Longest wait for a state before the stop condition is checked again [s]."""


@dataclass(frozen=True)
class ServeSummary:
    """What a :meth:`RemoteBase.serve` run did.

    Attributes:
        ticks: Base ticks run (one per new state) [-].
        published: Messages published (models and fault notices) [-].
        dropped: Received state messages dropped, by reason [-]; ``ground_invalid``: states
            whose new ground was not one ground per foot (the state was used, the ground kept).
        ground_updates: New grounds from the robot passed to the base stabilizer [-].
        compute_p50: Median base tick, encoding and publishing included [s].
        compute_p99: Its 99th percentile [s].
    """

    ticks: int
    published: int
    dropped: dict[str, int]
    compute_p50: float
    compute_p99: float
    ground_updates: int = 0


class RemoteBase:
    """The base stabilizer on its own computer, fed and read over Zenoh."""

    def __init__(self, spec: ControllerSpec, listen: str) -> None:
        """Build the controller from ``spec`` and listen on ``listen`` (e.g. ``tcp/0.0.0.0:7447``).

        Raises:
            ConfigError: The controller cannot be built from ``spec``.
            SteadyArmError: The Zenoh session did not open (e.g. the port is taken).
        """
        self.robot = spec.load_robot()
        self.ctrl = spec.build(self.robot)
        self.listen = listen
        name, sid = self.robot.name, stance_id(spec)
        self.stance_id = sid
        self._session = open_session(listen=listen)
        self._states = SlotSubscriber(self._session, state_key(name), STATE_CAPACITY)
        self._pub = declare_fast_publisher(self._session, model_key(name))
        self._encoder = WireEncoder(name, sid)
        self.decoder = WireDecoder(name, sid, (KIND_STATE, KIND_STATE_GROUND))
        self.published = 0
        self.ground_updates = 0
        self.ground_invalid = 0
        self._ground_seen = (0, 0)  # (robot's epoch, generation) of the last ground received
        # a robot that (re)starts has the stance's ground until it sends one
        self._stance_ground = per_foot(spec.stance.ground or FootGround(), len(self.robot.feet))

    def tick(self) -> bool:
        """A base tick on the newest state if there is a new valid one; True when it ran."""
        data = self._states.channel.read()
        state = None if data is None else self.decoder.state(data)
        if state is None:
            return False
        t, q, request = state.time, state.q, state.request
        if q.shape != (self.robot.model.nq,):
            self.decoder.dropped["malformed"] += 1
            return False
        if request is not None and request.shape != (self.robot.n_arm,):
            request = None
        base_tick(self.ctrl, Sample(q, request), t, self._publish, self._new_ground(state))
        return True

    def _new_ground(self, state: WireState) -> Grounds | None:
        """The ground for this tick; None keeps the last one.

        The state's ground if it is new and one per foot (else counted and not used); the
        stance's for a robot that (re)started (a new epoch) without one.
        """
        epoch = self.decoder.last[0]  # the state's sender
        restarted = epoch != self._ground_seen[0]
        if restarted:
            self._ground_seen = (epoch, 0)
        if state.ground is None or state.generation == self._ground_seen[1]:
            return self._stance_ground if restarted else None
        self._ground_seen = (epoch, state.generation)
        try:
            grounds = grounds_from_rows(state.ground)
        except Exception:  # not a ground: the state is still good
            grounds = ()
        if len(grounds) != len(self.robot.feet):
            self.ground_invalid += 1
            return self._stance_ground if restarted else None
        self.ground_updates += 1
        return grounds

    def _publish(self, update: BaseUpdate, entry: StoredModel | None) -> None:
        self._pub.put(self._encoder.update(update, entry))
        self.published += 1

    def serve(
        self, duration: float | None = None, stop: Callable[[], bool] | None = None
    ) -> ServeSummary:
        """Tick on each arriving state for ``duration`` [s] (None: until ``stop`` or Ctrl-C)."""
        end = time.perf_counter() + (np.inf if duration is None else duration)
        arrived = self._states.arrived
        compute: list[float] = []
        try:
            while (stop is None or not stop()) and time.perf_counter() < end:
                if not arrived.wait(WAIT):
                    continue
                arrived.clear()
                start = time.perf_counter()
                if self.tick():
                    compute.append(time.perf_counter() - start)
        except KeyboardInterrupt:
            pass
        p50, p99 = np.percentile(compute, [50, 99]) if compute else (np.nan, np.nan)
        dropped = {k: v for k, v in self.decoder.dropped.items() if v}
        if self.ground_invalid:
            dropped["ground_invalid"] = self.ground_invalid
        return ServeSummary(
            len(compute), self.published, dropped, float(p50), float(p99), self.ground_updates
        )

    def close(self) -> None:
        """Stop receiving and close the session."""
        self._states.undeclare()
        self._session.close()
