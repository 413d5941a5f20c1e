"""Contact detector: levels, hysteresis, debounce, collision latch and validation."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from steadyarm.errors import ConfigError
from steadyarm.limiter import ContactDetector, ContactThresholds

N = 3


def detector(
    on_ticks: int = 1, off_ticks: int = 1, collision: float | None = None
) -> ContactDetector:
    """Uniform levels: contact at 10 N m, release at 5 N m."""
    return ContactDetector(
        ContactThresholds.uniform(N, 10.0, 5.0, collision, on_ticks=on_ticks, off_ticks=off_ticks)
    )


def tau(value: float, joint: int = 0) -> np.ndarray:
    """A residual with ``value`` [N m] on one joint and zero elsewhere."""
    out = np.zeros(N)
    out[joint] = value
    return out


def feed(det: ContactDetector, values: list[float], joint: int = 0) -> list[bool]:
    """Feed one-joint residuals and collect the contact states."""
    return [det.update(tau(v, joint)) for v in values]


def test_below_contact_level_reports_no_contact() -> None:
    """Residuals at or under the contact level never report contact."""
    assert feed(detector(), [0.0, 9.0, 10.0, -10.0]) == [False] * 4


def test_above_contact_level_reports_contact_on_either_sign() -> None:
    """A magnitude above the contact level is contact, whatever its sign."""
    assert detector().update(tau(10.5)) and detector().update(tau(-10.5))


def test_contact_needs_on_ticks_consecutive_samples() -> None:
    """Contact switches on only after on_ticks consecutive samples over the level."""
    assert feed(detector(on_ticks=3), [11, 11, 11, 11]) == [False, False, True, True]


def test_interrupted_excursion_restarts_the_on_count() -> None:
    """A sample under the release level between excursions restarts the debounce."""
    assert feed(detector(on_ticks=3), [11, 11, 0, 11, 11]) == [False] * 5


def test_hysteresis_keeps_contact_between_release_and_contact_levels() -> None:
    """Once in contact, values between the release and contact levels keep it on."""
    assert feed(detector(), [11, 7, 6, 5.0]) == [True, True, True, True]


def test_hysteresis_holds_the_on_count_between_levels() -> None:
    """A joint latched above the contact level stays latched (counting) between the levels."""
    assert feed(detector(on_ticks=3), [11, 7, 7]) == [False, False, True]


def test_contact_releases_after_off_ticks_under_release_level() -> None:
    """Contact ends only after off_ticks consecutive samples under the release level."""
    assert feed(detector(off_ticks=3), [11, 4, 4, 4, 4]) == [True, True, True, False, False]


def test_excursion_during_release_restarts_the_off_count() -> None:
    """A sample over the contact level during the release count restarts it."""
    assert feed(detector(off_ticks=2), [11, 4, 11, 4, 4]) == [True, True, True, True, False]


def test_exceeded_names_the_joints_over_their_level() -> None:
    """The exceeded property flags exactly the joints whose latch is set."""
    det = detector()
    det.update(np.array([0.0, 12.0, -15.0]))
    np.testing.assert_array_equal(det.exceeded, [False, True, True])
    det.update(np.array([0.0, 6.0, 1.0]))  # joint 1 between levels stays, joint 2 releases
    np.testing.assert_array_equal(det.exceeded, [False, True, False])


def test_per_joint_levels_apply_to_their_joint() -> None:
    """Each joint is compared with its own contact level."""
    th = ContactThresholds(np.array([20.0, 5.0]), np.array([10.0, 2.0]), on_ticks=1)
    det = ContactDetector(th)
    assert not det.update(np.array([15.0, 0.0]))
    assert det.update(np.array([0.0, 6.0]))


def test_collision_latches_until_reset_and_implies_contact() -> None:
    """Over the collision level the collision flag latches until reset, and contact is held."""
    det = detector(off_ticks=1, collision=30.0)
    det.update(tau(31.0))
    assert det.in_collision and det.in_contact
    assert det.update(tau(0.0)) and det.in_collision
    det.reset()
    assert not det.in_collision and not det.in_contact


def test_collision_is_debounced_with_on_ticks() -> None:
    """A single sample over the collision level is not yet a collision when on_ticks is 2."""
    det = detector(on_ticks=2, collision=30.0)
    det.update(tau(31.0))
    assert not det.in_collision
    det.update(tau(31.0))
    assert det.in_collision


def test_non_finite_residual_counts_as_contact_and_flags_it() -> None:
    """A NaN entry is treated as over the contact level (fail-safe) and clears last_input_ok."""
    det = detector(on_ticks=2)
    assert not det.update(tau(np.nan))
    assert not det.last_input_ok
    assert det.update(tau(np.nan))
    det.update(tau(0.0))
    assert det.last_input_ok


def test_nan_never_triggers_collision() -> None:
    """A NaN residual does not latch the collision reflex."""
    det = detector(collision=30.0)
    det.update(tau(np.nan))
    assert det.in_contact and not det.in_collision


@given(st.lists(st.floats(-4.99, 4.99), min_size=1, max_size=50))
def test_never_in_contact_under_release_level(values: list[float]) -> None:
    """Any sequence under the release level leaves the detector free."""
    det = detector(on_ticks=1)
    assert not any(det.update(np.full(N, v)) for v in values)


@given(st.lists(st.floats(5.0, 1e6) | st.floats(-1e6, -5.0), min_size=1, max_size=50))
def test_once_in_contact_stays_while_over_release_level(values: list[float]) -> None:
    """After contact, any sequence at or over the release level keeps it."""
    det = detector(off_ticks=1)
    det.update(tau(11.0))
    assert all(det.update(tau(v)) for v in values)


def test_thresholds_are_frozen_and_read_only() -> None:
    """The thresholds cannot be reassigned and their arrays cannot be written."""
    th = ContactThresholds.uniform(N, 10.0, 5.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        th.on_ticks = 2  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        th.contact_on[0] = 1.0


def test_thresholds_store_read_only_float_copies() -> None:
    """Integer arrays become float copies: changing the caller's array changes nothing."""
    on = np.array([1, 2])
    th = ContactThresholds(on, np.array([0, 1]), collision=np.array([3, 4]))
    on[0] = 100
    assert th.n_arm == 2 and th.contact_on.dtype == float and th.contact_on[0] == 1.0
    assert th.collision is not None and not th.collision.flags.writeable


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"contact_on": [0.0, 1.0], "contact_off": [0.0, 0.5]}, "contact_on"),
        ({"contact_on": [[1.0]], "contact_off": [0.5]}, "contact_on"),
        ({"contact_on": [], "contact_off": []}, "contact_on"),
        ({"contact_on": [np.nan], "contact_off": [0.5]}, "contact_on"),
        ({"contact_on": [1.0, 1.0], "contact_off": [0.5]}, "contact_off"),
        ({"contact_on": [1.0], "contact_off": [1.0]}, "contact_off"),
        ({"contact_on": [1.0], "contact_off": [-0.1]}, "contact_off"),
        ({"contact_on": [1.0], "contact_off": [0.5], "collision": [1.0]}, "collision"),
        ({"contact_on": [1.0], "contact_off": [0.5], "collision": [2.0, 3.0]}, "collision"),
        ({"contact_on": [1.0], "contact_off": [0.5], "on_ticks": 0}, "on_ticks"),
        ({"contact_on": [1.0], "contact_off": [0.5], "on_ticks": 1.5}, "on_ticks"),
        ({"contact_on": [1.0], "contact_off": [0.5], "off_ticks": True}, "off_ticks"),
    ],
)
def test_bad_thresholds_raise_config_error_naming_the_field(
    kwargs: dict[str, object], field: str
) -> None:
    """Each invalid field is reported by name."""
    with pytest.raises(ConfigError) as info:
        ContactThresholds(**kwargs)  # type: ignore[arg-type]
    assert info.value.field == field


def test_uniform_rejects_a_bad_joint_count() -> None:
    """uniform() with n_arm < 1 is a ConfigError on 'n_arm'."""
    with pytest.raises(ConfigError) as info:
        ContactThresholds.uniform(0, 10.0, 5.0)
    assert info.value.field == "n_arm"


def test_detector_rejects_non_thresholds() -> None:
    """The detector needs a ContactThresholds."""
    with pytest.raises(ConfigError):
        ContactDetector({"contact_on": 1.0})  # type: ignore[arg-type]
