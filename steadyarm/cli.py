"""Command line: ``steadyarm model`` and ``steadyarm demo``."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from steadyarm.errors import SteadyArmError
from steadyarm.robot import DEFAULT_ROBOT, load_robot
from steadyarm.stabilizer.torque_modeler import KINDS, torque_limit_model


def _positive_float(text: str) -> float:
    try:
        x = float(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from e
    if not np.isfinite(x) or x < 0:
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return x


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="steadyarm", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    m = sub.add_parser("model", help="joint-torque-limit model of a robot at a pose")
    m.add_argument("--robot", default=DEFAULT_ROBOT, help="built-in name or URDF/MJCF path")
    m.add_argument("--config", help="YAML configuration (required for a path)")
    pose = m.add_mutually_exclusive_group()
    pose.add_argument("--q", help="configuration as a JSON list (Pinocchio order)")
    pose.add_argument("--pose", help="a named pose from the configuration")
    m.add_argument("--friction", type=_positive_float, default=0.6, help="[-] (default 0.6)")
    m.add_argument(
        "--min-normal-force", type=_positive_float, default=15.0, help="[N] (default 15)"
    )
    m.add_argument("--friction-sides", type=int, default=8, help="pyramid edges (default 8)")
    m.add_argument("--kind", choices=KINDS, default="polytope")
    m.add_argument("--json", action="store_true", help="print the model as JSON")
    m.add_argument("--plot", help="write a PNG plot to this file")
    s = sub.add_parser("sim", help="run one scenario in MuJoCo")
    s.add_argument("scenario", help="scenario YAML file (or a shipped scenario's name)")
    s.add_argument("--limiter", choices=("on", "off"), help="override the scenario's limiter")
    s.add_argument("--json", dest="json_path", help="write the run's metrics as JSON")
    s.add_argument("--report", dest="report_dir", help="write an HTML report into this folder")
    d = sub.add_parser("demo", help="every shipped scenario, limiter on and off, as a report")
    d.add_argument("--report", default="report", help="output folder (default report/)")
    d.add_argument(
        "--robots",
        nargs="+",
        default=None,
        help="built-in robots to run (default: spot-arm, b1-z1, anymal-kinova)",
    )
    d.add_argument("--no-faults", action="store_true", help="skip the fault-injection runs")
    f = sub.add_parser("faults", help="the fault-injection scenarios on spot-arm, as a report")
    f.add_argument("--report", default="report/faults", help="output folder")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 1 steadyarm error, 2 usage)."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "model":
            return _model(args)
        if args.command == "sim":
            from steadyarm.sim.cli_commands import run_sim

            return run_sim(args.scenario, args.limiter, args.json_path, args.report_dir)
        if args.command == "faults":
            from steadyarm.sim.cli_commands import run_fault_demo

            return run_fault_demo(args.report)
        return _demo(Path(args.report), args.robots, not args.no_faults)
    except SteadyArmError as e:
        print(f"steadyarm: {type(e).__name__}: {e}", file=sys.stderr)
        return 1


def _model(args: argparse.Namespace) -> int:
    from steadyarm.report.model_json import model_to_json
    from steadyarm.report.model_plot import plot_model

    robot = load_robot(args.robot, args.config)
    if args.q is not None:
        try:
            q = np.array(json.loads(args.q), dtype=float)
        except (ValueError, TypeError) as e:
            print(f"steadyarm: --q: expected a JSON list of numbers ({e})", file=sys.stderr)
            return 2
    else:
        q = robot.pose(args.pose)
    params: dict[str, Any] = {
        "friction": args.friction,
        "min_normal_force_N": args.min_normal_force,
        "friction_sides": args.friction_sides,
        "kind": args.kind,
    }
    model = torque_limit_model(
        robot,
        q,
        friction=args.friction,
        min_normal_force=args.min_normal_force,
        friction_sides=args.friction_sides,
        kind=args.kind,
    )
    if args.plot:
        plot_model(model, args.plot, list(robot.arm_joints))
    if args.json:
        json.dump(model_to_json(robot, model, params), sys.stdout)
        print()
    else:
        print(f"{robot.name}: {model.polytope.n_rows} rows; largest end-effector force [N]:")
        for axis, v in model.ee_force_limits().items():
            print(f"  {axis}: {v['force_N']:8.1f}  (bound by {v['binding']})")
    return 0


def _demo(report: Path, robots: list[str] | None, faults: bool) -> int:
    from steadyarm.sim.cli_commands import DEMO_ROBOT, OTHER_ROBOTS, run_demo

    return run_demo(report, robots or (DEMO_ROBOT, *OTHER_ROBOTS), faults=faults)


if __name__ == "__main__":
    raise SystemExit(main())
