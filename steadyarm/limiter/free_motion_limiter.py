r"""Free-motion limiter [0054]: bound the torques whose arm accelerations would upset the base.

In free motion the arm pushes on the base through its own reaction. With the legs holding the
stance, the arm's joint accelerations are :math:`\ddot q_a = M_{aa}^{-1}(\tau - b_a)`
(:math:`b_a` the arm rows of Coriolis and gravity terms at the measured velocity), and the
whole-robot centroidal momentum changes at

.. math:: \dot h_G = A_{G,a} \ddot q_a + A_{G,o} \ddot q_o + \dot A_G \dot q,

where :math:`\ddot q_o` is the measured acceleration of the base and legs (filtered finite
differences of the measured velocity, :meth:`FreeMotionLimiter.observe`). The feet supply
:math:`\dot h_G - [m g; 0]` (about the centre of gravity). A rigid-base model leaves the middle
term out; a stance of springs does not. On spot-arm swinging its hand at 1.75 Hz the rigid model
never saw more than 74 % of the feet's slack used while, in physics, the base rocked 6.9 deg and
a foot lifted 2.3 cm. The measured term makes the set the arm may use the one the base has left
*now*.

The request is scaled about :math:`b_a` (the torques that keep the arm from accelerating) until
the contact wrench stays in the allowable set, using ``fraction`` of each row's slack: the same
task-preserving limit as in contact, on the arm's inertial reaction instead of a contact force.
When the base's own motion already leaves the set, no scale is safe: the scale in [0, 1] whose
wrench leaves it least is taken (to :data:`LEAST_VIOLATION_STEPS`), so that a request that
brakes the arm, or swings it back, is not cut to nothing.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from steadyarm import kernels
from steadyarm.robot.robot import GRAVITY, POSITION, Robot
from steadyarm.sets.ray import ratio_test
from steadyarm.spatial import shift_matrix
from steadyarm.stabilizer.base_evaluator import AllowableBaseWrenchSet

BASE_MOTION_CUTOFF_HZ = 50.0
"""Default cutoff of the low-pass filter on the measured base and leg accelerations [Hz].

