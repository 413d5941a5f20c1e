"""Fault injection: the schema names bad fields, and each fault reaches what it should in MuJoCo."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from steadyarm.errors import ConfigError
from steadyarm.sim.faults import (
    FAULT_KINDS,
    BaseUpdatesFault,
    FaultInjector,
    FrictionFault,
    PayloadFault,
    ShoveFault,
    TorqueSensorFault,
    parse_faults,
)
from steadyarm.sim.runner import Runner, RunResult, run_scenario
from steadyarm.sim.scenario import (
    Scenario,
    load_scenario,
    scenario_from_dict,
    shipped_fault_scenarios,
    shipped_scenarios,
)

BASE: dict[str, Any] = {"name": "t", "robot": "spot-arm", "task": {"kind": "push-wall"}}


def _short(task: dict[str, Any], faults: list[dict[str, Any]], **over: Any) -> Scenario:
    """A short spot-arm run: 0.2 s of settling, then ``duration - 0.2`` s of task."""
    raw = dict(BASE, task=task, faults=faults, duration=0.5, settle_time=0.2)
    raw.update(over)
    return scenario_from_dict(raw)


@pytest.mark.parametrize(
    ("faults", "field"),
    [
        ({"kind": "torque_sensor", "noise_std": -1.0}, "faults[0].noise_std"),
        ({"kind": "torque_sensor", "bias": [0.0, "x"]}, "faults[0].bias[1]"),
        ({"kind": "torque_sensor", "bias": float("nan")}, "faults[0].bias"),
        ({"kind": "torque_sensor", "noise": 1.0}, "faults[0].noise"),
        ({"kind": "base_updates", "delay": -0.01}, "faults[0].delay"),
        ({"kind": "base_updates", "drop_probability": 1.5}, "faults[0].drop_probability"),
        ({"kind": "base_updates", "drop_windows": [[1.0, 0.5]]}, "faults[0].drop_windows[0]"),
        ({"kind": "base_updates", "drop_windows": [[0.1]]}, "faults[0].drop_windows[0]"),
        ({"kind": "base_updates", "drop_windows": 3}, "faults[0].drop_windows"),
        ({"kind": "friction", "true_friction": 0.0}, "faults[0].true_friction"),
        ({"kind": "friction", "true_friction": "low"}, "faults[0].true_friction"),
        ({"kind": "payload", "mass": -2.0}, "faults[0].mass"),
        ({"kind": "payload"}, "faults[0]"),
        ({"kind": "shove", "force": [0.0, 60.0]}, "faults[0].force"),
        ({"kind": "shove", "force": [0.0, 60.0, 0.0], "start": -1.0}, "faults[0].start"),
        ({"kind": "shove", "force": [0.0, 60.0, 0.0], "duration": 0.0}, "faults[0].duration"),
        ({"kind": "sensor_dropout"}, "faults[0].kind"),
        ("friction", "faults[0]"),
    ],
)
def test_fault_errors_name_the_field(faults: Any, field: str) -> None:
    """A wrong fault key or value raises ConfigError naming ``faults[i].field``."""
    with pytest.raises(ConfigError) as info:
        scenario_from_dict(dict(BASE, faults=[faults]))
    assert info.value.field == field


def test_each_kind_once() -> None:
    """A fault kind given twice names the second entry's kind."""
    raw = [{"kind": "payload", "mass": 1.0}, {"kind": "payload", "mass": 2.0}]
    with pytest.raises(ConfigError) as info:
        parse_faults(raw)
    assert info.value.field == "faults[1].kind"


def test_faults_must_be_a_list() -> None:
    """``faults`` that is not a list names ``faults``."""
    with pytest.raises(ConfigError) as info:
        scenario_from_dict(dict(BASE, faults={"kind": "payload", "mass": 1.0}))
    assert info.value.field == "faults"


def test_per_joint_length_is_checked_against_the_robot() -> None:
    """A per-joint bias with the wrong number of joints is refused when the injector is built."""
    with pytest.raises(ConfigError) as info:
        FaultInjector([FrictionFault(0.4), TorqueSensorFault(bias=(1.0, 2.0))], n_arm=6, seed=0)
    assert info.value.field == "faults[1].bias"


