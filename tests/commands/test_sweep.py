"""``steadyarm sweep`` from the command line: one draw, its JSON line, the report."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from steadyarm.cli import main
from tests.sim.test_sweep import SHORT


def test_sweep_command_writes_records_summary_and_report(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = tmp_path / "short.yaml"
    scenario.write_text(SHORT)
    out, report = tmp_path / "s.jsonl", tmp_path / "report"
    argv = ["sweep", "--scenario", str(scenario), "--runs", "1", "--seed", "3",
            "--vary", "friction=0.5:0.7", "--vary", "stance=stiff",
            "--json", str(out), "--report", str(report), "--workers", "1"]  # fmt: skip
    code = main(argv)
    rec = json.loads(out.read_text())
    assert code == (3 if rec["on"]["failed"] else 0)
    assert rec["params"]["stance"] == "stiff" and 0.5 <= rec["params"]["friction"] <= 0.7
    text = capsys.readouterr().out
    assert "1 runs: failed with the limiter" in text
    assert (report / "index.html").is_file() and (report / "sweep.png").is_file()
    assert json.loads((report / "summary.json").read_text())["runs"] == 1


def test_sweep_command_bad_vary_is_exit_1(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", "--scenario", "push-wall", "--vary", "friction=2:1"]) == 1
    assert "vary.friction" in capsys.readouterr().err
