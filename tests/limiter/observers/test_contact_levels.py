"""Contact levels scaled to the robot: the rule, its guarantee, the overrides and their errors."""

from __future__ import annotations

import dataclasses
import pickle
from typing import Any

import numpy as np
import pytest

from steadyarm.errors import ConfigError
from steadyarm.limiter.arm_limiter import make_detector
from steadyarm.limiter.observers.contact_detector import (
    RELEASE_RATIO,
    ContactLevels,
    ContactThresholds,
)
from steadyarm.limiter.observers.contact_levels import (
    DETECTION_FRACTION,
    DIRECTIONS,
    NOISE_MARGIN,
    REFERENCE_FRICTION,
    derive_contact_levels,
    noise_levels,
)
from steadyarm.params import LimiterParams, StanceParams
from steadyarm.robot import Robot, load_robot
from steadyarm.stabilizer.torque_modeler import torque_limit_model

ROBOTS = ("spot-arm", "b1-z1", "anymal-kinova", "g1")


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request: pytest.FixtureRequest) -> Robot:
    return load_robot(request.param)


def _with_config(robot: Robot, **changes: Any) -> Robot:
    return load_robot(robot.name, dataclasses.replace(robot.config, **changes))


def test_a_contact_at_the_fraction_of_the_limit_crosses_a_level(robot: Robot) -> None:
    """Along each direction, a force at DETECTION_FRACTION of the model's limit crosses a level.

    Checked against the model rebuilt here: J^T F for F = fraction * limit along d.
    """
    levels = derive_contact_levels(robot)
    model = torque_limit_model(robot, robot.pose(), StanceParams(REFERENCE_FRICTION, 0.0))
    J = model.state.ee_jacobian[:3]
    on = levels.thresholds.contact_on
    for d in DIRECTIONS:
        tau_ext = J.T @ (DETECTION_FRACTION * model.max_ee_force(d) * d)
        assert np.any(np.abs(tau_ext) >= on * (1 - 1e-9)), d
    assert levels.worst_detected_at == pytest.approx(DETECTION_FRACTION)


def test_levels_scale_with_the_torque_limits(robot: Robot) -> None:
    """With no noise floor binding (none does on the built-ins), levels share their limits'."""
    levels = derive_contact_levels(robot)
    assert np.all(levels.thresholds.contact_on > NOISE_MARGIN * noise_levels(robot))
    share = levels.thresholds.contact_on / robot.torque_limits
    assert np.allclose(share, levels.scale)
    assert np.allclose(levels.thresholds.contact_off, RELEASE_RATIO * levels.thresholds.contact_on)


def test_weaker_actuators_never_raise_the_levels(robot: Robot) -> None:
    """Halving the torque limits keeps the levels proportional to them and never raises one.

    Where the base binds, the torque that matters to it is the same, so the levels stay; where
    the halved actuators bind first, the model's limit falls, and the levels with it.
    """
    limits = dict(zip(robot.arm_joints, 0.5 * robot.torque_limits, strict=True))
    quiet = _with_config(robot, observer_noise=None)  # no noise floor: the scaling alone
    weak = derive_contact_levels(_with_config(quiet, torque_limits=limits))
    base = derive_contact_levels(quiet).thresholds.contact_on
    assert np.all(weak.thresholds.contact_on <= base + 1e-9)
    assert np.allclose(weak.thresholds.contact_on / (0.5 * robot.torque_limits), weak.scale)
    assert weak.worst_detected_at == pytest.approx(DETECTION_FRACTION)


def test_noise_floor_raises_a_level_and_the_evidence_says_so(robot: Robot) -> None:
    """observer_noise lifts a level to NOISE_MARGIN times it; detected_at then exceeds the share."""
    derived = derive_contact_levels(robot).thresholds.contact_on
    noisy = _with_config(robot, observer_noise={robot.arm_joints[0]: derived[0]})
    levels = derive_contact_levels(noisy)
    assert levels.thresholds.contact_on[0] == pytest.approx(NOISE_MARGIN * derived[0])
    assert np.allclose(levels.thresholds.contact_on[1:], derived[1:])
    assert levels.worst_detected_at >= DETECTION_FRACTION - 1e-12


def test_yaml_then_params_override_by_joint_name(robot: Robot) -> None:
    """The robot YAML's contact_levels replace derived levels; a ContactLevels replaces both."""
    first, last = robot.arm_joints[0], robot.arm_joints[-1]
    configured = _with_config(robot, contact_levels={first: 3.0, last: 1.0})
    levels = derive_contact_levels(configured, ContactLevels({last: 0.5}, on_ticks=2))
    on = levels.thresholds.contact_on
    assert on[0] == 3.0 and on[-1] == 0.5 and levels.thresholds.on_ticks == 2
    assert levels.overridden == (first, last)
    detector = make_detector(configured, LimiterParams(thresholds=ContactLevels({last: 0.5})))
    assert detector.thresholds.contact_on[-1] == 0.5


def test_full_thresholds_are_used_as_given(robot: Robot) -> None:
    """A ContactThresholds in LimiterParams is used as it is (no derivation)."""
    given = ContactThresholds.uniform(robot.n_arm, 8.0, 4.0)
    assert make_detector(robot, LimiterParams(thresholds=given)).thresholds is given


def test_unknown_joint_is_refused() -> None:
    """A level for a joint that is not an arm joint fails naming contact_levels."""
    spot = load_robot("spot-arm")
    with pytest.raises(ConfigError) as info:
        derive_contact_levels(spot, ContactLevels({"fl_hx": 1.0}))
    assert info.value.field == "contact_levels"


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"contact_on": {"a": 0.0}}, "contact_on.a"),
        ({"contact_on": [1.0]}, "contact_on"),
        ({"on_ticks": 0}, "on_ticks"),
    ],
)
def test_bad_contact_levels_name_the_field(kwargs: dict[str, object], field: str) -> None:
    """ContactLevels checks its levels and counts when built."""
    with pytest.raises(ConfigError) as info:
        ContactLevels(**kwargs)  # type: ignore[arg-type]
    assert info.value.field == field


def test_contact_levels_pickle_inside_limiter_params() -> None:
    """LimiterParams with ContactLevels pickles (the real-time runner sends it to a process)."""
    params = LimiterParams(thresholds=ContactLevels({"arm_wr0": 1.5}, off_ticks=20))
    back = pickle.loads(pickle.dumps(params))
    assert isinstance(back.thresholds, ContactLevels)
    assert dict(back.thresholds.contact_on) == {"arm_wr0": 1.5}
    assert back.thresholds.off_ticks == 20
