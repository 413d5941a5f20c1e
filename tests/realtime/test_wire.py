"""Wire format: a model crosses unchanged for the arm limiter; every bad message is dropped.

The independent check of a round trip is the arm limiter itself: a controller fed the decoded
model gives the same torques as one fed the original.
"""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest

from steadyarm.controller import ArmController, BaseUpdate
from steadyarm.params import FootGround
from steadyarm.realtime.config import ControllerSpec
from steadyarm.realtime.ground import ground_rows, grounds_from_rows
from steadyarm.realtime.wire import (
    DROP_REASONS,
    HEADER,
    KIND_FAULT,
    KIND_MODEL,
    KIND_STATE,
    KIND_STATE_GROUND,
    WireDecoder,
    WireEncoder,
    stance_id,
)
from steadyarm.stabilizer.storage import StoredModel
from tests.realtime.logs import G0, Q0, ROBOT

SPEC = ControllerSpec()
SID = stance_id(SPEC)
PUSH = G0 + np.array([0.0, 90.0, -90.0, 30.0, 15.0, 0.0])  # outside the model: a real optimum


@pytest.fixture(scope="module")
def entry() -> StoredModel:
    """A stored model of spot-arm at its default pose with an optimized push."""
    ctrl = SPEC.build()
    update = ctrl.base_tick(Q0, PUSH, t=0.25)
    assert update.fault is None
    stored = ctrl.storage.latest()
    assert stored is not None and stored.optimized is not None and not stored.optimized.inside
    return stored


def decoder(kinds: tuple[int, ...] = (KIND_MODEL, KIND_FAULT)) -> WireDecoder:
    return WireDecoder(ROBOT.name, SID, kinds)


def arm_torques(ctrl: ArmController, stored: StoredModel) -> np.ndarray:
    """Torques of a few contact ticks against ``stored`` (t just after it: not stale)."""
    ctrl.receive_base_update(stored)
    out = []
    for k in range(5):
        request = PUSH * (1.0 + 0.1 * k)
        cmd = ctrl.arm_tick(Q0, np.zeros(ROBOT.model.nv), request, G0, True, t=0.26 + 1e-3 * k)
        out.append(cmd.tau)
    return np.array(out)


def test_model_round_trip_gives_the_same_torques(entry: StoredModel) -> None:
    """Every field the 1 kHz side reads comes back equal; the limiter's torques are identical."""
    data = WireEncoder(ROBOT.name, SID).model(entry)
    result = decoder().update(data)
    assert result is not None
    got, fault = result
    assert fault is None and got is not None and got.model is None
    assert got.time == entry.time
    np.testing.assert_array_equal(got.q, entry.q)
    for name in ("A", "b", "com", "rows", "row_offsets", "gravity_weight", "reference"):
        np.testing.assert_array_equal(getattr(got.base_set, name), getattr(entry.base_set, name))
    assert got.base_set.mass == entry.base_set.mass
    a, b = got.optimized, entry.optimized
    assert a is not None and b is not None and a.tangent is not None and b.tangent is not None
    np.testing.assert_array_equal(a.optimum, b.optimum)
    np.testing.assert_array_equal(a.tangent.normal, b.tangent.normal)
    assert (a.active, a.scale, a.margin, a.method) == (b.active, b.scale, b.margin, b.method)
    original = arm_torques(SPEC.build(), entry)
    decoded = arm_torques(SPEC.build(), got)
    np.testing.assert_array_equal(decoded, original)
    assert len(data) < 32 * 1024  # spot-arm: 18 kB (a pickle of the entry: 88 kB)


def test_same_stance_keeps_the_same_rows(entry: StoredModel) -> None:
    """Two models of one stance share their row arrays and contact set after decoding."""
    enc, dec = WireEncoder(ROBOT.name, SID), decoder()
    first, second = dec.update(enc.model(entry)), dec.update(enc.model(entry))
    assert first is not None and second is not None
    a, b = first[0], second[0]
    assert a is not None and b is not None
    assert a.base_set.rows is b.base_set.rows
    assert a.base_set.contact_set is b.base_set.contact_set


def test_fault_and_state_round_trip() -> None:
    """A fault notice comes back as (time, reason); a state as (t, q, request or None)."""
    enc = WireEncoder(ROBOT.name, SID)
    update = BaseUpdate(1.5, None, None, "min_normal_force_unreachable")
    assert decoder().update(enc.update(update, None)) == (
        None,
        (1.5, "min_normal_force_unreachable"),
    )
    states = decoder((KIND_STATE,))
    got = states.state(enc.state(0.5, Q0, PUSH))
    assert got is not None and got[0] == 0.5 and got[2] is not None
    np.testing.assert_array_equal(got[1], Q0)
    np.testing.assert_array_equal(got[2], PUSH)
    got = states.state(enc.state(0.6, Q0, None))
    assert got is not None and got[2] is None
    assert decoder().update(enc.state(0.7, Q0, None)) is None  # a state is not a model


SWING = (FootGround(),) * (len(ROBOT.feet) - 1) + (FootGround(in_contact=False),)


