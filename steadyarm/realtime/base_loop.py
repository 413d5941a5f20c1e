r"""The base stabilizer (~200 Hz) beside the fast loop, in a thread or in its own process.

The base stabilizer [0035]-[0044] runs at its own rate with its own
:class:`~steadyarm.controller.ArmController` (and its own Pinocchio data: the two loops never
share a ``pin.Data``). The fast loop sees it through :class:`BaseSide`; there are two:

* :class:`ProcessBase` (``base_mode="process"``, default): a ``spawn``-ed process. The two
  processes exchange data through two :class:`~steadyarm.realtime.channel.SeqlockChannel`\ s in
  shared memory: arm state and request towards the base,
  :class:`~steadyarm.stabilizer.storage.StoredModel`\ s (or fault notices) back in the wire
  format of :mod:`steadyarm.realtime.wire` (the one the Zenoh transport uses);
* :class:`ThreadBase` (``base_mode="thread"``): a thread that publishes into the arm limiter's
  :class:`~steadyarm.stabilizer.storage.TorqueStorage` directly (its reference swap).

Why a process by default (measured, ``benchmarks/realtime_60s.py``, spot-arm, 2-core VM shared
with other jobs, load average 1-4): a base tick is 1-2 ms (p99 up to 7 ms) of mostly
Python-level work that holds the GIL. In a thread it delays the 1 kHz loop whenever it holds the
interpreter when the fast loop wakes (up to the switch interval, 5 ms by default): 60 s with the
contact path every tick gave 26 % arm deadline misses and 1,680 base misses in a thread, 24 %
with a 0.1 ms switch interval, 22 % and 957 in a process; the misses left in a process come from
the machine's other load, and with SCHED_FIFO (``priority``) the process split gave 0.9 % arm
misses (p99 0.99 ms, p99.9 1.32 ms) and no base miss. A process costs the fast loop the
decoding of one entry (spot-arm: 18 kB, 90 us; a pickle of it was 88 kB, 93 us to load, and
125 us instead of 37 us to make on the base side) every 5 ms.
"""

from __future__ import annotations

import multiprocessing as mp
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any, NamedTuple

import numpy as np

from steadyarm.controller import ArmController, BaseUpdate
from steadyarm.errors import SteadyArmError
from steadyarm.limiter.torque_transmitter import ArmState
from steadyarm.realtime.channel import MODEL_CAPACITY, SeqlockChannel, StateCodec
from steadyarm.realtime.config import ControllerSpec, RealtimeConfig
from steadyarm.realtime.ground import Grounds, grounds_from_rows
from steadyarm.realtime.os_grants import resolve_cpus, set_affinity
from steadyarm.realtime.pacing import BASE_SPIN, Slots, get_sched, is_fifo, set_fifo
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

READY_TIMEOUT = 120.0
"""Time for the base process to import, load the robot and build its first model [s]."""

GroundEntry = tuple[int, Grounds]  # generation (1, 2, ...), one ground per foot


class Sample(NamedTuple):
    """What a base tick runs on.

    Attributes:
        q: Configuration (nq,).
        request: The latest requested arm torques (n_arm,) [N m], or None.
        ground: The newest ground from the application with its generation, None if none.
    """

    q: np.ndarray
    request: np.ndarray | None
    ground: GroundEntry | None = None


Publish = Callable[[BaseUpdate, StoredModel | None], None]
Samples = tuple[np.ndarray, np.ndarray, int]  # compute [s], start lateness [s], skipped slots


