"""``steadyarm serve-base``: the base stabilizer on this computer, serving models over Zenoh."""

from __future__ import annotations

import signal
import sys
from pathlib import Path

from steadyarm.commands.exit_codes import OK, exits_on_error
from steadyarm.errors import ConfigError
from steadyarm.params import LimiterParams, StanceParams
from steadyarm.realtime.config import ControllerSpec, check_endpoint, cpu_set
from steadyarm.validation import integer


@exits_on_error
def run_serve_base(
    robot: str,
    *,
    listen: str,
    stance: StanceParams,
    config: str | Path | None = None,
    kind: str = "polytope",
    duration: float | None = None,
    priority: int | None = None,
    cpus: tuple[int, ...] | None = None,
) -> int:
    """Serve models until ``duration`` [s] has passed (None: until SIGTERM or Ctrl-C).

    A base tick runs on each state the robot sends (at the robot's base rate). Prints one
    ``ready`` line when it listens (the robot can connect from then on) and one summary line
    at the end.

    Args:
        robot: Built-in name or URDF/MJCF path (the robot side must name the same robot).
        listen: Zenoh endpoint to listen on, e.g. ``tcp/0.0.0.0:7447``.
        stance: What the base evaluator assumes (the robot side's must be the same).
        config: YAML configuration (required for a path).
        kind: Torque-limit model kind, ``"polytope"`` or ``"ellipsoid"``.
        duration: Length of the run [s]; None: until stopped.
        priority: SCHED_FIFO priority (1-99) of the serving thread, its Zenoh threads one
            below; None: the normal scheduler. A priority the OS refuses is reported on the
            ``ready`` line and the server runs without it.
        cpus: CPUs the server's threads run on (e.g. the ones the robot's fast loop leaves
            free); None: unchanged.

    Returns:
        0, or 1 on a steadyarm error (message on stderr).
    """
    from steadyarm.realtime.pacing import realtime_section
    from steadyarm.realtime.remote_base import RemoteBase  # needs eclipse-zenoh

    check_endpoint("listen", listen)
    if priority is not None and integer("priority", priority, minimum=1) > 99:
        raise ConfigError("priority", priority, "None or an int in 1..99")
    cpus = None if cpus is None else cpu_set("cpus", cpus)
    spec = ControllerSpec(robot, config, stance, LimiterParams(kind=kind))
    server = RemoteBase(spec, listen)
    stopping = []
    signal.signal(signal.SIGTERM, lambda *_: stopping.append(True))
    others = None if priority is None else max(1, priority - 1)
    try:
        with realtime_section(None, priority, cpus, cpus, False, others) as grants:
            print(
                f"ready: {server.robot.name} on {listen}, stance id {server.stance_id:#010x}; "
                f"{grants.summary()}",
                flush=True,
            )
            summary = server.serve(duration, stop=lambda: bool(stopping))
    finally:
        server.close()
    print(
        f"served {summary.ticks} ticks, published {summary.published}, "
        f"tick p50 {summary.compute_p50 * 1e3:.2f} ms p99 {summary.compute_p99 * 1e3:.2f} ms, "
        f"dropped {summary.dropped or 'none'}",
        file=sys.stderr,
    )
    return OK
