"""Randomized sweeps: draws, parameters, resuming, local against Ray, the summary's rates.

Draws are a function of (seed, index); parameters reach the scenario; an interrupted sweep
resumes; local processes and Ray give the same records.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from steadyarm.errors import ConfigError
from steadyarm.sim.balance_stance import stance_controller
from steadyarm.sim.sweep import SweepSpec, draw, parse_vary, scenario_raw
from steadyarm.sim.sweep_executor import read_records, run_sweep
from steadyarm.sim.sweep_summary import summarize, wilson_interval

SHORT = (
    "name: short-push\nrobot: spot-arm\n"
    "task: {kind: push-wall, wall_distance: 0.02, push_force: 40.0, ramp_time: 0.2}\n"
    "duration: 0.5\nsettle_time: 0.2\n"
)


def short_spec(tmp_path: Path, runs: int = 2) -> SweepSpec:
    path = tmp_path / "short-push.yaml"
    path.write_text(SHORT)
    varies = tuple(parse_vary(v) for v in ("friction=0.5:0.8", "payload=0:1", "direction=cone:20"))
    return SweepSpec(str(path), None, runs, 7, varies)


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("friction", "vary"),
        ("friction=0.9:0.4", "vary.friction"),
        ("friction=0:0.4", "vary.friction"),
        ("payload=a:b", "vary.payload"),
        ("direction=ball:30", "vary.direction"),
        ("stance=stiff,wobbly", "vary.stance"),
        ("gravity=0:1", "vary"),
    ],
)
def test_bad_vary_names_the_field(text: str, field: str) -> None:
    with pytest.raises(ConfigError) as info:
        parse_vary(text)
    assert info.value.field == field


def test_the_stance_choice_picks_gains_or_the_balance_stance(tmp_path: Path) -> None:
    spec = short_spec(tmp_path)
    params = {**draw(spec, 0), "stance": "balance"}
    stance = scenario_raw(spec, params, limiter=True)["stance_controller"]
    # the stance QP assumes the friction the controller is told
    assert stance == {"kind": "balance", "friction": params["friction"]}
    assert stance_controller(stance).friction == params["friction"]  # type: ignore[union-attr]
    params["stance"] = "menagerie"
    raw = scenario_raw(spec, params, limiter=True)
    assert raw["stance_gains"] == "menagerie" and "stance_controller" not in raw
    assert parse_vary("stance=stiff,balance").choices == ("stiff", "balance")


def test_told_gains_tell_a_pd_stance_its_kp_and_leave_the_balance_stance_rigid(
    tmp_path: Path,
) -> None:
    """``told="gains"``: leg_joint_stiffness = the PD legs' kp and claim 2's bound; not balance."""
    spec = SweepSpec(
        short_spec(tmp_path).scenario, None, 2, 7, (parse_vary("stance=stiff,balance"),), "gains"
    )
    params = draw(spec, 0)
    assert params["told"] == "gains"
    for stance, kp in (("stiff", 5000.0), ("menagerie", 500.0), (None, 5000.0)):
        raw = scenario_raw(spec, {**params, "stance": stance}, limiter=True)
        assert raw["leg_joint_stiffness"] == kp
        assert raw["max_base_displacement"] == [0.02, 0.087]
    raw = scenario_raw(spec, {**params, "stance": "balance"}, limiter=True)
    assert "leg_joint_stiffness" not in raw and "max_base_displacement" not in raw
    rigid = scenario_raw(short_spec(tmp_path), draw(short_spec(tmp_path), 0), limiter=True)
    assert "leg_joint_stiffness" not in rigid
    with pytest.raises(ConfigError) as info:
        SweepSpec(spec.scenario, None, 2, 7, (), "soft")
    assert info.value.field == "told"
    with pytest.raises(ConfigError, match="soles") as info:  # no compliance model for soles
        SweepSpec(spec.scenario, "g1", 2, 7, (), "gains")
    assert info.value.field == "told"


def test_draws_depend_only_on_seed_and_index(tmp_path: Path) -> None:
    """Same (seed, index) -> same draw; in range; the direction within its cone."""
    spec = short_spec(tmp_path)
    a, b = draw(spec, 3), draw(spec, 3)
    assert a == b and draw(spec, 4) != a
    for i in range(50):
        p = draw(spec, i)
        assert (
            0.5 <= p["friction"] <= 0.8
            and p["friction"] <= p["true_friction"] <= 1.3 * p["friction"]
        )
        assert 0.0 <= p["payload"] <= 1.0
        assert math.degrees(math.acos(np.clip(p["direction"][0], -1, 1))) <= 20.0 + 1e-9
    raw = scenario_raw(spec, a, limiter=False)
    assert raw["limiter"]["enabled"] is False and raw["friction"] == a["friction"]
    assert raw["task"]["direction"] == a["direction"]
    kinds = {f["kind"]: f for f in raw["faults"]}
    assert kinds["friction"]["true_friction"] == a["true_friction"]


def test_a_sweep_resumes_and_ray_gives_the_same_records(tmp_path: Path) -> None:
    """Two runs locally into a file; a rerun skips them; the same draws on Ray are equal."""
    spec = short_spec(tmp_path)
    out = tmp_path / "sweep.jsonl"
    first = run_sweep(spec, out, workers=1, progress=False)
    assert [r["index"] for r in first] == [0, 1] and len(out.read_text().splitlines()) == 2
    again = run_sweep(spec, out, workers=1, progress=False)
    assert again == first and len(out.read_text().splitlines()) == 2  # nothing rerun
    assert json.loads(out.read_text().splitlines()[0])["params"] == draw(spec, 0)
    pytest.importorskip("ray")
    on_ray = run_sweep(spec, None, ray_address="local", progress=False)
    assert on_ray == first


def test_records_of_another_seed_are_refused(tmp_path: Path) -> None:
    out = tmp_path / "sweep.jsonl"
    out.write_text(json.dumps({"schema": "steadyarm.sweep/1", "seed": 1, "index": 0}) + "\n")
    with pytest.raises(ConfigError):
        read_records(out, short_spec(tmp_path))


def test_records_of_other_draws_are_refused(tmp_path: Path) -> None:
    """A resumed file must hold this sweep's draws: other --vary or --told settings are refused."""
    spec = short_spec(tmp_path)
    out = tmp_path / "sweep.jsonl"
    record = {"schema": "steadyarm.sweep/1", "seed": spec.seed, "index": 0}
    out.write_text(json.dumps({**record, "params": draw(spec, 0)}) + "\n")
    assert list(read_records(out, spec)) == [0]
    out.write_text(json.dumps({**record, "params": {**draw(spec, 0), "told": "gains"}}) + "\n")
    with pytest.raises(ConfigError) as info:
        read_records(out, spec)
    assert "--told" in info.value.expected


