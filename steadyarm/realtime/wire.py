"""The wire format of the base stabilizer's messages: versioned, checksummed, no pickle.

One message is a fixed little-endian header, a table of arrays (dtype code and up to two
dimensions each) and the arrays' raw bytes, each padded to 8 bytes. Nothing received is ever
unpickled: a message is decoded with ``struct`` and ``np.frombuffer`` only, and every check is
made before any object is built.

Header (:data:`HEADER`, 96 bytes): schema name (16 bytes, :data:`SCHEMA`), version (u16),
kind (u8: model, fault, state, or state with the terrain estimate), array count (u8), epoch
(u64: the sender's start time [ns], so a restarted sender is told from a replay), sequence
number (u64), time (f64 [s], the robot's run time of the state the message is about), stance id
(u64, :func:`stance_id`), robot name (32 bytes), CRC-32 (u32, of every byte but its own
field), total length (u32).

:class:`WireDecoder` drops (and counts by reason, :data:`DROP_REASONS`) a message of another
schema or version, of the wrong length or kind, with a bad checksum, of another robot or stance
id, or whose ``(epoch, sequence)`` is not after the last one taken; it never raises.

A model message carries what the 1 kHz side reads of a
:class:`~steadyarm.stabilizer.storage.StoredModel` (:data:`MODEL_ARRAYS`): the stance rows of
its :class:`~steadyarm.stabilizer.base_evaluator.AllowableBaseWrenchSet` with the centre of
gravity, mass and feet, and its :class:`~steadyarm.stabilizer.torque_optimizer.OptimizedTorque`.
Not carried: the torque-limit model itself (``model``: the arm limiter never reads it; it is
None after decoding) and the contact set's generators (empty after decoding).

A state message (robot -> remote base stabilizer) carries ``q`` and the request
(:data:`KIND_STATE`) and, once the application has given a terrain estimate, also the newest
ground as ``(n_feet, 6)`` floats of :data:`~steadyarm.realtime.ground.GROUND_FIELDS` and its
generation (:data:`KIND_STATE_GROUND`; a decoder from before it drops it as ``kind``).
"""

from __future__ import annotations

import struct
import time
import zlib
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from steadyarm.controller import BaseUpdate
from steadyarm.realtime.config import ControllerSpec
from steadyarm.sets.half_space import HalfSpace
from steadyarm.spatial import gravity_wrench, shift_matrix
from steadyarm.stabilizer.base_evaluator import AllowableBaseWrenchSet
from steadyarm.stabilizer.contact_wrench_set import ContactWrenchSet
from steadyarm.stabilizer.storage import StoredModel
from steadyarm.stabilizer.torque_optimizer import OptimizedTorque

SCHEMA = b"steadyarm.base"
"""Schema name at the start of every message."""
VERSION = 1
"""Schema version; a message of another version is dropped."""
KIND_MODEL, KIND_FAULT, KIND_STATE, KIND_STATE_GROUND = 1, 2, 3, 4
"""Message kinds: a stored model, a fault notice (failed base tick), the robot's state, the
robot's state with its terrain estimate (a decoder that predates it drops it as ``kind``)."""

HEADER = struct.Struct("<16sHBB4xQQdQ32sII")
_ENTRY = struct.Struct("<BB2xII")  # dtype code, dimensions, shape
_CRC_AT = HEADER.size - 8  # offset of the CRC field
_DTYPES: dict[int, np.dtype[Any]] = {1: np.dtype("<f8"), 2: np.dtype("<i8"), 3: np.dtype("u1")}
_CODES = {dt: code for code, dt in _DTYPES.items()}

MODEL_ARRAYS = (
    "q", "rows", "row_offsets", "gravity_weight", "reference", "com", "foot_points",
    "support_polygon", "base_stiffness", "base_scalars", "min_force_model",
    "opt_request", "opt_optimum", "opt_normal", "opt_active", "opt_scalars", "opt_method",
)  # fmt: skip
"""The arrays of a model message, in order. ``base_scalars``: mass [kg], friction [-], minimum
normal force [N], contact rows [-]; ``opt_scalars``: present, inside, tangent offset [N m],
scale [-], margin [N m], solve time [s]; strings as UTF-8 bytes."""

DROP_REASONS = (
    "malformed", "schema", "version", "kind", "checksum", "robot", "stance", "sequence",
)  # fmt: skip
"""Why a received message was dropped, in the order the checks are made. A later epoch always
wins: a restarted sender is taken at once, and an old one still running is dropped."""


