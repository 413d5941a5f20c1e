"""Metrics on synthetic traces: each definition in steadyarm.sim.metrics checked by hand."""

from __future__ import annotations

import json

import numpy as np
import pytest

from steadyarm.sim.metrics import Trace, compute_metrics


def _trace(n: int = 1000, dt: float = 0.001, **over: object) -> Trace:
    t = np.arange(n) * dt - 0.1  # 100 samples of settling first
    fields: dict[str, object] = {
        "t": t,
        "tilt_deg": np.zeros(n),
        "foot_gap": np.full((n, 4), -0.01),
        "foot_slip": np.zeros((n, 4)),
        "foot_normal": np.full((n, 4), 100.0),
        "ee_force": np.zeros((n, 3)),
        "limit_along_task": np.full(n, 200.0),
        "true_contact": np.zeros(n, dtype=bool),
        "detected_contact": np.zeros(n, dtype=bool),
        "adjusted": np.zeros(n, dtype=bool),
        "tau_requested": np.zeros((n, 6)),
        "tau_sent": np.zeros((n, 6)),
        "tau_coarse": np.full((n, 6), np.nan),
        "residual": np.zeros((n, 6)),
        "model_margin": np.full(n, -1.0),
        "com_xy": np.zeros((n, 2)),
        "ee_xyz": np.zeros((n, 3)),
        "sim_time": n * dt,
        "wall_time": 2 * n * dt,
    }
    fields.update(over)
    return Trace(**fields)  # type: ignore[arg-type]


def test_quiet_run_holds() -> None:
    """Nothing happening: no failure, feet on the floor, real-time factor 0.5."""
    m = compute_metrics(_trace(), np.array([1.0, 0, 0]))
    assert not m.failed and not m.tipped and m.failure == ()
    assert m.max_foot_lift_m == 0.0
    assert m.min_foot_normal_force_N == 100.0
    assert m.real_time_factor == 0.5
    assert m.ticks == 900


def test_settling_is_ignored() -> None:
    """Tilt and slip before task time 0 do not count."""
    n = 1000
    tilt = np.zeros(n)
    tilt[:50] = 30.0
    slip = np.zeros((n, 4))
    slip[:50] = 0.5
    m = compute_metrics(_trace(tilt_deg=tilt, foot_slip=slip), np.array([1.0, 0, 0]))
    assert not m.failed


def test_tip_slip_lift_thresholds() -> None:
    """Tilt over 10 deg tips; slip over 2 cm and lift over 1 cm fail."""
    n = 1000
    tilt = np.linspace(0, 12, n)
    slip = np.zeros((n, 4))
    slip[:, 2] = np.linspace(0, 0.03, n)
    gap = np.full((n, 4), -0.01)
    gap[500:, 1] = 0.015
    m = compute_metrics(_trace(tilt_deg=tilt, foot_slip=slip, foot_gap=gap), np.array([1.0, 0, 0]))
    assert m.tipped
    assert m.failure == ("tip", "slip", "lift")
    assert np.isclose(m.max_foot_lift_m, 0.015)
    assert np.isclose(m.max_foot_slip_m, 0.03)


def test_force_and_limit_fraction() -> None:
    """A 150 N push along +x held to the end uses 0.75 of a 200 N limit."""
    n = 1000
    F = np.zeros((n, 3))
    F[300:, 0] = 150.0
    F[300:310, 0] = 400.0  # impact
    true = np.linalg.norm(F, axis=1) > 2.0
    m = compute_metrics(_trace(ee_force=F, true_contact=true), np.array([0, 1.0, 0]))
    assert m.ee_force_direction == (1.0, 0.0, 0.0)
    assert m.peak_ee_force_N == 400.0
    assert np.isclose(m.sustained_ee_force_N, 150.0)
    assert np.isclose(m.quasi_static_limit_N, 200.0)
    assert np.isclose(m.limit_fraction_used, 0.75)
    assert np.isclose(m.peak_limit_fraction, 2.0)


def test_limit_along_callable() -> None:
    """A given limit function is evaluated along the force direction."""
    n = 1000
    F = np.zeros((n, 3))
    F[400:, 2] = -50.0
    true = np.linalg.norm(F, axis=1) > 2.0
    m = compute_metrics(
        _trace(ee_force=F, true_contact=true),
        np.array([1.0, 0, 0]),
        lambda d: 100.0 if d[2] < -0.99 else 1.0,
    )
    assert m.quasi_static_limit_N == 100.0
    assert np.isclose(m.limit_fraction_used, 0.5)