def test_wilson_interval_and_summary() -> None:
    """0 of 200 -> [0, 1.9 %]; 60 of 200 -> about [24, 37] %; rates and the worst runs."""
    assert wilson_interval(0, 200) == pytest.approx((0.0, 0.0188), abs=1e-4)
    lo, hi = wilson_interval(60, 200)
    assert lo == pytest.approx(0.240, abs=2e-3) and hi == pytest.approx(0.368, abs=2e-3)

    def outcome(failed: bool, tilt: float, used: float) -> dict[str, object]:
        return {"failed": failed, "failure": ["tip"] if failed else [], "max_tilt_deg": tilt,
                "max_foot_slip_m": 0.0, "max_foot_lift_m": 0.0, "limit_fraction_used": used,
                "limit_bound_by": "base"}  # fmt: skip

    recs = [
        {
            "index": i,
            "on": outcome(i == 2, float(i), 0.8 + 0.01 * i),
            "off": outcome(i < 3, 20.0, 1.2),
        }
        for i in range(5)
    ]
    s = summarize(recs)
    assert (s.failed_on, s.failed_off, s.base_bound_runs) == (1, 3, 5)
    assert s.worst[:2] == (2, 4) and s.force_used_median == pytest.approx(0.82)
    assert s.rate_on[0] == pytest.approx(0.2) and s.rate_on[1] < 0.2 < s.rate_on[2]
    assert s.by_stance == (("scenario", 5, 1, 3),)


def test_a_drawn_limit_fraction_may_not_pass_the_rest_fraction(tmp_path: Path) -> None:
    """A draw above the scenario's rest_limit_fraction would be refused in a worker: now."""
    path = tmp_path / "rest.yaml"
    path.write_text(SHORT + "limiter: {rest_limit_fraction: 0.9}\n")
    SweepSpec(str(path), None, 2, 7, (parse_vary("limit_fraction=0.7:0.9"),))
    with pytest.raises(ConfigError, match=r"rest_limit_fraction 0\.9") as info:
        SweepSpec(str(path), None, 2, 7, (parse_vary("limit_fraction=0.7:0.95"),))
    assert info.value.field == "vary"
