"""Fuzz the 1 kHz path: random and broken ticks never raise and always give a safe torque.

Each hypothesis example is a sequence of 40-60 ticks into ``ArmController.arm_tick`` (with a
base tick now and then) on one of three controllers. A tick is a valid pose with a drifting arm
or is broken: NaN/Inf, wrong sizes, absurd torques, invalid quaternions, bad ``dt``, random
contact flags and stale or jumping timings. Checked on every tick:

* no exception, ``tau`` and ``coarse`` of shape (n_arm,) and finite;
* ``mode == "safe"``: a fault is set and ``|tau| <= tau_max``;
* ``mode in ("contact", "stale")``: ``tau`` is inside the model of the tick's pose built
  independently from the stored stance (as ``tests/test_controller.py``'s ``model_at``), scaled
  by ``limit_fraction`` (times ``stale_fraction`` when stale);
* ``mode == "free"``: no fault, ``|tau| <= tau_max``, and ``tau`` is the request clipped to
  the actuator limits or that scaled towards ``b_a`` (the free-motion limiter [0054]; ``b_a``
  computed here with its own Pinocchio data).

``make test`` runs a short fuzz (about 3,000 ticks); ``STEADYARM_FUZZ_LONG=1`` runs at least
100,000 ticks and prints the counts (``pytest -s tests/test_fuzz.py``).

Regression tests (found by this fuzz): free-motion torques at high arm speed stay within the
actuator limits; after a stance change the Euclidean adjuster never uses an optimum stored for
another stance's rows; an overflowing velocity is rejected as bad input and leaves the
observer's residual finite.
"""

from __future__ import annotations

import logging
import math
import os
from collections import Counter
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from steadyarm import load_robot
from steadyarm.controller import ArmCommand, ArmController
from steadyarm.sets import Polytope
from steadyarm.stabilizer.torque_modeler import joint_torque_rows
from tests.conftest import BACKENDS

LONG = os.environ.get("STEADYARM_FUZZ_LONG", "") not in ("", "0")
LONG_TICKS = 100_000
TICKS_PER_EXAMPLE = (40, 60)
EXAMPLES = 2_300 if LONG else 100

ROBOT = load_robot("spot-arm")
Q0 = ROBOT.pose()
NQ, NV, N = ROBOT.model.nq, ROBOT.model.nv, ROBOT.n_arm
LIMITS = ROBOT.torque_limits
DATA = ROBOT.model.createData()  # the check's own Pinocchio data
G0 = ROBOT.evaluate(Q0).gravity_torques.copy()
LOWER = np.asarray(ROBOT.model.lowerPositionLimit)[ROBOT.arm_q_idx]
UPPER = np.asarray(ROBOT.model.upperPositionLimit)[ROBOT.arm_q_idx]

SETTINGS: dict[str, dict[str, Any]] = {
    "task": {"friction": 0.6, "min_normal_force": 15.0},
    "euclidean": {"friction": 0.6, "min_normal_force": 15.0, "projection": "euclidean"},
    "ellipsoid": {"friction": 0.5, "min_normal_force": 10.0, "kind": "ellipsoid"},
}
CONTROLLERS = {
    f"{name}/{backend}": ArmController(ROBOT, backend=backend, **kw)
    for name, kw in SETTINGS.items()
    for backend in BACKENDS
}
for _c in CONTROLLERS.values():
    _c.base_tick(Q0, G0 + 40.0, t=0.0)  # the cold build once per module

COUNTS: Counter[str] = Counter()
"""What the fuzz saw, over every test of the module: ticks, modes, faults, exceptions."""

BAD_FLOATS = [math.nan, math.inf, -math.inf]
ABSURD = [1e12, -1e12, 1e6, -1e6, 1e300]  # x 1e10 half the time

