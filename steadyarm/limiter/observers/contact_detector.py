r"""Contact detection on the filtered external-torque residual ([0050], [0052]).

Per joint, a hysteresis latch: it sets when :math:`|\tau_{fil}|` rises above the contact level
``contact_on`` and clears when it falls below ``contact_off`` (< ``contact_on``). The arm is
reported in contact once any latch has been set for ``on_ticks`` consecutive updates, and free
again once every latch has been clear for ``off_ticks`` consecutive updates. A second, higher
level ``collision`` (Franka's two-level scheme: contact reported, collision reflex) latches
:attr:`ContactDetector.in_collision` until :meth:`ContactDetector.reset`.

The levels come as :class:`ContactThresholds` (every joint's level given) or as
:class:`ContactLevels` (some joints' levels by name, the others derived from the robot by
:mod:`steadyarm.limiter.observers.contact_levels`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from steadyarm import kernels
from steadyarm.errors import ConfigError
from steadyarm.validation import integer, joint_numbers

RELEASE_RATIO = 0.5
"""``contact_off / contact_on`` of levels given by name or derived [-] (the hysteresis band)."""
ON_TICKS = 3
"""Default debounce before contact is reported [ticks]."""
OFF_TICKS = 50
"""Default debounce before contact ends [ticks]."""


def _levels(field: str, value: float | Sequence[float] | np.ndarray, n: int | None) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if arr.ndim != 1 or arr.size == 0 or (n is not None and arr.shape != (n,)):
        expected = f"shape ({n},)" if n is not None else "a non-empty 1-D array"
        raise ConfigError(field, value, f"per-joint levels [N m], {expected}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0.0):
        raise ConfigError(field, value, "finite levels >= 0 [N m]")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class ContactThresholds:
    """Levels and debounce counts of a :class:`ContactDetector`; checked when built.

    The levels are stored as read-only float copies of the arrays given.

    Attributes:
        contact_on: Per-joint level above which a joint's latch sets, shape (n_arm,) [N m], > 0.
        contact_off: Per-joint level below which it clears, shape (n_arm,) [N m],
            0 <= contact_off < contact_on.
        collision: Per-joint collision level, shape (n_arm,) [N m], > contact_on; ``None`` for
            no collision level.
        on_ticks: Consecutive updates with a set latch before contact is reported [-], >= 1.
        off_ticks: Consecutive updates with every latch clear before contact ends [-], >= 1.
    """

    contact_on: np.ndarray
    contact_off: np.ndarray
    collision: np.ndarray | None = None
    on_ticks: int = ON_TICKS
    off_ticks: int = OFF_TICKS

    def __post_init__(self) -> None:
        """Convert the levels to read-only arrays and check them.

        Raises:
            ConfigError: A field is out of range; the message names the field.
        """
        on = _levels("contact_on", self.contact_on, None)
        n = on.size
        if np.any(on <= 0.0):
            raise ConfigError("contact_on", self.contact_on, "levels > 0 [N m]")
        off = _levels("contact_off", self.contact_off, n)
        if np.any(off >= on):
            raise ConfigError("contact_off", self.contact_off, f"levels < contact_on = {on}")
        collision = None
        if self.collision is not None:
            collision = _levels("collision", self.collision, n)
            if np.any(collision <= on):
                raise ConfigError("collision", self.collision, f"levels > contact_on = {on}")
        for name in ("on_ticks", "off_ticks"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
                raise ConfigError(name, value, "an int >= 1 [ticks]")
            object.__setattr__(self, name, int(value))
        object.__setattr__(self, "contact_on", on)
        object.__setattr__(self, "contact_off", off)
        object.__setattr__(self, "collision", collision)

    @property
    def n_arm(self) -> int:
        """Number of joints the levels are for [-]."""
        return int(self.contact_on.size)

    @classmethod
    def uniform(
        cls,
        n_arm: int,
        contact_on: float,
        contact_off: float,
        collision: float | None = None,
        on_ticks: int = ON_TICKS,
        off_ticks: int = OFF_TICKS,
    ) -> ContactThresholds:
        """The same levels on every joint.

        Args:
            n_arm: Number of arm joints [-], >= 1.
            contact_on: Contact level [N m].
            contact_off: Release level [N m].
            collision: Collision level [N m], or ``None``.
            on_ticks: Debounce to switch on [ticks].
            off_ticks: Debounce to switch off [ticks].

        Returns:
            The thresholds.

        Raises:
            ConfigError: An argument is out of range.
        """
        if isinstance(n_arm, bool) or not isinstance(n_arm, int) or n_arm < 1:
            raise ConfigError("n_arm", n_arm, "an int >= 1")
        return cls(
            contact_on=np.full(n_arm, contact_on, dtype=float),
            contact_off=np.full(n_arm, contact_off, dtype=float),
            collision=None if collision is None else np.full(n_arm, collision, dtype=float),
            on_ticks=on_ticks,
            off_ticks=off_ticks,
        )


@dataclass(frozen=True)
class ContactLevels:
    """Contact levels of some joints by name; the others' are derived from the robot.

    What the robot YAML's ``contact_levels``, a scenario's ``limiter.contact_levels`` and
    ``LimiterParams(thresholds=ContactLevels(...))`` give. Each named joint's release level is
    ``RELEASE_RATIO`` times its contact level.

    Attributes:
        contact_on: Arm joint name -> contact level [N m], each > 0 (read-only mapping; the
            names are checked against the robot's arm joints when the detector is built).
        on_ticks: Consecutive updates over a level before contact is reported [-], >= 1.
        off_ticks: Consecutive updates under every release level before contact ends [-], >= 1.
    """

    contact_on: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    on_ticks: int = ON_TICKS
    off_ticks: int = OFF_TICKS

    def __post_init__(self) -> None:
        """Check the levels and counts; store the levels as a read-only mapping.

        Raises:
            ConfigError: A name is not a string, a level not a number > 0, a count not an
                int >= 1; the message names ``contact_on.<joint>``.
        """
        object.__setattr__(self, "contact_on", joint_levels("contact_on", self.contact_on))
        for name in ("on_ticks", "off_ticks"):
            object.__setattr__(
                self, name, integer(name, getattr(self, name), minimum=1, unit="ticks")
            )

    def __reduce__(self) -> tuple[Any, ...]:
        # MappingProxyType does not pickle; the real-time runner sends params to its process
        return (type(self), (dict(self.contact_on), self.on_ticks, self.off_ticks))


def joint_levels(where: str, value: Any) -> Mapping[str, float]:
    """A read-only mapping arm joint name -> level [N m] > 0.

    Raises:
        ConfigError: Not a mapping, a key not a string, or a value not a finite number > 0
            (the message names ``where.<joint>``).
    """
    return MappingProxyType(joint_numbers(where, value, positive=True, what="arm joint"))


class ContactDetector:
    """Debounced, hysteretic contact (and collision) detection on ``tau_fil``.

    :meth:`update` never raises. A non-finite residual entry counts as above the contact level
    (fail-safe: a persistent fault ends in the contact state, whose torque limit is the stricter
    one, [0053]) and clears :attr:`last_input_ok`.

    Attributes:
        thresholds: The levels and debounce counts.
        in_contact: Debounced contact state.
        in_collision: Collision latched since the last :meth:`reset`.
        last_input_ok: ``False`` if the last residual had a non-finite entry.
    """

    def __init__(self, thresholds: ContactThresholds, backend: str = "auto") -> None:
        """Build a detector in the free (no contact) state.

        Args:
            thresholds: Levels and debounce counts.
            backend: ``"auto"``, ``"numpy"`` or ``"compiled"`` (:mod:`steadyarm.kernels`).

        Raises:
            ConfigError: ``thresholds`` is not a :class:`ContactThresholds`.
        """
        if not isinstance(thresholds, ContactThresholds):
            raise ConfigError("thresholds", thresholds, "a ContactThresholds")
        self.thresholds = thresholds
        self._latched = np.zeros(thresholds.n_arm, dtype=bool)
        self._kernel = kernels.resolve(backend)
        self.in_contact = False
        self.in_collision = False
        self.last_input_ok = True
        self._on_count = 0
        self._off_count = 0
        self._collision_count = 0

    @property
    def exceeded(self) -> np.ndarray:
        """Per-joint hysteresis latches (joints over their contact level), shape (n_arm,) bool."""
        return self._latched.copy()

    def reset(self) -> None:
        """Return to the free state and clear the collision latch."""
        self._latched[:] = False
        self.in_contact = False
        self.in_collision = False
        self.last_input_ok = True
        self._on_count = self._off_count = self._collision_count = 0

    def update(self, tau_fil: np.ndarray) -> bool:
        """Feed one residual and return the debounced contact state.

        Args:
            tau_fil: Filtered external-torque residual, shape (n_arm,) [N m].

        Returns:
            ``True`` while the arm is in contact (always ``True`` while in collision).
        """
        th = self.thresholds
        if self._kernel is not None:
            flags = self._kernel.latch_update(
                np.asarray(tau_fil, dtype=float),
                th.contact_on,
                th.contact_off,
                th.collision,
                self._latched,
            )
            self.last_input_ok = bool(flags & 4)
            return self._debounce(bool(flags & 1), bool(flags & 2))
        finite = np.isfinite(tau_fil)
        self.last_input_ok = bool(np.all(finite))
        magnitude = np.where(finite, np.abs(tau_fil), np.inf)  # NaN -> "above every level"
        still_on = magnitude >= th.contact_off
        self._latched = np.where(self._latched, still_on, magnitude > th.contact_on)
        hit = th.collision is not None and bool(
            np.any(np.where(finite, magnitude > th.collision, False))
        )
        return self._debounce(bool(np.any(self._latched)), hit)

    def _debounce(self, latched: bool, hit: bool) -> bool:
        """Advance the debounce counters by one update; returns the contact state."""
        th = self.thresholds
        if latched:
            self._on_count += 1
            self._off_count = 0
        else:
            self._off_count += 1
            self._on_count = 0
        if not self.in_contact and self._on_count >= th.on_ticks:
            self.in_contact = True
        elif self.in_contact and self._off_count >= th.off_ticks:
            self.in_contact = False
        if th.collision is not None:
            self._collision_count = self._collision_count + 1 if hit else 0
            if self._collision_count >= th.on_ticks:
                self.in_collision = True
        if self.in_collision:
            self.in_contact = True
        return self.in_contact
