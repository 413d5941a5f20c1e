"""The simulation runner: rate checks, and short runs that show the scenarios mean something."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from steadyarm.errors import ConfigError
from steadyarm.params import LimiterParams, StanceParams
from steadyarm.sim.runner import (
    LIMITER_OFF_MODEL_HZ,
    Runner,
    make_controller,
    rate_ratios,
    run_scenario,
)
from steadyarm.sim.scenario import Rates, Scenario, load_scenario, scenario_dir, scenario_from_dict


def test_rate_ratios_default() -> None:
    """1 kHz physics, 1 kHz arm, 200 Hz base: 1 and 5 physics steps per tick."""
    assert rate_ratios(1000, 1000, 200) == (1, 5)
    assert rate_ratios(2000, 1000, 250) == (2, 8)


@pytest.mark.parametrize(
    ("rates", "field"),
    [
        ((1000, 300, 100), "rates.arm_hz"),
        ((1000, 1000, 300), "rates.base_hz"),
        ((1000, 2000, 200), "rates.arm_hz"),
        ((1000, 500, 1000), "rates.base_hz"),
    ],
)
def test_rate_ratios_must_be_integers(rates: tuple[float, float, float], field: str) -> None:
    """A rate that does not divide the faster loop is a ConfigError naming it."""
    with pytest.raises(ConfigError) as info:
        rate_ratios(*rates)
    assert info.value.field == field


def test_runner_checks_rates_when_built() -> None:
    """The runner refuses a 300 Hz base loop under a 1 kHz arm loop when it is built."""
    s = scenario_from_dict(
        {"name": "r", "robot": "spot-arm", "task": {"kind": "fast-swing"}, "limiter": False}
    )
    s = dataclasses.replace(s, rates=Rates(1000.0, 1000.0, 300.0))
    with pytest.raises(ConfigError) as info:
        Runner(s)
    assert info.value.field == "rates.base_hz"


def test_limiter_off_clips_to_torque_limits() -> None:
    """Limiter off sends the request, clipped only to the arm's torque limits, in mode off."""
    s = scenario_from_dict(
        {"name": "r", "robot": "spot-arm", "task": {"kind": "fast-swing"}, "limiter": False}
    )
    runner = Runner(s)
    robot = runner.robot
    request = np.array([500.0, -500.0, 1.0, 0.0, 0.0, 0.0])
    q = robot.pose()
    cmd = runner.controller.arm_tick(q, np.zeros(robot.model.nv), request, np.zeros(6), t=0.0)
    assert np.allclose(cmd.tau, np.clip(request, -robot.torque_limits, robot.torque_limits))
    assert not cmd.adjusted and not cmd.contact and cmd.fault is None
    assert cmd.mode == "off"


def test_controller_gets_the_scenario_params() -> None:
    """The controller is built from the scenario's stance and limiter parameters."""
    s = scenario_from_dict(
        {
            "name": "r",
            "robot": "spot-arm",
            "task": {"kind": "push-wall"},
            "friction": 0.5,
            "min_normal_force": 10.0,
            "limiter": {"limit_fraction": 0.7, "friction_sides": 6, "projection": "euclidean"},
        }
    )
    ctrl = make_controller(s, Runner(s).robot)
    assert ctrl.stance == StanceParams(friction=0.5, min_normal_force=10.0, friction_sides=6)
    assert ctrl.limiter_params == LimiterParams(limit_fraction=0.7, projection="euclidean")


def test_limiter_off_builds_the_model_at_its_low_rate() -> None:
    """Limiter off, the base tick runs at LIMITER_OFF_MODEL_HZ only (the demo's cost)."""
    s = scenario_from_dict(
        {
            "name": "r",
            "robot": "spot-arm",
            "task": {"kind": "fast-swing", "amplitude": 0.0},
            "limiter": False,
            "duration": 1.2,
            "settle_time": 0.2,
        }
    )
    runner = Runner(s)
    r = runner.run()
    ticks = runner.controller.diagnostics.base_ticks
    assert ticks == int(s.duration * LIMITER_OFF_MODEL_HZ) + 1
    assert r.start_model is not None
    assert np.isfinite(r.trace.model_margin).all()
    # free motion touches nothing and is not judged on contact
    assert not r.metrics.contact_task and r.metrics.contact_reached is None
    assert r.metrics.verdict == "held"


