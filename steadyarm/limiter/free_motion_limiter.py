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

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from steadyarm.robot.robot import GRAVITY, Robot
from steadyarm.stabilizer.base_evaluator import AllowableBaseWrenchSet, shift_matrix


@dataclass(frozen=True)
class FreeMotionLimit:
    """One tick of the free-motion limiter.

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

    def __init__(self, robot: Robot) -> None:
        """Keep its own Pinocchio data so it does not disturb the caller's."""
        self.robot = robot
        self.data = robot.model.createData()
        self._v = robot.arm_v_idx

    def limit(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        request: np.ndarray,
        base: AllowableBaseWrenchSet,
        fraction: float = 1.0,
    ) -> FreeMotionLimit:
        """Scale ``request`` so the arm's reaction keeps the base in its allowable set.

        Args:
            q: Configuration (nq,).
            dq: Velocity (nv,).
            request: Requested arm torques (n_arm,) [N m].
            base: The stance's allowable base wrench set (its contact rows are used).
            fraction: Share of the set's slack the reaction may use, in (0, 1].
        """
        model, data, v = self.robot.model, self.data, self._v
        M = pin.crba(model, data, q)
        M_aa = np.triu(M)[np.ix_(v, v)]
        M_aa = M_aa + np.triu(M_aa, 1).T
        b_a = pin.nonLinearEffects(model, data, q, dq)[v]
        dAg = pin.computeCentroidalMapTimeVariation(model, data, q, dq)  # also fills data.Ag
        Ag = data.Ag
        com = pin.centerOfMass(model, data, q, False)
        W = np.linalg.solve(M_aa.T, Ag[:, v].T).T  # A_G,a M_aa^-1, (6, n_arm)
        mg = base.mass * GRAVITY
        # contact wrench about the CoM at tau = b_a, then about the stance reference
        w0 = dAg @ dq - np.concatenate([mg, np.zeros(3)])
        S = shift_matrix(com - base.reference)
        contact = base.gravity_weight > 0  # contact rows only: displacement is a static metric
        R = base.rows[contact] @ S
        slack = base.row_offsets[contact] - R @ w0
        if np.min(slack) < 0.0:
            return FreeMotionLimit(np.array(b_a), True, 0.0, False)
        ad = R @ (W @ (request - b_a))
        pos = ad > 1e-12
        s = float(min(1.0, np.min(fraction * slack[pos] / ad[pos]))) if np.any(pos) else 1.0
        if s >= 1.0:
            return FreeMotionLimit(np.asarray(request), False, 1.0, True)
        return FreeMotionLimit(b_a + s * (request - b_a), True, s, True)