class BaseSide:
    """The base stabilizer loop as the fast loop sees it."""

    updates: int = 0
    torn_reads: int = 0
    priority_granted: bool = False
    cpus_granted: tuple[int, ...] | None = None  # the base loop's CPUs, None: not pinned
    cpus_refused: str = ""  # why the base loop's CPUs were not set, "" if they were

    def warm_up(self, state: ArmState, request: np.ndarray) -> None:
        """Build the first model (the slow, cold build) before the clock starts."""

    def start(self, t0: float, t_end: float) -> None:
        """Start the loop with slots from ``t0`` to ``t_end`` on ``perf_counter`` [s]."""

    def share(self, q: np.ndarray, t: float) -> None:
        """Leave the newest configuration (and its run time [s]) for the base loop."""

    def share_request(self, request: np.ndarray) -> None:
        """Leave the newest request [N m] for the base loop."""

    def share_ground(self, grounds: Grounds) -> None:
        """Leave a new terrain estimate (one checked ground per foot) for the base loop.

        The base loop passes it to ``base_tick(..., ground=...)`` once, at its next tick; it
        stays the stance's ground until the next one. Sent with the next :meth:`share_request`.
        """

    def poll(self, ctrl: ArmController) -> None:
        """Take over a new base update, if any, without waiting."""

    def finish(self, wall: float) -> tuple[LoopStats, dict[str, int], str]:
        """Stop the loop after a run of ``wall`` [s]; its stats, base faults and error text."""
        raise NotImplementedError

    def close(self) -> None:
        """Release everything (idempotent)."""


def take_update(ctrl: ArmController, decoder: WireDecoder, data: bytes | None) -> int:
    """Hand a received model message (None: nothing new) to ``ctrl`` if it passes the checks.

    Returns:
        1 when it was taken, else 0 (a drop is counted by ``decoder``); never raises.
    """
    if data is None:
        return 0
    result = decoder.update(data)
    if result is None:
        return 0
    ctrl.receive_base_update(*result)
    return 1


def base_tick(
    ctrl: ArmController, sample: Sample, t: float, publish: Publish, ground: Grounds | None = None
) -> None:
    """One base tick at run time ``t`` [s] on ``sample``; its result goes to ``publish``.

    ``ground``: a new ground for this tick on (None keeps the last one).
    """
    update = ctrl.base_tick(sample.q, sample.request, t=t, ground=ground)
    publish(update, ctrl.storage.latest() if update.fault is None else None)


def base_loop(
    ctrl: ArmController,
    slots: Slots,
    latest: Callable[[], Sample | None],
    publish: Publish,
    stop: Callable[[], bool],
) -> Samples:
    """The base stabilizer on ``slots``: per slot, a base tick on the newest sample, published.

    A sample's ground is passed to the tick when its generation is new.

    Args:
        ctrl: The base loop's own controller.
        slots: Its tick slots.
        latest: The newest configuration and request, None before the first.
        publish: Where each tick's update (and stored entry, None on a fault) goes.
        stop: True when the loop is to end before its last slot.

    Returns:
        Compute times [s], start lateness [s] and skipped slots.
    """
    compute: list[float] = []
    lateness: list[float] = []
    applied = 0  # generation of the last ground passed on
    while not stop():
        slot = slots.wait(BASE_SPIN)
        if slot is None:
            break
        scheduled, start = slot
        sample = latest()
        if sample is not None:
            ground = None
            if sample.ground is not None and sample.ground[0] != applied:
                applied, ground = sample.ground
            base_tick(ctrl, sample, start - slots.t0, publish, ground)
            end = time.perf_counter()
            compute.append(end - start)
            lateness.append(start - scheduled)
        else:
            end = time.perf_counter()
        slots.advance(end)
    return np.array(compute), np.array(lateness), slots.skipped


