"""Expected-torque observer and its pose-keyed torque history."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

import steadyarm.robot
from steadyarm.errors import ConfigError
from steadyarm.limiter import ExpectedTorqueObserver, TorqueHistory, make_observer
from steadyarm.robot import Robot, load_robot

SCENE = Path(steadyarm.robot.__file__).parent / "data" / "spot_arm" / "scene.xml"
DT = 0.001  # [s]
TAU_EXT = np.array([5.0, -3.0, 2.0, 1.0, -1.0, 0.5])  # step of external torque [N m]


@pytest.fixture(scope="module")
def robot() -> Robot:
    return load_robot("spot-arm")


def simulate(
    robot: Robot,
    observer: ExpectedTorqueObserver,
    n_steps: int,
    amplitude: float = 0.0,
    freq: float = 1.0,
    step_at: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Spot arm in MuJoCo, base welded, swinging by ``amplitude (1 - cos(2 pi freq t))`` [rad].

    Computed-torque PD plus MuJoCo's bias forces; ``TAU_EXT`` acts from step ``step_at`` on.

    Returns:
        Residuals and commanded arm torques after each step, each (n_steps, n_arm) [N m].
    """
    spec = mujoco.MjSpec.from_file(str(SCENE))
    spec.delete(spec.joint("freejoint"))  # welded: the body stays at its MJCF pos (0, 0, 0.75)
    for key in list(spec.keys):
        spec.delete(key)
    spec.option.timestep = DT
    m = spec.compile()
    d = mujoco.MjData(m)
    for i in range(m.nu):
        if m.actuator(i).name.startswith("arm_"):  # arm servos off: torques via qfrc_applied
            m.actuator_gainprm[i, :] = 0.0
            m.actuator_biasprm[i, :] = 0.0
    names = [str(n) for n in robot.model.names[2:]]
    qadr = np.array([m.joint(n).qposadr[0] for n in names])
    vadr = np.array([m.joint(n).dofadr[0] for n in names])
    arm = vadr[np.array(robot.arm_v_idx) - 6]
    d.qpos[qadr] = robot.pose("reach")[7:]
    for i in range(m.nu):
        d.ctrl[i] = d.qpos[m.jnt_qposadr[m.actuator_trnid[i, 0]]]
    mujoco.mj_forward(m, d)
    q_ref = d.qpos[arm].copy()

    def state() -> tuple[np.ndarray, np.ndarray]:
        q = np.zeros(robot.model.nq)
        q[2], q[6] = 0.75, 1.0
        q[7:] = d.qpos[qadr]
        dq = np.zeros(robot.model.nv)
        dq[6:] = d.qvel[vadr]
        return q, dq

    observer.reset(*state())
    M = np.zeros((m.nv, m.nv))
    w = 2.0 * np.pi * freq
    residuals = np.empty((n_steps, robot.n_arm))
    taus = np.empty((n_steps, robot.n_arm))
    for k in range(n_steps):
        t = k * DT
        e = q_ref + amplitude * (1.0 - np.cos(w * t)) - d.qpos[arm]
        de = amplitude * w * np.sin(w * t) - d.qvel[arm]
        mujoco.mj_fullM(m, d, M)
        taus[k] = M[np.ix_(arm, arm)] @ (400.0 * e + 40.0 * de) + d.qfrc_bias[arm]
        d.qfrc_applied[:] = 0.0
        d.qfrc_applied[arm] = taus[k] + (TAU_EXT if step_at is not None and k >= step_at else 0.0)
        mujoco.mj_step(m, d)
        residuals[k] = observer.update(*state(), taus[k], DT)
    return residuals, taus


def two_pole_step(t: np.ndarray, f1: float, f2: float) -> np.ndarray:
    """Unit step response of two first-order low-passes in series, cutoffs f1 != f2 [Hz]."""
    a, b = 2.0 * np.pi * f1, 2.0 * np.pi * f2
    return 1.0 - (a * np.exp(-b * t) - b * np.exp(-a * t)) / (a - b)


def test_free_motion_residual_is_small(robot: Robot) -> None:
    """A fast free swing (1 rad at 1.5 Hz on every joint) leaves under 2% of the peak torque."""
    r, taus = simulate(robot, ExpectedTorqueObserver(robot), 1000, amplitude=0.5, freq=1.5)
    # measured: at most 0.33 N m against peaks of 62 N m
    assert np.all(np.abs(r).max(axis=0) < 0.02 * np.abs(taus).max(axis=0) + 0.05)


