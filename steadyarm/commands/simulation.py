"""``steadyarm sim``, ``steadyarm demo`` and ``steadyarm faults``: MuJoCo runs, then their report.

``run_sim(SCENARIO.yaml, limiter, json_path, report_dir)`` runs one scenario;
``run_demo(report_dir)`` runs every shipped scenario on each robot with the limiter on and off,
then the fault-injection scenarios on ``spot-arm``, and writes the report;
``run_fault_demo(report_dir)`` runs only the fault-injection scenarios (and the nominal runs
they are compared with). They return an exit code (0 ok, 1 a steadyarm error, 3 a run without
injected faults failed with the limiter on; a fault run that fails is a result, not an error)
and print one summary line per run.
"""

from __future__ import annotations

import html
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from tqdm import tqdm

from steadyarm.commands.exit_codes import OK, RUN_FAILED, exits_on_error
from steadyarm.errors import ConfigError, SteadyArmError
from steadyarm.report.fault_report import fault_summary
from steadyarm.report.model_report import write_model_report
from steadyarm.report.sim_report import demo_intro, folder_size, run_summary, write_sim_report
from steadyarm.report.sweep_report import write_sweep_report
from steadyarm.sim.free_motion_sweep import free_motion_cases, run_cases
from steadyarm.sim.runner import RunResult, run_scenario
from steadyarm.sim.scenario import (
    Scenario,
    load_scenario,
    scenario_dir,
    shipped_fault_scenarios,
    shipped_scenarios,
    shipped_terrain_scenarios,
)
from steadyarm.sim.sweep import SweepSpec, parse_vary
from steadyarm.sim.sweep_executor import run_sweep
from steadyarm.sim.sweep_summary import summarize

DEMO_ROBOT = "spot-arm"
OTHER_ROBOTS = ("b1-z1", "anymal-kinova", "g1")
DEMO_SWEEP_RUNS = 6
"""Draws of the demo's randomized sweep (each limiter on and off: about a minute on 2 cores)."""
DEMO_SWEEP_VARY = ("friction=0.4:0.9", "payload=0:3", "direction=cone:30", "stance=stiff,balance")
"""What the demo's sweep varies (``steadyarm sweep --vary``)."""
"""Also run by the demo: their arms are weak next to their bases (the report says where)."""


@exits_on_error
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
        0 when the run held (or the limiter was off), 3 when it failed with the limiter on or
        never reached its contact ("no contact"), 1 on a steadyarm error (message on stderr).
    """
    scenario = _scenario(scenario_path, limiter)
    result = run_scenario(scenario, progress=True)
    print(run_summary(result))
    if json_path is not None:
        text = json.dumps(result.to_json(), indent=1)
        if str(json_path) == "-":
            print(text)
        else:
            Path(json_path).write_text(text)
    if report_dir is not None:
        index = write_sim_report([result], report_dir, title=f"steadyarm: {scenario.name}")
        print(f"report: {index}")
    return RUN_FAILED if _failed_with_limiter([result]) else OK


def _scenario(scenario_path: str | Path, limiter: str | None) -> Scenario:
    """The scenario from a file or a shipped scenario's name, its limiter ``"on"``/``"off"``."""
    path = Path(scenario_path)
    if not path.exists():
        shipped = [*shipped_scenarios(), *shipped_fault_scenarios(), *shipped_terrain_scenarios()]
        by_name = {p.stem: p for p in shipped}
        path = by_name.get(str(scenario_path), path)
    scenario = load_scenario(path)
    if limiter is None:
        return scenario
    if limiter not in ("on", "off"):
        raise ConfigError("--limiter", limiter, "on or off")
    return scenario.with_limiter(limiter == "on")


def _failed_with_limiter(results: Sequence[RunResult]) -> bool:
    """A run with the limiter on failed, or never reached its contact (then it showed nothing).

    Fault runs are not passed here: theirs is a result.
    """
    return any(
        r.scenario.limiter.enabled and r.metrics.verdict in ("failed", "no contact")
        for r in results
    )


def _on_robot(scenario: Scenario, robot: str) -> Scenario:
    return scenario.on_robot(robot)  # with the file's ``robots`` entry for it, if any


def demo_scenarios(robots: Sequence[str] = (DEMO_ROBOT,)) -> list[Scenario]:
    """Every shipped scenario on each robot (at its default pose), limiter on then off."""
    out = []
    for robot in robots:
        for path in shipped_scenarios():
            s = _on_robot(load_scenario(path), robot)
            out += [s.with_limiter(True), s.with_limiter(False)]
    return out


def terrain_demo_scenarios(robots: Sequence[str] = (DEMO_ROBOT,)) -> list[Scenario]:
    """The shipped terrain scenarios (slope, stairs, steps) whose robot is in ``robots``.

    Each file names its robot (its ground is per foot, its pose robot-specific); limiter on,
    then off.
    """
    out = []
    for path in shipped_terrain_scenarios():
        s = load_scenario(path)
        if s.robot.label in robots:
            out += [s.with_limiter(True), s.with_limiter(False)]
    return out


def fault_scenarios(robot: str = DEMO_ROBOT) -> list[Scenario]:
    """The shipped fault-injection scenarios on ``robot``, as their files set them."""
    return [_on_robot(load_scenario(p), robot) for p in shipped_fault_scenarios()]