class ThreadBase(BaseSide):
    """The base stabilizer in a thread, publishing straight into the fast controller's storage."""

    def __init__(self, spec: ControllerSpec, fast: ArmController, cfg: RealtimeConfig) -> None:
        """Build the base loop's controller (its own robot: its own Pinocchio data)."""
        self.cfg = cfg
        self.ctrl = spec.build()
        self.fast = fast
        self._latest_q: tuple[np.ndarray, float] | None = None
        self._latest_request: np.ndarray | None = None
        self._latest_ground: GroundEntry | None = None
        self._stop = False
        self._result: Samples | None = None
        self._error = ""
        self._thread: threading.Thread | None = None
        self.updates = 0

    def warm_up(self, state: ArmState, request: np.ndarray) -> None:
        """Build the first model in the calling thread (on the ground shared before, if any)."""
        ground = self._latest_ground
        sample = Sample(state.q, request, ground)
        base_tick(self.ctrl, sample, 0.0, self._publish, None if ground is None else ground[1])

    def _publish(self, update: BaseUpdate, entry: StoredModel | None) -> None:
        fault = None if update.fault is None else (update.time, update.fault)
        self.fast.receive_base_update(entry, fault)
        self.updates += 1

    def _latest(self) -> Sample | None:
        s = self._latest_q
        return None if s is None else Sample(s[0], self._latest_request, self._latest_ground)

    def start(self, t0: float, t_end: float) -> None:
        """Start the thread (it inherits the calling thread's scheduling policy)."""
        self.priority_granted = is_fifo(get_sched())
        slots = Slots(t0, t_end, self.cfg.base_hz)

        def target() -> None:
            self.cpus_granted, self.cpus_refused = pin_base(self.cfg)
            try:
                self._result = base_loop(
                    self.ctrl, slots, self._latest, self._publish, lambda: self._stop
                )
            except Exception as e:  # reported, never raised into the fast loop
                self._error = repr(e)

        self._thread = threading.Thread(target=target, name="steadyarm-base", daemon=True)
        self._thread.start()

    def share(self, q: np.ndarray, t: float) -> None:
        """Leave ``q`` by one reference swap."""
        self._latest_q = (q, t)

    def share_request(self, request: np.ndarray) -> None:
        """Leave ``request`` by one reference swap."""
        self._latest_request = request

    def share_ground(self, grounds: Grounds) -> None:
        """Leave ``grounds`` (with the next generation) by one reference swap."""
        previous = self._latest_ground
        self._latest_ground = (1 if previous is None else previous[0] + 1, grounds)

    def finish(self, wall: float) -> tuple[LoopStats, dict[str, int], str]:
        """Stop and join the thread."""
        self._stop = True
        if self._thread is not None:
            self._thread.join(timeout=10.0)
        compute, lateness, skipped = self._result or (np.zeros(0), np.zeros(0), 0)
        stats = LoopStats.from_samples("base", self.cfg.base_hz, compute, lateness, skipped, wall)
        return stats, dict(self.ctrl.diagnostics.base_faults), self._error

    def close(self) -> None:
        """Ask the thread to stop."""
        self._stop = True


@dataclass(frozen=True)
class _Link:
    """What the fast loop and the base process share (handed to the process when spawned).

    Attributes:
        robot: The robot's name (in every model message).
        stance: :func:`~steadyarm.realtime.wire.stance_id` of the spec.
        nq: Configuration size [-].
        n_arm: Arm joints [-].
        n_feet: Configured feet [-].
        state_raw: Shared bytes of the state channel (fast loop -> base).
        model_raw: Shared bytes of the model channel (base -> fast loop).
        times: Shared ``[t0, t_end]`` on ``perf_counter`` [s].
        stop: Event: end the loop.
        ready: Event: the first model is built.
        go: Event: ``times`` are set, start.
        conn: The base's end of the pipe for its result.
    """

    robot: str
    stance: int
    nq: int
    n_arm: int
    n_feet: int
    state_raw: Any
    model_raw: Any
    times: Any
    stop: Any
    ready: Any
    go: Any
    conn: Connection


