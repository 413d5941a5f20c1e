"""Seqlock channel and its messages: only complete, new messages get through, unchanged."""

from __future__ import annotations

import numpy as np
import pytest

from steadyarm.errors import ConfigError
from steadyarm.params import FootGround
from steadyarm.realtime import SeqlockChannel
from steadyarm.realtime.channel import StateCodec
from steadyarm.realtime.ground import ground_rows, grounds_from_rows
from tests.realtime.logs import Q0, ROBOT


def test_seqlock_roundtrip_and_torn_reads() -> None:
    """Only complete, new messages are read; a slot being written or corrupted is skipped."""
    chan, raw = SeqlockChannel.create(64)
    reader = SeqlockChannel(raw, 64)
    assert reader.read() is None
    assert chan.write(b"first") and reader.read() == b"first"
    assert reader.read() is None  # nothing new
    assert chan.write(b"second") and chan.write(b"third")
    assert reader.read() == b"third"  # latest only
    assert not chan.write(b"x" * 65)  # too big: nothing written
    chan.write(b"fourth")
    header, payload = reader._slots[chan._written % 2]
    header[0] += 1  # the writer is inside the slot
    assert reader.read() is None and reader.torn_reads == 1
    header[0] += 1  # done, but the payload was changed under the reader (CRC mismatch)
    payload[0] ^= 0xFF
    assert reader.read() is None and reader.torn_reads == 2
    chan.write(b"fifth")
    assert reader.read() == b"fifth"


def test_state_codec_roundtrip() -> None:
    """Configuration and request come back as sent; a wrong-size request comes back as None."""
    codec = StateCodec(ROBOT.model.nq, ROBOT.n_arm)
    request = np.arange(ROBOT.n_arm, dtype=float)
    data = codec.encode(0.25, Q0, request)
    assert len(data) == codec.size
    q, got, generation, ground = codec.decode(data)
    np.testing.assert_array_equal(q, Q0)
    assert got is not None and generation == 0 and ground is None
    np.testing.assert_array_equal(got, request)
    q, got, _, _ = codec.decode(codec.encode(0.5, None, np.zeros(2)))
    np.testing.assert_array_equal(q, Q0)  # the last q given is kept
    assert got is None


def test_state_codec_carries_the_newest_ground() -> None:
    """A ground set once is in every later message, with its generation; None fields survive."""
    n_feet = len(ROBOT.feet)
    codec = StateCodec(ROBOT.model.nq, ROBOT.n_arm, n_feet)
    swing = (FootGround(),) * (n_feet - 1) + (FootGround(in_contact=False),)
    codec.set_ground(1, swing)
    request = np.zeros(ROBOT.n_arm)
    codec.encode(0.1, Q0, request)
    msg = codec.decode(codec.encode(0.2, None, request))  # a later message: still there
    assert msg.generation == 1 and msg.ground is not None
    np.testing.assert_array_equal(msg.ground, ground_rows(swing))
    assert [g.in_contact for g in grounds_from_rows(msg.ground)] == [True] * (n_feet - 1) + [False]
    slope = FootGround(0.02, (0.1, 0.0, 1.0), 0.4)
    codec.set_ground(2, (slope,) * n_feet)
    msg = codec.decode(codec.encode(0.3, None, request))
    assert msg.generation == 2 and msg.ground is not None
    np.testing.assert_array_equal(msg.ground, ground_rows((slope,) * n_feet))
    with pytest.raises(ConfigError, match="one ground per foot"):
        codec.set_ground(3, swing[:2])
