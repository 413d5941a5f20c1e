r"""Generalized momentum observer on the floating-base model, reported on the arm joints.

De Luca et al. (2006): with the generalized momentum :math:`p = M(q)\dot q` and
:math:`\dot M = C + C^T`, the equations of motion give

.. math::

    \dot p = \tau + C^T(q, \dot q)\,\dot q - g(q) + \tau_{ext},

and the residual :math:`r = K_O\,(p - \int_0^t (\tau + C^T\dot q - g + r)\,ds - p(0))` obeys
:math:`\dot r = K_O(\tau_{ext} - r)`: a first-order filter of the external torque with bandwidth
:math:`K_O` [rad/s] per joint, without joint accelerations.

Why the arm rows alone are exact on a legged base: each row of :math:`\dot p = \dots` holds on its
own. In the rows of the arm joints the generalized forces are only the arm motor torques, gravity,
the velocity terms and whatever touches the arm: the feet are not descendants of the arm joints, so
the foot contact forces (and the leg torques) have no component there, and the base has no actuator.
Base motion still enters, through the base columns of :math:`M` in :math:`p` and through
:math:`C^T\dot q`, so the caller must pass the true base velocity (a state estimate). The observer
therefore needs only the arm torques, not the leg torques or the contact wrenches. Passing a zero
base velocity on a moving base is the "base is still" approximation and shows up as a residual of
the size of the base-arm coupling.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from steadyarm import kernels
from steadyarm.limiter.torque_observer import TorqueObserver, per_joint_values, register_observer
from steadyarm.robot import Robot


@register_observer("momentum")
class MomentumObserver(TorqueObserver):
    r"""Momentum-based residual :math:`r \approx \tau_{ext}` for the arm joints.

    Discretisation: one step of length ``dt`` is

    .. math::

        \hat\tau_{ext} = \frac{p_k - p_{k-1}}{dt} - \tau_k + \tfrac12(\beta_{k-1} + \beta_k),
        \quad \beta = g - C^T\dot q,
        \qquad r_k = r_{k-1} + (1 - e^{-K_O dt})\,(\hat\tau_{ext} - r_{k-1}),

    the De Luca recursion with the trapezoid rule for :math:`\beta`, the torque held over the
    step, and the exact (zero-order-hold) gain :math:`1 - e^{-K_O dt}` in place of :math:`K_O dt`,
    so a step of external torque is followed with time constant :math:`1/K_O` whatever the rate.
    Detection delay for a step of size ``A`` and threshold ``theta``:
    :math:`t = -\ln(1 - \theta/A)/K_O`.

    Joint friction, motor inertia and joint-limit forces are not modelled: they appear in the
    residual (a joint at its stop looks like a contact).
    """

    def __init__(self, robot: Robot, gain: float | np.ndarray = 50.0) -> None:
        """Build the observer.

        Args:
            robot: The robot (floating-base Pinocchio model).
            gain: Observer bandwidth :math:`K_O` [rad/s], a scalar or one value per arm joint.

        Raises:
            ConfigError: ``gain`` is not positive and finite or has the wrong shape.
        """
        super().__init__(robot)
        self.gain = per_joint_values("gain", gain, self.n_arm)
        self._model = robot.model
        self._data = robot.model.createData()  # own workspace: robot.data is shared
        self._p = np.zeros(self.n_arm)
        self._beta = np.zeros(self.n_arm)
        # Pinocchio 4 fills both triangles of data.M in crba; older versions only the upper one.
        q0 = pin.neutral(self._model)
        M0 = pin.crba(self._model, self._data, q0)
        self._symmetric_crba = bool(np.allclose(M0, M0.T))
        # the compiled step reads the arm rows as one block (and M's upper triangle only)
        self._kernel = kernels.compiled if isinstance(self._arm_v, slice) else None
        self._lo = self._arm_v.start if isinstance(self._arm_v, slice) else 0

    def _momentum_and_beta(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Arm rows of ``p = M dq`` [N m s] and of ``beta = g - C^T dq`` [N m]."""
        arm = self._arm_v
        M, C, g = self._dynamics(q, dq)  # (nv, nv), (nv, nv), (nv,)
        if not self._symmetric_crba:
            M = np.triu(M) + np.triu(M, 1).T
        p = M[arm] @ dq
        beta = g[arm] - C[:, arm].T @ dq
        return p, beta

    def _dynamics(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, ...]:
        """Whole-model ``M`` (upper triangle at least), ``C`` and ``g`` at ``(q, dq)``."""
        model, data = self._model, self._data
        g = pin.computeGeneralizedGravity(model, data, q)
        self.last_gravity = g
        return pin.crba(model, data, q), pin.computeCoriolisMatrix(model, data, q, dq), g

    def _reset(self, q: np.ndarray, dq: np.ndarray) -> None:
        if self._kernel is not None:
            self._p, self._beta = np.zeros(self.n_arm), np.zeros(self.n_arm)
            self._kernel.momentum_reset(*self._dynamics(q, dq), dq, self._lo, self._p, self._beta)
            return
        self._p, self._beta = self._momentum_and_beta(q, dq)

    def _update(
        self, q: np.ndarray, dq: np.ndarray, tau_commanded: np.ndarray, dt: float
    ) -> np.ndarray:
        if self._kernel is not None:
            r = self._residual.copy()
            M, C, g = self._dynamics(q, dq)
            self._kernel.momentum_step(
                M, C, g, dq, self._lo, tau_commanded, dt, self.gain, self._p, self._beta, r
            )
            return r
        p, beta = self._momentum_and_beta(q, dq)
        tau_ext = (p - self._p) / dt - tau_commanded + 0.5 * (self._beta + beta)
        alpha = 1.0 - np.exp(-self.gain * dt)
        self._p, self._beta = p, beta
        return self._residual + alpha * (tau_ext - self._residual)