class ProcessBase(BaseSide):
    """The base stabilizer in a spawned process, talking through two seqlock channels."""

    def __init__(
        self,
        spec: ControllerSpec,
        cfg: RealtimeConfig,
        robot: str,
        nq: int,
        n_arm: int,
        n_feet: int,
    ) -> None:
        """Start the process; it loads the robot (named ``robot``) and builds its controller.

        ``nq``, ``n_arm``, ``n_feet``: the robot's configuration size, arm joints and
        configured feet [-] (the state channel's size).
        """
        self.cfg = cfg
        self.decoder = WireDecoder(robot, stance_id(spec), (KIND_MODEL, KIND_FAULT))
        self._codec = StateCodec(nq, n_arm, n_feet)
        self._generation = 0
        ctx = mp.get_context("spawn")  # no fork of a process with MuJoCo, threads and locks
        self._state_chan, state_raw = SeqlockChannel.create(self._codec.size, ctx)
        self._model_chan, model_raw = SeqlockChannel.create(MODEL_CAPACITY, ctx)
        self._stop, self._ready, self._go = ctx.Event(), ctx.Event(), ctx.Event()
        self._times = ctx.RawArray("d", 2)
        self._conn, child = ctx.Pipe()
        link = _Link(
            robot,
            stance_id(spec),
            nq,
            n_arm,
            n_feet,
            state_raw,
            model_raw,
            self._times,
            self._stop,
            self._ready,
            self._go,
            child,
        )
        self._proc = ctx.Process(
            target=base_process_main, args=(spec, cfg, link), name="steadyarm-base", daemon=True
        )
        self._proc.start()
        child.close()
        self._q: np.ndarray | None = None
        self._t = 0.0
        self.updates = 0

    @property
    def torn_reads(self) -> int:  # type: ignore[override]
        """Seqlock reads of model entries thrown away [-]."""
        return self._model_chan.torn_reads

    def warm_up(self, state: ArmState, request: np.ndarray) -> None:
        """Give the process its first state and wait until it has built its first model.

        Raises:
            SteadyArmError: The process died or was not ready after :data:`READY_TIMEOUT`.
        """
        self.share(state.q, 0.0)
        self.share_request(request)
        deadline = time.perf_counter() + READY_TIMEOUT
        while not self._ready.wait(0.1):
            if not self._proc.is_alive():
                raise SteadyArmError(f"base stabilizer process died (exit {self._proc.exitcode})")
            if time.perf_counter() > deadline:
                raise SteadyArmError(f"base stabilizer process not ready after {READY_TIMEOUT} s")

    def start(self, t0: float, t_end: float) -> None:
        """Hand the process its slots and let it go."""
        self._times[0], self._times[1] = t0, t_end
        self._go.set()

    def share(self, q: np.ndarray, t: float) -> None:
        """Keep ``q`` until :meth:`share_request` sends both."""
        self._q, self._t = q, t

    def share_request(self, request: np.ndarray) -> None:
        """Send the newest configuration and ``request`` through the state channel."""
        self._state_chan.write(self._codec.encode(self._t, self._q, request))

    def share_ground(self, grounds: Grounds) -> None:
        """Put ``grounds`` (the next generation) into every state message from now on."""
        self._generation += 1
        self._codec.set_ground(self._generation, grounds)

    def poll(self, ctrl: ArmController) -> None:
        """Take over the newest complete model message, if there is a new one."""
        self.updates += take_update(ctrl, self.decoder, self._model_chan.read())

    def finish(self, wall: float) -> tuple[LoopStats, dict[str, int], str]:
        """Stop the process and collect its samples, faults and error."""
        self._stop.set()
        self._go.set()
        result: Any = None
        if self._conn.poll(30.0):
            try:
                result = self._conn.recv()
            except (EOFError, OSError):
                result = None
        self._proc.join(timeout=10.0)
        if result is None:
            stats = LoopStats.empty("base", self.cfg.base_hz, wall)
            return stats, {}, f"base process gave no result (exit {self._proc.exitcode})"
        compute, lateness, skipped, faults, error, self.priority_granted, pinned = result
        self.cpus_granted, self.cpus_refused = pinned
        stats = LoopStats.from_samples("base", self.cfg.base_hz, compute, lateness, skipped, wall)
        return stats, {**faults, **drop_counts(self.decoder)}, error

    def close(self) -> None:
        """Stop the process (terminated if it does not end) and close the pipe."""
        self._stop.set()
        self._go.set()
        if self._proc.is_alive():
            self._proc.join(timeout=5.0)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(timeout=5.0)
        self._conn.close()