def _heavy_push(limiter: bool) -> Scenario:
    s = load_scenario(scenario_dir() / "push-wall.yaml").with_limiter(limiter)
    params = dict(s.task.params, push_force=250.0, ramp_time=0.5)
    return dataclasses.replace(
        s,
        duration=1.6,
        settle_time=0.3,
        task=dataclasses.replace(s.task, params=params),
    )


def test_push_wall_without_limiter_upsets_spot() -> None:
    """Limiter off, a push beyond the quasi-static limit tips or slides Spot."""
    r = run_scenario(_heavy_push(False))
    m = r.metrics
    assert m.failed, m
    assert set(m.failure) & {"tip", "slip", "lift"}
    assert m.peak_ee_force_N > m.quasi_static_limit_N
    assert m.model_violations > 0
    assert r.trace.ee_force[:, 0].max() > 0  # the wall is pushed along +x


def test_push_wall_with_limiter_holds() -> None:
    """Limiter on, the same push leaves Spot standing and uses most of the margin."""
    r = run_scenario(_heavy_push(True))
    m = r.metrics
    assert not m.failed, m
    assert m.model_violations == 0
    assert m.ticks_adjusted > 0
    assert m.limit_fraction_used > 0.8 * r.scenario.limiter.limit_fraction
    assert r.to_json()["rest_limit_fraction"] is None  # the rigid set: no rest fraction


def test_the_json_gives_the_rest_fraction_the_controller_used() -> None:
    """Told claim 2's bound, the run's controller allowed a settled push the default 1.0."""
    s = dataclasses.replace(_heavy_push(True), duration=0.5, settle_time=0.2)
    stance = dataclasses.replace(
        s.stance, leg_joint_stiffness=5000.0, max_base_displacement=(0.02, 0.087)
    )
    r = run_scenario(dataclasses.replace(s, stance=stance))
    assert r.rest_limit_fraction == r.to_json()["rest_limit_fraction"] == 1.0


def test_payload_force_is_its_weight() -> None:
    """Holding a 5 kg payload still, the hand exerts about its weight upward."""
    s = load_scenario(scenario_dir() / "lift-payload.yaml").with_limiter(False)
    params = dict(s.task.params, lift_height=0.0, grasp_time=0.1)
    s = dataclasses.replace(
        s, duration=1.0, settle_time=0.2, task=dataclasses.replace(s.task, params=params)
    )
    r = run_scenario(s)
    late = r.trace.t > 0.6
    F = r.trace.ee_force[late].mean(axis=0)
    assert np.allclose(F, [0.0, 0.0, 5.0 * 9.81], atol=2.0)


def test_the_shipped_fast_swing_holds_with_the_limiter_and_fails_without() -> None:
    """Issue 12's case in physics: the free swing that upsets the base off is held on.

    The limiter must not see a contact (nothing is touched), and it must hold the base where
    the same swing, unlimited, lifts a foot or slides it.
    """
    shipped = load_scenario(scenario_dir() / "fast-swing.yaml")
    on_run = run_scenario(shipped)
    on = on_run.metrics
    assert on_run.base_faults == {}  # every base tick built a model: all feet stay down
    off = run_scenario(
        dataclasses.replace(shipped, limiter=dataclasses.replace(shipped.limiter, enabled=False))
    ).metrics
    assert off.failed and ("lift" in off.failure or "slip" in off.failure)
    assert not on.failed and on.max_tilt_deg < 5.0
    assert on.false_contact_detections == 0 and on.contact_detection_delay_ms is None
    assert on.ticks_adjusted > 0  # it held because it limited, not by luck


def test_g1_push_wall_tips_without_the_limiter_and_holds_with_it() -> None:
    """Issue 11: the shipped push-wall on g1 (its `robots` entry: elbow-bent pose, slower ramp).

    From the default pose the G1's nearly straight arm rode up the wall and held without the
    limiter; from `push` the unlimited push tips it, and the limiter holds it near 0.85 of the
    limit with no torque outside the model in an undetected contact. Shortened to 2.5 s.
    """
    s = load_scenario(scenario_dir() / "push-wall.yaml").on_robot("g1")
    s = dataclasses.replace(s, duration=2.5, settle_time=0.3)
    off = run_scenario(s.with_limiter(False)).metrics
    assert off.failed and "tip" in off.failure
    on = run_scenario(s.with_limiter(True)).metrics
    assert on.verdict == "held" and on.max_tilt_deg < 5.0
    assert on.max_foot_slip_m < 0.02 and on.max_foot_lift_m < 0.01
    assert 0.8 <= on.limit_fraction_used <= 1.0
    assert on.undetected_contact_violations == 0
