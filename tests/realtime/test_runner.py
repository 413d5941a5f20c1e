"""Real-time runner: both loops run, the storage handoff works, outputs are finite, report fields.

Short runs (0.3 s); no assertion on timing, which depends on the machine.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np
import pytest

from steadyarm.errors import ConfigError
from steadyarm.realtime import (
    ControllerSpec,
    ImpedanceRequest,
    LogBackend,
    RealtimeConfig,
    RealtimeReport,
    RealtimeRunner,
    save_log,
)
from steadyarm.realtime.stats import MODE_CODES
from tests.realtime.grounds import N_FEET, NAN_GROUND, OFF_GROUND, SWING, ground_script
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


def test_thread_mode_ground_reaches_the_base_stabilizer() -> None:
    """A foot in swing shrinks the stance; a NaN ground is counted; off the ground is a fault."""
    backend = LogBackend(log_arrays())
    config = RealtimeConfig(duration=0.3, base_mode="thread", record=True)
    source = ground_script((0.05, SWING), (0.1, NAN_GROUND), (0.2, OFF_GROUND))
    runner = RealtimeRunner(SPEC, backend, CONTACT_REQUEST, config, ground=source)
    report = runner.run()
    assert report.ground == {"updates": 2, "dropped_invalid": 1}
    entry = runner.controller.storage.latest()  # the last good model: one foot in swing
    assert entry is not None and entry.time >= 0.05
    assert entry.base_set.foot_points.shape == (N_FEET - 1, 3)
    assert report.base_faults.get("no_allowable_set", 0) > 0  # from 0.2 s on
    assert report.trace["mode"][-1] == MODE_CODES["safe"]  # not standing: safe to the end
    assert report.all_finite and report.base_error == ""


def test_a_bad_ground_source_is_refused_before_the_run() -> None:
    """Not callable: refused when built; a bad first ground: refused at the warm-up."""
    backend = LogBackend(log_arrays())
    config = RealtimeConfig(duration=0.05, base_mode="thread")
    with pytest.raises(ConfigError, match="callable"):
        RealtimeRunner(SPEC, backend, CONTACT_REQUEST, config, ground=SWING)  # type: ignore[arg-type]
    runner = RealtimeRunner(SPEC, backend, CONTACT_REQUEST, config, ground=lambda s, t: SWING[:2])
    with pytest.raises(ConfigError, match="one ground per configured foot"):
        runner.run()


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
    source = ground_script((0.1, SWING), (0.15, NAN_GROUND))  # through the state channel
    runner = RealtimeRunner(SPEC, backend, CONTACT_REQUEST, config, ground=source)
    report = runner.run()
    check_report(report)
    assert report.torn_reads >= 0
    entry = runner.controller.storage.latest()
    assert entry is not None and entry.time >= 0.1
    assert entry.base_set.foot_points.shape == (N_FEET - 1, 3)  # the foot in swing is no support
    assert report.ground == {"updates": 1, "dropped_invalid": 1}
    assert "ground_invalid" not in report.base_faults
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
