"""Models over Zenoh on loopback: message sizes, codec times, latency, and a real-time run.

1. Per built-in robot: the wire message of one stored model (spot-arm at its default pose with a
   push outside its model) against a pickle of it, and the encode / decode times of both.
2. Publish to use: a model message put on one Zenoh session and taken, decoded, from the seqlock
   slot by a reader polling every 20 us on another session of this process (TCP on 127.0.0.1),
   p50 / p99; ``--busy`` polls without sleeping (the subscriber then waits for the interpreter
   lock).
   (The pickle is what the shared-memory channel carried before this format.)
3. State to use: ``steadyarm serve-base`` in a child process; the robot side sends its state at
   200 Hz and polls at 1 kHz; the age of each model when first used (robot clock), p50 / p99
   (the base tick on the remote side included).
4. With ``--realtime SECONDS``: the real-time runner in MuJoCo (spot-arm, contact every tick) in
   process mode and in zenoh mode, deadline misses side by side.

Usage::

    python benchmarks/zenoh_latency.py [--samples 400] [--realtime 20]
"""

from __future__ import annotations

import argparse
import functools
import pickle
import socket
import subprocess
import sys
import time

import numpy as np

from steadyarm.limiter.torque_transmitter import ArmState
from steadyarm.realtime.config import ControllerSpec, RealtimeConfig
from steadyarm.realtime.pacing import sleep_until
from steadyarm.realtime.wire import KIND_FAULT, KIND_MODEL, WireDecoder, WireEncoder, stance_id
from steadyarm.realtime.zenoh_transport import (
    SlotSubscriber,
    ZenohBase,
    declare_fast_publisher,
    open_session,
)
from steadyarm.robot import BUILTIN_ROBOTS
from steadyarm.stabilizer.storage import StoredModel

POLL = 2e-5
"""Sleep between the publish-to-use reader's polls [s]."""
PUSH = np.array([0.0, 90.0, -90.0, 30.0, 15.0, 0.0])  # added to g(q): outside the model


def stored_model(name: str) -> tuple[ControllerSpec, StoredModel]:
    """A stored model of ``name`` at its default pose with a push on its first six joints."""
    spec = ControllerSpec(name)
    ctrl = spec.build()
    robot = ctrl.robot
    q = robot.pose()
    push = np.zeros(robot.n_arm)
    push[: min(6, robot.n_arm)] = PUSH[: robot.n_arm]
    ctrl.base_tick(q, robot.evaluate(q).gravity_torques + push, t=0.25)
    entry = ctrl.storage.latest()
    assert entry is not None
    return spec, entry


def per_call(fn: object, n: int = 300) -> float:
    """Median time of ``fn()`` over ``n`` calls [s]."""
    times = []
    for _ in range(n):
        t = time.perf_counter()
        fn()  # type: ignore[operator]
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def sizes() -> None:
    """Section 1: sizes and codec times per robot."""
    print("| robot | rows | wire [B] | pickle [B] | wire enc / dec | pickle enc / dec [us] |")
    print("|---|---|---|---|---|---|")
    for name in BUILTIN_ROBOTS:
        spec, entry = stored_model(name)
        enc = WireEncoder(spec.load_robot().name, stance_id(spec))
        dec = WireDecoder(enc.robot.rstrip(b"\0").decode(), enc.stance, (KIND_MODEL, KIND_FAULT))
        data = enc.model(entry)

        def decode(d: WireDecoder = dec, m: bytes = data) -> None:
            d.last = (0, 0)
            assert d.update(m) is not None

        blob = pickle.dumps(("entry", entry), protocol=pickle.HIGHEST_PROTOCOL)
        times = [
            per_call(lambda e=enc, s=entry: e.model(s)),
            per_call(decode),
            per_call(lambda s=entry: pickle.dumps(("entry", s), protocol=pickle.HIGHEST_PROTOCOL)),
            per_call(lambda b=blob: pickle.loads(b)),
        ]
        us = [1e6 * t for t in times]
        print(
            f"| {name} | {entry.base_set.rows.shape[0]} | {len(data)} | {len(blob)} | "
            f"{us[0]:.0f} / {us[1]:.0f} | {us[2]:.0f} / {us[3]:.0f} |"
        )