def drop_counts(decoder: WireDecoder) -> dict[str, int]:
    """A decoder's drops as ``{"dropped_<reason>": count}``, reasons with none left out."""
    return {f"dropped_{k}": v for k, v in decoder.dropped.items() if v}


def stance_id(spec: ControllerSpec) -> int:
    """The id of what a model depends on beside the robot: stance and limiter parameters.

    CRC-32 of their ``repr`` (frozen dataclasses: the same parameters give the same text on
    both computers).
    """
    return zlib.crc32(repr((spec.stance, spec.limiter)).encode())


def robot_field(name: str) -> bytes:
    """The robot name as the header's 32-byte field (UTF-8, cut at 32 bytes, zero-padded)."""
    return name.encode()[:32].ljust(32, b"\0")


class WireEncoder:
    """Encodes one sender's messages: its epoch and a rising sequence number."""

    def __init__(self, robot: str, stance: int, epoch: int | None = None) -> None:
        """Messages about ``robot`` (its name) for stance id ``stance``.

        Args:
            robot: The robot's name.
            stance: :func:`stance_id` of the spec.
            epoch: The sender's epoch; default the wall clock [ns] (later after a restart).
        """
        self.robot = robot_field(robot)
        self.stance = int(stance)
        self.epoch = time.time_ns() if epoch is None else int(epoch)
        self.seq = 0

    def pack(self, kind: int, t: float, arrays: Sequence[np.ndarray]) -> bytes:
        """A message of ``kind`` at time ``t`` [s] carrying ``arrays`` (at most 2-D each)."""
        self.seq += 1
        parts = [b""]
        table = bytearray()
        for a in arrays:
            code = _CODES[a.dtype.newbyteorder("<") if a.dtype.byteorder == ">" else a.dtype]
            shape = (*a.shape, 1, 1)[:2] if a.ndim else (1, 1)
            table += _ENTRY.pack(code, a.ndim, *shape)
            data = np.ascontiguousarray(a, dtype=_DTYPES[code]).tobytes()
            parts.append(data + b"\0" * (-len(data) % 8))
        table += b"\0" * (-len(table) % 8)
        parts[0] = bytes(table)
        body = b"".join(parts)
        total = HEADER.size + len(body)
        head = HEADER.pack(
            SCHEMA, VERSION, kind, len(arrays), self.epoch, self.seq, t, self.stance,
            self.robot, 0, total,
        )  # fmt: skip
        crc = zlib.crc32(body, zlib.crc32(head[HEADER.size - 4 :], zlib.crc32(head[:_CRC_AT])))
        return head[:_CRC_AT] + struct.pack("<I", crc) + head[HEADER.size - 4 :] + body

    def model(self, entry: StoredModel) -> bytes:
        """A model message for ``entry`` (its time is the message's)."""
        return self.pack(KIND_MODEL, entry.time, model_arrays(entry))

    def fault(self, t: float, reason: str) -> bytes:
        """A fault notice of a base tick at ``t`` [s] that failed for ``reason``."""
        return self.pack(KIND_FAULT, t, [_text(reason)])

    def update(self, update: BaseUpdate, entry: StoredModel | None) -> bytes:
        """A base tick's result: its ``entry``, or a fault notice without one."""
        if entry is not None:
            return self.model(entry)
        return self.fault(update.time, update.fault or "no_allowable_set")

    def state(
        self,
        t: float,
        q: np.ndarray,
        request: np.ndarray | None,
        ground: tuple[int, np.ndarray] | None = None,
    ) -> bytes:
        """The robot's state at run time ``t`` [s]: ``q``, the request (none: empty), the ground.

        Args:
            t: Run time [s].
            q: Configuration (nq,).
            request: Requested arm torques (n_arm,) [N m], or None.
            ground: None (a :data:`KIND_STATE` message), or the newest ground's generation and
                its rows (n_feet, 6) of :data:`~steadyarm.realtime.ground.GROUND_FIELDS` (a
                :data:`KIND_STATE_GROUND` message).
        """
        arrays = [q, np.zeros(0) if request is None else request]
        if ground is None:
            return self.pack(KIND_STATE, t, arrays)
        generation, rows = ground
        return self.pack(KIND_STATE_GROUND, t, [*arrays, rows, np.array([generation], np.int64)])


def _text(s: str) -> np.ndarray:
    return np.frombuffer(s.encode(), dtype=np.uint8)


