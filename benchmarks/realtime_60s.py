"""Real-time runner for 60 s: arm limiter at 1 kHz, base stabilizer at 200 Hz, spot-arm in MuJoCo.

Prints, per run, the deadline misses and the p50 / p99 / p99.9 tick times of both loops, the
machine's load average and a Markdown table for the README.

Runs (``--runs``, comma-separated):

* ``process``: the base stabilizer in its own process, the fast loop busy-waiting between ticks
  (the runner's defaults), default scheduler;
* ``process-fifo``: the same with the fast loop at SCHED_FIFO priority 50 (needs the right);
* ``process-sleep``: the process mode with the fast loop sleeping until 0.3 ms before each tick;
* ``thread``: the base stabilizer in a thread of the same interpreter (GIL shared);
* ``thread-si``: the same with the interpreter's switch interval at 0.1 ms instead of 5 ms;
* ``log``: the process mode against a recorded log instead of MuJoCo;
* ``zenoh``: the base stabilizer in ``steadyarm serve-base`` (a child process, loopback Zenoh);
  ``zenoh-fifo`` with the fast loop at SCHED_FIFO 50 (and the Zenoh threads at 49);
* ``process-rt`` / ``zenoh-rt``: the same as ``process`` / ``zenoh`` with the fast loop pinned
  to CPU 1, the base stabilizer (and serve-base, and the fast loop's process's other threads)
  on the other CPUs, and the memory locked (``cpus``, ``lock_memory``);
* ``process-rt-fifo`` / ``zenoh-rt-fifo``: the ``-rt`` runs with SCHED_FIFO 50 as well.

Each run's missed deadlines are classified (:mod:`steadyarm.realtime.miss_probe`: late start or
long tick; preempted, page fault, off-CPU or on-CPU) and printed; ``--json PATH`` writes every
run's :meth:`~steadyarm.realtime.stats.RealtimeReport.as_dict` with the ``uptime`` line.

The request is a Cartesian impedance hold moving the hand +-5 cm at 0.5 Hz while pushing up to
60 N forward, with the contact flag set every tick (``--contact always``: the limiter's heaviest
path, every tick limited) or left to the observer (``--contact observer``).

Usage::

    python benchmarks/realtime_60s.py [--duration 60] [--runs process,zenoh] [--contact always]
        [--json out.json]
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import socket
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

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
from steadyarm.realtime.miss_probe import CAUSES
from steadyarm.realtime.mujoco_backend import MujocoBackend
from steadyarm.realtime.os_grants import resolve_cpus

FAST_CPU = (1,)
"""The fast loop's CPU in the ``-rt`` runs."""
RT: dict[str, Any] = {"cpus": FAST_CPU, "lock_memory": True}
RUNS: dict[str, dict[str, Any]] = {
    "process": {"base_mode": "process"},
    "process-fifo": {"base_mode": "process", "priority": 50},
    "process-sleep": {"base_mode": "process", "spin": 3e-4},
    "thread": {"base_mode": "thread"},
    "thread-si": {"base_mode": "thread", "switch_interval": 1e-4},
    "log": {"base_mode": "process"},
    "zenoh": {"base_mode": "zenoh"},
    "zenoh-fifo": {"base_mode": "zenoh", "priority": 50},
    "process-rt": {"base_mode": "process", **RT},
    "zenoh-rt": {"base_mode": "zenoh", **RT},
    "process-rt-fifo": {"base_mode": "process", "priority": 50, **RT},
    "zenoh-rt-fifo": {"base_mode": "zenoh", "priority": 50, **RT},
}


def record_log(spec: ControllerSpec, path: Path, seconds: float, contact: bool | None) -> Path:
    """Record q, dq, tau_measured, t from a MuJoCo run (stepped as fast as it goes)."""
    backend = MujocoBackend(spec.load_robot(), realtime=False)
    robot = spec.load_robot()
    ctrl = spec.build(robot)
    request = ImpedanceRequest(robot, contact=contact)
    n = round(seconds * 1000)
    state = backend.read_state()
    q, dq, tm, t = [], [], [], []
    for k in range(n):
        state = backend.read_state()
        if k % 5 == 0:
            ctrl.base_tick(state.q, None, t=state.time)
        tau, flag = request(state, state.time)
        cmd = ctrl.arm_tick(state.q, state.dq, tau, state.tau_measured, flag, t=state.time)
        backend.send(cmd.tau)
        q.append(state.q)
        dq.append(state.dq)
        tm.append(state.tau_measured)
        t.append(state.time)
    return save_log(path, np.array(q), np.array(dq), np.array(tm), np.array(t))


def free_endpoint() -> str:
    """``tcp/127.0.0.1:<a port free now>``."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{s.getsockname()[1]}"


def start_server(endpoint: str, cpus: tuple[int, ...] | None) -> subprocess.Popen[str]:
    """``steadyarm serve-base`` on ``endpoint`` in a child (on ``cpus``), once it listens."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "steadyarm.cli", "serve-base", "--listen", endpoint],
        stdout=subprocess.PIPE,
        text=True,
        preexec_fn=(lambda: os.sched_setaffinity(0, cpus)) if cpus else None,
    )
    assert proc.stdout is not None
    line = proc.stdout.readline()
    if not line.startswith("ready"):
        raise RuntimeError(f"serve-base did not start: {line!r}")
    return proc


