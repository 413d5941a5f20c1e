"""Log backend: a checked log, replayed one sample per send."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from steadyarm import ConfigError
from steadyarm.realtime import LogBackend, save_log
from tests.realtime.logs import ROBOT, log_arrays


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"t": None}, "log.t"),
        ({"q": np.zeros((3, 3))}, "log.q"),
        ({"dq": np.full((50, ROBOT.model.nv), np.nan)}, "log.dq"),
        ({"t": np.zeros((0,))}, "log.t"),
    ],
)
def test_log_errors_name_the_field(change: dict[str, object], field: str) -> None:
    """A log with a missing, misshapen or non-finite array is refused naming it."""
    arrays: dict[str, object] = dict(log_arrays())
    arrays.update(change)
    arrays = {k: v for k, v in arrays.items() if v is not None}
    with pytest.raises(ConfigError) as info:
        LogBackend(arrays)  # type: ignore[arg-type]
    assert info.value.field == field


def test_log_replays_in_order_and_loops() -> None:
    """The log backend steps one sample per send and its time keeps growing across laps."""
    backend = LogBackend(log_arrays(3))
    times = []
    for _ in range(7):
        times.append(backend.read_state().time)
        backend.send(np.zeros(ROBOT.n_arm))
    assert np.all(np.diff(times) > 0) and backend.laps == 2


def test_saved_log_loads_back(tmp_path: Path) -> None:
    """save_log writes what LogBackend reads; an unreadable file is refused naming the log."""
    arrays = log_arrays(5)
    backend = LogBackend(save_log(tmp_path / "log.npz", **arrays))
    np.testing.assert_array_equal(backend.q, arrays["q"])
    (tmp_path / "bad.npz").write_text("not a log")
    with pytest.raises(ConfigError) as info:
        LogBackend(tmp_path / "bad.npz")
    assert info.value.field == "log"
