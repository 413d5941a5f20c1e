"""``steadyarm sweep``: randomized closed-loop runs of one scenario, limiter on and off."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from steadyarm.commands.exit_codes import OK, RUN_FAILED, exits_on_error
from steadyarm.report.sweep_report import write_sweep_report
from steadyarm.sim.sweep import SweepSpec, parse_vary
from steadyarm.sim.sweep_executor import run_sweep
from steadyarm.sim.sweep_summary import summarize


@exits_on_error
def run_sweep_command(
    scenario: str,
    robot: str | None,
    runs: int,
    seed: int,
    vary: Sequence[str],
    json_path: str | None,
    report_dir: str | None,
    workers: int | None = None,
    ray_address: str | None = None,
    told: str = "rigid",
) -> int:
    """Run the sweep (resuming ``json_path``), print its summary, write the report.

    Returns:
        0, 3 when a limiter-on run failed, 1 on a steadyarm error (message on stderr).
    """
    spec = SweepSpec(scenario, robot, runs, seed, tuple(parse_vary(v) for v in vary), told)
    path = Path(json_path) if json_path else None
    records = run_sweep(spec, path, workers=workers, ray_address=ray_address)
    summary = summarize(records)
    print(summary.text())
    if report_dir:
        title = f"steadyarm sweep: {scenario} on {robot or 'its robot'}, seed {seed}"
        print(f"sweep report: {write_sweep_report(records, summary, title, Path(report_dir))}")
    return RUN_FAILED if summary.failed_on else OK
