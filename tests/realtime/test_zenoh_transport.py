"""Models over Zenoh on loopback: ``steadyarm serve-base`` in a child process, the robot side here.

The robot side is the test's own process running a 1 kHz loop (:func:`fast_loop`) the way the
real-time runner does (share, poll, share the request, ``arm_tick``), so that each tick's mode
and the age of the model it used can be read. Addresses: 127.0.0.1 only. A Zenoh session that
cannot open fails the test (no skip).
"""

from __future__ import annotations

import functools
import socket
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from steadyarm.cli import main
from steadyarm.commands.exit_codes import USAGE
from steadyarm.controller import ArmController
from steadyarm.errors import ConfigError
from steadyarm.limiter.torque_transmitter import ArmState
from steadyarm.realtime import ImpedanceRequest, LogBackend, RealtimeRunner, save_log
from steadyarm.realtime.config import ControllerSpec, RealtimeConfig
from steadyarm.realtime.ground import ground_rows
from steadyarm.realtime.pacing import sleep_until
from steadyarm.realtime.remote_base import RemoteBase
from steadyarm.realtime.wire import WireEncoder
from steadyarm.realtime.zenoh_transport import ZenohBase
from tests.realtime.grounds import NAN_GROUND, OFF_GROUND, SWING, ground_script
from tests.realtime.logs import G0, Q0, ROBOT, log_arrays

SPEC = ControllerSpec()
PUSH = G0 + np.array([0.0, 90.0, -90.0, 30.0, 15.0, 0.0])  # outside the model: contact mode
STALE_AFTER = SPEC.limiter.stale_after


def free_port() -> int:
    """A TCP port free on 127.0.0.1 right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def start_server(endpoint: str) -> subprocess.Popen[str]:
    """``steadyarm serve-base`` on ``endpoint`` in a child process, once it is listening."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "steadyarm.cli", "serve-base", "--listen", endpoint,
         "--duration", "60"],
        stdout=subprocess.PIPE,
        text=True,
    )  # fmt: skip
    assert proc.stdout is not None
    line = proc.stdout.readline()  # blocks until ready (or the child died: empty)
    assert line.startswith("ready"), f"serve-base did not start: {line!r}, exit {proc.poll()}"
    return proc


def fast_loop(
    base: ZenohBase, ctrl: ArmController, t0: float, seconds: float, stop_on: str | None = None
) -> tuple[np.ndarray, list[str], np.ndarray]:
    """A 1 kHz loop for ``seconds`` [s] (or until a tick in mode ``stop_on``).

    Returns:
        Tick times [s] since ``t0``, their modes, the age of the model each used [s].
    """
    times, modes, ages = [], [], []
    nv = ROBOT.model.nv
    slot = time.perf_counter()
    end = slot + seconds
    while slot < end:
        now = sleep_until(slot, 3e-4)
        t = now - t0
        base.share(Q0, t)
        base.poll(ctrl)
        base.share_request(PUSH)
        cmd = ctrl.arm_tick(Q0, np.zeros(nv), PUSH, G0, True, t=t)
        entry = ctrl.storage.latest()
        times.append(t)
        modes.append(cmd.mode)
        ages.append(np.nan if entry is None else t - entry.time)
        if cmd.mode == stop_on:
            break
        slot += 1e-3
    return np.array(times), modes, np.array(ages)


