"""Command line: ``steadyarm model``, ``sim``, ``demo``, ``faults`` and ``serve-base``.

This module only parses: each command is a function of :mod:`steadyarm.commands`. Exit codes:
0 ok, 1 a steadyarm error, 2 a bad command line, 3 a run the limiter should have held failed.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from steadyarm.commands.exit_codes import USAGE
from steadyarm.commands.model import DEFAULT_STANCE, run_model
from steadyarm.errors import ConfigError
from steadyarm.params import KINDS, LOAD_SHARINGS, MIN_FORCE_MODELS, STANCE_FIELDS, StanceParams
from steadyarm.realtime.config import check_endpoint
from steadyarm.robot import DEFAULT_ROBOT
from steadyarm.robot.config import ACTUATORS

STANCE_OPTIONS = STANCE_FIELDS
"""The stance options of ``model`` and ``serve-base``: fields of
:class:`~steadyarm.params.StanceParams`, each ``--field-name`` on the command line."""


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="steadyarm", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    _model_parser(sub.add_parser("model", help="joint-torque-limit model of a robot at a pose"))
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
        help="built-in robots to run (default: spot-arm, b1-z1, anymal-kinova, g1)",
    )
    d.add_argument("--no-faults", action="store_true", help="skip the fault-injection runs")
    f = sub.add_parser("faults", help="the fault-injection scenarios on spot-arm, as a report")
    f.add_argument("--report", default="report/faults", help="output folder")
    _serve_parser(sub.add_parser("serve-base", help="the base stabilizer serving models on Zenoh"))
    w = sub.add_parser("sweep", help="randomized runs of one scenario, limiter on and off")
    w.add_argument("--scenario", required=True, help="shipped scenario name or YAML file")
    w.add_argument("--robot", help="built-in robot (default: the scenario's)")
    w.add_argument("--runs", type=int, default=20, help="random draws (default 20)")
    w.add_argument("--seed", type=int, default=0, help="seed of the draws (default 0)")
    w.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="friction=LO:HI, true_friction=LO:HI (x told), payload=LO:HI [kg], "
        "limit_fraction=LO:HI, direction=cone:DEG, stance=PRESET,PRESET (repeatable)",
    )
    w.add_argument(
        "--told",
        choices=("rigid", "gains"),
        default="rigid",
        help="what the controller is told of PD legs: the rigid set (default) or their joint "
        "gain and a displacement bound (leg_joint_stiffness, max_base_displacement)",
    )
    w.add_argument("--json", dest="json_path", help="JSON-lines file of runs (resumed if present)")
    w.add_argument("--report", dest="report_dir", help="write an HTML report into this folder")
    w.add_argument("--workers", type=int, help="local processes (default: the CPU count)")
    w.add_argument("--ray", dest="ray_address", help="run on Ray: auto, local or an address")
    return p


def _stance_options(m: argparse.ArgumentParser) -> None:
    """The robot and every :class:`StanceParams` field; an option not given keeps its default."""
    s = DEFAULT_STANCE
    m.add_argument("--robot", default=DEFAULT_ROBOT, help="built-in name or URDF/MJCF path")
    m.add_argument("--config", help="YAML configuration (required for a path)")
    m.add_argument("--friction", type=_number, help=f"[-] (default {s.friction:g})")
    m.add_argument("--min-normal-force", type=_number, help=f"[N] (default {s.min_normal_force:g})")
    m.add_argument("--friction-sides", type=int, help=f"pyramid edges (default {s.friction_sides})")
    m.add_argument(
        "--min-force-model",
        choices=MIN_FORCE_MODELS,
        help=f"how each foot keeps its minimum normal force (default {s.min_force_model})",
    )
    m.add_argument(
        "--foot-tolerance",
        type=_number,
        metavar="M",
        help=f"foot movement that reuses the stance's set [m] (default {s.foot_tolerance:g})",
    )
    m.add_argument(
        "--ground-tolerance",
        type=_number,
        metavar="M",
        help=f"how far a foot may be off the ground [m] (default {s.ground_tolerance:g})",
    )
    m.add_argument(
        "--max-base-displacement",
        nargs=2,
        type=_number,
        metavar=("M", "RAD"),
        help="claim 2: largest base translation [m] and rotation [rad] (needs a stiffness)",
    )
    m.add_argument(
        "--ground",
        type=_ground,
        metavar="JSON",
        help="the ground under the feet: a JSON object for every foot or a list of one per foot, "
        "keys height [m], normal [x, y, z] or slope_deg/azimuth_deg, friction, in_contact "
        '(e.g. \'{"slope_deg": 15, "azimuth_deg": 180}\'); default flat ground',
    )
    m.add_argument(
        "--leg-joint-stiffness",
        type=_joint_stiffness,
        metavar="K",
        help='leg joints\' stiffness [N m/rad]: a number, JSON {"joint": number, ...} or actuators',
    )
    m.add_argument(
        "--leg-stiffness",
        nargs=3,
        type=_number,
        metavar=("KX", "KY", "KZ"),
        help="override: every leg's stiffness at its foot along world x, y, z [N/m]",
    )
    m.add_argument(
        "--load-sharing",
        choices=LOAD_SHARINGS,
        help="how the feet share a load once a stiffness is known (default stiffness)",
    )
    m.add_argument("--kind", choices=KINDS, default="polytope")


def _serve_parser(m: argparse.ArgumentParser) -> None:
    _stance_options(m)
    m.add_argument(
        "--listen", default="tcp/0.0.0.0:7447", help="Zenoh endpoint (default tcp/0.0.0.0:7447)"
    )
    m.add_argument("--duration", type=float, help="[s] (default: until stopped)")
    m.add_argument(
        "--priority",
        type=int,
        help="SCHED_FIFO priority 1-99 of the server (its Zenoh threads one below); "
        "default: the normal scheduler",
    )
    m.add_argument(
        "--cpus",
        type=_cpus,
        metavar="LIST",
        help="CPUs the server runs on, e.g. 0 or 0,2 (default: unchanged)",
    )


def _cpus(text: str) -> tuple[int, ...]:
    """``--cpus``: comma-separated CPU indices."""
    try:
        return tuple(int(c) for c in text.split(","))
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"CPU indices separated by commas, got {text!r}") from e


def _model_parser(m: argparse.ArgumentParser) -> None:
    _stance_options(m)
    pose = m.add_mutually_exclusive_group()
    pose.add_argument(
        "--q",
        metavar="JSON|FILE",
        help="configuration (Pinocchio order): a JSON list, or a file holding one "
        "(or numbers separated by spaces, commas or lines)",
    )
    pose.add_argument("--pose", help="a named pose from the configuration")
    m.add_argument("--json", action="store_true", help="print the model as JSON")
    m.add_argument("--plot", help="write a PNG plot to this file")


def _number(text: str) -> int | float:
    """A number as written: ``0`` stays the int 0, so a refusal shows it as Python would."""
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"a number, got {text!r}") from e


def _ground(text: str) -> dict[str, Any] | list[Any]:
    """``--ground``: a JSON object or a list of objects (checked by :class:`StanceParams`)."""
    try:
        value = json.loads(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"a JSON object or list, got {text!r}") from e
    if isinstance(value, dict | list):
        return value
    raise argparse.ArgumentTypeError(f"a JSON object or list, got {text!r}")


def _joint_stiffness(text: str) -> float | dict[str, float] | str:
    """``--leg-joint-stiffness``: a number, a JSON object of numbers or ``actuators``."""
    if text == ACTUATORS:
        return text
    try:
        value = json.loads(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(
            f"a number, a JSON object or {ACTUATORS}, got {text!r}"
        ) from e
    if isinstance(value, dict | int | float) and not isinstance(value, bool):
        return value
    raise argparse.ArgumentTypeError(f"a number, a JSON object or {ACTUATORS}, got {text!r}")


def configuration_text(text: str) -> np.ndarray:
    """``--q``: a JSON list of numbers, or the path of a file holding one.

    A file may also hold the numbers separated by spaces, commas or line breaks (as
    ``numpy.savetxt`` writes them).

    Raises:
        ValueError: Neither a JSON list nor a readable file of numbers (the message says which).
    """
    if not text.lstrip().startswith("["):
        path = Path(text)
        if not path.is_file():
            raise ValueError(f"not a JSON list and no such file: {text!r}")
        text = path.read_text()
        if not text.lstrip().startswith("["):
            return _numbers(text.replace(",", " ").split(), str(path))
    try:
        value = json.loads(text)
    except ValueError as e:
        raise ValueError(f"not a JSON list ({e})") from e
    if not isinstance(value, list):
        raise ValueError(f"not a JSON list: {value!r}")
    return _numbers(value, "the list")


def _numbers(items: Sequence[object], where: str) -> np.ndarray:
    """``items`` as a float vector; bools and non-numbers refused."""
    out = []
    for x in items:
        if isinstance(x, bool) or not isinstance(x, int | float | str):
            raise ValueError(f"{where} holds {x!r}, not a number")
        try:
            out.append(float(x))
        except ValueError as e:
            raise ValueError(f"{where} holds {x!r}, not a number") from e
    return np.array(out, dtype=float)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 1 steadyarm error, 2 usage, 3 run failed)."""
    args = _parser().parse_args(argv)
    if args.command == "model":
        return _model(args)
    if args.command == "serve-base":
        return _serve(args)
    # the simulation needs the sim extra (MuJoCo): imported only by the commands that run it
    from steadyarm.commands import simulation

    if args.command == "sim":
        return simulation.run_sim(args.scenario, args.limiter, args.json_path, args.report_dir)
    if args.command == "faults":
        return simulation.run_fault_demo(args.report)
    if args.command == "sweep":
        from steadyarm.commands.sweep import run_sweep_command

        return run_sweep_command(
            args.scenario, args.robot, args.runs, args.seed, args.vary, args.json_path,
            args.report_dir, args.workers, args.ray_address, args.told,
        )  # fmt: skip
    robots = args.robots or (simulation.DEMO_ROBOT, *simulation.OTHER_ROBOTS)
    return simulation.run_demo(args.report, robots, faults=not args.no_faults)