def test_state_with_ground_reaches_the_base_stabilizer() -> None:
    """A state with a foot in swing: decoded, ticked, the model sent back has one support less."""
    enc = WireEncoder(ROBOT.name, SID)
    states = decoder((KIND_STATE, KIND_STATE_GROUND))
    got = states.state(enc.state(0.5, Q0, PUSH, (3, ground_rows(SWING))))
    assert got is not None and got.generation == 3 and got.ground is not None
    np.testing.assert_array_equal(got.q, Q0)
    ctrl = SPEC.build()
    before = ctrl.base_tick(got.q, got.request, t=0.4)
    after = ctrl.base_tick(got.q, got.request, t=got.time, ground=grounds_from_rows(got.ground))
    assert before.fault is None and after.fault is None
    stored = ctrl.storage.latest()
    assert stored is not None
    result = decoder().update(WireEncoder(ROBOT.name, SID).model(stored))
    assert result is not None and result[0] is not None
    feet = result[0].base_set.foot_points
    assert feet.shape == (len(ROBOT.feet) - 1, 3)  # the swing foot is no support
    plain = states.state(enc.state(0.6, Q0, None))
    assert plain is not None and plain.generation == 0 and plain.ground is None


def test_an_old_decoder_refuses_a_state_with_ground() -> None:
    """A plain-state decoder drops a state with a ground as ``kind``; a short one: malformed."""
    enc = WireEncoder(ROBOT.name, SID)
    old = decoder((KIND_STATE,))
    assert old.state(enc.state(0.5, Q0, PUSH, (1, ground_rows(SWING)))) is None
    assert old.dropped["kind"] == 1
    new = decoder((KIND_STATE, KIND_STATE_GROUND))
    short = enc.pack(KIND_STATE_GROUND, 0.7, [Q0, PUSH, ground_rows(SWING)])  # no generation
    assert new.state(short) is None and new.dropped["malformed"] == 1


def _resealed(data: bytes, fmt: str, offset: int, value: object) -> bytes:
    """``data`` with a header field changed and the CRC made valid again (a real sender)."""
    buf = bytearray(data)
    struct.pack_into(fmt, buf, offset, value)
    crc_at = HEADER.size - 8
    crc = zlib.crc32(bytes(buf[crc_at + 4 :]), zlib.crc32(bytes(buf[:crc_at])))
    struct.pack_into("<I", buf, crc_at, crc)
    return bytes(buf)


def bad_messages(entry: StoredModel, n: int, rng: np.random.Generator) -> list[bytes]:
    """``n`` messages that must all be dropped: corrupted, replayed, foreign, of another version."""
    enc = WireEncoder(ROBOT.name, SID, epoch=10)
    old = [enc.model(entry) for _ in range(4)]  # sent before the good one: replays
    good = [enc.model(entry)]
    foreign = WireEncoder("b1-z1", SID, epoch=11).model(entry)
    other_stance = WireEncoder(ROBOT.name, SID ^ 1, epoch=12).model(entry)
    newer = WireEncoder(ROBOT.name, SID, epoch=13).model(entry)
    other_version = _resealed(newer, "<H", 16, 2)
    out: list[bytes] = []
    for i in range(n):
        k = i % 6
        if k == 0:  # one flipped bit anywhere, CRC field included
            buf = bytearray(newer)
            bit = int(rng.integers(len(buf) * 8))
            buf[bit // 8] ^= 1 << (bit % 8)
            out.append(bytes(buf))
        elif k == 1:
            out.append(newer[: int(rng.integers(len(newer)))])  # truncated
        elif k == 2:
            out.append(old[int(rng.integers(len(old)))] if (i // 6) % 2 else good[0])  # replayed
        elif k == 3:
            out.append(foreign if (i // 6) % 2 else other_stance)
        elif k == 4:
            out.append(other_version)
        else:
            out.append(rng.bytes(int(rng.integers(0, 512))))  # noise
    return [good[0], *out]


def test_ten_thousand_bad_messages_never_reach_the_fast_loop(entry: StoredModel) -> None:
    """10,000 bad messages: all dropped and counted, no exception; the good one stays."""
    ctrl, dec = SPEC.build(), decoder()
    messages = bad_messages(entry, 10_000, np.random.default_rng(7))
    taken = 0
    for k, data in enumerate(messages):
        result = dec.update(data)  # the fast loop's poll: never raises
        if result is not None:
            ctrl.receive_base_update(*result)
            taken += 1
        if k % 50 == 0:
            cmd = ctrl.arm_tick(Q0, np.zeros(ROBOT.model.nv), PUSH, G0, True, t=0.26)
            assert cmd.mode == "contact"
    assert taken == 1  # the good message only
    assert dec.drops == 10_000
    for reason in ("checksum", "malformed", "sequence", "robot", "stance", "version"):
        assert dec.dropped[reason] > 0, reason
    assert set(dec.dropped) == set(DROP_REASONS)
    latest = ctrl.storage.latest()
    assert latest is not None and latest.time == entry.time
