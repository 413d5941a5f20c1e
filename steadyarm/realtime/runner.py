"""Real-time runner: the arm limiter (~1 kHz) in the calling thread, the base stabilizer beside it.

The arm limiter runs against an :class:`~steadyarm.limiter.torque_transmitter.ArmInterface`
backend (the MuJoCo scene of :mod:`steadyarm.realtime.mujoco_backend` or
:class:`~steadyarm.realtime.log_backend.LogBackend`) and sends every tick's torques through a
:class:`~steadyarm.limiter.torque_transmitter.TorqueTransmitter` [0058]. The base stabilizer
runs at its own rate in a process or a thread (:mod:`steadyarm.realtime.base_loop`), both
paced on one clock (:mod:`steadyarm.realtime.pacing`); the report is
:class:`~steadyarm.realtime.stats.RealtimeReport`.

A fast-loop tick: read the arm's state, leave it for the base loop (with a new terrain estimate
when the application's ground source gives one, :mod:`steadyarm.realtime.ground`), take over a
new base update if there is one, ask the application for its request, ``arm_tick``, send. By
default the fast loop busy-waits between ticks instead of sleeping (see
:class:`~steadyarm.realtime.config.RealtimeConfig`).
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from steadyarm.limiter.torque_transmitter import ArmInterface, ArmState, TorqueTransmitter
from steadyarm.realtime.base_loop import BaseSide, ProcessBase, ThreadBase
from steadyarm.realtime.config import ControllerSpec, RealtimeConfig
from steadyarm.realtime.ground import GroundFeed, GroundSource
from steadyarm.realtime.miss_probe import MissProbe, MissReport
from steadyarm.realtime.os_grants import Grants, resolve_cpus
from steadyarm.realtime.pacing import BASE_SPIN, Slots, realtime_section
from steadyarm.realtime.request_source import RequestSource
from steadyarm.realtime.stats import MODE_CODES, ArmSamples, LoopStats, RealtimeReport, percentiles
from steadyarm.robot import Robot

START_DELAY = 0.05
"""Time from the end of the warm-up to the first slot [s]: the base loop is started first."""
ZENOH_SWITCH_INTERVAL = 2e-4
"""Switch interval of a zenoh-mode run [s]. The fast loop busy-waits holding the interpreter
lock; the subscriber's callback that copies a received model needs it, and with Python's 5 ms
it waited up to 5 ms. Measured, 20 s in MuJoCo, spot-arm, 2-core VM: busy-wait and 5 ms, 0.035 %
arm misses and 4 stale ticks; busy-wait and 0.2 ms, 0.010 % and none; sleeping until 0.3 ms
before each slot, 0.090 % (process mode in the same conditions: 0 %)."""


class _FastRun(NamedTuple):
    """What the fast loop did, beside its per-tick samples."""

    ticks: int
    adjusted: int
    all_finite: bool
    skipped: int
    wall: float
    grants: Grants
    misses: MissReport


class RealtimeRunner:
    """Runs the arm limiter against a backend and the base stabilizer beside it, in real time."""

    def __init__(
        self,
        spec: ControllerSpec,
        backend: ArmInterface,
        request: Callable[[Robot], RequestSource],
        config: RealtimeConfig | None = None,
        robot: Robot | None = None,
        ground: GroundSource | None = None,
    ) -> None:
        """Build the fast loop's controller (the base loop's is built when the run starts).

        Args:
            spec: How to build the robot and the controllers.
            backend: The arm (MuJoCo scene, log, hardware).
            request: Factory of the request source, given the fast loop's robot (a source
                that uses Pinocchio must use that robot's data, e.g.
                :class:`~steadyarm.realtime.request_source.ImpedanceRequest` or
                ``functools.partial(ImpedanceRequest, force=0.0)``).
            config: Rates and pacing; defaults when None.
            robot: The fast loop's robot; loaded from ``spec`` when None. Must not be the
                backend's or another loop's (each loop needs its own Pinocchio data).
            ground: The terrain estimate and the feet in swing: ``ground(state, t)`` of the arm
                state and the run time [s], called every arm tick in the fast loop (keep it
                short), returns None (unchanged), a :class:`~steadyarm.params.FootGround` for
                every foot or a list of one per configured foot (heights [m] in world z,
                normals in world axes; see :mod:`steadyarm.realtime.ground`). The base
                stabilizer uses each new one from its next tick on; until the first, the
                stance's ``ground``. None: the stance's ``ground`` throughout.

        Raises:
            ConfigError: The controller cannot be built from ``spec`` (e.g. an unknown
                observer), or ``ground`` is not callable.
        """
        self.spec = spec
        self.config = config or RealtimeConfig()
        self.backend = backend
        self.transmitter = TorqueTransmitter(backend)
        self.robot = robot if robot is not None else spec.load_robot()
        self.controller = spec.build(self.robot)
        self.request: RequestSource = request(self.robot)
        self.ground = None if ground is None else GroundFeed(ground, len(self.robot.feet))

    def run(self) -> RealtimeReport:
        """Run both loops for ``config.duration`` and report their timing.

        Raises:
            SteadyArmError: The base stabilizer process died or did not start.
            ConfigError: The ground source's first ground (at the warm-up) is not a ground.
        """
        load = os.getloadavg()
        state = self.backend.read_state()
        base = self._base_side()
        try:
            self._warm_up(base, state)
            return self._run(base, load)
        finally:
            base.close()

    def _base_side(self) -> BaseSide:
        if self.config.base_mode == "thread":
            return ThreadBase(self.spec, self.controller, self.config)
        if self.config.base_mode == "zenoh":
            from steadyarm.realtime.zenoh_transport import ZenohBase  # needs eclipse-zenoh

            return ZenohBase(self.spec, self.config, self.robot.name)
        robot = self.robot
        return ProcessBase(
            self.spec, self.config, robot.name, robot.model.nq, robot.n_arm, len(robot.feet)
        )

    def _warm_up(self, base: BaseSide, state: ArmState) -> None:
        """First model, then ``warmup_ticks`` arm ticks on ``state``; their faults forgotten.

        Raises:
            ConfigError: The ground source's first ground is not a ground per foot.
        """
        if self.ground is not None:
            grounds = self.ground.first(state)
            if grounds is not None:
                base.share_ground(grounds)
        base.warm_up(state, self._request(state, 0.0)[0])
        for _ in range(self.config.warmup_ticks):
            base.poll(self.controller)
            request, contact = self._request(state, 0.0)
            self.controller.arm_tick(state.q, state.dq, request, state.tau_measured, contact, t=0.0)
        self.controller.diagnostics.faults.clear()
        self.controller.reset_episode()

    def _request(self, state: ArmState, t: float) -> tuple[np.ndarray, bool | None]:
        try:
            return self.request(state, t)
        except Exception:  # the application failed: the limiter makes the torque safe
            return np.full(self.robot.n_arm, np.nan), True

    def _arm_spin(self) -> float:
        """Busy-wait of the fast loop before its slot [s]; inf: it never sleeps.

        It sleeps where spinning would starve something: a thread-mode base stabilizer (it
        needs the interpreter lock), or Linux's real-time throttling under SCHED_FIFO (a task
        that never sleeps is stopped 50 ms a second). The Zenoh subscriber's callback needs the
        lock too, but only for a copy: a short switch interval serves it (see
        :meth:`_switch_interval`).
        """
        cfg = self.config
        if cfg.spin is not None:
            return cfg.spin
        return BASE_SPIN if cfg.base_mode == "thread" or cfg.priority is not None else math.inf

    def _switch_interval(self) -> float | None:
        """The interpreter's switch interval for the run [s]; None keeps Python's.

        With ``base_mode="zenoh"`` and none configured: :data:`ZENOH_SWITCH_INTERVAL`.
        """
        cfg = self.config
        if cfg.switch_interval is None and cfg.base_mode == "zenoh":
            return ZENOH_SWITCH_INTERVAL
        return cfg.switch_interval

    def _run(self, base: BaseSide, load: tuple[float, float, float]) -> RealtimeReport:
        cfg = self.config
        samples = ArmSamples(math.ceil(cfg.duration * cfg.arm_hz) + 1, self.robot.n_arm, cfg.record)
        probe = MissProbe(1.0 / cfg.arm_hz, cfg.probe_misses)
        base_cpus = resolve_cpus(cfg.cpus, cfg.base_cpus)
        zenoh_priority = (
            max(1, cfg.priority - 1)
            if cfg.priority is not None and cfg.base_mode == "zenoh"
            else None
        )
        with realtime_section(
            self._switch_interval(),
            cfg.priority,
            cfg.cpus,
            base_cpus,
            cfg.lock_memory,
            zenoh_priority,
        ) as grants:
            t0 = time.perf_counter() + START_DELAY
            slots = Slots(t0, t0 + cfg.duration, cfg.arm_hz)
            base.start(t0, slots.t_end)
            probe.start(time.perf_counter())
            ticks, adjusted, all_finite = self._loop(base, slots, samples, probe)
            wall = time.perf_counter() - t0
            misses = probe.finish()
        fast = _FastRun(ticks, adjusted, all_finite, slots.skipped, wall, grants, misses)
        return self._report(base, samples, fast, load)

    def _loop(
        self, base: BaseSide, slots: Slots, samples: ArmSamples, probe: MissProbe
    ) -> tuple[int, int, bool]:
        """The fast loop on ``slots``, each tick's timing into ``samples``, misses to ``probe``.

        Returns:
            Ticks run, ticks that limited the request, whether every torque sent was finite.
        """
        ctrl, read_state = self.controller, self.backend.read_state
        transmit = self.transmitter.transmit
        period, spin, t0 = slots.period, self._arm_spin(), slots.t0
        unknown_mode = MODE_CODES["safe"]
        compute, lateness = samples.compute, samples.lateness
        tick_time, backend_time = samples.arm_tick, samples.backend
        modes, taus, capacity = samples.modes, samples.taus, len(samples)
        all_finite, adjusted, last_time, n = True, 0, math.nan, 0
        after_tick = probe.after_tick if probe.active else None
        ground = None if self.ground is None else self.ground.poll
        share_ground = base.share_ground
        while n < capacity:
            slot = slots.wait(spin)
            if slot is None:
                break
            scheduled, start = slot
            t = start - t0
            state = read_state()
            r1 = time.perf_counter()
            base.share(state.q, t)
            if ground is not None:
                grounds = ground(state, t)
                if grounds is not None:
                    share_ground(grounds)
            base.poll(ctrl)
            request, contact = self._request(state, t)
            base.share_request(request)
            dt = state.time - last_time
            if not dt > 0.0:
                dt = period
            last_time = state.time
            a0 = time.perf_counter()
            cmd = ctrl.arm_tick(state.q, state.dq, request, state.tau_measured, contact, t=t, dt=dt)
            a1 = time.perf_counter()
            transmit(cmd.tau)
            end = time.perf_counter()
            if not np.all(np.isfinite(cmd.tau)):
                all_finite = False
            adjusted += cmd.adjusted
            compute[n] = end - start
            lateness[n] = start - scheduled
            tick_time[n] = a1 - a0
            backend_time[n] = (r1 - start) + (end - a1)
            modes[n] = MODE_CODES.get(cmd.mode, unknown_mode)
            if taus is not None:
                taus[n] = cmd.tau
            if after_tick is not None:
                after_tick(n, t, scheduled, start, end, spin)
            n += 1
            slots.advance(end)
        return n, adjusted, all_finite

    def _report(
        self,
        base: BaseSide,
        samples: ArmSamples,
        fast: _FastRun,
        load: tuple[float, float, float],
    ) -> RealtimeReport:
        """Stop the base loop and put both loops' numbers together."""
        cfg, n = self.config, fast.ticks
        base_stats, base_faults, base_error = base.finish(fast.wall)
        grants = fast.grants
        if cfg.base_mode != "zenoh":  # the base loop's own CPUs, as it set them
            grants = dataclasses.replace(
                grants,
                base_priority=base.priority_granted,
                base_cpus=base.cpus_granted,
                refused=grants.refused + ((base.cpus_refused,) if base.cpus_refused else ()),
            )
        arm_stats = LoopStats.from_samples(
            "arm", cfg.arm_hz, samples.compute[:n], samples.lateness[:n], fast.skipped, fast.wall
        )
        info = getattr(self.backend, "info", None)
        return RealtimeReport(
            config=cfg,
            arm=arm_stats,
            base=base_stats,
            arm_tick_s=percentiles(samples.arm_tick[:n]),
            backend_s=percentiles(samples.backend[:n]),
            base_updates=base.updates,
            torn_reads=base.torn_reads,
            base_faults=base_faults,
            faults=dict(self.controller.diagnostics.faults),
            modes=samples.mode_counts(n),
            adjusted=fast.adjusted,
            all_finite=fast.all_finite,
            priority_granted=grants.priority,
            base_priority_granted=grants.base_priority,
            load_average=(load[0], load[1], load[2]),
            wall_s=fast.wall,
            backend_info=info() if callable(info) else {},
            base_error=base_error,
            grants=grants,
            misses=fast.misses.with_parts(samples.arm_tick[:n], samples.backend[:n]),
            trace=samples.trace(n),
            ground={} if self.ground is None else self.ground.counts(),
        )
