"""Storage [0044]: what the base stabilizer leaves for the arm limiter, readable without blocking.

The writer builds a complete, immutable :class:`StoredModel` and publishes it by replacing one
tuple reference; a reader takes the reference once and works on that snapshot. Python makes the
reference swap atomic, so a reader never sees a half-written entry and never waits for the
writer (no lock on the read side).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from steadyarm.stabilizer.base_evaluator import AllowableBaseWrenchSet
from steadyarm.stabilizer.torque_modeler import TorqueLimitModel
from steadyarm.stabilizer.torque_optimizer import OptimizedTorque


@dataclass(frozen=True)
class StoredModel:
    """One base-stabilizer update.

    Attributes:
        time: When the update was made [s] (the caller's clock).
        q: The configuration it was built at.
        model: The joint-torque-limit model at ``q`` (unscaled); None for a model received
            over the network (:mod:`steadyarm.realtime.wire` carries only what the arm limiter
            reads: the stance and the optimum).
        base_set: The allowable base wrench set (stance, mass) for per-tick refreshes.
        optimized: The optimized request with its tangent, or None when no request was given.
    """

    time: float
    q: np.ndarray
    model: TorqueLimitModel | None
    base_set: AllowableBaseWrenchSet
    optimized: OptimizedTorque | None


class TorqueStorage:
    """The last few base-stabilizer updates, newest first."""

    def __init__(self, capacity: int = 8) -> None:
        """Keep at most ``capacity`` entries (>= 1)."""
        self.capacity = max(1, int(capacity))
        self._entries: tuple[StoredModel, ...] = ()
        # stored requests stacked for a one-product nearest search, published with the entries
        self._index: tuple[np.ndarray, tuple[OptimizedTorque, ...], np.ndarray] | None = None
        # the same per stance (id of its contact set), for the 1 kHz lookup of one stance
        self._by_stance: dict[int, tuple[np.ndarray, np.ndarray, tuple[OptimizedTorque, ...]]] = {}

    def put(self, entry: StoredModel) -> None:
        """Publish a new entry (one atomic reference swap each for entries and index)."""
        entries = (entry, *self._entries[: self.capacity - 1])
        kept = [e for e in entries if e.optimized is not None and not e.optimized.inside]
        optima = tuple(e.optimized for e in kept if e.optimized is not None)
        # a stance is its contact set (cached per stance, alive while stored): same rows
        stances = np.array([id(e.base_set.contact_set) for e in kept], dtype=np.uint64)
        index = (np.array([o.request for o in optima]), optima, stances) if optima else None
        by_stance: dict[int, tuple[np.ndarray, np.ndarray, tuple[OptimizedTorque, ...]]] = {}
        for key in dict.fromkeys(int(k) for k in stances):
            mine = tuple(o for o, k in zip(optima, stances, strict=True) if int(k) == key)
            requests = np.array([o.request for o in mine])
            # |r - x|^2 = |r|^2 - 2 r.x + |x|^2: one product per lookup, |x|^2 is common
            by_stance[key] = (requests, np.einsum("ij,ij->i", requests, requests), mine)
        self._entries = entries
        self._index = index
        self._by_stance = by_stance

    def stance_optima(self, contact_set: object) -> tuple[OptimizedTorque, ...]:
        """The stored optima computed for the stance ``contact_set``, newest first.

        Those :meth:`nearest_optimum` chooses from with a ``base_set`` of that contact set (not
        inside): gathered when an entry is published, so the 1 kHz lookup is one dict read.
        """
        found = self._by_stance.get(id(contact_set))
        return () if found is None else found[2]

    def snapshot(self) -> tuple[StoredModel, ...]:
        """All entries, newest first: an immutable snapshot."""
        return self._entries

    def latest(self) -> StoredModel | None:
        """The newest entry, or None."""
        entries = self._entries
        return entries[0] if entries else None

    def nearest_optimum(
        self,
        request: np.ndarray,
        entries: tuple[StoredModel, ...] | None = None,
        base_set: AllowableBaseWrenchSet | None = None,
    ) -> OptimizedTorque | None:
        """The stored optimum whose request is closest to ``request`` [0056]; None if none.

        With ``base_set``, only optima computed for that stance (the same model rows) count.
        """
        if entries is not None:
            best, best_d = None, np.inf
            for e in entries:
                opt = e.optimized
                if opt is None or opt.inside:
                    continue
                d = float(np.sum((opt.request - request) ** 2))
                if d < best_d:
                    best, best_d = opt, d
            return best
        if base_set is not None:
            found = self._by_stance.get(id(base_set.contact_set))
            if found is None:
                return None
            requests, squares, optima = found
            if len(optima) == 1:
                return optima[0]
            return optima[int((squares - 2.0 * (requests @ request)).argmin())]
        index = self._index
        if index is None:
            return None
        requests, optima, _ = index
        diff = requests - request
        return optima[int(np.einsum("ij,ij->i", diff, diff).argmin())]
