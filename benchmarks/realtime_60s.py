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
* ``log``: the process mode against a recorded log instead of MuJoCo.

The request is a Cartesian impedance hold moving the hand +-5 cm at 0.5 Hz while pushing up to
60 N forward, with the contact flag set every tick (``--contact always``: the limiter's heaviest
path, every tick limited) or left to the observer (``--contact observer``).

Usage::

    python benchmarks/realtime_60s.py [--duration 60] [--runs process,thread] [--contact always]
"""

from __future__ import annotations

import argparse
import functools
import os
import subprocess
import tempfile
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
from steadyarm.realtime.mujoco_backend import MujocoBackend

RUNS = {
    "process": {"base_mode": "process"},
    "process-fifo": {"base_mode": "process", "priority": 50},
    "process-sleep": {"base_mode": "process", "spin": 3e-4},
    "thread": {"base_mode": "thread"},
    "thread-si": {"base_mode": "thread", "switch_interval": 1e-4},
    "log": {"base_mode": "process"},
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


def run_one(name: str, duration: float, contact: bool | None, log: Path | None) -> RealtimeReport:
    """One run of ``duration`` seconds."""
    spec = ControllerSpec()
    backend: MujocoBackend | LogBackend
    backend = (
        LogBackend(log) if name == "log" and log is not None else MujocoBackend(spec.load_robot())
    )
    config = RealtimeConfig(duration=duration, **RUNS[name])  # type: ignore[arg-type]
    factory = functools.partial(ImpedanceRequest, contact=contact)
    return RealtimeRunner(spec, backend, factory, config).run()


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
        " | backend p99 [ms] | base ticks | base misses | base p99 / p99.9 [ms] | load at start |",
        "|---|---|---|---|---|---|---|---|---|---|",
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
            f"{r.load_average[0]:.2f} |"
        )
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; returns the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0, help="seconds per run")
    parser.add_argument(
        "--runs", default="process,process-fifo,process-sleep,thread", help=",".join(RUNS)
    )
    parser.add_argument("--contact", choices=("always", "observer"), default="always")
    args = parser.parse_args(argv)
    names = [n.strip() for n in args.runs.split(",") if n.strip()]
    unknown = [n for n in names if n not in RUNS]
    if unknown:
        parser.error(f"unknown runs {unknown}; runs: {sorted(RUNS)}")
    contact = True if args.contact == "always" else None
    print(f"spot-arm, 1 kHz / 200 Hz, {args.duration:g} s per run, contact {args.contact}")
    print(f"CPUs {os.cpu_count()}; before: {uptime()}")
    rows: list[tuple[str, RealtimeReport]] = []
    with tempfile.TemporaryDirectory() as tmp:
        log = (
            record_log(ControllerSpec(), Path(tmp) / "log.npz", 10.0, contact)
            if ("log" in names)
            else None
        )
        for name in names:
            report = run_one(name, args.duration, contact, log)
            print(f"\n== {name}  ({uptime()})")
            print(report.summary())
            rows.append((name, report))
    print(f"\nafter: {uptime()}\n")
    print(table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
