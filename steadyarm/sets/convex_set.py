"""All convex sets derive from :class:`ConvexSet`."""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from steadyarm.sets.half_space import HalfSpace
from steadyarm.sets.point import as_point


@dataclass(frozen=True)
class Projection:
    """Result of projecting a point onto a convex set, with its evidence.

    Attributes:
        point: The projected point, shape (dim,).
        moved: False when the query was already inside and is returned unchanged.
        distance: Euclidean distance from the query to ``point``.
        margin: The set's margin at ``point`` (<= 0 inside; checked by the caller's tolerance).
        active: Indices of active constraints (polytope rows) at ``point``; empty for smooth sets.
        tangent: Supporting half-space at ``point`` whose plane separates the query from the set;
            ``None`` when the query was inside.
        solve_time: Wall time of the projection [s].
        solver: Name of the method that produced ``point``.
    """

    point: np.ndarray
    moved: bool
    distance: float
    margin: float
    active: tuple[int, ...] = ()
    tangent: HalfSpace | None = None
    solve_time: float = 0.0
    solver: str = ""
    extras: dict[str, float] = field(default_factory=dict)


class ConvexSet(ABC):
    """A closed convex set in R^dim with a level-set function.

    Subclasses implement :meth:`margin`, :meth:`project`, :meth:`tangent_at` and
    :meth:`ray_limit`; the rest is derived here. Each takes vectors of shape ``(dim,)`` and
    refuses another size with a :class:`~steadyarm.errors.ConfigError`
    (:func:`~steadyarm.sets.point.as_point`): a shape comparison, cheap enough for the ticks
    that call them.
    """

    dim: int

    def _point(self, x: np.ndarray, name: str = "x") -> np.ndarray:
        """``x`` as a vector of this set's space, shape ``(dim,)``.

        An array of the right shape is returned as it is (one shape comparison); anything else
        is converted (a list of numbers) or refused.

        Args:
            x: The vector.
            name: Its name in the error (the method's argument).

        Raises:
            ConfigError: ``x`` is not ``dim`` numbers (e.g. a torque vector of another arm).
        """
        return as_point(x, self.dim, name, type(self).__name__)

    @abstractmethod
    def margin(self, x: np.ndarray) -> float:
        """Signed level-set value at ``x``: <= 0 inside, > 0 outside, 0 on the boundary."""

    @abstractmethod
    def project(self, x: np.ndarray) -> Projection:
        """Exact Euclidean nearest point of the set to ``x``."""

    @abstractmethod
    def tangent_at(self, point: np.ndarray, toward: np.ndarray | None = None) -> HalfSpace:
        """Supporting half-space at a boundary ``point``.

        Args:
            point: A point on the boundary.
            toward: Optional outside point whose projection is ``point``; where the boundary has
                a corner, the tangent is then the one that separates ``toward`` from the set.
        """

    @abstractmethod
    def ray_limit(self, origin: np.ndarray, direction: np.ndarray) -> float:
        """Largest ``s >= 0`` with ``origin + s * direction`` in the set (``inf`` if unbounded).

        ``origin`` must be inside the set.
        """

    def contains(self, x: np.ndarray, tol: float = 1e-9) -> bool:
        """True when ``margin(x) <= tol``.

        Raises:
            ConfigError: ``x`` is not of shape ``(dim,)``.
        """
        return bool(self.margin(x) <= tol)

    def _moved(
        self,
        x: np.ndarray,
        y: np.ndarray,
        margin: float,
        t0: float,
        solver: str,
        active: tuple[int, ...] = (),
        extras: dict[str, float] | None = None,
    ) -> Projection:
        """The :class:`Projection` of an outside query ``x`` onto ``y``, with its evidence."""
        return Projection(
            point=y,
            moved=True,
            distance=float(np.linalg.norm(y - x)),
            margin=margin,
            active=active,
            tangent=self.tangent_at(y, toward=x),
            solve_time=time.perf_counter() - t0,
            solver=solver,
            extras=extras or {},
        )