def run_one(name: str, duration: float, contact: bool | None, log: Path | None) -> RealtimeReport:
    """One run of ``duration`` seconds (serve-base started and stopped for a zenoh run)."""
    spec = ControllerSpec()
    backend: MujocoBackend | LogBackend
    backend = (
        LogBackend(log) if name == "log" and log is not None else MujocoBackend(spec.load_robot())
    )
    fields: dict[str, Any] = dict(RUNS[name])
    server = None
    if fields["base_mode"] == "zenoh":
        fields["endpoint"] = free_endpoint()
        cpus = fields.get("cpus")
        server = start_server(fields["endpoint"], resolve_cpus(cpus, None) if cpus else None)
    try:
        config = RealtimeConfig(duration=duration, **fields)
        factory = functools.partial(ImpedanceRequest, contact=contact)
        return RealtimeRunner(spec, backend, factory, config).run()
    finally:
        if server is not None:
            server.terminate()
            server.wait(10.0)


def uptime() -> str:
    """The ``uptime`` line (load of the machine) [-]."""
    try:
        return subprocess.run(
            ["uptime"], capture_output=True, text=True, check=False
        ).stdout.strip()
    except OSError:
        return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def table(rows: list[tuple[str, RealtimeReport]]) -> str:
    """Markdown table of the runs (times in ms)."""
    out = [
        "| run | arm ticks | arm misses | arm p99 / p99.9 / max [ms] | arm_tick p99 / p99.9 [ms]"
        " | backend p99 [ms] | base ticks | base misses | base p99 / p99.9 [ms] | load at start |"
        " misses: late / long; preempted / page fault / blocked / off-CPU / on-CPU; steal seen |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, r in rows:
        a, b = r.arm, r.base
        share = 100 * a.deadline_misses / max(1, a.ticks)
        ac, bc, at = (1e3 * np.array(x) for x in (a.compute_s, b.compute_s, r.arm_tick_s))
        out.append(
            f"| {name} | {a.ticks} | {a.deadline_misses} ({share:.2f} %), {a.skipped} skipped"
            f" | {ac[1]:.2f} / {ac[2]:.2f} / {1e3 * a.compute_max_s:.2f} | {at[1]:.2f} / "
            f"{at[2]:.2f} | {1e3 * r.backend_s[1]:.2f} | {b.ticks} | {b.deadline_misses} | "
            f"{bc[1]:.2f} / {bc[2]:.2f} | "
            f"{r.load_average[0]:.2f} | {classes(r)} |"
        )
    return "\n".join(out)


def classes(r: RealtimeReport) -> str:
    """The misses by kind and cause, for the table."""
    m = r.misses
    if not m.probed:
        return "not probed"
    k, c = m.kinds, m.causes
    late, long = k.get("late", 0) + k.get("late+long", 0), k.get("long", 0)
    causes = " / ".join(str(c.get(x, 0)) for x in CAUSES)
    return f"{late} / {long}; {causes}; {m.steal_seen}"


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; returns the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0, help="seconds per run")
    parser.add_argument(
        "--runs", default="process,process-fifo,process-sleep,thread", help=",".join(RUNS)
    )
    parser.add_argument("--contact", choices=("always", "observer"), default="always")
    parser.add_argument("--json", type=Path, default=None, help="write every run's report here")
    args = parser.parse_args(argv)
    names = [n.strip() for n in args.runs.split(",") if n.strip()]
    unknown = [n for n in names if n not in RUNS]
    if unknown:
        parser.error(f"unknown runs {unknown}; runs: {sorted(RUNS)}")
    contact = True if args.contact == "always" else None
    print(f"spot-arm, 1 kHz / 200 Hz, {args.duration:g} s per run, contact {args.contact}")
    print(f"CPUs {os.cpu_count()}; before: {uptime()}")
    rows: list[tuple[str, RealtimeReport]] = []
    dumps: list[dict[str, object]] = []
    with tempfile.TemporaryDirectory() as tmp:
        log = (
            record_log(ControllerSpec(), Path(tmp) / "log.npz", 10.0, contact)
            if ("log" in names)
            else None
        )
        for name in names:
            report = run_one(name, args.duration, contact, log)
            line = uptime()
            print(f"\n== {name}  ({line})")
            print(report.summary())
            rows.append((name, report))
            dumps.append({"run": name, "uptime_after": line, **report.as_dict()})
            for rec in report.misses.records[:12]:
                print(
                    f"   miss tick {rec.tick}: {rec.kind} {rec.cause}, late "
                    f"{1e3 * rec.lateness:.2f} ms, compute {1e3 * rec.compute:.2f} ms, window "
                    f"{1e3 * rec.window:.2f} ms = cpu {1e3 * rec.cpu_time:.2f} + run delay "
                    f"{1e3 * rec.run_delay:.2f} + slept {1e3 * rec.slept:.2f} + off-CPU "
                    f"{1e3 * rec.off_cpu:.2f}; invol {rec.involuntary}, vol {rec.voluntary}, "
                    f"faults {rec.minor_faults}/{rec.major_faults}, steal "
                    f"{rec.steal_ticks}, irq {rec.irq_ticks}, cpu {rec.cpu}; arm_tick "
                    f"{1e3 * rec.arm_tick:.2f} ms, backend {1e3 * rec.backend:.2f} ms"
                )
    print(f"\nafter: {uptime()}\n")
    print(table(rows))
    if args.json is not None:
        args.json.write_text(json.dumps(dumps, indent=1, default=list))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