def model_arrays(entry: StoredModel) -> list[np.ndarray]:
    """The arrays of :data:`MODEL_ARRAYS` for ``entry``."""
    base, opt = entry.base_set, entry.optimized
    n = len(base.contact_set.h)
    stiffness = np.zeros((0, 0)) if base.base_stiffness is None else base.base_stiffness
    scalars = np.array([base.mass, base.friction, base.min_normal_force, n], dtype=float)
    arrays = [
        entry.q, base.rows, base.row_offsets, base.gravity_weight, base.reference, base.com,
        base.foot_points, base.support_polygon, stiffness, scalars,
        _text(base.contact_set.min_force_model),
    ]  # fmt: skip
    if opt is None:
        empty = np.zeros(0)
        return [*arrays, empty, empty, empty, np.zeros(0, np.int64), np.zeros(6), _text("")]
    tangent = opt.tangent
    normal = np.zeros(0) if tangent is None else tangent.normal
    offset = 0.0 if tangent is None else tangent.offset
    o_scalars = np.array([1.0, opt.inside, offset, opt.scale, opt.margin, opt.solve_time])
    active = np.array(opt.active, dtype=np.int64)
    return [*arrays, opt.request, opt.optimum, normal, active, o_scalars, _text(opt.method)]


class Message:
    """A received message that passed every check: its header fields and arrays (read-only)."""

    __slots__ = ("arrays", "epoch", "kind", "seq", "time")

    def __init__(self, kind: int, epoch: int, seq: int, t: float, arrays: list[np.ndarray]) -> None:
        """The message's ``kind``, sender ``epoch``, sequence number, time [s] and arrays."""
        self.kind, self.epoch, self.seq, self.time, self.arrays = kind, epoch, seq, t, arrays


class WireState(NamedTuple):
    """A received state message.

    Attributes:
        time: The robot's run time [s].
        q: Configuration (nq,).
        request: Requested arm torques (n_arm,) [N m], None when none was sent.
        generation: The ground's generation [-] (0: no ground in the message).
        ground: Its rows (n_feet, 6) of :data:`~steadyarm.realtime.ground.GROUND_FIELDS`, None
            without one.
    """

    time: float
    q: np.ndarray
    request: np.ndarray | None
    generation: int
    ground: np.ndarray | None