def test_detection_delay_and_false_detections() -> None:
    """Delay from true contact to detection; a detection far from contact is false."""
    n = 1000  # t = -0.1 .. 0.899
    true = np.zeros(n, dtype=bool)
    true[600:] = True  # t = 0.5
    det = np.zeros(n, dtype=bool)
    det[614:] = True  # 14 ms later
    det[200:210] = True  # t = 0.1, no contact near: false
    m = compute_metrics(_trace(true_contact=true, detected_contact=det), np.array([1.0, 0, 0]))
    assert m.contact_detection_delay_ms is not None
    assert np.isclose(m.contact_detection_delay_ms, 14.0)
    assert m.false_contact_detections == 1


def test_violations_and_adjusted_counts() -> None:
    """Margins above 1e-9 count as violations; NaN margins do not."""
    n = 1000
    margin = np.full(n, -1.0)
    margin[500:505] = 1e-6
    margin[505:510] = 1e-12
    margin[510:520] = np.nan
    adjusted = np.zeros(n, dtype=bool)
    adjusted[400:450] = True
    m = compute_metrics(_trace(model_margin=margin, adjusted=adjusted), np.array([1.0, 0, 0]))
    assert m.model_violations == 5
    assert m.ticks_adjusted == 50


def test_json_is_plain() -> None:
    """The metrics serialise to JSON, NaN as null."""
    m = compute_metrics(_trace(limit_along_task=np.full(1000, np.nan)), np.array([1.0, 0, 0]))
    data = json.loads(json.dumps(m.to_json()))
    assert data["quasi_static_limit_N"] is None
    assert data["failure"] == []


def test_contact_task_that_never_touched_is_no_contact() -> None:
    """A contact task whose hand never pushed on its object is "no contact", not held."""
    m = compute_metrics(_trace(), np.array([1.0, 0, 0]))
    assert not m.failed
    assert m.contact_task and m.contact_reached is False and m.verdict == "no contact"
    assert m.to_json()["verdict"] == "no contact"


def test_free_motion_is_not_judged_on_contact() -> None:
    """A free-motion task (contact_task False) that touched nothing held; reached is None."""
    m = compute_metrics(_trace(), np.array([1.0, 0, 0]), contact_task=False)
    assert m.verdict == "held" and m.contact_reached is None and not m.contact_task


def test_a_touch_makes_a_held_contact_run_and_a_failure_wins() -> None:
    """One tick over the contact force makes the contact reached; a base failure is "failed"."""
    n = 1000
    true = np.zeros(n, dtype=bool)
    true[500:] = True
    F = np.zeros((n, 3))
    F[500:, 0] = 50.0
    held = compute_metrics(_trace(ee_force=F, true_contact=true), np.array([1.0, 0, 0]))
    assert held.contact_reached and held.verdict == "held"
    tilt = np.zeros(n)
    tilt[700:] = 20.0
    failed = compute_metrics(_trace(tilt_deg=tilt), np.array([1.0, 0, 0]))
    assert failed.verdict == "failed" and failed.contact_reached is False


def test_violations_in_an_undetected_contact_are_counted_with_their_longest_run() -> None:
    """Outside the model in a true contact before detection: counted; the longest run in ms."""
    n = 1000
    true = np.zeros(n, dtype=bool)
    true[300:] = True
    det = np.zeros(n, dtype=bool)
    det[320:] = True
    margin = np.full(n, -1.0)
    margin[200:210] = 0.5  # free motion: a violation, not a contact's
    margin[305:315] = 0.5  # in contact, 10 ticks before the detection at 320
    margin[400:450] = 0.5  # detected: the limiter is on its contact path
    m = compute_metrics(
        _trace(true_contact=true, detected_contact=det, model_margin=margin), np.array([1.0, 0, 0])
    )
    assert m.model_violations == 70
    assert m.undetected_contact_violations == 10
    assert m.longest_undetected_contact_violation_ms == pytest.approx(10.0)
    assert m.contact_detection_delay_ms == pytest.approx(20.0)
