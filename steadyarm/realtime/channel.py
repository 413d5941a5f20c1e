"""The handoff between the two processes: a seqlock channel and the messages it carries.

:class:`SeqlockChannel` moves bytes without blocking. The writer makes the slot's sequence number
odd, writes the payload and its CRC-32, makes the sequence even, then publishes the slot's
message number; the reader takes the published slot, copies it and keeps the copy only when the
sequence was even and unchanged across the copy and the CRC matches. A torn read is thrown away
(and counted) and the previous message stays in use, so the fast loop never waits and never
unpickles a half-written entry. Two slots alternate, so the writer is almost never in the slot
the reader wants. 8-byte aligned stores are atomic and stay in order on x86-64 (total store
order); the CRC also catches a reordered read on a weaker CPU.

Two kinds of message cross it: the fast loop's newest configuration, request and terrain
estimate towards the base stabilizer (:class:`StateCodec`, raw floats: both ends are the same
program on the same machine), and the base stabilizer's updates back in the checked wire format of
:mod:`steadyarm.realtime.wire` (a :class:`~steadyarm.stabilizer.storage.StoredModel` or a
fault notice; the Zenoh transport's format too).
"""

from __future__ import annotations

import multiprocessing as mp
import zlib
from typing import Any, NamedTuple

import numpy as np

from steadyarm.errors import ConfigError
from steadyarm.realtime.ground import GROUND_FIELDS, Grounds, ground_rows

_HEADER = 64  # bytes per header: published count, or a slot's seq, length, crc

MODEL_CAPACITY = 4 * 1024 * 1024
"""Payload bytes per slot of the model channel [B]; a spot-arm model message is 18 kB."""


class SeqlockChannel:
    """One writer, one reader, latest value only, in shared memory; neither side ever waits.

    Layout: a header (message count), then two slots, each a header (sequence, length,
    CRC-32) and ``capacity`` payload bytes. See the module docstring for the protocol.
    """

    def __init__(self, buffer: Any, capacity: int) -> None:
        """Wrap ``buffer`` (a ``multiprocessing`` RawArray of :meth:`size` bytes).

        Args:
            buffer: The shared bytes.
            capacity: Payload bytes per slot [B].

        Raises:
            ConfigError: ``buffer`` is smaller than :meth:`size` of ``capacity``.
        """
        self.capacity = int(capacity)
        raw = np.frombuffer(buffer, dtype=np.uint8)
        if raw.size < self.size(capacity):
            raise ConfigError("buffer", raw.size, f"at least {self.size(capacity)} bytes")
        self._raw = raw
        self._published = raw[:8].view(np.uint64)
        self._slots = []
        for i in range(2):
            off = _HEADER + i * (_HEADER + self.capacity)
            header = raw[off : off + 24].view(np.uint64)  # seq, length, crc
            payload = raw[off + _HEADER : off + _HEADER + self.capacity]
            self._slots.append((header, payload))
        self._written = int(self._published[0])
        self._read = 0
        self.torn_reads = 0

    @staticmethod
    def size(capacity: int) -> int:
        """Bytes of shared memory for ``capacity`` payload bytes per slot [B]."""
        return _HEADER + 2 * (_HEADER + int(capacity))

    @classmethod
    def create(cls, capacity: int, ctx: Any = None) -> tuple[SeqlockChannel, Any]:
        """A new channel and its RawArray (pass the RawArray to the other process).

        Args:
            capacity: Payload bytes per slot [B].
            ctx: A multiprocessing context; the default one when None.
        """
        raw = (ctx or mp).RawArray("B", cls.size(capacity))
        return cls(raw, capacity), raw

    def write(self, data: bytes) -> bool:
        """Publish ``data`` (single writer). Returns False, writing nothing, when it is too big."""
        n = len(data)
        if n > self.capacity:
            return False
        k = self._written + 1
        header, payload = self._slots[k % 2]
        header[0] += 1  # odd: the slot is being written
        payload[:n] = np.frombuffer(data, dtype=np.uint8)
        header[1] = n
        header[2] = zlib.crc32(data)
        header[0] += 1  # even: the slot is complete
        self._published[0] = k
        self._written = k
        return True

    def read(self) -> bytes | None:
        """The newest complete message if it is new since the last read, else None; never waits."""
        k = int(self._published[0])
        if k == self._read:
            return None
        header, payload = self._slots[k % 2]
        s1 = int(header[0])
        if s1 % 2:
            self.torn_reads += 1
            return None
        n = min(int(header[1]), self.capacity)
        crc = int(header[2])
        data = payload[:n].tobytes()
        if int(header[0]) != s1 or zlib.crc32(data) != crc:
            self.torn_reads += 1
            return None
        self._read = k
        return data


