"""Real-time runner: both loops run, the storage handoff works, outputs are finite, report fields.

Short runs (0.3 s); no assertion on timing, which depends on the machine.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from pathlib import Path

import numpy as np
import pytest

from steadyarm import ConfigError, load_robot
from steadyarm.realtime import (
    ControllerSpec,
    ImpedanceRequest,
    LogBackend,
    LoopStats,
    RealtimeConfig,
    RealtimeReport,
    RealtimeRunner,
    SeqlockChannel,
    save_log,
    sleep_until,
)

ROBOT = load_robot("spot-arm")
Q0 = ROBOT.pose()
G0 = ROBOT.evaluate(Q0).gravity_torques.copy()
SPEC = ControllerSpec()
CONTACT_REQUEST = functools.partial(ImpedanceRequest, contact=True, force=40.0)


def log_arrays(n: int = 50) -> dict[str, np.ndarray]:
    """A log of the robot standing still at its default pose, 1 kHz."""
    return {
        "q": np.tile(Q0, (n, 1)),
        "dq": np.zeros((n, ROBOT.model.nv)),
        "tau_measured": np.tile(G0, (n, 1)),
        "t": 0.001 * np.arange(n),
    }


def check_report(report: RealtimeReport) -> None:
    """Both loops ran, the base handed over updates, every torque was finite."""
    assert report.arm.ticks > 0 and report.base.ticks > 0
    assert len(report.backend_s) == 3 and len(report.arm_tick_s) == 3
    assert report.base_updates > 1  # the warm-up model and at least one from the run
    assert report.all_finite
    assert report.base_error == ""
    assert sum(report.modes.values()) == report.arm.ticks
    for stats in (report.arm, report.base):
        assert len(stats.compute_s) == 3 and all(math.isfinite(x) for x in stats.compute_s)
        assert len(stats.lateness_s) == 3 and stats.deadline_misses >= 0
        assert stats.deadline_misses <= stats.ticks
    assert "arm" in report.summary() and "base" in report.summary()


def test_thread_mode_against_a_log(tmp_path: Path) -> None:
    """Base stabilizer in a thread, arm limiter against a replayed log: both loops ran."""
    path = save_log(tmp_path / "log.npz", **log_arrays())
    backend = LogBackend(path)
    config = RealtimeConfig(duration=0.3, base_mode="thread", record=True)
    runner = RealtimeRunner(SPEC, backend, CONTACT_REQUEST, config)
    report = runner.run()
    check_report(report)
    assert report.modes.get("contact", 0) > 0
    assert backend.sends == report.arm.ticks and backend.laps >= 1
    entry = runner.controller.storage.latest()
    assert entry is not None and entry.time > 0.0  # made during the run, not the warm-up
    assert report.trace["tau"].shape == (report.arm.ticks, ROBOT.n_arm)
    assert np.all(np.isfinite(report.trace["tau"]))


def test_process_mode_against_mujoco() -> None:
    """Base stabilizer in a process, arm limiter against MuJoCo: models come through the seqlock."""
    from steadyarm.realtime.mujoco_backend import MujocoBackend

    backend = MujocoBackend(SPEC.load_robot())
    config = RealtimeConfig(duration=0.3, base_mode="process")
    runner = RealtimeRunner(SPEC, backend, CONTACT_REQUEST, config)
    report = runner.run()
    check_report(report)
    assert report.torn_reads >= 0
    entry = runner.controller.storage.latest()
    assert entry is not None and entry.time > 0.0
    info = report.backend_info
    assert info["physics_steps"] >= report.arm.ticks and info["max_tilt_deg"] < 5.0


def test_base_faults_cross_the_process_boundary() -> None:
    """A base that cannot stand (min normal force 400 N) is reported and the arm held safe."""
    spec = ControllerSpec(controller={"friction": 0.6, "min_normal_force": 400.0})
    backend = LogBackend(log_arrays())
    report = RealtimeRunner(spec, backend, CONTACT_REQUEST, RealtimeConfig(duration=0.3)).run()
    assert report.base_faults.get("no_allowable_set", 0) > 0
    assert report.faults.get("no_allowable_set", 0) == report.arm.ticks
    assert report.modes == {"safe": report.arm.ticks} and report.all_finite


def test_seqlock_roundtrip_and_torn_reads() -> None:
    """Only complete, new messages are read; a slot being written or corrupted is skipped."""
    chan, raw = SeqlockChannel.create(64)
    reader = SeqlockChannel(raw, 64)
    assert reader.read() is None
    assert chan.write(b"first") and reader.read() == b"first"
    assert reader.read() is None  # nothing new
    assert chan.write(b"second") and chan.write(b"third")
    assert reader.read() == b"third"  # latest only
    assert not chan.write(b"x" * 65)  # too big: nothing written
    chan.write(b"fourth")
    header, payload = reader._slots[chan._written % 2]
    header[0] += 1  # the writer is inside the slot
    assert reader.read() is None and reader.torn_reads == 1
    header[0] += 1  # done, but the payload was changed under the reader (CRC mismatch)
    payload[0] ^= 0xFF
    assert reader.read() is None and reader.torn_reads == 2
    chan.write(b"fifth")
    assert reader.read() == b"fifth"


def test_loop_stats_count_misses() -> None:
    """A tick is a miss when its compute exceeds the period or it starts a period late."""
    compute = np.array([0.2e-3, 1.5e-3, 0.3e-3, 0.4e-3])
    lateness = np.array([0.0, 0.0, 2e-3, 0.1e-3])
    stats = LoopStats.from_samples("arm", 1000.0, compute, lateness, skipped=3, wall=0.004)
    assert (stats.ticks, stats.deadline_misses, stats.overruns, stats.late_starts) == (4, 2, 1, 1)
    assert stats.skipped == 3 and stats.compute_max_s == 1.5e-3
    assert stats.compute_s[0] == pytest.approx(0.35e-3)


def test_sleep_until_returns_at_or_after_the_deadline() -> None:
    """sleep_until never returns before its deadline (sleep, then spin)."""
    for spin in (0.0, 2e-4):
        deadline = time.perf_counter() + 2e-3
        assert sleep_until(deadline, spin) >= deadline


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"arm_hz": 0.0}, "arm_hz"),
        ({"base_hz": 2000.0}, "base_hz"),
        ({"duration": -1.0}, "duration"),
        ({"base_mode": "fiber"}, "base_mode"),
        ({"spin": 2e-3}, "spin"),
        ({"switch_interval": 0.0}, "switch_interval"),
        ({"priority": 100}, "priority"),
        ({"warmup_ticks": -1}, "warmup_ticks"),
    ],
)
def test_config_errors_name_the_field(kwargs: dict[str, object], field: str) -> None:
    """RealtimeConfig checks its fields when built."""
    with pytest.raises(ConfigError) as info:
        RealtimeConfig(**kwargs)  # type: ignore[arg-type]
    assert info.value.field == field


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"t": None}, "log.t"),
        ({"q": np.zeros((3, 3))}, "log.q"),
        ({"dq": np.full((50, ROBOT.model.nv), np.nan)}, "log.dq"),
        ({"t": np.zeros((0,))}, "log.t"),
    ],
)
def test_log_errors_name_the_field(change: dict[str, object], field: str) -> None:
    """A log with a missing, misshapen or non-finite array is refused naming it."""
    arrays: dict[str, object] = dict(log_arrays())
    arrays.update(change)
    arrays = {k: v for k, v in arrays.items() if v is not None}
    with pytest.raises(ConfigError) as info:
        LogBackend(arrays)  # type: ignore[arg-type]
    assert info.value.field == field


def test_log_replays_in_order_and_loops() -> None:
    """The log backend steps one sample per send and its time keeps growing across laps."""
    backend = LogBackend(log_arrays(3))
    times = []
    for _ in range(7):
        times.append(backend.read_state().time)
        backend.send(np.zeros(ROBOT.n_arm))
    assert np.all(np.diff(times) > 0) and backend.laps == 2


def test_report_is_frozen() -> None:
    """The report and its stats are frozen values."""
    stats = LoopStats.from_samples("base", 200.0, np.zeros(2), np.zeros(2), 0, 0.01)
    with pytest.raises(dataclasses.FrozenInstanceError):
        stats.ticks = 3  # type: ignore[misc]