def test_residual_converges_to_constant_external_torque(robot: Robot) -> None:
    """A constant external torque on a held arm is recovered to 1% on every joint."""
    r, _ = simulate(robot, ExpectedTorqueObserver(robot), 500, step_at=100)
    np.testing.assert_allclose(r[-1], TAU_EXT, rtol=0.01, atol=0.01)


def test_step_response_follows_the_two_filters_in_series(robot: Robot) -> None:
    """The time to half of a step matches two first-order filters (cutoff, accel_cutoff)."""
    cutoff, accel_cutoff, k_step = 10.0, 50.0, 100
    observer = ExpectedTorqueObserver(robot, cutoff=cutoff, accel_cutoff=accel_cutoff)
    r, _ = simulate(robot, observer, 400, step_at=k_step)
    t = np.arange(1, 301) * DT
    t_expected = t[np.argmax(two_pole_step(t, cutoff, accel_cutoff) >= 0.5)]
    crossed = np.abs(r[k_step:]) >= 0.5 * np.abs(TAU_EXT)
    t_cross = (np.argmax(crossed, axis=0) + 1) * DT
    np.testing.assert_allclose(t_cross, t_expected, rtol=0.05, atol=DT)


def held_residual(observer: ExpectedTorqueObserver, q: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Residual after 0.5 s at rest at ``q`` with arm torque ``tau`` [N m]."""
    dq = np.zeros(observer.robot.model.nv)
    observer.reset(q, dq)
    for _ in range(500):
        r = observer.update(q, dq, tau, DT)
    return r


def test_history_removes_an_unmodelled_static_load_at_that_pose(robot: Robot) -> None:
    """After remember() at a pose, a payload the model lacks no longer shows in the residual."""
    q = robot.pose("reach")
    g = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)[robot.arm_v_idx]
    payload = np.array([0.0, 4.0, 3.0, 0.0, 1.0, 0.0])  # holding torque the model lacks [N m]
    observer = ExpectedTorqueObserver(robot, history=TorqueHistory(robot.n_arm))
    np.testing.assert_allclose(held_residual(observer, q, g + payload), -payload, atol=1e-3)
    assert observer.remember()
    np.testing.assert_allclose(held_residual(observer, q, g + payload), 0.0, atol=1e-3)


def test_history_is_not_used_far_from_the_remembered_pose(robot: Robot) -> None:
    """Beyond the history radius the residual is the model's alone."""
    model, data = robot.model, robot.model.createData()
    q = robot.pose("reach")
    bias = np.full(robot.n_arm, 2.0)  # [N m]
    history = TorqueHistory(robot.n_arm, radius=0.1)
    history.add(q[robot.arm_q_idx], bias)
    far = q.copy()
    far[robot.arm_q_idx[0]] += 0.5  # [rad]
    g = pin.computeGeneralizedGravity(model, data, far)[robot.arm_v_idx]
    observer = ExpectedTorqueObserver(robot, history=history)
    np.testing.assert_allclose(held_residual(observer, far, g), 0.0, atol=1e-6)


def test_remember_without_history_or_sample_returns_false(robot: Robot) -> None:
    """remember() stores nothing without a history, or before the first update after reset."""
    q, dq = robot.pose("reach"), np.zeros(robot.model.nv)
    plain = ExpectedTorqueObserver(robot)
    plain.reset(q, dq)
    assert not plain.remember()
    with_history = ExpectedTorqueObserver(robot, history=TorqueHistory(robot.n_arm))
    with_history.reset(q, dq)
    assert not with_history.remember()
    assert with_history.history is not None and len(with_history.history) == 0


def test_history_averages_samples_within_resolution() -> None:
    """Two samples closer than the resolution share one entry holding their mean."""
    history = TorqueHistory(2, resolution=0.05, radius=0.1)
    history.add(np.array([0.0, 0.0]), np.array([1.0, 2.0]))
    history.add(np.array([0.01, 0.0]), np.array([3.0, 4.0]))
    value, dist = history.lookup(np.array([0.0, 0.0]))
    assert len(history) == 1
    np.testing.assert_allclose(value, [2.0, 3.0])
    assert dist == pytest.approx(0.0)


def test_history_lookup_returns_nearest_entry() -> None:
    """Lookup gives the value of the nearest entry and its distance."""
    history = TorqueHistory(1, resolution=0.05, radius=0.5)
    history.add(np.array([0.0]), np.array([1.0]))
    history.add(np.array([1.0]), np.array([5.0]))
    value, dist = history.lookup(np.array([0.8]))
    np.testing.assert_allclose(value, [5.0])
    assert dist == pytest.approx(0.2)


def test_history_lookup_beyond_radius_gives_zeros_and_inf() -> None:
    """With no entry within the radius, lookup returns zeros and an infinite distance."""
    history = TorqueHistory(1, radius=0.1)
    assert history.lookup(np.array([0.0]))[1] == np.inf  # empty
    history.add(np.array([0.0]), np.array([1.0]))
    value, dist = history.lookup(np.array([0.3]))
    np.testing.assert_array_equal(value, [0.0])
    assert dist == np.inf


def test_history_replaces_oldest_entry_when_full() -> None:
    """A full history overwrites its oldest entry."""
    history = TorqueHistory(1, capacity=2, resolution=0.01, radius=0.01)
    for x in (0.0, 1.0, 2.0):
        history.add(np.array([x]), np.array([x + 10.0]))
    assert len(history) == 2
    assert history.lookup(np.array([0.0]))[1] == np.inf
    np.testing.assert_allclose(history.lookup(np.array([2.0]))[0], [12.0])


def test_history_ignores_non_finite_samples() -> None:
    """A NaN key or value is not stored."""
    history = TorqueHistory(1)
    history.add(np.array([np.nan]), np.array([1.0]))
    history.add(np.array([0.0]), np.array([np.inf]))
    assert len(history) == 0


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"n_arm": 0}, "n_arm"),
        ({"n_arm": 2, "capacity": 0}, "capacity"),
        ({"n_arm": 2, "resolution": 0.0}, "resolution"),
        ({"n_arm": 2, "resolution": 0.2, "radius": 0.1}, "radius"),
    ],
)
def test_bad_history_arguments_raise_config_error(kwargs: dict[str, float], field: str) -> None:
    """Out-of-range history arguments are a ConfigError naming the argument."""
    with pytest.raises(ConfigError) as info:
        TorqueHistory(**kwargs)  # type: ignore[arg-type]
    assert info.value.field == field


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"cutoff": 0.0}, "cutoff"),
        ({"cutoff": np.ones(3)}, "cutoff"),
        ({"accel_cutoff": -5.0}, "accel_cutoff"),
        ({"history": TorqueHistory(3)}, "history"),
    ],
)
def test_bad_observer_arguments_raise_config_error(
    robot: Robot, kwargs: dict[str, object], field: str
) -> None:
    """Bad cutoffs or a history of the wrong size are a ConfigError naming the argument."""
    with pytest.raises(ConfigError) as info:
        ExpectedTorqueObserver(robot, **kwargs)  # type: ignore[arg-type]
    assert info.value.field == field