def test_models_over_zenoh_stale_on_kill_and_back_on_restart(tmp_path: Path) -> None:
    """Models arrive fresh; killing serve-base goes stale within 30 ms; a restart clears it."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    cfg = RealtimeConfig(base_mode="zenoh", endpoint=endpoint)
    server = start_server(endpoint)
    base = ZenohBase(SPEC, cfg, ROBOT.name)
    try:
        ctrl = SPEC.build()
        base.warm_up(ArmState(Q0, np.zeros(ROBOT.model.nv), G0, 0.0), PUSH)
        t0 = time.perf_counter()  # run time 0: the warm-up's state and model
        _, modes, ages = fast_loop(base, ctrl, t0, 1.0)
        # age of each model when first used: the state is sent every base period, the remote
        # ticks on its arrival, the model comes back (remote tick + transport, the latency of
        # benchmarks/zenoh_latency.py) and is polled at the next 1 kHz tick
        fresh = ages[1:][np.diff(ages) < 0]
        # about one per base period on an idle machine; at least a quarter of them on a loaded
        # one (105 of 200 measured with other jobs' test suites on both cores, load 5.5)
        assert len(fresh) > 0.25 * cfg.base_hz
        # the latency itself is benchmarks/zenoh_latency.py's; here: well inside stale_after
        # (a base period plus the remote tick, about 6 ms idle; 9.8 ms measured with a sweep
        # beside the test suite on both cores)
        assert float(np.median(fresh)) < 0.5 * ctrl.limiter.params.stale_after
        # stale ticks are the loaded machine's late models, flagged and counted, not lost
        # models (the decoder's drops, checked below): 186 of 1000 measured with make demo on
        # both cores beside the test; far fewer than the contact ticks on any machine
        stale = modes.count("stale")
        assert stale < 0.25 * len(modes)
        assert ctrl.diagnostics.faults.get("stale_model", 0) == stale  # each one flagged

        killed: list[float] = []  # killed while the loop runs, 0.1 s into it

        def kill(proc: subprocess.Popen[str] = server) -> None:
            killed.append(time.perf_counter())
            proc.kill()

        timer = threading.Timer(0.1, kill)
        timer.start()
        times, modes, _ = fast_loop(base, ctrl, t0, 0.5, stop_on="stale")
        timer.join()
        server.wait(5.0)
        assert modes[-1] == "stale"
        assert times[-1] - (killed[0] - t0) < 0.030  # measured 19-21 ms
        assert ctrl.diagnostics.faults.get("stale_model", 0) >= 1

        server = start_server(endpoint)
        _, modes, _ = fast_loop(base, ctrl, t0, 15.0, stop_on="contact")
        assert modes[-1] == "contact"  # fresh models again, the stale mode left by itself
        assert base.decoder.drops == 0
        run_the_runner(cfg, tmp_path)
    finally:
        base.close()
        server.kill()
        server.wait(5.0)


def run_the_runner(cfg: RealtimeConfig, tmp: Path) -> None:
    """The runner in zenoh mode against serve-base: models taken, used, on the robot's ground."""
    backend = LogBackend(save_log(tmp / "log.npz", **log_arrays()))
    config = replace(cfg, duration=0.3)
    factory = functools.partial(ImpedanceRequest, contact=True, force=40.0)
    ground = ground_script((0.0, SWING), (0.1, NAN_GROUND))  # the first one at the warm-up
    runner = RealtimeRunner(SPEC, backend, factory, config, ground=ground)
    report = runner.run()
    assert report.base_updates > 0.5 * config.base_hz * config.duration
    # most ticks on a fresh model, the rest stale (flagged): 198 of 231 in contact with make
    # demo beside the test on 2 cores (33 stale, 69 ticks skipped); over 0.9 when idle
    assert report.modes.get("contact", 0) > 0.5 * report.arm.ticks
    assert report.all_finite and report.base_error == ""
    assert report.ground == {"updates": 1, "dropped_invalid": 1}
    entry = runner.controller.storage.latest()  # serve-base ticked on the robot's ground
    assert entry is not None and entry.base_set.foot_points.shape == (len(ROBOT.feet) - 1, 3)


def test_bad_endpoints_are_refused() -> None:
    """A malformed endpoint is a configuration error; on the command line a usage error."""
    with pytest.raises(ConfigError, match="endpoint"):
        RealtimeConfig(base_mode="zenoh", endpoint="127.0.0.1:7447")
    assert main(["serve-base", "--listen", "tcp/nowhere"]) == USAGE


def test_serve_base_ticks_on_each_robots_ground() -> None:
    """serve-base takes each new ground once, keeps it past a bad one, resets on a restart.

    States go straight into the subscriber's slot (no network); a robot that restarted (a new
    epoch) gets the stance's ground until it sends its own.
    """
    remote = RemoteBase(SPEC, f"tcp/127.0.0.1:{free_port()}")
    try:

        def tick(enc: WireEncoder, ground: tuple[int, np.ndarray] | None) -> int:
            """Feed one state as the subscriber would; the feet of the model it gave, 0: none."""
            remote._states.channel.write(enc.state(0.1 * enc.seq, Q0, PUSH, ground))
            assert remote.tick()
            entry = remote.ctrl.storage.latest()
            failed = any(remote.ctrl.diagnostics.base_faults.values())
            return 0 if entry is None or failed else len(entry.base_set.foot_points)

        n = len(ROBOT.feet)
        first = WireEncoder(ROBOT.name, remote.stance_id, epoch=10)
        assert tick(first, (1, ground_rows(SWING))) == n - 1
        assert tick(first, (1, ground_rows(SWING))) == n - 1 and remote.ground_updates == 1
        bad = ground_rows(SWING)
        bad[0, 1:4] = np.nan
        assert tick(first, (2, bad)) == n - 1 and remote.ground_invalid == 1
        second = WireEncoder(ROBOT.name, remote.stance_id, epoch=20)  # the robot restarted
        assert tick(second, None) == n
        assert tick(second, (1, ground_rows((OFF_GROUND,) * n))) == 0  # not standing
        assert remote.ctrl.diagnostics.base_faults.get("no_allowable_set", 0) == 1
        assert remote.ground_updates == 2 and remote.decoder.drops == 0
    finally:
        remote.close()
