"""The terrain estimate of a real-time run: from the application to the base stabilizer.

The application tells the runner the ground under the feet, and which feet are in swing, with
a *ground source* (``RealtimeRunner(..., ground=source)``): a callable ``source(state, t)`` of
the arm's :class:`~steadyarm.limiter.torque_transmitter.ArmState` and the run time ``t`` [s],
called by the fast loop every arm tick, that returns

* None: the ground is unchanged (the cheap answer; return it whenever nothing changed);
* a :class:`~steadyarm.params.FootGround` (or its mapping): that ground under every foot;
* a list of one per configured foot, in the order of the robot's ``feet`` (each a
  :class:`~steadyarm.params.FootGround` or its mapping): height [m] of the ground under the
  foot in world z (None: the plane through the feet), unit normal in world axes [-] (up),
  friction [-] (None: the stance's) and ``in_contact`` (False: the foot is in swing).

The fast loop checks each new ground (:class:`GroundFeed`) and hands it to the base side
(:meth:`~steadyarm.realtime.base_loop.BaseSide.share_ground`), which passes it to
``ArmController.base_tick(..., ground=...)`` once, on its next base tick; from then on it is
the stance's ground until the next one. The first ground (at the warm-up, before the clock
starts) must be valid: a bad one is a :class:`~steadyarm.errors.ConfigError`. At run time a bad
one (an exception in the source, a value that is not a ground such as a NaN height, the wrong
number of feet) never reaches the base and never stops the fast loop: it is dropped, counted by
reason (:data:`GROUND_DROP_REASONS`, in the report's ``ground``), and the last good one stays.

Across a process or the network the ground is :data:`GROUND_FIELDS` floats per foot
(:func:`ground_rows`, :func:`grounds_from_rows`) with a generation number: each new ground
gets the next one, so the receiver applies it once even though every state message carries it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from steadyarm.errors import ConfigError
from steadyarm.limiter.torque_transmitter import ArmState
from steadyarm.params import FootGround, ground_params

GroundSource = Callable[[ArmState, float], Any]
"""``source(state, t)`` -> None (unchanged), a ground for every foot, or one per foot."""
Grounds = tuple[FootGround, ...]
"""One :class:`~steadyarm.params.FootGround` per configured foot."""

GROUND_FIELDS = ("height", "normal_x", "normal_y", "normal_z", "friction", "in_contact")
"""The floats of one foot's ground on the wire: height [m] (NaN: None), unit normal (3) in world
axes [-], friction [-] (NaN: None), in contact (1.0 or 0.0)."""
GROUND_DROP_REASONS = ("source_error", "invalid", "foot_count")
"""Why a ground from the source was dropped: the source raised, the value is not a ground
(e.g. a NaN height, a normal pointing down), not one ground per configured foot."""


def per_foot(value: Any, n_feet: int, where: str = "ground") -> Grounds:
    """One ground per foot from a source's value (not None).

    Args:
        value: A :class:`~steadyarm.params.FootGround` or mapping for every foot, or a list of
            one per foot.
        n_feet: Configured feet [-].
        where: Field name for the error.

    Raises:
        ConfigError: Not ground values (``field`` ``where...``), or a list whose length is not
            ``n_feet`` (:class:`FootCountError`).
    """
    grounds = ground_params(value, where)
    if grounds is None:
        raise ConfigError(where, value, "a ground for every foot, or a list of one per foot")
    if isinstance(grounds, FootGround):
        return (grounds,) * n_feet
    if len(grounds) != n_feet:
        raise FootCountError(where, len(grounds), f"one ground per configured foot, {n_feet}")
    return grounds


class FootCountError(ConfigError):
    """A list of grounds whose length is not the number of configured feet."""


def ground_rows(grounds: Sequence[FootGround], out: np.ndarray | None = None) -> np.ndarray:
    """The grounds as ``(n_feet, 6)`` floats of :data:`GROUND_FIELDS` (into ``out`` if given)."""
    rows = np.empty((len(grounds), len(GROUND_FIELDS))) if out is None else out
    for row, g in zip(rows, grounds, strict=True):
        row[0] = math.nan if g.height is None else g.height
        row[1:4] = g.normal
        row[4] = math.nan if g.friction is None else g.friction
        row[5] = 1.0 if g.in_contact else 0.0
    return rows


def grounds_from_rows(rows: np.ndarray) -> Grounds:
    """The grounds of :func:`ground_rows`'s floats, checked.

    Raises:
        ConfigError: Not ``(n, 6)`` rows, or a row that is not a ground (e.g. a zero normal).
    """
    if rows.ndim != 2 or rows.shape[1] != len(GROUND_FIELDS) or not len(rows):
        raise ConfigError("ground", rows.shape, f"(n_feet, {len(GROUND_FIELDS)}) rows")
    out = []
    for h, nx, ny, nz, mu, contact in rows.tolist():
        out.append(
            FootGround(
                None if math.isnan(h) else h,
                (nx, ny, nz),
                None if math.isnan(mu) else mu,
                contact > 0.5,
            )
        )
    return tuple(out)


class GroundFeed:
    """The fast loop's end of a ground source: checks each new ground, counts the bad ones.

    Attributes:
        updates: New grounds taken (the warm-up's included) [-].
        dropped: Grounds dropped, by reason of :data:`GROUND_DROP_REASONS` [-].
    """

    def __init__(self, source: GroundSource, n_feet: int) -> None:
        """Feed ``source``'s grounds for a robot with ``n_feet`` configured feet.

        Raises:
            ConfigError: ``source`` is not callable.
        """
        if not callable(source):
            raise ConfigError("ground", source, "None or a callable source(state, t)")
        self.source = source
        self.n_feet = n_feet
        self.updates = 0
        self.dropped = dict.fromkeys(GROUND_DROP_REASONS, 0)

    def first(self, state: ArmState) -> Grounds | None:
        """The source's ground at the warm-up (run time 0), None when it gives none.

        Raises:
            ConfigError: The source raised or its value is not a ground per foot.
        """
        try:
            value = self.source(state, 0.0)
        except ConfigError:
            raise
        except Exception as e:
            raise ConfigError("ground", repr(e), "a ground source that runs") from e
        if value is None:
            return None
        grounds = per_foot(value, self.n_feet)
        self.updates += 1
        return grounds

    def poll(self, state: ArmState, t: float) -> Grounds | None:
        """The source's new ground at run time ``t`` [s] if it gave a good one; never raises."""
        try:
            value = self.source(state, t)
        except Exception:  # the application failed: its ground is not used
            self.dropped["source_error"] += 1
            return None
        if value is None:
            return None
        try:
            grounds = per_foot(value, self.n_feet)
        except FootCountError:
            self.dropped["foot_count"] += 1
            return None
        except Exception:  # not a ground (ConfigError), or anything else odd in the value
            self.dropped["invalid"] += 1
            return None
        self.updates += 1
        return grounds

    def counts(self) -> dict[str, int]:
        """``{"updates": n, "dropped_<reason>": n}`` (reasons with none left out)."""
        out = {"updates": self.updates}
        out.update({f"dropped_{k}": v for k, v in self.dropped.items() if v})
        return out
