"""The ``steadyarm sim`` and ``steadyarm demo`` commands, as functions the CLI calls.

``run_sim(SCENARIO.yaml, limiter, json_path, report_dir)`` runs one scenario;
``run_demo(report_dir)`` runs every shipped scenario on each robot with the limiter on and off,
then the fault-injection scenarios on ``spot-arm``, and writes the report;
``run_fault_demo(report_dir)`` runs only the fault-injection scenarios (and the nominal runs
they are compared with). They return an exit code (0 ok, 1 a steadyarm error, 3 a run without
injected faults failed with the limiter on; a fault run that fails is a result, not an error)
and print one summary line per run.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from tqdm import tqdm

from steadyarm.errors import ConfigError, SteadyArmError
from steadyarm.sim.metrics import CONTACT_FORCE
from steadyarm.sim.runner import RunResult, run_scenario
from steadyarm.sim.scenario import (
    RobotSpec,
    Scenario,
    load_scenario,
    scenario_dir,
    shipped_fault_scenarios,
    shipped_scenarios,
)

DEMO_ROBOT = "spot-arm"
OTHER_ROBOTS = ("b1-z1", "anymal-kinova")
"""Also run by the demo: their arms are weak next to their bases (the report says where)."""


def _summary(r: RunResult) -> str:
    m = r.metrics
    state = "FAILED (" + ", ".join(m.failure) + ")" if m.failed else "held"
    return (
        f"{r.scenario.name} [{r.scenario.robot.label}, limiter "
        f"{'on' if r.scenario.limiter.enabled else 'off'}]: {state}; tilt "
        f"{m.max_tilt_deg:.1f} deg, lift {100 * m.max_foot_lift_m:.1f} cm, slip "
        f"{100 * m.max_foot_slip_m:.1f} cm, force {m.sustained_ee_force_N:.0f} N of "
        f"{m.quasi_static_limit_N:.0f} N ({m.limit_fraction_used:.2f}); "
        f"real-time factor {m.real_time_factor:.2f}"
    )


def run_sim(
    scenario_path: str | Path,
    limiter: str | None = None,
    json_path: str | Path | None = None,
    report_dir: str | Path | None = None,
) -> int:
    """``steadyarm sim SCENARIO.yaml [--limiter on|off] [--json FILE] [--report DIR]``.

    Args:
        scenario_path: The scenario YAML file, or the name of a shipped one (``push-wall``,
            ``push-wall-friction``).
        limiter: ``"on"`` or ``"off"`` to override the file's setting; None keeps it.
        json_path: Write the run's JSON (schema ``steadyarm.sim/1``) here; ``"-"`` prints it.
        report_dir: Write an HTML report into this folder.

    Returns:
        0 when the run held (or the limiter was off), 3 when it failed with the limiter on,
        1 on a steadyarm error (message on stderr).
    """
    try:
        path = Path(scenario_path)
        if not path.exists():
            by_name = {p.stem: p for p in [*shipped_scenarios(), *shipped_fault_scenarios()]}
            path = by_name.get(str(scenario_path), path)  # a shipped scenario by its name
        scenario = load_scenario(path)
        if limiter is not None:
            if limiter not in ("on", "off"):
                raise ConfigError("--limiter", limiter, "on or off")
            scenario = scenario.with_limiter(limiter == "on")
        result = run_scenario(scenario, progress=True)
        print(_summary(result))
        data = result.to_json()
        if json_path is not None:
            text = json.dumps(data, indent=1)
            if str(json_path) == "-":
                print(text)
            else:
                Path(json_path).write_text(text)
        if report_dir is not None:
            from steadyarm.report.sim_report import write_sim_report

            index = write_sim_report([result], report_dir, title=f"steadyarm: {scenario.name}")
            print(f"report: {index}")
    except SteadyArmError as e:
        print(f"steadyarm: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    return 3 if (scenario.limiter.enabled and result.metrics.failed) else 0


def demo_scenarios(robots: Sequence[str] = (DEMO_ROBOT,)) -> list[Scenario]:
    """Every shipped scenario on each robot (at its default pose), limiter on then off."""
    out = []
    for robot in robots:
        for path in shipped_scenarios():
            s = load_scenario(path)
            s = dataclasses.replace(s, robot=RobotSpec(name=robot))
            out += [s.with_limiter(True), s.with_limiter(False)]
    return out


def fault_scenarios(robot: str = DEMO_ROBOT) -> list[Scenario]:
    """The shipped fault-injection scenarios on ``robot``, as their files set them."""
    return [
        dataclasses.replace(load_scenario(p), robot=RobotSpec(name=robot))
        for p in shipped_fault_scenarios()
    ]


def _run_all(scenarios: Sequence[Scenario], desc: str) -> list[RunResult]:
    results = []
    for s in tqdm(scenarios, desc=desc, unit="run"):
        r = run_scenario(s, progress=True)
        tqdm.write(_summary(r))
        results.append(r)
    return results


def _nominal_scenarios(faulty: Sequence[Scenario]) -> list[Scenario]:
    """The shipped scenario of each task the fault scenarios use, on their robot, limiter on."""
    out = []
    for key in dict.fromkeys((s.task.kind, s.robot.label) for s in faulty):
        kind, robot = key
        path = scenario_dir() / f"{kind}.yaml"
        if path.is_file():
            s = dataclasses.replace(load_scenario(path), robot=RobotSpec(name=robot))
            out.append(s.with_limiter(True))
    return out


def _fault_lines(fault_runs: Sequence[RunResult], results: Sequence[RunResult]) -> str:
    from steadyarm.report.sim_report import explain_fault_run, nominal_run

    return "\n".join(
        f"  {r.scenario.name}: {explain_fault_run(r, nominal_run(r, results))}" for r in fault_runs
    )


def run_fault_demo(report_dir: str | Path = "report/faults", robot: str = DEMO_ROBOT) -> int:
    """The fault-injection scenarios on ``robot`` (limiter on) and the nominal runs of their tasks.

    Writes ``DIR/index.html`` (the fault-injection table and plots) and ``DIR/sim.json``
    (``runs``: the nominal runs; ``fault_runs``: each with ``held`` and ``why``), and prints
    one line per fault run.

    Returns:
        0 when the runs completed and every nominal run held (a fault run that fails is a
        result), 3 when a nominal run failed, 1 on a steadyarm error.
    """
    from steadyarm.report.sim_report import write_sim_report

    try:
        faulty = fault_scenarios(robot)
        wall0 = time.perf_counter()
        nominal = _run_all(_nominal_scenarios(faulty), "nominal runs")
        fault_runs = _run_all(faulty, "fault runs")
        wall = time.perf_counter() - wall0
        print("fault injection:\n" + _fault_lines(fault_runs, nominal))
        index = write_sim_report(
            nominal,
            report_dir,
            title="steadyarm: fault injection in MuJoCo",
            intro=f"<p>{len(nominal)} nominal and {len(fault_runs)} fault runs on {robot}, "
            f"wall time {wall:.0f} s.</p>",
            pictures=False,
            fault_results=fault_runs,
        )
        print(f"fault-injection report: {index}")
    except SteadyArmError as e:
        print(f"steadyarm: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    return 3 if any(r.metrics.failed for r in nominal) else 0


def run_demo(
    report_dir: str | Path = "report",
    robots: Sequence[str] = (DEMO_ROBOT, *OTHER_ROBOTS),
    faults: bool = True,
) -> int:
    """``steadyarm demo [--report DIR]``: the shipped scenarios, limiter on and off.

    Spot with arm first, then the other built-in robots (``robots``); then, when ``faults`` and
    ``spot-arm`` is among the robots, the fault-injection scenarios on ``spot-arm`` (limiter
    on; a table in the simulation report).

    Writes ``DIR/index.html`` (the model report of the built-in robots, with a link to the
    simulation), ``DIR/sim/index.html`` and ``DIR/sim/sim.json``.

    Returns:
        0 when every limiter-on run without injected faults held, 3 otherwise, 1 on a
        steadyarm error.
    """
    from steadyarm.report.sim_report import write_sim_report

    folder = Path(report_dir)
    try:
        scenarios = demo_scenarios(robots)
        wall0 = time.perf_counter()
        results = _run_all(scenarios, "scenarios")
        wall = time.perf_counter() - wall0
        fault_runs: list[RunResult] = []
        fault_wall = 0.0
        if faults and DEMO_ROBOT in robots:
            wall1 = time.perf_counter()
            fault_runs = _run_all(fault_scenarios(DEMO_ROBOT), "fault scenarios")
            fault_wall = time.perf_counter() - wall1
            print("fault injection:\n" + _fault_lines(fault_runs, results))
        intro = _demo_intro(results, wall, fault_runs, fault_wall)
        index = write_sim_report(
            results,
            folder / "sim",
            title="steadyarm demo: MuJoCo simulation",
            intro=intro,
            fault_results=fault_runs,
        )
        print(f"simulation report: {index}")
        try:
            from steadyarm.report.demo import write_demo_report

            models = write_demo_report(folder)
            text = models.read_text().replace(
                "<body>",
                "<body><p><a href='sim/index.html'>MuJoCo simulation report: the limiter on "
                "and off in every shipped scenario</a></p>",
                1,
            )
            models.write_text(text)
            print(f"model report: {models}")
        except (ImportError, SteadyArmError) as e:  # the simulation report stands alone
            print(f"steadyarm: model report not written: {e}", file=sys.stderr)
    except SteadyArmError as e:
        print(f"steadyarm: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    failed = [r for r in results if r.scenario.limiter.enabled and r.metrics.failed]
    return 3 if failed else 0


def _demo_intro(
    results: list[RunResult],
    wall: float,
    fault_runs: Sequence[RunResult] = (),
    fault_wall: float = 0.0,
) -> str:
    lines = []
    for robot in dict.fromkeys(r.scenario.robot.label for r in results):
        mine = [r for r in results if r.scenario.robot.label == robot]
        on = [r for r in mine if r.scenario.limiter.enabled]
        off = [r for r in mine if not r.scenario.limiter.enabled]
        held = sum(not r.metrics.failed for r in on)
        failed_off = [r.scenario.name for r in off if r.metrics.failed]
        weak = sorted(
            {
                r.scenario.name
                for r in on
                if r.limit_bound_by() == "actuators" and r.metrics.peak_ee_force_N > CONTACT_FORCE
            }
        )
        lines.append(
            f"<li><b>{robot}</b>: limiter on, {held} of {len(on)} runs held; limiter off, "
            f"{len(failed_off)} of {len(off)} failed ({', '.join(failed_off) or 'none'}). "
            + (
                f"Actuators, not the base, bind the limit in: {', '.join(weak)} (the arm is "
                "too weak to upset the base that way)."
                if weak
                else ""
            )
            + "</li>"
        )
    return (
        "<p>Built-in robots in MuJoCo (1 kHz physics and arm limiter, 200 Hz base stabilizer, "
        "stiff stance legs: kp 5000 N m/rad, kv 150 N m s/rad). Every shipped scenario runs "
        "twice: with the limiter (green) and with the requested torques sent as they are, "
        "clipped only to the arm's torque limits (red). The arm is driven by a Cartesian "
        "impedance whose target lies behind the wall, beyond the handle or below the table, "
        "so it asks for more than the base can carry.</p><ul>"
        + "".join(lines)
        + f"</ul><p>Total wall time {wall:.0f} s"
        + (
            f"; then {len(fault_runs)} fault-injection runs on {DEMO_ROBOT}, "
            f"{sum(not r.metrics.failed for r in fault_runs)} of them held, in {fault_wall:.0f} s "
            "(<a href='#fault-injection'>table</a>)"
            if fault_runs
            else ""
        )
        + ".</p>"
    )