def test_valid_faults_are_values() -> None:
    """Every kind parses to a frozen value with its fields converted and described in units."""
    faults = parse_faults(
        [
            {"kind": "torque_sensor", "noise_std": 1, "bias": [0, 1, 2, 3, 4, 5]},
            {"kind": "base_updates", "delay": 0.02, "drop_windows": [[0.1, 0.2]]},
            {"kind": "friction", "true_friction": 0.4},
            {"kind": "payload", "mass": 2},
            {"kind": "shove", "force": [0, 60, 0], "start": 1, "duration": 0.2},
        ]
    )
    assert {f.kind for f in faults} == set(FAULT_KINDS)
    sensor, updates, _, payload, shove = faults
    assert isinstance(shove, ShoveFault) and shove.force == (0.0, 60.0, 0.0)
    assert isinstance(sensor, TorqueSensorFault) and sensor.bias == (0.0, 1.0, 2.0, 3.0, 4.0, 5.0)
    assert isinstance(updates, BaseUpdatesFault) and updates.drop_windows == ((0.1, 0.2),)
    assert isinstance(payload, PayloadFault) and "2 kg" in payload.describe()
    with pytest.raises(dataclasses.FrozenInstanceError):
        payload.mass = 3.0  # type: ignore[misc]
    assert faults[0].to_json()["bias"] == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]


def test_fault_scenarios_are_shipped_apart() -> None:
    """The fault scenarios load, cover every kind, and are not among the regular demo's files."""
    paths = shipped_fault_scenarios()
    kinds = {f.kind for p in paths for f in load_scenario(p).faults}
    assert kinds == set(FAULT_KINDS)
    assert not set(paths) & set(shipped_scenarios())
    assert all(not load_scenario(p).faults for p in shipped_scenarios())
    tasks = {load_scenario(p).task.kind for p in paths}
    assert tasks == {"push-wall", "pull-handle", "lift-payload"}


def test_sensor_noise_is_seeded() -> None:
    """The same seed gives the same measured torques; another seed other ones."""
    fault = [TorqueSensorFault(noise_std=2.0, bias=1.0)]

    def draws(seed: int) -> np.ndarray:
        inj = FaultInjector(fault, n_arm=6, seed=seed)
        return np.array([inj.measured_torque(np.zeros(6), 0.001 * k) for k in range(50)])

    a, b, c = draws(3), draws(3), draws(4)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)
    assert abs(float(a.mean()) - 1.0) < 0.5  # the bias is there
    inj = FaultInjector(fault, n_arm=6, seed=3)
    assert np.array_equal(inj.measured_torque(np.ones(6), -0.1), np.ones(6))  # settling: none


def test_delayed_updates_arrive_late_with_their_own_stamp() -> None:
    """A 20 ms delay hands each update over 20 ms later, stamped with its computation time."""
    inj = FaultInjector([BaseUpdatesFault(delay=0.02)], n_arm=6, seed=0)
    q = np.zeros(3)
    inj.base_update(1.0, 0.5, q, None)
    assert inj.arrivals(1.019) == []
    (u,) = inj.arrivals(1.020)
    assert u.t == 1.0 and u.arrival == pytest.approx(1.02)
    assert inj.counts.max_update_age_s == pytest.approx(0.02)


def test_noisy_run_is_reproducible() -> None:
    """Two runs with the same seed and a noisy sensor see the same residuals; another seed not."""
    task = {"kind": "fast-swing", "amplitude": 0.05}
    fault = [{"kind": "torque_sensor", "noise_std": 3.0}]
    s = _short(task, fault, duration=0.35)
    a, b = run_scenario(s), run_scenario(s)
    c = run_scenario(dataclasses.replace(s, seed=1))
    late = a.trace.t > 0.01
    assert np.array_equal(a.trace.residual, b.trace.residual)
    assert not np.allclose(a.trace.residual[late], c.trace.residual[late])


@pytest.fixture(scope="module")
def dropped() -> RunResult:
    """Fast swing, limiter on; every base update from task time 0.05 s to 0.2 s is lost."""
    task = {"kind": "fast-swing", "amplitude": 0.05}
    fault = [{"kind": "base_updates", "drop_windows": [[0.05, 0.2]]}]
    return run_scenario(_short(task, fault, duration=0.6))


