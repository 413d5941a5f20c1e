r"""Expected-torque observer ([0048]-[0050]): model torques minus commanded torques, low-passed.

The expected arm torques :math:`\tau_{exp}` are what the arm needs for its motion without contact:
gravity, Coriolis and acceleration terms from the rigid-body model (RNEA on the whole
floating-base model, arm rows), optionally corrected by torques remembered at nearby poses
([0048], :class:`TorqueHistory`). With the finite-differenced acceleration
:math:`\ddot q_k \approx (\dot q_k - \dot q_{k-1})/dt`, evaluated at the middle of the step,

.. math::

    e_k = \tau_{exp}(q_{k-1/2}, \dot q_{k-1/2}, \ddot q_k) - \tau_{com,k},
    \qquad \tau_{fil} = \mathrm{LPF}_{f_c}\big(\mathrm{LPF}_{f_a}(e)\big),

two first-order low-pass filters: :math:`f_a` [Hz] for the noisy finite-differenced acceleration
and :math:`f_c` [Hz] for the residual. The acceleration filter is applied to the whole raw
residual rather than to the acceleration alone: filtering only :math:`\ddot q` lags the
:math:`M\ddot q` term behind the gravity, Coriolis and commanded torques, and that mismatch showed
up as a residual of 2.2 N m in a fast free swing of the Spot arm (0.3 N m with this form at
:math:`f_a` = 50 Hz, :math:`f_c` = 10 Hz). For the linear part (noise through :math:`M`) both forms
filter the acceleration the same way.

As for the momentum observer, the arm rows need no leg torques or foot forces, but they do need
the base velocity (and so, through the finite difference, the base acceleration): the base
columns of the mass matrix couple base acceleration into the arm rows.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from steadyarm.errors import ConfigError
from steadyarm.limiter.observers.torque_observer import (
    TorqueObserver,
    per_joint_values,
    register_observer,
)
from steadyarm.robot import Robot


class TorqueHistory:
    """Nearest-neighbour table of torque corrections keyed on the arm pose ([0048]).

    Each entry holds an arm configuration [rad] and the mean correction measured there without
    contact [N m]. A new sample within ``resolution`` of an entry is averaged into it; otherwise
    it starts a new entry, replacing the oldest once ``capacity`` entries exist. Lookups are brute
    force (``capacity`` x n_arm distances), a few microseconds for the default size.

    Attributes:
        n_arm: Key and value size [-].
        capacity: Maximum number of entries [-].
        resolution: Distance under which samples share an entry [rad] (Euclidean over arm joints).
        radius: Largest distance at which an entry is used by :meth:`lookup` [rad].
    """

    def __init__(
        self, n_arm: int, capacity: int = 1024, resolution: float = 0.05, radius: float = 0.1
    ) -> None:
        """Build an empty table.

        Args:
            n_arm: Number of arm joints [-].
            capacity: Maximum number of entries [-], >= 1.
            resolution: Merge distance [rad], > 0.
            radius: Lookup distance [rad], >= ``resolution``.

        Raises:
            ConfigError: An argument is out of range (the message names it).
        """
        if not isinstance(n_arm, int) or n_arm < 1:
            raise ConfigError("n_arm", n_arm, "an int >= 1")
        if not isinstance(capacity, int) or capacity < 1:
            raise ConfigError("capacity", capacity, "an int >= 1")
        if not (np.isfinite(resolution) and resolution > 0.0):
            raise ConfigError("resolution", resolution, "a finite value > 0 [rad]")
        if not (np.isfinite(radius) and radius >= resolution):
            raise ConfigError("radius", radius, f"a finite value >= resolution={resolution} [rad]")
        self.n_arm = n_arm
        self.capacity = capacity
        self.resolution = float(resolution)
        self.radius = float(radius)
        self._keys = np.full((capacity, n_arm), np.inf)  # unused rows are infinitely far
        self._values = np.zeros((capacity, n_arm))
        self._counts = np.zeros(capacity, dtype=int)
        self._size = 0
        self._next = 0  # ring-buffer slot for the next new entry

    def __len__(self) -> int:
        return self._size

    def _nearest(self, q_arm: np.ndarray) -> tuple[int, float]:
        if self._size == 0:
            return -1, float("inf")
        d2 = np.sum((self._keys - q_arm) ** 2, axis=1)  # (capacity,)
        i = int(np.argmin(d2))
        return i, float(np.sqrt(d2[i]))

    def add(self, q_arm: np.ndarray, value: np.ndarray) -> None:
        """Record ``value`` [N m] measured at arm pose ``q_arm`` [rad]; non-finite input is ignored.

        Args:
            q_arm: Arm joint positions, shape (n_arm,) [rad].
            value: Torque correction at that pose, shape (n_arm,) [N m].
        """
        if not (np.all(np.isfinite(q_arm)) and np.all(np.isfinite(value))):
            return
        i, dist = self._nearest(q_arm)
        if i >= 0 and dist <= self.resolution:
            self._counts[i] += 1
            self._values[i] += (value - self._values[i]) / self._counts[i]
            return
        i = self._next
        self._keys[i] = q_arm
        self._values[i] = value
        self._counts[i] = 1
        self._next = (i + 1) % self.capacity
        self._size = min(self._size + 1, self.capacity)

    def lookup(self, q_arm: np.ndarray) -> tuple[np.ndarray, float]:
        """The correction stored nearest to ``q_arm``, or zeros if none is within :attr:`radius`.

        Args:
            q_arm: Arm joint positions, shape (n_arm,) [rad].

        Returns:
            The correction, shape (n_arm,) [N m] (a copy), and the distance to its entry [rad]
            (``inf`` when nothing is close enough).
        """
        i, dist = self._nearest(q_arm)
        if i < 0 or not dist <= self.radius:
            return np.zeros(self.n_arm), float("inf")
        return self._values[i].copy(), dist

    def clear(self) -> None:
        """Forget every entry."""
        self._keys[:] = np.inf
        self._values[:] = 0.0
        self._counts[:] = 0
        self._size = 0
        self._next = 0


def _lowpass_gain(cutoff: np.ndarray, dt: float) -> np.ndarray:
    """Exact discrete gain of a first-order low-pass with ``cutoff`` [Hz] over ``dt`` [s]."""
    return 1.0 - np.exp(-2.0 * np.pi * cutoff * dt)


@register_observer("expected")
class ExpectedTorqueObserver(TorqueObserver):
    """Residual between model-expected and commanded arm torques, low-pass filtered ([0050]).

    The sign is the same as :class:`~steadyarm.limiter.observers.MomentumObserver`'s:
    ``tau_fil = tau_exp - tau_com`` estimates the external torque on the joints. A step of
    external torque reaches the residual through both filters in series (time constants
    ``1 / (2 pi cutoff)`` and ``1 / (2 pi accel_cutoff)``).

    Attributes:
        cutoff: Residual filter cutoff per arm joint [Hz].
        accel_cutoff: Cutoff of the filter on the raw residual, which carries the
            finite-differenced acceleration [Hz].
        history: Pose-keyed corrections added to the model torques, or ``None`` (model only).
    """

    def __init__(
        self,
        robot: Robot,
        cutoff: float | np.ndarray = 10.0,
        accel_cutoff: float = 50.0,
        history: TorqueHistory | None = None,
        *,
        backend: str = "auto",
    ) -> None:
        """Build the observer.

        Args:
            robot: The robot (floating-base Pinocchio model).
            cutoff: Residual low-pass cutoff [Hz], a scalar or one value per arm joint.
            accel_cutoff: Low-pass cutoff for the finite-differenced acceleration [Hz].
            backend: Accepted for a common signature; this observer has no compiled step.
            history: Optional table of corrections ([0048]); fill it with :meth:`remember`.

        Raises:
            ConfigError: A cutoff is not positive and finite, or ``history`` has the wrong size.
        """
        super().__init__(robot, backend=backend)
        self.cutoff = per_joint_values("cutoff", cutoff, self.n_arm)
        self.accel_cutoff = float(per_joint_values("accel_cutoff", accel_cutoff, 1)[0])
        if history is not None and history.n_arm != self.n_arm:
            raise ConfigError("history", history.n_arm, f"a TorqueHistory with n_arm={self.n_arm}")
        self.history = history
        self._model = robot.model
        self._data = robot.model.createData()  # own workspace: robot.data is shared
        self._arm_q = np.array(robot.arm_q_idx, dtype=int)
        self._q_prev = pin.neutral(self._model)
        self._dq_prev = np.zeros(self._nv)
        self._raw = np.zeros(self.n_arm)  # LPF_a(tau_model - tau_com) [N m]
        self._model_error = np.zeros(self.n_arm)  # -self._raw: what remember() stores [N m]
        self._q_arm = np.zeros(self.n_arm)
        self._has_sample = False

    def _reset(self, q: np.ndarray, dq: np.ndarray) -> None:
        self._q_prev = q.copy()
        self._dq_prev = dq.copy()
        self._raw = np.zeros(self.n_arm)
        self._model_error = np.zeros(self.n_arm)
        self._q_arm = q[self._arm_q].copy()
        self._has_sample = False

    def _update(
        self, q: np.ndarray, dq: np.ndarray, tau_commanded: np.ndarray, dt: float
    ) -> np.ndarray:
        model = self._model
        ddq = (dq - self._dq_prev) / dt  # mean acceleration over the step (nv,)
        q_mid = pin.interpolate(model, self._q_prev, q, 0.5)  # where that mean belongs
        dq_mid = 0.5 * (dq + self._dq_prev)
        self._q_prev = q.copy()
        self._dq_prev = dq.copy()
        tau_model = pin.rnea(model, self._data, q_mid, dq_mid, ddq)[self._arm_v]
        raw = tau_model - tau_commanded  # (n_arm,) [N m]
        if self._has_sample:
            self._raw += (1.0 - np.exp(-2.0 * np.pi * self.accel_cutoff * dt)) * (raw - self._raw)
        else:  # no history before the first sample: start the filter on it
            self._raw = raw
            self._has_sample = True
        self._model_error = -self._raw  # filtered commanded minus model torque
        self._q_arm = q[self._arm_q]
        error = self._raw
        if self.history is not None:
            correction, _ = self.history.lookup(self._q_arm)
            error = self._raw + correction
        alpha = _lowpass_gain(self.cutoff, dt)
        return self._residual + alpha * (error - self._residual)

    def remember(self) -> bool:
        """Store the current model error (filtered commanded minus model torque) in the history.

        Call it only while the arm is known to be free of contact, preferably slow ([0048]: "a
        history of the measured joint torque values for a given arm pose when the arm is not in
        contact"). Then, at that pose, the residual no longer shows unmodelled loads such as a
        payload or static friction.

        Returns:
            ``True`` if a sample was stored; ``False`` without a history, before the first update
            after a reset, or after a bad sample.
        """
        if self.history is None or not self._has_sample or not self.last_input_ok:
            return False
        self.history.add(self._q_arm, self._model_error)
        return True
