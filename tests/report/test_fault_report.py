"""The fault-injection part of the report: one line of why per run, the table, the section."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from steadyarm.report.fault_report import (
    FAULT_COLUMNS,
    explain_fault_run,
    fault_rows,
    fault_summary,
    nominal_run,
)
from steadyarm.report.sim_report import write_sim_report
from steadyarm.sim.faults import (
    BaseUpdatesFault,
    Fault,
    FrictionFault,
    PayloadFault,
    TorqueSensorFault,
)
from steadyarm.sim.runner import RunResult


def with_faults(r: RunResult, *faults: Fault) -> RunResult:
    """``r`` as if its scenario had had ``faults`` (the measurements stay; for the text only)."""
    scenario = dataclasses.replace(r.scenario, name=f"{r.scenario.name}-fault", faults=faults)
    return dataclasses.replace(r, scenario=scenario)


def test_nominal_run_is_the_limiter_on_run_without_faults(
    wall_runs: tuple[RunResult, RunResult],
) -> None:
    """Same task and robot, limiter on, no faults; None when there is none."""
    on, off = wall_runs
    faulty = with_faults(on, FrictionFault(true_friction=0.3))
    assert nominal_run(faulty, [off, faulty, on]) is on
    assert nominal_run(faulty, [off]) is None


def test_each_fault_kind_gets_its_clause(wall_runs: tuple[RunResult, RunResult]) -> None:
    """One clause per fault, in the order of the scenario, after held or FAILED."""
    on, _ = wall_runs
    faults = (
        FrictionFault(true_friction=0.9),
        BaseUpdatesFault(delay=0.05),
        TorqueSensorFault(noise_std=1.0),
        PayloadFault(mass=2.0),
    )
    why = explain_fault_run(with_faults(on, *faults), on)
    head = "held" if not on.metrics.failed else "FAILED ("
    assert why.startswith(head)
    clauses = why.split(": ", 1)[1].split("; ")
    assert clauses[0] == "friction 0.9 >= assumed 0.6: the model is conservative"
    assert "updates lost" in why and "contact seen on" in why and "unknown 2 kg" in why


def test_slipping_on_low_friction_is_explained(wall_runs: tuple[RunResult, RunResult]) -> None:
    """A run that slid on a floor below the assumed friction says the model allowed too much."""
    on, _ = wall_runs
    slid = dataclasses.replace(
        on, metrics=dataclasses.replace(on.metrics, failed=True, failure=("slip",))
    )
    why = explain_fault_run(with_faults(slid, FrictionFault(true_friction=0.3)))
    assert why.startswith("FAILED (slip ")
    assert "friction 0.3 < assumed 0.6: the model allows forces the floor cannot hold" in why


def test_fault_table_and_section(wall_runs: tuple[RunResult, RunResult], tmp_path: Path) -> None:
    """The nominal row first, then the fault run; sim.json's fault runs carry held and why."""
    on, _ = wall_runs
    faulty = with_faults(on, BaseUpdatesFault(delay=0.05))
    rows = fault_rows([faulty], [on])
    assert len(rows) == 2 and rows[0]["fault"] == "none"
    assert set(rows[1]) == set(FAULT_COLUMNS)
    assert rows[1]["why"] == explain_fault_run(faulty, on)
    index = write_sim_report([on], tmp_path, pictures=False, fault_results=[faulty])
    assert "<h2 id='fault-injection'>Fault injection</h2>" in index.read_text()
    assert (tmp_path / "faults_push-wall_spot-arm.png").is_file()
    (entry,) = json.loads((tmp_path / "sim.json").read_text())["fault_runs"]
    assert entry["held"] == (not on.metrics.failed)
    assert entry["why"] == rows[1]["why"]
    summary = fault_summary([faulty], [on])
    assert summary == f"fault injection:\n  push-wall-fault: {rows[1]['why']}"
