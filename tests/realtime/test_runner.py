"""Real-time runner: both loops run, the storage handoff works, outputs are finite, report fields.

Short runs (0.3 s); no assertion on timing, which depends on the machine.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np

from steadyarm.realtime import (
    ControllerSpec,
    ImpedanceRequest,
    LogBackend,
    RealtimeConfig,
    RealtimeReport,
    RealtimeRunner,
    save_log,
)
from tests.realtime.logs import ROBOT, log_arrays

SPEC = ControllerSpec()
CONTACT_REQUEST = functools.partial(ImpedanceRequest, contact=True, force=40.0)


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


def test_every_torque_goes_through_the_transmitter() -> None:
    """The transmitter [0058] sent the last tick's torque, the one the backend got."""
    backend = LogBackend(log_arrays())
    config = RealtimeConfig(duration=0.05, base_mode="thread", record=True)
    runner = RealtimeRunner(SPEC, backend, CONTACT_REQUEST, config)
    report = runner.run()
    sent = runner.transmitter.last_sent
    assert sent is not None and backend.last_sent is not None
    np.testing.assert_array_equal(sent, backend.last_sent)
    np.testing.assert_array_equal(sent, report.trace["tau"][-1])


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
    spec = ControllerSpec.from_fields(friction=0.6, min_normal_force=400.0)
    backend = LogBackend(log_arrays())
    report = RealtimeRunner(spec, backend, CONTACT_REQUEST, RealtimeConfig(duration=0.3)).run()
    assert report.base_faults.get("no_allowable_set", 0) > 0
    assert report.faults.get("no_allowable_set", 0) == report.arm.ticks
    assert report.modes == {"safe": report.arm.ticks} and report.all_finite