class WireDecoder:
    """Checks received messages and rebuilds what they carry; drops and counts the rest.

    Keeps the last few stances it rebuilt: a model of an unchanged stance gets the very same
    row arrays and contact set (the arm limiter then keeps its buffers, and the storage's
    nearest-optimum search tells stances apart by their contact set).
    """

    def __init__(self, robot: str, stance: int, kinds: tuple[int, ...]) -> None:
        """Accept messages about ``robot`` for stance id ``stance`` of ``kinds`` only."""
        self.robot = robot_field(robot)
        self.stance = int(stance)
        self.kinds = kinds
        self.dropped = dict.fromkeys(DROP_REASONS, 0)
        self.last = (0, 0)  # (epoch, seq) of the last message taken
        self._stances: list[tuple[np.ndarray, np.ndarray, np.ndarray, ContactWrenchSet]] = []

    @property
    def drops(self) -> int:
        """Messages dropped so far [-]."""
        return sum(self.dropped.values())

    def check(self, data: bytes) -> Message | None:
        """The message if it passes every check, else None (the reason counted); never raises."""
        try:
            reason, msg = self._check(data)
        except Exception:  # anything odd in a received message is a drop, never an error
            reason, msg = "malformed", None
        if msg is None:
            self.dropped[reason] += 1
            return None
        self.last = (msg.epoch, msg.seq)
        return msg

    def _check(self, data: bytes) -> tuple[str, Message | None]:
        if len(data) < HEADER.size:
            return "malformed", None
        name, version, kind, count, epoch, seq, t, stance, robot, crc, total = HEADER.unpack_from(
            data
        )
        if name != SCHEMA.ljust(16, b"\0"):
            return "schema", None
        if version != VERSION:
            return "version", None
        if kind not in self.kinds:
            return "kind", None
        if total != len(data):
            return "malformed", None
        view = memoryview(data)
        got = zlib.crc32(view[HEADER.size - 4 :], zlib.crc32(view[:_CRC_AT]))
        if got != crc:
            return "checksum", None
        if robot != self.robot:
            return "robot", None
        if stance != self.stance:
            return "stance", None
        if (epoch, seq) <= self.last:
            return "sequence", None
        return "", Message(kind, epoch, seq, t, _arrays(data, count))

    def update(self, data: bytes) -> tuple[StoredModel | None, tuple[float, str] | None] | None:
        """The ``(entry, fault)`` pair of a model or fault message, or None when dropped."""
        msg = self.check(data)
        if msg is None:
            return None
        try:
            if msg.kind == KIND_FAULT:
                return None, (msg.time, _string(msg.arrays[0]))
            return self._model(msg), None
        except Exception:  # passed the checksum but does not make a model: a drop
            self.dropped["malformed"] += 1
            return None

    def state(self, data: bytes) -> WireState | None:
        """The contents of a state message (with or without a ground), None when dropped."""
        msg = self.check(data)
        if msg is None:
            return None
        arrays = msg.arrays
        if len(arrays) != (4 if msg.kind == KIND_STATE_GROUND else 2) or (
            len(arrays) == 4 and (arrays[3].shape != (1,) or arrays[2].ndim != 2)
        ):
            self.dropped["malformed"] += 1
            return None
        q, request = arrays[:2]
        generation, rows = (int(arrays[3][0]), arrays[2]) if len(arrays) == 4 else (0, None)
        return WireState(msg.time, q, request if request.size else None, generation, rows)

    def _model(self, msg: Message) -> StoredModel:
        a = dict(zip(MODEL_ARRAYS, msg.arrays, strict=True))
        mass, friction, min_normal, n_contact = (float(x) for x in a["base_scalars"])
        rows, offsets, weight, contact = self._stance(a, int(n_contact))
        com, ref = a["com"], a["reference"]
        gravity = gravity_wrench(mass, com, ref)
        b = offsets + weight * (rows @ gravity)
        A = -rows @ shift_matrix(com - ref)
        for x in (A, b):
            x.setflags(write=False)
        stiffness = a["base_stiffness"]
        base = AllowableBaseWrenchSet(
            A=A, b=b, com=com, mass=mass,
            foot_points=a["foot_points"], support_polygon=a["support_polygon"], reference=ref,
            contact_set=contact, offset=b, friction=friction, min_normal_force=min_normal,
            rows=rows, row_offsets=offsets, gravity_weight=weight,
            base_stiffness=stiffness if stiffness.size else None,
        )  # fmt: skip
        # nothing on the 1 kHz side reads the model (see the module docstring)
        return StoredModel(msg.time, a["q"], None, base, _optimum(a))

    def _stance(
        self, a: dict[str, np.ndarray], n_contact: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, ContactWrenchSet]:
        """The stance's rows, offsets, gravity weights and contact set; the cached ones if equal."""
        rows, offsets, weight = a["rows"], a["row_offsets"], a["gravity_weight"]
        for cached in self._stances:
            if (
                cached[0].shape == rows.shape
                and np.array_equal(cached[0], rows)
                and np.array_equal(cached[1], offsets)
                and np.array_equal(cached[2], weight)
            ):
                return cached
        points = a["foot_points"] - a["reference"]
        contact = ContactWrenchSet(
            rows[:n_contact], offsets[:n_contact], points, np.zeros((0, 6)),
            _string(a["min_force_model"]),
        )  # fmt: skip
        built = (rows, offsets, weight, contact)
        self._stances = [built, *self._stances[:3]]
        return built


def _optimum(a: dict[str, np.ndarray]) -> OptimizedTorque | None:
    present, inside, offset, scale, margin, solve_time = (float(x) for x in a["opt_scalars"])
    if not present:
        return None
    normal = a["opt_normal"]
    tangent = HalfSpace(normal, offset) if normal.size else None
    return OptimizedTorque(
        a["opt_request"], a["opt_optimum"], bool(inside), tangent,
        tuple(int(i) for i in a["opt_active"]), scale, margin, _string(a["opt_method"]),
        solve_time,
    )  # fmt: skip


def _string(a: np.ndarray) -> str:
    return a.tobytes().decode()


def _arrays(data: bytes, count: int) -> list[np.ndarray]:
    """The ``count`` arrays after the header, as read-only views of ``data``."""
    pos = HEADER.size + count * _ENTRY.size
    pos += -pos % 8
    out = []
    for code, ndim, d0, d1 in _ENTRY.iter_unpack(data[HEADER.size : HEADER.size + count * 12]):
        dtype = _DTYPES[code]
        shape = (d0, d1)[:ndim]
        end = pos + d0 ** (ndim > 0) * d1 ** (ndim > 1) * dtype.itemsize
        if ndim > 2 or end > len(data):
            raise ValueError("array outside the message")
        out.append(np.ndarray(shape, dtype, data, pos))
        pos = end + (-end % 8)
    return out
