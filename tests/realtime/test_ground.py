"""The fast loop's ground source: good grounds pass once per change, bad ones are counted."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from steadyarm.errors import ConfigError
from steadyarm.limiter.torque_transmitter import ArmState
from steadyarm.params import FootGround
from steadyarm.realtime.ground import (
    GROUND_DROP_REASONS,
    GroundFeed,
    ground_rows,
    grounds_from_rows,
    per_foot,
)
from tests.realtime.grounds import N_FEET, SWING
from tests.realtime.logs import G0, Q0, ROBOT

STATE = ArmState(Q0, np.zeros(ROBOT.model.nv), G0, 0.0)


def test_rows_round_trip_with_none_fields() -> None:
    """Height and friction None travel as NaN and come back None; in_contact as 1.0 or 0.0."""
    grounds = (FootGround(), FootGround(0.15, (0.0, 0.2, 1.0), 0.3, False))
    rows = ground_rows(grounds)
    assert rows.shape == (2, 6) and math.isnan(rows[0, 0]) and math.isnan(rows[0, 4])
    assert rows[1, 5] == 0.0
    back = grounds_from_rows(rows)  # the normal normalised again: equal to within 1 ulp
    assert [(g.height, g.friction, g.in_contact) for g in back] == [
        (g.height, g.friction, g.in_contact) for g in grounds
    ]
    np.testing.assert_allclose(ground_rows(back), rows, rtol=0, atol=1e-15)
    with pytest.raises(ConfigError):
        grounds_from_rows(np.zeros((2, 6)))  # a zero normal is no ground
    with pytest.raises(ConfigError):
        grounds_from_rows(np.zeros((2, 5)))


def test_per_foot_spreads_one_ground_and_checks_the_count() -> None:
    """One ground (or its mapping) is every foot's; a list must have one per foot."""
    assert per_foot(FootGround(0.1), N_FEET) == (FootGround(0.1),) * N_FEET
    sloped = per_foot({"slope_deg": 5.0}, N_FEET)
    assert sloped[0].normal[2] == pytest.approx(math.cos(math.radians(5.0)))
    assert per_foot(SWING, N_FEET)[-1].in_contact is False
    with pytest.raises(ConfigError, match="one ground per configured foot"):
        per_foot(SWING[:2], N_FEET)


def test_feed_passes_good_grounds_and_counts_bad_ones() -> None:
    """At run time nothing raises: each bad ground is counted by reason and not passed on."""
    answers: list[Any] = [
        None,
        SWING,
        {"height": float("nan")},  # NaN height
        [{"normal": [0.0, 0.0, math.nan]}] * N_FEET,  # NaN normal
        SWING[:2],  # wrong count
        "flat",  # not a ground
        RuntimeError("estimator down"),  # the source raises
        FootGround(0.0),
    ]

    def source(state: ArmState, t: float) -> Any:
        answer = answers[round(t)]
        if isinstance(answer, Exception):
            raise answer
        return answer

    feed = GroundFeed(source, N_FEET)
    got = [feed.poll(STATE, float(k)) for k in range(len(answers))]
    assert got[0] is None and got[1] == tuple(SWING) and got[-1] == (FootGround(0.0),) * N_FEET
    assert all(g is None for g in got[2:-1])
    assert feed.dropped == {"source_error": 1, "invalid": 3, "foot_count": 1}
    assert set(feed.dropped) == set(GROUND_DROP_REASONS)
    assert feed.counts() == {
        "updates": 2,
        "dropped_source_error": 1,
        "dropped_invalid": 3,
        "dropped_foot_count": 1,
    }


def test_configuration_errors() -> None:
    """A source that is not callable, or a bad first ground, is a ConfigError before the run."""
    with pytest.raises(ConfigError, match="callable"):
        GroundFeed(SWING, N_FEET)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="height"):
        GroundFeed(lambda s, t: {"height": math.nan}, N_FEET).first(STATE)
    with pytest.raises(ConfigError, match="one ground per configured foot"):
        GroundFeed(lambda s, t: SWING[:1], N_FEET).first(STATE)
    with pytest.raises(ConfigError, match="ground source that runs"):
        GroundFeed(lambda s, t: 1 / 0, N_FEET).first(STATE)
    assert GroundFeed(lambda s, t: None, N_FEET).first(STATE) is None