def _stance(args: argparse.Namespace) -> StanceParams | int:
    """The stance options given, on top of :data:`DEFAULT_STANCE`, or the usage exit code.

    The values go through :class:`StanceParams` itself, so a refusal is its own message
    (``--friction 0``: ``got 0; expected a number > 0``, as ``StanceParams(friction=0)`` says).
    """
    values = {name: getattr(args, name) for name in STANCE_OPTIONS}
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in values.items() if v is not None}
    try:
        return dataclasses.replace(DEFAULT_STANCE, **values)
    except ConfigError as e:
        head, dot, rest = e.field.partition(".")
        return _usage_error(
            f"--{head.replace('_', '-')}{dot}{rest}", f"got {e.value!r}; expected {e.expected}"
        )


def _serve(args: argparse.Namespace) -> int:
    stance = _stance(args)
    if isinstance(stance, int):
        return stance
    try:
        check_endpoint("listen", args.listen)
    except ConfigError as e:
        return _usage_error("--listen", f"got {e.value!r}; expected {e.expected}")
    from steadyarm.commands.serve_base import run_serve_base

    return run_serve_base(
        args.robot,
        listen=args.listen,
        stance=stance,
        config=args.config,
        kind=args.kind,
        duration=args.duration,
        priority=args.priority,
        cpus=args.cpus,
    )


def _model(args: argparse.Namespace) -> int:
    stance = _stance(args)
    if isinstance(stance, int):
        return stance
    q = None
    if args.q is not None:
        try:
            q = configuration_text(args.q)
        except (OSError, ValueError) as e:
            return _usage_error(
                "--q", f"expected a JSON list of numbers or a file holding one; {e}"
            )
    return run_model(
        args.robot,
        config=args.config,
        q=q,
        pose=args.pose,
        stance=stance,
        kind=args.kind,
        as_json=args.json,
        plot=args.plot,
    )


def _usage_error(option: str, message: str) -> int:
    """Print a bad option's value as one line on stderr; the usage exit code."""
    print(f"steadyarm: {option}: {message}", file=sys.stderr)
    return USAGE


if __name__ == "__main__":
    raise SystemExit(main())