Far above a stance's rocking modes (a few Hz) and far below the 1 kHz tick, where finite
differences of measured velocities are noise."""
LEAST_VIOLATION_STEPS = 20
"""Grid of scales in [0, 1] searched when no scale keeps the base in its set [-]."""


class FreeMotionLimit(NamedTuple):
    """One tick of the free-motion limiter (a NamedTuple: it is built every free tick).

    Attributes:
        tau: Torques to send (n_arm,) [N m].
        adjusted: True when the request was scaled down.
        scale: Share of the request's acceleration kept, in [0, 1] [-].
        feasible: False when no scale keeps the base in its set (the base's own motion already
            leaves it); ``scale`` is then the least-violating one.
    """

    tau: np.ndarray
    adjusted: bool
    scale: float
    feasible: bool


class FreeMotionLimiter:
    """Limits free-motion torques by the base's allowable wrench set [0054]."""

    def __init__(
        self,
        robot: Robot,
        backend: str = "auto",
        base_motion_cutoff: float = BASE_MOTION_CUTOFF_HZ,
    ) -> None:
        """Keep its own Pinocchio data so it does not disturb the caller's.

        Args:
            robot: The robot.
            backend: ``"auto"``, ``"numpy"`` or ``"compiled"`` (:mod:`steadyarm.kernels`).
            base_motion_cutoff: Cutoff of the filter on the measured base and leg accelerations
                [Hz], > 0; ``math.inf`` for raw finite differences.
        """
        self.robot = robot
        self.data = robot.model.createData()
        self._v = robot.arm_v
        # the compiled limit reads the arm rows as one block of up to six joints
        kernel = kernels.resolve(backend)
        self._kernel = kernel if isinstance(self._v, slice) and robot.n_arm <= 6 else None
        self._lo = self._v.start if isinstance(self._v, slice) else 0
        self._contact_of: tuple[AllowableBaseWrenchSet, np.ndarray, np.ndarray] | None = None
        other = np.ones(robot.model.nv, dtype=bool)
        other[robot.arm_v_idx] = False
        self._other = np.flatnonzero(other)
        self._cutoff = float(base_motion_cutoff)
        self._dq_prev = np.zeros(robot.model.nv)
        self._seen = False
        # filtered, every row of dq; the arm's rows stay 0 (its accelerations are the request's)
        self._acceleration = np.zeros(robot.model.nv)
        self._step: tuple[float, float, np.ndarray] = (math.nan, 0.0, np.zeros(robot.model.nv))
        self._bias = np.zeros(6)
        self._grid = np.linspace(0.0, 1.0, LEAST_VIOLATION_STEPS + 1)

    @property
    def base_acceleration(self) -> np.ndarray:
        """Filtered acceleration of the base and leg velocities (the non-arm rows of dq), a view."""
        return self._acceleration[self._other]

    @base_acceleration.setter
    def base_acceleration(self, value: np.ndarray) -> None:
        self._acceleration[self._other] = value

    def reset(self) -> None:
        """Forget the velocity history (a new episode, or a gap in the ticks)."""
        self._seen = False
        self._acceleration[:] = 0.0

    def observe(self, dq: np.ndarray, dt: float) -> None:
        """Update the base and leg acceleration estimate from this tick's velocity (every tick).

        Args:
            dq: Measured velocity (nv,).
            dt: Time since the previous tick [s], > 0.
        """
        if not self._seen:
            self._dq_prev[:] = dq
            self._seen = True
            return
        if dt != self._step[0]:  # a first-order filter: keep (1 - a) of the old, a of the new
            a = (
                1.0
                if math.isinf(self._cutoff)
                else 1.0 - math.exp(-2 * math.pi * self._cutoff * dt)
            )
            gain = np.zeros(self.robot.model.nv)
            gain[self._other] = a / dt
            self._step = (dt, 1.0 - a, gain)
        _, keep, gain = self._step
        if self._kernel is not None:
            self._kernel.rate_filter(self._acceleration, dq, self._dq_prev, keep, gain)
            return
        acc = self._acceleration
        acc *= keep
        change = dq - self._dq_prev
        change *= gain
        acc += change
        self._dq_prev[:] = dq

    def _contact_rows(self, base: AllowableBaseWrenchSet) -> tuple[np.ndarray, np.ndarray]:
        """The contact rows and their stance offsets, kept while the stance's arrays are."""
        cached = self._contact_of
        if cached is not None and cached[0] is base:  # every tick between two base ticks
            return cached[1], cached[2]
        if cached is None or not cached[0].same_stance_rows(base):
            contact = base.gravity_weight > 0  # contact rows only: displacement is static
            rows = np.ascontiguousarray(base.rows[contact])
            cached = (base, rows, np.ascontiguousarray(base.row_offsets[contact]))
        self._contact_of = (base, cached[1], cached[2])
        return cached[1], cached[2]

    def limit(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        request: np.ndarray,
        base: AllowableBaseWrenchSet,
        fraction: float = 1.0,
        dynamics: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> FreeMotionLimit:
        """Scale ``request`` so the arm's reaction keeps the base in its allowable set.

        Args:
            q: Configuration (nq,).
            dq: Velocity (nv,).
            request: Requested arm torques (n_arm,) [N m].
            base: The stance's allowable base wrench set (its contact rows are used).
            fraction: Share of the set's slack the reaction may use, in (0, 1].
            dynamics: ``(M_aa, b_a)`` at ``(q, dq)`` when the caller has them already (the
                momentum observer computes both every tick): the arm block of M (its upper
                triangle at least) [kg m^2] and the arm rows of ``C dq + g`` [N m].
        """
        model, data, v = self.robot.model, self.data, self._v
        if dynamics is None:
            M, n = pin.crba(model, data, q), pin.nonLinearEffects(model, data, q, dq)
            dynamics = M[v, v] if isinstance(v, slice) else M[np.ix_(v, v)], n[v]
        M_aa, b_a = dynamics
        dAg = pin.computeCentroidalMapTimeVariation(model, data, q, dq)  # also fills data.Ag
        Ag = data.Ag
        com = pin.centerOfMass(model, data, POSITION, False)  # on the kinematics just computed
        rows, offsets = self._contact_rows(base)
        # what the contact wrench has besides dAg dq and the arm: -[mg; 0] and the base's motion
        bias = self._bias
        bias[:3] = base.mass * GRAVITY
        bias[3:] = 0.0
        bias -= Ag @ self._acceleration  # zero on the arm's rows
        if self._kernel is not None:
            tau = np.empty(self.robot.n_arm)
            out = self._kernel.free_motion_limit(
                M_aa, b_a, Ag, dAg, dq, self._lo, com, base.reference, bias, rows, offsets,
                request, fraction, tau,
            )  # fmt: skip
            if out is not None:
                scale, feasible = out
                return FreeMotionLimit(tau, scale < 1.0 or not feasible, scale, feasible)
        M_aa = np.triu(M_aa) + np.triu(M_aa, 1).T
        W = np.linalg.solve(M_aa.T, Ag[:, v].T).T  # A_G,a M_aa^-1, (6, n_arm)
        # contact wrench about the CoM at tau = b_a, then about the stance reference
        w0 = dAg @ dq - bias
        R = rows @ shift_matrix(com - base.reference)
        slack = offsets - R @ w0
        d = R @ (W @ (request - b_a))
        if np.min(slack) < 0.0:
            worst = np.min(slack[None, :] - self._grid[:, None] * d[None, :], axis=1)
            s = float(self._grid[int(np.argmax(worst))])  # the first of equal ones: smallest
            return FreeMotionLimit(b_a + s * (request - b_a), True, s, False)
        s, _ = ratio_test(d, fraction * slack, 1.0)
        if s >= 1.0:
            return FreeMotionLimit(np.asarray(request), False, 1.0, True)
        return FreeMotionLimit(b_a + s * (request - b_a), True, s, True)