def test_nan_input_holds_last_residual_and_flags_it(robot: Robot) -> None:
    """A NaN torque returns the previous residual with last_input_ok False, without raising."""
    q, dq = robot.pose("reach"), np.zeros(robot.model.nv)
    observer = ExpectedTorqueObserver(robot)
    observer.reset(q, dq)
    before = observer.update(q, dq, np.ones(robot.n_arm), DT)
    after = observer.update(q, dq, np.full(robot.n_arm, np.nan), DT)
    assert not observer.last_input_ok
    np.testing.assert_array_equal(after, before)


def test_update_before_reset_returns_zeros_and_flags_it(robot: Robot) -> None:
    """Without a reset, update returns zeros and sets last_input_ok False."""
    observer = ExpectedTorqueObserver(robot)
    r = observer.update(robot.pose("reach"), np.zeros(robot.model.nv), np.ones(6), DT)
    np.testing.assert_array_equal(r, np.zeros(robot.n_arm))
    assert not observer.last_input_ok


def test_registry_builds_expected_observer(robot: Robot) -> None:
    """make_observer('expected', ...) passes the cutoff on."""
    observer = make_observer("expected", robot, cutoff=5.0)
    assert isinstance(observer, ExpectedTorqueObserver)
    np.testing.assert_array_equal(observer.cutoff, np.full(robot.n_arm, 5.0))