class StateCodec:
    """The fast loop's newest state for the base stabilizer as one message of floats.

    Layout (float64): run time [s], configuration q (nq,), a request flag (1.0: a request
    follows), request (n_arm,) [N m], the ground's generation (0: none given yet), the ground
    (``n_feet`` rows of :data:`~steadyarm.realtime.ground.GROUND_FIELDS`). The configuration and
    the ground stay in the message until new ones are given: every message carries the newest
    ground, and its generation tells the receiver whether it is new.
    """

    def __init__(self, nq: int, n_arm: int, n_feet: int = 0) -> None:
        """Messages for ``nq`` configuration entries, ``n_arm`` arm joints, ``n_feet`` feet."""
        self.nq, self.n_arm, self.n_feet = nq, n_arm, n_feet
        self._ground_at = 1 + nq + 1 + n_arm  # the generation, then the rows
        self._buf = np.zeros(self._ground_at + 1 + n_feet * len(GROUND_FIELDS))
        self._rows = self._buf[self._ground_at + 1 :].reshape(n_feet, len(GROUND_FIELDS))

    @property
    def size(self) -> int:
        """Bytes of one message [B]."""
        return 8 * len(self._buf)

    def set_ground(self, generation: int, grounds: Grounds) -> None:
        """Carry ``grounds`` (one per foot) as generation ``generation`` (> 0) from now on.

        Raises:
            ConfigError: Not one ground per foot, or a generation < 1.
        """
        if len(grounds) != self.n_feet:
            raise ConfigError("ground", len(grounds), f"one ground per foot, {self.n_feet}")
        if generation < 1:
            raise ConfigError("generation", generation, "an int >= 1")
        ground_rows(grounds, self._rows)
        self._buf[self._ground_at] = generation

    def encode(self, t: float, q: np.ndarray | None, request: np.ndarray) -> bytes:
        """The message for run time ``t`` [s], ``q`` (None: the last one given) and ``request``.

        A request of the wrong shape is sent as none (the base ticks without it).
        """
        buf, nq = self._buf, self.nq
        buf[0] = t
        if q is not None:
            buf[1 : 1 + nq] = q
        end = self._ground_at
        if request.shape == (self.n_arm,):
            buf[1 + nq] = 1.0
            buf[2 + nq : end] = request
        else:
            buf[1 + nq] = 0.0
        return buf.tobytes()

    def decode(self, data: bytes) -> StateMessage:
        """Configuration, request (None when none was sent) and ground of a message, as copies."""
        nq, at = self.nq, self._ground_at
        v = np.frombuffer(data, dtype=float)
        request = v[2 + nq : at].copy() if v[1 + nq] > 0.5 else None
        generation = int(v[at])
        rows = v[at + 1 :].reshape(self.n_feet, len(GROUND_FIELDS)).copy() if generation else None
        return StateMessage(v[1 : 1 + nq].copy(), request, generation, rows)


class StateMessage(NamedTuple):
    """A decoded state message.

    Attributes:
        q: Configuration (nq,).
        request: Requested arm torques (n_arm,) [N m], None when none was sent.
        generation: The ground's generation [-], 0 when none was given.
        ground: The ground's rows (n_feet, 6) of
            :data:`~steadyarm.realtime.ground.GROUND_FIELDS`, None when none was given.
    """

    q: np.ndarray
    request: np.ndarray | None
    generation: int
    ground: np.ndarray | None