def nominal_scenarios(faulty: Sequence[Scenario]) -> list[Scenario]:
    """The shipped scenario of each task the fault scenarios use, on their robot, limiter on."""
    out = []
    for kind, robot in dict.fromkeys((s.task.kind, s.robot.label) for s in faulty):
        path = scenario_dir() / f"{kind}.yaml"
        if path.is_file():
            out.append(_on_robot(load_scenario(path), robot).with_limiter(True))
    return out


def _run_all(scenarios: Sequence[Scenario], desc: str) -> tuple[list[RunResult], float]:
    """Run each scenario, printing its summary line; the results and the wall time [s]."""
    wall0 = time.perf_counter()
    results = []
    for s in tqdm(scenarios, desc=desc, unit="run"):
        r = run_scenario(s, progress=True)
        tqdm.write(run_summary(r))
        results.append(r)
    return results, time.perf_counter() - wall0


@exits_on_error
def run_fault_demo(report_dir: str | Path = "report/faults", robot: str = DEMO_ROBOT) -> int:
    """The fault-injection scenarios on ``robot`` (limiter on) and the nominal runs of their tasks.

    Writes ``DIR/index.html`` (the fault-injection table and plots) and ``DIR/sim.json``
    (``runs``: the nominal runs; ``fault_runs``: each with ``held`` and ``why``), and prints
    one line per fault run.

    Returns:
        0 when the runs completed and every nominal run held (a fault run that fails is a
        result), 3 when a nominal run failed, 1 on a steadyarm error.
    """
    faulty = fault_scenarios(robot)
    nominal, nominal_wall = _run_all(nominal_scenarios(faulty), "nominal runs")
    fault_runs, fault_wall = _run_all(faulty, "fault runs")
    wall = nominal_wall + fault_wall
    print(fault_summary(fault_runs, nominal))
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
    return RUN_FAILED if any(r.metrics.failed for r in nominal) else OK


def _demo_sweep(folder: Path, runs: int) -> Path:
    """The demo's randomized sweep of push-wall on the demo robot; the report's index."""
    spec = SweepSpec("push-wall", DEMO_ROBOT, runs, 0, tuple(map(parse_vary, DEMO_SWEEP_VARY)))
    records = run_sweep(spec, None)
    summary = summarize(records)
    print(summary.text())
    title = f"steadyarm demo: randomized sweep of push-wall on {DEMO_ROBOT}"
    return write_sweep_report(records, summary, title, folder)


@exits_on_error
def run_demo(
    report_dir: str | Path = "report",
    robots: Sequence[str] = (DEMO_ROBOT, *OTHER_ROBOTS),
    faults: bool = True,
    free_motion: bool = True,
    sweep_runs: int = DEMO_SWEEP_RUNS,
) -> int:
    """``steadyarm demo [--report DIR]``: the shipped scenarios, limiter on and off.

    Spot with arm first, then the other built-in robots (``robots``); then, when ``faults`` and
    ``spot-arm`` is among the robots, the fault-injection scenarios on ``spot-arm`` (limiter
    on; a table in the simulation report); when ``free_motion``, a small sweep of fast swings
    and unplanned impacts on ``spot-arm``, limiter on and off (its own section); with
    ``sweep_runs`` > 0, a randomized sweep of that many draws (``DIR/sweep/``, linked).

    Writes ``DIR/index.html`` (the model report of the built-in robots, with a link to the
    simulation), ``DIR/sim/index.html`` and ``DIR/sim/sim.json``.

    Returns:
        0 when every limiter-on run without injected faults held, 3 otherwise, 1 on a
        steadyarm error.
    """
    folder = Path(report_dir)
    scenarios = demo_scenarios(robots) + terrain_demo_scenarios(robots)
    results, wall = _run_all(scenarios, "scenarios")
    fault_runs: list[RunResult] = []
    fault_wall = 0.0
    if faults and DEMO_ROBOT in robots:
        fault_runs, fault_wall = _run_all(fault_scenarios(DEMO_ROBOT), "fault scenarios")
        print(fault_summary(fault_runs, results))
    free_runs = []
    if free_motion and DEMO_ROBOT in robots:
        free_runs = run_cases(free_motion_cases(DEMO_ROBOT), desc="free-motion sweep")
    sweep_link = ""
    if sweep_runs > 0 and DEMO_ROBOT in robots:
        _demo_sweep(folder / "sweep", sweep_runs)
        vary = " ".join(f"--vary {html.escape(v)}" for v in DEMO_SWEEP_VARY)
        sweep_link = (
            f"<p>A small randomized sweep ({sweep_runs} draws of push-wall on {DEMO_ROBOT}, "
            "each limiter on and off, <code>steadyarm sweep --scenario push-wall --robot "
            f"{DEMO_ROBOT} --runs {sweep_runs} {vary}</code>): "
            "<a href='../sweep/index.html'>its report</a>.</p>"
        )
    index = write_sim_report(
        results,
        folder / "sim",
        title="steadyarm demo: MuJoCo simulation",
        intro=demo_intro(results, wall, fault_runs, fault_wall, DEMO_ROBOT) + sweep_link,
        fault_results=fault_runs,
        free_motion_runs=free_runs,
    )
    print(f"simulation report: {index}")
    try:
        print(f"model report: {write_model_report(folder, sim_report='sim/index.html')}")
    except (ImportError, SteadyArmError) as e:  # the simulation report stands alone
        print(f"steadyarm: model report not written: {e}", file=sys.stderr)
    mb, n = folder_size(folder)
    print(f"report: {mb:.1f} MB in {n} files in {folder}")
    return RUN_FAILED if _failed_with_limiter(results) else OK