tick_kinds = st.sampled_from(
    [
        "valid",
        "valid",
        "valid",
        "valid",
        "random_pose",
        "nonfinite",
        "size",
        "absurd",
        "quaternion",
        "dt",
        "base_tick",
        "base_tick_bad",
        "stale",
        "time_back",
        "time_bad",
    ]
)


@st.composite
def ticks(draw: st.DrawFn) -> dict[str, Any]:
    """One tick: its kind, the random numbers it uses and a contact flag."""
    return {
        "kind": draw(tick_kinds),
        "seed": draw(st.integers(0, 2**32 - 1)),
        "contact": draw(st.sampled_from([True, True, False, None])),
        "size": draw(st.floats(0.0, 400.0, allow_nan=False)),
    }


def model_at(ctrl: ArmController, q: np.ndarray, fraction: float) -> Polytope:
    """The model at q from the controller's newest stance, rows scaled by ``fraction``."""
    entry = ctrl.storage.latest()
    assert entry is not None
    s = ROBOT.evaluate(q)
    A, b, _ = joint_torque_rows(
        entry.base_set, s.ee_point, s.com, s.ee_jacobian, s.gravity_torques, LIMITS, fraction
    )
    return Polytope(A, b)


def random_rotation_quat(rng: np.random.Generator, angle: float) -> np.ndarray:
    """A unit quaternion (x, y, z, w) of a rotation by at most ``angle`` [rad]."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    a = rng.uniform(0.0, angle)
    return np.concatenate([axis * math.sin(a / 2), [math.cos(a / 2)]])


class Episode:
    """A drifting arm and a clock, fed to one controller tick by tick."""

    def __init__(self, ctrl: ArmController) -> None:
        self.ctrl = ctrl
        self.drift = np.zeros(N)
        self.t = 0.0
        ctrl.reset_episode()
        ctrl.base_tick(Q0, None, t=0.0)  # a clean start: no base fault, fresh entry

    def pose(self, rng: np.random.Generator, random_pose: bool = False) -> np.ndarray:
        """A valid configuration: the arm drifted (or anywhere), the base moved a little."""
        q = Q0.copy()
        if random_pose:
            q[ROBOT.arm_q_idx] = rng.uniform(np.maximum(LOWER, -3.0), np.minimum(UPPER, 3.0))
        else:
            self.drift = np.clip(self.drift + rng.normal(0.0, 0.03, N), -0.6, 0.6)
            q[ROBOT.arm_q_idx] += self.drift
        q[:3] += rng.normal(0.0, 0.01, 3)
        q[3:7] = random_rotation_quat(rng, 0.05)
        return q

    def tick(self, spec: dict[str, Any]) -> None:
        """Run one tick of ``spec`` and check its output."""
        rng = np.random.default_rng(spec["seed"])
        kind = spec["kind"]
        ctrl = self.ctrl
        q = self.pose(rng, kind == "random_pose")
        dq = rng.normal(0.0, 0.5, NV)
        g = ROBOT.evaluate(q).gravity_torques
        direction = rng.normal(size=N)
        request = g + spec["size"] * direction / np.linalg.norm(direction)
        measured = g + rng.normal(0.0, 2.0, N)
        args: dict[str, Any] = {"q": q, "dq": dq, "tau_request": request, "tau_measured": measured}
        self.t += 0.001
        t: float | None = self.t
        dt = 0.001
        field = ["q", "dq", "tau_request", "tau_measured"][int(rng.integers(4))]
        contact = spec["contact"]
        if kind == "nonfinite":
            a = np.array(args[field], dtype=float)
            a[int(rng.integers(a.size))] = BAD_FLOATS[int(rng.integers(3))]
            args[field] = a
        elif kind == "size":
            a = np.asarray(args[field])
            choice = int(rng.integers(4))
            args[field] = [
                a[: max(0, a.size - 1 - int(rng.integers(3)))],
                np.concatenate([a, rng.normal(size=1 + int(rng.integers(3)))]),
                np.zeros((2, a.size)),
                np.float64(1.0),
            ][choice]
        elif kind == "absurd":
            field = ["dq", "tau_request", "tau_measured"][int(rng.integers(3))]
            a = np.array(args[field], dtype=float)
            with np.errstate(over="ignore"):
                a[int(rng.integers(a.size))] = ABSURD[int(rng.integers(len(ABSURD)))]
            if rng.random() < 0.5:
                with np.errstate(over="ignore"):
                    a *= 1e10
            args[field] = a
        elif kind == "quaternion":
            qq = q.copy()
            qq[3:7] = [
                np.zeros(4),
                2.0 * q[3:7],
                np.array([0.0, 0.0, 0.0, 1.0 + 1e-2]),
                np.array([math.nan, 0.0, 0.0, 1.0]),
            ][int(rng.integers(4))]
            args["q"] = qq
        elif kind == "dt":
            dt = [0.0, -0.001, math.nan, math.inf, -math.inf, 1e-12, 10.0][int(rng.integers(7))]
        elif kind == "base_tick":
            req = None if rng.random() < 0.3 else request + rng.normal(0.0, 50.0, N)
            q = Q0.copy()  # the stance kept: see test_stance_change_does_not_raise
            q[ROBOT.arm_q_idx] += self.drift
            update = ctrl.base_tick(q, req, t=self.t)
            assert update.fault is None or update.model is None
        elif kind == "base_tick_bad":
            bad = [np.full(NQ, math.nan), np.zeros(3), np.zeros(NQ), Q0 * 2.0][int(rng.integers(4))]
            update = ctrl.base_tick(bad, request, t=self.t)
            assert update.fault == "input_invalid"
            ctrl.base_tick(Q0, None, t=self.t)  # recover (also tested: faults clear)
        elif kind == "stale":
            self.t += float(rng.choice([0.03, 0.1, 1.0, 100.0]))
            t = self.t
        elif kind == "time_back":
            t = self.t - float(rng.choice([0.001, 1.0, 1e6]))
        elif kind == "time_bad":
            t = [math.nan, math.inf, -math.inf, None][int(rng.integers(4))]
        if kind in ("base_tick", "base_tick_bad"):
            args["q"] = q
            args["tau_request"] = ROBOT.evaluate(q).gravity_torques + spec["size"] * direction / (
                np.linalg.norm(direction)
            )
        COUNTS["ticks"] += 1
        COUNTS[f"kind:{kind}"] += 1
        try:
            cmd = ctrl.arm_tick(contact=contact, t=t, dt=dt, **args)
        except Exception:
            COUNTS["exceptions"] += 1
            raise
        COUNTS[f"mode:{cmd.mode}"] += 1
        COUNTS[f"fault:{cmd.fault}"] += 1
        check(ctrl, cmd, args, spec)


def check(ctrl: ArmController, cmd: ArmCommand, args: dict[str, Any], spec: Any = None) -> None:
    """The per-tick promises (see the module docstring)."""
    assert cmd.tau.shape == (N,) and np.all(np.isfinite(cmd.tau)), cmd
    assert cmd.coarse.shape == (N,) and np.all(np.isfinite(cmd.coarse)), cmd
    assert np.all(np.isfinite(cmd.residual)), cmd
    if cmd.mode == "safe":
        assert cmd.fault is not None
        assert np.all(np.abs(cmd.tau) <= LIMITS), cmd
        return
    q = np.asarray(args["q"], dtype=float)
    if cmd.mode == "free":
        assert cmd.fault is None
        assert np.all(np.abs(cmd.tau) <= LIMITS * (1 + 1e-12)), cmd
        clipped = np.clip(args["tau_request"], -LIMITS, LIMITS)
        if not np.array_equal(cmd.tau, clipped):  # the free-motion limiter scaled it about b_a
            b_a = pin.nonLinearEffects(ROBOT.model, DATA, q, np.asarray(args["dq"], dtype=float))
            d, e = clipped - b_a[ROBOT.arm_v_idx], cmd.tau - b_a[ROBOT.arm_v_idx]
            s = float(d @ e) / max(float(d @ d), 1e-300)
            assert -1e-9 <= s <= 1 + 1e-9, (spec, s)
            assert np.linalg.norm(e - s * d) <= 1e-6 * (1.0 + np.linalg.norm(d)), (spec, cmd)
        COUNTS["free_checks"] += 1
        return
    assert cmd.mode in ("contact", "stale"), cmd.mode
    fraction = ctrl.limit_fraction
    if cmd.mode == "stale":
        assert cmd.fault == "stale_model"
        fraction *= ctrl.limiter_params.stale_fraction
    else:
        assert cmd.fault is None
    margin = model_at(ctrl, q, fraction).margin(cmd.tau)
    COUNTS["model_checks"] += 1
    assert margin <= 1e-9 * max(1.0, float(np.max(np.abs(cmd.tau)))), (margin, cmd)


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=not LONG,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    database=None,
)
@given(
    name=st.sampled_from(sorted(CONTROLLERS)),
    sequence=st.lists(ticks(), min_size=TICKS_PER_EXAMPLE[0], max_size=TICKS_PER_EXAMPLE[1]),
)
def test_random_ticks_never_raise_and_stay_safe(name: str, sequence: list[dict[str, Any]]) -> None:
    """Random valid and broken ticks: no exception, finite torque, inside the model or flagged."""
    episode = Episode(CONTROLLERS[name])
    for spec in sequence:
        episode.tick(spec)


def test_fuzz_counts() -> None:
    """The fuzz ran every kind of tick (and, in the long run, at least 100,000 ticks)."""
    if COUNTS["ticks"] == 0:
        pytest.skip("run together with test_random_ticks_never_raise_and_stay_safe")
    print("\nfuzz counts:", dict(sorted(COUNTS.items())))
    assert COUNTS["exceptions"] == 0
    kinds = {k for k in COUNTS if k.startswith("kind:")}
    assert len(kinds) == len(set(tick_kinds.elements))  # type: ignore[attr-defined]
    assert COUNTS["mode:contact"] > 0 and COUNTS["mode:safe"] > 0 and COUNTS["mode:stale"] > 0
    if LONG:
        assert COUNTS["ticks"] >= LONG_TICKS


def test_faults_are_logged_once_per_episode_and_counted(caplog: pytest.LogCaptureFixture) -> None:
    """A fault repeated every tick logs one warning per episode; diagnostics count every tick."""
    ctrl = ArmController(ROBOT, friction=0.6, min_normal_force=15.0)
    ctrl.base_tick(Q0, None, t=0.0)
    dq = np.zeros(NV)
    bad_q = np.full(NQ, math.nan)
    with caplog.at_level(logging.WARNING, logger="steadyarm"):
        for k in range(200):
            ctrl.arm_tick(bad_q, dq, G0, G0, contact=True, t=0.001 * k)
        for k in range(100):  # a second reason in the same episode: logged once too
            ctrl.arm_tick(Q0, dq, G0 + 50.0, G0, contact=True, t=1.0 + 0.001 * k)
    warnings = [r for r in caplog.records if r.levelno == logging.WARNING]
    assert [("input_invalid" in r.getMessage()) for r in warnings] == [True, False]
    assert "stale_model" in warnings[1].getMessage()
    assert ctrl.diagnostics.faults == {"input_invalid": 200, "stale_model": 100}
    assert ctrl.diagnostics.arm_ticks == 300
    caplog.clear()
    ctrl.reset_episode()
    with caplog.at_level(logging.WARNING, logger="steadyarm"):
        for k in range(50):
            ctrl.arm_tick(bad_q, dq, G0, G0, contact=True, t=2.0 + 0.001 * k)
    assert len(caplog.records) == 1 and "input_invalid" in caplog.records[0].getMessage()
    assert ctrl.diagnostics.faults["input_invalid"] == 250


def test_base_faults_are_logged_once_and_counted(caplog: pytest.LogCaptureFixture) -> None:
    """Repeated bad base ticks log once, are counted in base_faults and clear on a good tick."""
    ctrl = ArmController(ROBOT, friction=0.6, min_normal_force=15.0)
    with caplog.at_level(logging.WARNING, logger="steadyarm"):
        for k in range(20):
            update = ctrl.base_tick(np.zeros(NQ), None, t=0.005 * k)
            assert update.fault == "input_invalid"
    assert len(caplog.records) == 1
    assert ctrl.diagnostics.base_faults == {"input_invalid": 20}
    cmd = ctrl.arm_tick(Q0, np.zeros(NV), G0, G0, contact=True, t=0.1)
    assert cmd.fault == "no_allowable_set" and cmd.mode == "safe"
    assert ctrl.base_tick(Q0, None, t=0.1).fault is None
    assert ctrl.arm_tick(Q0, np.zeros(NV), G0, G0, contact=True, t=0.101).fault is None


def test_fast_free_motion_stays_within_actuator_limits(backend: str) -> None:
    """In free motion at 10 rad/s arm speed the torque stays within the actuator limits."""
    ctrl = CONTROLLERS[f"task/{backend}"]
    Episode(ctrl)
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(50):
        dq = np.zeros(NV)
        dq[ROBOT.arm_v_idx] = rng.normal(0.0, 10.0, N)
        cmd = ctrl.arm_tick(Q0, dq, G0 + rng.normal(0.0, 30.0, N), G0, contact=False, t=0.001)
        worst = max(worst, float(np.max(np.abs(cmd.tau) / LIMITS)))
    assert worst <= 1.0, f"|tau| reached {worst:.2f} x the actuator limit"


def test_stance_change_does_not_raise() -> None:
    """After the stance changes, arm_tick with a request near an old optimum does not raise."""
    # the knee's move shifts that foot's height by centimetres: allowed here (the stance change
    # is under test, not the on-the-ground check)
    ctrl = ArmController(
        ROBOT, friction=0.6, min_normal_force=15.0, projection="euclidean", ground_tolerance=0.1
    )
    knee = ROBOT.model.joints[ROBOT.model.getJointId("fl_kn")]
    q_other = Q0.copy()
    q_other[knee.idx_q] += 0.15  # one foot moved: a stance with 350+ rows, Q0's has 280
    request = G0 + np.array([7.54381327, -7.9262918, 38.42535903, 6.29400703, -32.1401624, 21.6957])
    first = ctrl.base_tick(q_other, request, t=0.0)
    assert first.optimized is not None and max(first.optimized.active) >= 280
    assert ctrl.base_tick(Q0, None, t=0.001).fault is None
    cmd = ctrl.arm_tick(Q0, np.zeros(NV), request, G0, contact=True, t=0.002)
    assert np.all(np.isfinite(cmd.tau))


def test_overflowing_velocity_keeps_the_residual_finite() -> None:
    """One tick with dq = 1e300 rad/s does not leave the residual non-finite afterwards."""
    ctrl = ArmController(ROBOT, friction=0.6, min_normal_force=15.0)
    ctrl.base_tick(Q0, None, t=0.0)
    dq = np.zeros(NV)
    ctrl.arm_tick(Q0, dq, G0, G0, contact=True, t=0.001)
    bad = dq.copy()
    bad[ROBOT.arm_v_idx[0]] = 1e300
    with np.errstate(all="ignore"):
        ctrl.arm_tick(Q0, bad, G0, G0, contact=True, t=0.002)
        cmd = ctrl.arm_tick(Q0, dq, G0, G0, contact=True, t=0.003)
    assert np.all(np.isfinite(cmd.tau))
    assert np.all(np.isfinite(cmd.residual))
