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
        self._published = _Published((), (), {})

    def put(self, entry: StoredModel) -> None:
        """Publish a new entry (one atomic reference swap: entries and lookup together).

        Only tuples are built here: a publication runs in the arm loop's thread between two
        ticks, and NumPy work here (the lookup arrays, about 30 us) left the next tick 8-10 us
        slower on a cold cache. The arrays the NumPy lookups need are built by the first of
        them, once per publication.
        """
        entries = (entry, *self._published.entries[: self.capacity - 1])
        optima: list[OptimizedTorque] = []
        # a stance is its contact set (cached per stance, alive while stored): same rows
        by_stance: dict[int, tuple[OptimizedTorque, ...]] = {}
        for e in entries:
            opt = e.optimized
            if opt is None or opt.inside:
                continue
            optima.append(opt)
            key = id(e.base_set.contact_set)
            by_stance[key] = (*by_stance.get(key, ()), opt)
        self._published = _Published(entries, tuple(optima), by_stance)

    def stance_optima(self, contact_set: object) -> tuple[OptimizedTorque, ...]:
        """The stored optima computed for the stance ``contact_set``, newest first.

        Those :meth:`nearest_optimum` chooses from with a ``base_set`` of that contact set (not
        inside): gathered when an entry is published, so the 1 kHz lookup is one dict read.
        """
        return self._published.by_stance.get(id(contact_set), ())

    def snapshot(self) -> tuple[StoredModel, ...]:
        """All entries, newest first: an immutable snapshot."""
        return self._published.entries

    def latest(self) -> StoredModel | None:
        """The newest entry, or None."""
        entries = self._published.entries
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
        published = self._published
        if base_set is not None:
            key = id(base_set.contact_set)
            optima = published.by_stance.get(key, ())
            if len(optima) <= 1:
                return optima[0] if optima else None
            requests, squares = published.arrays(key)
            return optima[int((squares - 2.0 * (requests @ request)).argmin())]
        if not published.optima:
            return None
        requests, squares = published.arrays(None)
        return published.optima[int((squares - 2.0 * (requests @ request)).argmin())]


class _Published:
    r"""What one :meth:`TorqueStorage.put` published: entries, optima, and their lookup arrays.

    Immutable but for :attr:`_arrays`, a cache the readers fill: the stacked requests and
    their squared norms per stance (None: every stance), for one-product nearest searches
    (:math:`|r - x|^2 = |r|^2 - 2 r \cdot x + |x|^2`, with :math:`|x|^2` common). Two readers
    racing build the same arrays.
    """

    __slots__ = ("_arrays", "by_stance", "entries", "optima")

    def __init__(
        self,
        entries: tuple[StoredModel, ...],
        optima: tuple[OptimizedTorque, ...],
        by_stance: dict[int, tuple[OptimizedTorque, ...]],
    ) -> None:
        self.entries = entries
        self.optima = optima
        self.by_stance = by_stance
        self._arrays: dict[int | None, tuple[np.ndarray, np.ndarray]] = {}

    def arrays(self, stance: int | None) -> tuple[np.ndarray, np.ndarray]:
        """Requests (k, n) [N m] and their squared norms (k,) of one stance's optima (None: all)."""
        found = self._arrays.get(stance)
        if found is None:
            optima = self.optima if stance is None else self.by_stance[stance]
            requests = np.array([o.request for o in optima])
            found = (requests, np.einsum("ij,ij->i", requests, requests))
            self._arrays[stance] = found
        return found