def test_dropped_updates_make_the_model_stale(dropped: RunResult) -> None:
    """A 150 ms gap in base updates shows as ``stale_model`` for about 125 ticks, then clears."""
    stale = dropped.controller_faults.get("stale_model", 0)
    # stale from 25 ms after the last update before the window to the first one after it
    assert 115 <= stale <= 135, dropped.controller_faults
    assert dropped.injected["updates_dropped"] == 30
    assert not dropped.metrics.failed


def test_fault_table_in_the_report(dropped: RunResult, tmp_path: Path) -> None:
    """The sim report gets a fault-injection table saying held and naming the stale mode."""
    from steadyarm.report.fault_report import explain_fault_run, fault_rows
    from steadyarm.report.sim_report import write_sim_report

    why = explain_fault_run(dropped)
    assert why.startswith("held") and "stale-model" in why
    (row,) = fault_rows([dropped])
    assert row["base"] == "held" and "stale_model" in row["flagged by the controller (ticks)"]
    index = write_sim_report([], tmp_path, pictures=False, fault_results=[dropped])
    assert "Fault injection" in index.read_text()


def test_true_friction_reaches_mujoco() -> None:
    """``true_friction`` is on MuJoCo's floor and feet; the controller keeps the assumed one."""
    s = _short({"kind": "push-wall"}, [{"kind": "friction", "true_friction": 0.4}])
    runner = Runner(s)
    m = runner.scene.model
    feet = np.asarray(runner.scene.foot_geom_ids)
    assert np.allclose(m.geom_friction[feet, 0], 0.4)
    floor = [i for i in range(m.ngeom) if m.geom_type[i] == 0]  # mjGEOM_PLANE
    assert floor and np.allclose(m.geom_friction[floor, 0], 0.4)
    assert runner.controller.stance.friction == 0.6


def test_unknown_payload_changes_the_ee_force() -> None:
    """A 2 kg payload nobody told the controller about: the hand holds about 2 g N up."""
    task = {"kind": "fast-swing", "amplitude": 0.0}
    fault = [{"kind": "payload", "mass": 2.0}]
    s = _short(task, fault, duration=0.6, limiter=False)
    plain = Runner(dataclasses.replace(s, faults=()))
    runner = Runner(s)
    body = runner.scene.ee_body_id
    assert runner.scene.model.body_mass[body] == pytest.approx(
        plain.scene.model.body_mass[body] + 2.0
    )
    r = runner.run()
    late = r.trace.t > 0.1
    assert np.allclose(r.trace.ee_force[late].mean(axis=0), [0.0, 0.0, 2.0 * 9.81], atol=1.5)
    assert r.metrics.peak_ee_force_N > 15.0
    assert np.allclose(plain.run().trace.ee_force, 0.0)


def test_a_shove_pushes_the_base_while_it_lasts() -> None:
    """The push acts on the root body from start for duration: the base moves its way."""
    f = ShoveFault(force=(0.0, 300.0, 0.0), start=0.05, duration=0.1)
    assert f.force_at(0.04) == (0.0, 0.0, 0.0) and f.force_at(0.1) == (0.0, 300.0, 0.0)
    assert f.force_at(0.16) == (0.0, 0.0, 0.0) and "shove (0, 300, 0) N" in f.describe()
    task = {"kind": "fast-swing", "amplitude": 0.0}
    s = _short(task, [{"kind": "shove", "force": [0.0, 300.0, 0.0], "start": 0.05,
                       "duration": 0.1}], duration=0.6, limiter=False)  # fmt: skip
    shoved = run_scenario(s).trace
    plain = run_scenario(dataclasses.replace(s, faults=())).trace
    moved = shoved.com_xy - plain.com_xy
    before = shoved.t < 0.05
    assert np.abs(moved[before]).max() < 1e-9  # the same run until the shove
    assert moved[:, 1].max() > 5e-3 and abs(moved[:, 0]).max() < 0.5 * moved[:, 1].max()
