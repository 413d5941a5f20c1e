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

    def put(self, entry: StoredModel) -> None:
        """Publish a new entry (one atomic reference swap each for entries and index)."""
        entries = (entry, *self._entries[: self.capacity - 1])
        kept = [e for e in entries if e.optimized is not None and not e.optimized.inside]
        optima = tuple(e.optimized for e in kept if e.optimized is not None)
        # a stance is its contact set (cached per stance, alive while stored): same rows
        stances = np.array([id(e.base_set.contact_set) for e in kept], dtype=np.uint64)
        index = (np.array([o.request for o in optima]), optima, stances) if optima else None
        self._entries = entries
        self._index = index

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
        index = self._index
        if index is None:
            return None
        requests, optima, stances = index
        diff = requests - request
        dist = np.einsum("ij,ij->i", diff, diff)
        if base_set is not None:
            same = stances == id(base_set.contact_set)
            if not same.any():
                return None
            dist[~same] = np.inf
        return optima[int(dist.argmin())]
