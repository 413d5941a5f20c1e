r"""Free-motion limiter [0054]: bound the torques whose arm accelerations would upset the base.

In free motion the arm pushes on the base through its own reaction. With the base held by a
stiff stance (base and legs not accelerating), the arm's joint accelerations are
:math:`\ddot q_a = M_{aa}^{-1}(\tau - b_a)` (:math:`b_a` the arm rows of Coriolis and gravity
terms at the measured velocity), and the whole-robot centroidal momentum changes at
:math:`\dot h_G = A_{G,a} \ddot q_a + \dot A_G \dot q`. The feet must supply
:math:`\dot h_G - [m g; 0]` (about the centre of gravity): the allowable base wrench set then
bounds :math:`\tau` by a polytope. The request is scaled about :math:`b_a` (the torques that
keep the arm from accelerating) until the contact wrench stays in the set, scaled by
``fraction`` about the wrench at :math:`b_a`: the same task-preserving limit as in contact, on
the arm's inertial reaction instead of a contact force.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from steadyarm import kernels
from steadyarm.robot.robot import GRAVITY, POSITION, Robot
from steadyarm.sets.ray import ratio_test
from steadyarm.spatial import shift_matrix
from steadyarm.stabilizer.base_evaluator import AllowableBaseWrenchSet


class FreeMotionLimit(NamedTuple):
    """One tick of the free-motion limiter (a NamedTuple: it is built every free tick).

    Attributes:
        tau: Torques to send (n_arm,) [N m].
        adjusted: True when the request was scaled down.
        scale: Share of the request's acceleration kept [-].
        feasible: False when even zero arm acceleration leaves the set (then tau = b_a).
    """

    tau: np.ndarray
    adjusted: bool
    scale: float
    feasible: bool


class FreeMotionLimiter:
    """Limits free-motion torques by the base's allowable wrench set [0054]."""

    def __init__(self, robot: Robot, backend: str = "auto") -> None:
        """Keep its own Pinocchio data so it does not disturb the caller's.

        Args:
            robot: The robot.
            backend: ``"auto"``, ``"numpy"`` or ``"compiled"`` (:mod:`steadyarm.kernels`).
        """
        self.robot = robot
        self.data = robot.model.createData()
        self._v = robot.arm_v
        # the compiled limit reads the arm rows as one block of up to six joints
        kernel = kernels.resolve(backend)
        self._kernel = kernel if isinstance(self._v, slice) and robot.n_arm <= 6 else None
        self._lo = self._v.start if isinstance(self._v, slice) else 0
        self._contact_of: tuple[AllowableBaseWrenchSet, np.ndarray, np.ndarray] | None = None

    def _contact_rows(self, base: AllowableBaseWrenchSet) -> tuple[np.ndarray, np.ndarray]:
        """The contact rows and their stance offsets, kept while the stance's arrays are."""
        cached = self._contact_of
        if cached is None or not cached[0].same_stance_rows(base):
            contact = base.gravity_weight > 0  # contact rows only: displacement is static
            rows = np.ascontiguousarray(base.rows[contact])
            cached = (base, rows, np.ascontiguousarray(base.row_offsets[contact]))
            self._contact_of = cached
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
            dynamics: The whole model's ``(M, C dq + g)`` at ``(q, dq)`` when the caller has
                them already (the momentum observer computes both every tick); M may hold only
                its upper triangle.
        """
        model, data, v = self.robot.model, self.data, self._v
        if dynamics is None:
            dynamics = pin.crba(model, data, q), pin.nonLinearEffects(model, data, q, dq)
        M, n = dynamics
        dAg = pin.computeCentroidalMapTimeVariation(model, data, q, dq)  # also fills data.Ag
        Ag = data.Ag
        com = pin.centerOfMass(model, data, POSITION, False)  # on the kinematics just computed
        rows, offsets = self._contact_rows(base)
        mg = base.mass * GRAVITY
        if self._kernel is not None:
            tau = np.empty(self.robot.n_arm)
            out = self._kernel.free_motion_limit(
                M, n, Ag, dAg, dq, self._lo, com, base.reference, mg, rows, offsets,
                request, fraction, tau,
            )  # fmt: skip
            if out is not None:
                scale, feasible = out
                return FreeMotionLimit(tau, scale < 1.0 or not feasible, scale, feasible)
        M_aa = np.triu(M)[np.ix_(self.robot.arm_v_idx, self.robot.arm_v_idx)]
        M_aa = M_aa + np.triu(M_aa, 1).T
        b_a = n[v]
        W = np.linalg.solve(M_aa.T, Ag[:, v].T).T  # A_G,a M_aa^-1, (6, n_arm)
        # contact wrench about the CoM at tau = b_a, then about the stance reference
        w0 = dAg @ dq - np.concatenate([mg, np.zeros(3)])
        R = rows @ shift_matrix(com - base.reference)
        slack = offsets - R @ w0
        if np.min(slack) < 0.0:
            return FreeMotionLimit(np.array(b_a), True, 0.0, False)
        s, _ = ratio_test(R @ (W @ (request - b_a)), fraction * slack, 1.0)
        if s >= 1.0:
            return FreeMotionLimit(np.asarray(request), False, 1.0, True)
        return FreeMotionLimit(b_a + s * (request - b_a), True, s, True)