class _ProcessEnd:
    """The base process's ends of the two channels."""

    def __init__(self, link: _Link) -> None:
        self._codec = StateCodec(link.nq, link.n_arm, link.n_feet)
        self._state_chan = SeqlockChannel(link.state_raw, self._codec.size)
        self._model_chan = SeqlockChannel(link.model_raw, MODEL_CAPACITY)
        self._encoder = WireEncoder(link.robot, link.stance)
        self._cache: Sample | None = None
        self._ground: GroundEntry | None = None
        self._seen = 0  # generation of the last ground received
        self.ground_invalid = 0  # grounds received that did not make a ground [-]

    def latest(self) -> Sample | None:
        """The newest state sent, None before the first; its ground rebuilt when it is new."""
        data = self._state_chan.read()
        if data is not None:
            msg = self._codec.decode(data)
            if msg.ground is not None and msg.generation != self._seen:
                self._seen = msg.generation
                try:
                    self._ground = (msg.generation, grounds_from_rows(msg.ground))
                except Exception:  # checked by the fast loop: only a corrupted one gets here
                    self.ground_invalid += 1
            self._cache = Sample(msg.q, msg.request, self._ground)
        return self._cache

    def publish(self, update: BaseUpdate, entry: StoredModel | None) -> None:
        """Send the update; a fault notice when its entry does not fit the channel."""
        if not self._model_chan.write(self._encoder.update(update, entry)):
            self._model_chan.write(self._encoder.fault(update.time, "payload_too_large"))


def pin_base(cfg: RealtimeConfig) -> tuple[tuple[int, ...] | None, str]:
    """Put the calling (base loop's) thread on its CPUs (``cfg.base_cpus`` resolved).

    Returns:
        The CPUs set (None when none are asked for or the OS refused) and the refusal ("").
    """
    cpus = resolve_cpus(cfg.cpus, cfg.base_cpus)
    if cpus is None:
        return None, ""
    why = set_affinity(cpus)
    return (None, f"base_cpus {list(cpus)}: {why}") if why else (cpus, "")


def base_process_main(spec: ControllerSpec, cfg: RealtimeConfig, link: _Link) -> None:
    """Entry point of the base stabilizer process (top level so that ``spawn`` can import it).

    Builds the first model, reports ready, waits for the start, runs :func:`base_loop` (at
    SCHED_FIFO one below the fast loop with a ``priority``) and sends its samples back.
    """
    error = ""
    samples: Samples = (np.zeros(0), np.zeros(0), 0)
    ctrl: ArmController | None = None
    granted = False
    pinned: tuple[tuple[int, ...] | None, str] = (None, "")
    end: _ProcessEnd | None = None
    try:
        end = _ProcessEnd(link)
        ctrl = spec.build()
        for _ in range(1000):  # the first state from the fast loop
            if end.latest() is not None:
                break
            time.sleep(0.01)
        sample = end.latest()
        if sample is not None:
            ground = None if sample.ground is None else sample.ground[1]
            base_tick(ctrl, sample, 0.0, end.publish, ground)
        link.ready.set()
        link.go.wait()
        if cfg.priority is not None:  # below the fast loop, above everything else
            granted = set_fifo(max(1, cfg.priority - 1))
        pinned = pin_base(cfg)
        if not link.stop.is_set():
            slots = Slots(link.times[0], link.times[1], cfg.base_hz)
            samples = base_loop(ctrl, slots, end.latest, end.publish, link.stop.is_set)
    except Exception as e:  # reported to the parent
        error = repr(e)
        link.ready.set()
    faults = dict(ctrl.diagnostics.base_faults) if ctrl is not None else {}
    if end is not None and end.ground_invalid:
        faults["ground_invalid"] = end.ground_invalid
    try:
        link.conn.send((*samples, faults, error, granted, pinned))
    except (OSError, BrokenPipeError):
        pass
    link.conn.close()
