"""Short simulation runs the report tests draw, run once for the package."""

from __future__ import annotations

from pathlib import Path

import pytest

from steadyarm.report.model_report import write_model_report
from steadyarm.sim.runner import RunResult, run_scenario
from steadyarm.sim.scenario import load_scenario, scenario_dir

SHORT = (
    ("duration: 4.0", "duration: 0.6"),
    ("settle_time: 0.5", "settle_time: 0.2"),
    ("wall_distance: 0.08", "wall_distance: 0.01"),
)
"""push-wall cut to 0.2 s of settling and 0.4 s of pushing, the wall 1 cm from the hand (at 8 cm
the hand would not reach it in 0.4 s: a "no contact" run)."""


@pytest.fixture(scope="package")
def wall_runs(tmp_path_factory: pytest.TempPathFactory) -> tuple[RunResult, RunResult]:
    """push-wall on spot-arm, shortened, limiter on and off."""
    text = (scenario_dir() / "push-wall.yaml").read_text()
    for old, new in SHORT:
        assert old in text
        text = text.replace(old, new)
    path = tmp_path_factory.mktemp("scenarios") / "push-wall.yaml"
    path.write_text(text)
    scenario = load_scenario(path)
    return run_scenario(scenario.with_limiter(True)), run_scenario(scenario.with_limiter(False))


@pytest.fixture(scope="package")
def model_report_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The model report of the built-in robots, linking to ``sim/index.html``, as the demo."""
    folder = tmp_path_factory.mktemp("report")
    write_model_report(folder, sim_report="sim/index.html")
    return folder
