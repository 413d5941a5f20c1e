r"""The share of the base's limit the arm limiter allows this tick: a margin for transients.

The quasi-static limit is the limit of a base at rest. A compliant stance (legs on position
gains, claim 2's displacement bound) sways past it when the load changes fast: on spot-arm's
stock gains, a hand reaching a wall at ``limit_fraction`` 1.0 slid feet 2.1-2.4 cm where the
same push, approached slowly, held at 1.0 with slips of 0.5-1.4 cm. So ``limit_fraction`` is the
margin of a load that changes, and ``rest_limit_fraction`` the one of a settled push (by default
under claim 2's limit, :func:`steadyarm.params.default_rest_fraction`):
once the limiter has limited, on one stance and with the base at rest, for ``rest_time``, the
fraction rises to ``rest_limit_fraction`` over as long again. Anything that ends the rest (the
base moving faster than ``rest_speed``, free motion, a new stance, a stale model, a fault) puts
it back to ``limit_fraction`` at once. A new stance while the fraction was raised (a foot moved
under the raised load) ends the rest until the contact ends: on anymal-kinova's soft stance a
raised fraction crept a foot 1 mm, the stance was rebuilt, and the rise, repeated after each
rebuild, slid the feet farther than ``limit_fraction`` alone for no more force.
"""

from __future__ import annotations

import math

import numpy as np

from steadyarm.params import LimiterParams


class RestMargin:
    """The base rows' fraction of one arm limiter, tick by tick (see the module docstring)."""

    def __init__(self, params: LimiterParams) -> None:
        """From checked parameters; off (always ``limit_fraction``) without a rest fraction."""
        self.moving_fraction = params.limit_fraction
        self.rest_fraction = params.rest_limit_fraction
        self.rest_time = params.rest_time
        self.rest_linear, self.rest_angular = params.rest_speed
        self.at_rest_for = 0.0
        """How long the base has rested while the limiter limited, on this stance [s]."""
        self.fraction = self.moving_fraction
        """The fraction of the last :meth:`update` [-]."""
        self.spent = False
        """The stance changed under a raised fraction: no rise until :meth:`reset`."""
        self._stance: object = None

    def update(self, dq: np.ndarray, limiting: bool, stance: object, dt: float) -> float:
        """The fraction for this tick.

        Args:
            dq: The tick's velocity (nv,): the base's linear [m/s] and angular [rad/s]
                velocity first, in the base frame (their norms are what count).
            limiting: The tick limits in contact on a fresh model (not free motion, not stale).
            stance: The stance's identity (the arm limiter's rows object, new for a new stance):
                a new one ends the rest.
            dt: Time since the previous tick [s].

        Returns:
            ``limit_fraction``, or on the way to ``rest_limit_fraction`` [-].
        """
        if self.rest_fraction is None or self.spent:
            return self.moving_fraction
        v = math.sqrt(float(dq[0] * dq[0] + dq[1] * dq[1] + dq[2] * dq[2]))
        w = math.sqrt(float(dq[3] * dq[3] + dq[4] * dq[4] + dq[5] * dq[5]))
        resting = limiting and stance is self._stance and v <= self.rest_linear
        if resting and w <= self.rest_angular:
            self.at_rest_for += dt
        else:
            # a new stance under a raised fraction: a foot moved under that load
            self.spent = stance is not self._stance and self.fraction > self.moving_fraction
            self.at_rest_for = 0.0
            self._stance = stance
        rise = min(1.0, max(0.0, (self.at_rest_for - self.rest_time) / self.rest_time))
        self.fraction = self.moving_fraction + rise * (self.rest_fraction - self.moving_fraction)
        return self.fraction

    def reset(self) -> None:
        """End the rest (free motion, a fault, the safe torque); a spent rest may rise again."""
        self.spent = False
        self.at_rest_for = 0.0
        self._stance = None
        self.fraction = self.moving_fraction