def free_endpoint() -> str:
    """``tcp/127.0.0.1:<a port free now>``."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{s.getsockname()[1]}"


def publish_to_use(samples: int, busy: bool = False) -> np.ndarray:
    """Section 2: put-to-decoded latency between two sessions of this process [s]."""
    spec, entry = stored_model("spot-arm")
    endpoint = free_endpoint()
    server, client = open_session(listen=endpoint), open_session(connect=endpoint)
    try:
        slot = SlotSubscriber(client, "steadyarm/bench/model", 1 << 20)
        pub = declare_fast_publisher(server, "steadyarm/bench/model")
        enc = WireEncoder("spot-arm", stance_id(spec))
        dec = WireDecoder("spot-arm", stance_id(spec), (KIND_MODEL, KIND_FAULT))
        time.sleep(0.5)  # the two sessions find each other
        out = []
        for _ in range(samples + 10):
            data = enc.model(entry)
            t0 = time.perf_counter()
            pub.put(data)
            while True:  # a poll every 20 us, sleeping in between
                got = slot.channel.read()
                if got is not None and dec.update(got) is not None:
                    break
                # a reader that never sleeps holds the interpreter lock the subscriber's
                # callback needs: then the callback waits for the switch interval (5 ms)
                if not busy:
                    time.sleep(POLL)
                if time.perf_counter() - t0 > 0.1:
                    raise RuntimeError("no message within 100 ms")
            out.append(time.perf_counter() - t0)
            time.sleep(0.005)
        return np.array(out[10:])
    finally:
        client.close()
        server.close()


def start_server(endpoint: str) -> subprocess.Popen[str]:
    """``steadyarm serve-base`` on ``endpoint`` in a child process, once it listens."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "steadyarm.cli", "serve-base", "--listen", endpoint],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None
    line = proc.stdout.readline()
    if not line.startswith("ready"):
        raise RuntimeError(f"serve-base did not start: {line!r}")
    return proc


def state_to_use(seconds: float) -> np.ndarray:
    """Section 3: the age of each model when first used, through serve-base [s]."""
    spec, _ = stored_model("spot-arm")
    ctrl = spec.build()
    robot = ctrl.robot
    q, nv = robot.pose(), robot.model.nv
    g = robot.evaluate(q).gravity_torques
    request = g + PUSH
    endpoint = free_endpoint()
    server = start_server(endpoint)
    base = ZenohBase(spec, RealtimeConfig(base_mode="zenoh", endpoint=endpoint), robot.name)
    try:
        base.warm_up(ArmState(q, np.zeros(nv), g, 0.0), request)
        t0 = slot = time.perf_counter()
        ages, seen = [], base.updates
        while slot < t0 + seconds:
            t = sleep_until(slot, 3e-4) - t0
            base.share(q, t)
            base.poll(ctrl)
            base.share_request(request)
            ctrl.arm_tick(q, np.zeros(nv), request, g, True, t=t)
            entry = ctrl.storage.latest()
            if base.updates != seen and entry is not None:
                seen = base.updates
                ages.append(t - entry.time)
            slot += 1e-3
        return np.array(ages[1:])
    finally:
        base.close()
        server.terminate()
        server.wait(10.0)


def realtime(seconds: float) -> None:
    """Section 4: the runner in MuJoCo, process mode against zenoh mode."""
    from steadyarm.realtime import ImpedanceRequest, RealtimeRunner
    from steadyarm.realtime.mujoco_backend import MujocoBackend

    spec = ControllerSpec()
    factory = functools.partial(ImpedanceRequest, contact=True)
    for mode in ("process", "zenoh"):
        endpoint = free_endpoint()
        server = start_server(endpoint) if mode == "zenoh" else None
        try:
            cfg = RealtimeConfig(duration=seconds, base_mode=mode, endpoint=endpoint)
            report = RealtimeRunner(spec, MujocoBackend(spec.load_robot()), factory, cfg).run()
        finally:
            if server is not None:
                server.terminate()
                server.wait(10.0)
        a = report.arm
        print(f"\n== {mode}: {100 * a.deadline_misses / max(1, a.ticks):.3f} % arm misses")
        print(report.summary())


def ms(x: np.ndarray) -> str:
    """p50 / p99 / max of ``x`` [s] in ms."""
    p50, p99 = np.percentile(x, [50, 99])
    return f"{1e3 * p50:.3f} / {1e3 * p99:.3f} / {1e3 * x.max():.3f} ms"


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; returns the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=400, help="publish-to-use samples")
    parser.add_argument("--busy", action="store_true", help="publish-to-use reader never sleeps")
    parser.add_argument("--seconds", type=float, default=3.0, help="state-to-use run [s]")
    parser.add_argument("--realtime", type=float, default=0.0, help="real-time runs [s] (0: none)")
    args = parser.parse_args(argv)
    sizes()
    lat = publish_to_use(args.samples, args.busy)
    print(f"\npublish to use (loopback, {len(lat)} models): p50 / p99 / max {ms(lat)}")
    ages = state_to_use(args.seconds)
    print(f"state to use via serve-base ({len(ages)} models): p50 / p99 / max {ms(ages)}")
    if args.realtime > 0:
        realtime(args.realtime)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
