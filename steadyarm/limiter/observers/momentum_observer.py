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
from steadyarm.limiter.observers.torque_observer import (
    TorqueObserver,
    per_joint_values,
    register_observer,
)
from steadyarm.robot import Robot
from steadyarm.robot.arm_branch import arm_branch
from steadyarm.robot.tick_dynamics import TickDynamics


@register_observer("momentum")
class MomentumObserver(TorqueObserver):
    r"""Momentum-based residual :math:`r \approx \tau_{ext}` for the arm joints.

    Discretisation. The De Luca recursion over one step of length ``dt``, with the trapezoid
    rule for :math:`\beta = g - C^T\dot q`, is

    .. math::

        \hat\tau_{ext} = \frac{p_k - p_{k-1}}{dt} - \tau_k + \tfrac12(\beta_{k-1} + \beta_k),
        \qquad r_k = r_{k-1} + (1 - e^{-K_O dt})\,(\hat\tau_{ext} - r_{k-1}).

    From :math:`\dot M = C + C^T`, :math:`\beta = n - \dot M\dot q` with
    :math:`n = C\dot q + g` (Pinocchio's ``nonLinearEffects``). Integrating :math:`\dot M \dot q`
    over the step with M's change taken exactly and :math:`\dot q` by the trapezoid rule,
    :math:`(M_k - M_{k-1})\tfrac12(\dot q_{k-1} + \dot q_k)`, the step becomes

    .. math::

        \hat\tau_{ext} = \bar M\,\frac{\dot q_k - \dot q_{k-1}}{dt}
            + \tfrac12(n_{k-1} + n_k) - \tau_k, \qquad \bar M = \tfrac12(M_{k-1} + M_k),

    the same to second order in ``dt``, for a mass matrix and one RNEA pass per tick instead of
    a mass matrix, a Coriolis matrix and g(q) (a third of the time). The torque is held over the
    step, and the exact (zero-order-hold) gain :math:`1 - e^{-K_O dt}` replaces :math:`K_O dt`,
    so a step of external torque is followed with time constant :math:`1/K_O` whatever the rate.
    Detection delay for a step of size ``A`` and threshold ``theta``:
    :math:`t = -\ln(1 - \theta/A)/K_O`.

    Joint friction, motor inertia and joint-limit forces are not modelled: they appear in the
    residual (a joint at its stop looks like a contact).
    """

    def __init__(
        self, robot: Robot, gain: float | np.ndarray = 50.0, *, backend: str = "auto"
    ) -> None:
        """Build the observer.

        Args:
            robot: The robot (floating-base Pinocchio model).
            gain: Observer bandwidth :math:`K_O` [rad/s], a scalar or one value per arm joint.
            backend: ``"auto"``, ``"numpy"`` or ``"compiled"`` (:mod:`steadyarm.kernels`).

        Raises:
            ConfigError: ``gain`` is not positive and finite or has the wrong shape.
        """
        super().__init__(robot, backend=backend)
        self.gain = per_joint_values("gain", gain, self.n_arm)
        # the arm rows on the arm's branch alone (legs dropped): the same rows in half the time
        branch = None
        if isinstance(self._arm_v, slice):
            branch = arm_branch(robot.model, robot.arm_joints)
        self._model = robot.model if branch is None else branch.model
        self._data = self._model.createData()  # own workspace: robot.data is shared
        self._branch = branch
        if branch is not None:
            self._arm_v = branch.arm_v
        nv = self._model.nv
        # the previous sample: arm rows of M, of n = C dq + g, and dq (the branch's)
        self._M = np.zeros((self.n_arm, nv))
        self._n = np.zeros(self.n_arm)
        self._dq = np.zeros(nv)
        # Pinocchio 4 fills both triangles of data.M in crba; older versions only the upper one.
        q0 = pin.neutral(self._model)
        M0 = pin.crba(self._model, self._data, q0)
        self._symmetric_crba = bool(np.allclose(M0, M0.T))
        # the compiled step reads the arm rows as one block (and M's upper triangle only)
        kernel = kernels.resolve(backend)
        self._kernel = kernel if isinstance(self._arm_v, slice) else None
        self._lo = self._arm_v.start if isinstance(self._arm_v, slice) else 0
        # crba and nonLinearEffects in one compiled call (arm rows and columns only), where the
        # kernels take the model's joints; with the NumPy backend, Pinocchio's
        self._tick = TickDynamics.build(self._model, robot.arm_joints, backend=backend)

    def _dynamics(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``M`` (upper triangle at least), ``n = C dq + g`` and dq, on the branch's coordinates.

        Also keeps the arm block of M and the arm rows of n as :attr:`last_dynamics`.
        """
        model, data, arm = self._model, self._data, self._arm_v
        if self._branch is not None:  # indexing: a fifth of np.take(..., out=) here
            q, dq = q[self._branch.q_index], dq[self._branch.v_index]
        tick = self._tick
        if tick is not None:  # new arrays, as Pinocchio's: last_dynamics stays this sample's
            M, n = np.zeros((tick.nv, tick.nv)), np.zeros(tick.nv)
            tick.arm_dynamics(q, dq, M, n)
        else:
            M, n = pin.crba(model, data, q), pin.nonLinearEffects(model, data, q, dq)
        block = M[arm, arm] if isinstance(arm, slice) else M[np.ix_(arm, arm)]
        self.last_dynamics = block, n[arm]
        return M, n, dq

    def _arm_rows(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arm rows of ``M`` (n_arm, nv_b) [kg m^2, ...] and of ``n`` (n_arm,) [N m], and dq."""
        M, n, dq = self._dynamics(q, dq)
        if not self._symmetric_crba:
            M = np.triu(M) + np.triu(M, 1).T
        return M[self._arm_v], n[self._arm_v], dq

    def _reset(self, q: np.ndarray, dq: np.ndarray) -> None:
        if self._kernel is not None:
            M, n, dq = self._dynamics(q, dq)
            self._kernel.momentum_reset(M, n, dq, self._lo, self._M, self._n, self._dq)
            return
        self._M, self._n, dq = self._arm_rows(q, dq)
        self._dq = dq.copy()

    def _update(
        self, q: np.ndarray, dq: np.ndarray, tau_commanded: np.ndarray, dt: float
    ) -> np.ndarray:
        if self._kernel is not None:
            r = self._residual  # advanced in place: the base class hands out copies only
            M, n, dq = self._dynamics(q, dq)
            self._kernel.momentum_step(
                M, n, dq, self._lo, tau_commanded, dt, self.gain, self._M, self._n, self._dq, r
            )
            return r
        M, n, dq = self._arm_rows(q, dq)
        tau_ext = 0.5 * (M + self._M) @ (dq - self._dq) / dt + 0.5 * (n + self._n) - tau_commanded
        alpha = 1.0 - np.exp(-self.gain * dt)
        self._M, self._n, self._dq = M, n, dq.copy()
        return self._residual + alpha * (tau_ext - self._residual)
