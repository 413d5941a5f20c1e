"""All external torque observers derive from :class:`TorqueObserver`.

An external torque observer ([0046]-[0050], box 310 of FIG. 3B) turns the commanded arm torques
``tau_com`` and the measured state into the filtered external-torque residual ``tau_fil`` for the
arm joints. Every observer here uses the same sign: ``tau_fil`` estimates the joint torques that
the environment exerts on the arm, ``tau_ext = J^T F_ext`` with ``F_ext`` the wrench the world
applies to the arm (the opposite of the wrench the end effector exerts on the world). With a
correct model it is the patent's ``tau_exp - tau_com``: near zero in free motion, large in
contact.

Conventions shared by all observers:

* ``q`` (nq,) and ``dq`` (nv,) are the whole floating-base state in Pinocchio's ordering and
  velocity convention (base linear velocity in the base frame; see ``NOTES.md`` for the conversion
  from MuJoCo's world-frame ``qvel``).
* ``tau_commanded`` (n_arm,) [N m] is the arm torque that acted over the interval ending at this
  sample: what the arm reports together with the pose ([0046]: "commanded joint torque set 312 ...
  for the current arm pose"). In a simulation loop it is the torque applied during the step that
  produced ``q`` and ``dq``.
* ``update`` is on the high-rate path: it never raises. A sample with a non-finite value or a
  non-positive ``dt`` is skipped (the state is not advanced, its ``dt`` is carried into the next
  good sample), the last residual is returned and :attr:`TorqueObserver.last_input_ok` is
  ``False``.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any, TypeVar

import numpy as np

from steadyarm.errors import ConfigError, SolverNotFound
from steadyarm.robot import Robot

_OBSERVERS: dict[str, type[TorqueObserver]] = {}
OBSERVERS: Mapping[str, type[TorqueObserver]] = MappingProxyType(_OBSERVERS)
"""Observer classes by registry name (read-only view), filled by :func:`register_observer`."""

_T = TypeVar("_T", bound="type[TorqueObserver]")


def register_observer(name: str) -> Callable[[_T], _T]:
    """Class decorator that registers an observer under ``name`` for :func:`make_observer`.

    Args:
        name: Registry name, e.g. ``"momentum"``.

    Returns:
        The decorator; it returns the class unchanged.

    Raises:
        ConfigError: ``name`` is already registered to another class.
    """

    def decorator(cls: _T) -> _T:
        if name in _OBSERVERS and _OBSERVERS[name] is not cls:
            raise ConfigError("name", name, f"a name not yet registered: {sorted(_OBSERVERS)}")
        _OBSERVERS[name] = cls
        cls.name = name
        return cls

    return decorator


def make_observer(
    name: str, robot: Robot, *, backend: str = "auto", **kwargs: Any
) -> TorqueObserver:
    """Build the observer registered as ``name``.

    Args:
        name: Registry name, one of ``sorted(OBSERVERS)`` (``"expected"``, ``"momentum"``).
        robot: The robot whose arm joints are observed.
        backend: ``"auto"``, ``"numpy"`` or ``"compiled"`` (:mod:`steadyarm.kernels`).
        **kwargs: Passed to the observer's constructor (e.g. ``gain`` [rad/s] for ``"momentum"``,
            ``cutoff`` [Hz] for ``"expected"``).

    Returns:
        The observer, not yet reset.

    Raises:
        SolverNotFound: Unknown ``name``; the message lists the registered names. (Every observer
            here needs only Pinocchio, a core dependency, so none can be "not installed".)
        ConfigError: A bad constructor argument.
    """
    if name not in _OBSERVERS:
        raise SolverNotFound(f"unknown observer {name!r}; observers: {sorted(_OBSERVERS)}")
    return _OBSERVERS[name](robot, backend=backend, **kwargs)


class TorqueObserver(abc.ABC):
    """Estimates the external torques on the arm joints from state and commanded torques.

    Subclasses implement :meth:`_reset` and :meth:`_update`; this base class checks the input,
    holds the last residual and the fault flag.

    Attributes:
        robot: The observed robot.
        n_arm: Number of arm joints [-].
        last_input_ok: ``False`` when the last :meth:`update` got a non-finite value or
            ``dt <= 0`` and held the previous residual instead.
    """

    name: str = "abstract"
    """Registry name; set by :func:`register_observer`."""

    def __init__(self, robot: Robot, *, backend: str = "auto") -> None:
        """Bind the observer to ``robot``.

        Args:
            robot: The robot; its model must be the one ``q`` and ``dq`` refer to.
            backend: ``"auto"``, ``"numpy"`` or ``"compiled"`` (:mod:`steadyarm.kernels`), for
                observers with a compiled step.
        """
        self.robot = robot
        self.backend = backend
        self.n_arm = robot.n_arm
        self._nq = robot.model.nq
        self._nv = robot.model.nv
        self._arm_v = robot.arm_v
        self._residual = np.zeros(self.n_arm)
        self._skipped_dt = 0.0
        self._is_reset = False
        self.last_input_ok = True
        self.last_dynamics: tuple[np.ndarray, np.ndarray] | None = None
        """``(M_aa, b_a)`` at the last sample: the arm block of M (upper triangle at least)
        [kg m^2] and the arm rows of ``C dq + g`` [N m], where the observer computed them (for
        reuse on the same tick: the free-motion limiter needs both); else None."""

    @property
    def residual(self) -> np.ndarray:
        """Last filtered external-torque residual ``tau_fil``, shape (n_arm,) [N m] (a copy)."""
        return self._residual.copy()

    def reset(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Start observing from the state ``(q, dq)`` with a zero residual.

        Call it once before the first :meth:`update` and after any gap in the data. Not on the
        high-rate path: it raises on bad input.

        Args:
            q: Configuration, shape (nq,) (Pinocchio ordering).
            dq: Generalized velocity, shape (nv,) [m/s, rad/s] (Pinocchio convention).

        Raises:
            ConfigError: Wrong shape or non-finite values.
        """
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        if q.shape != (self._nq,) or not np.all(np.isfinite(q)):
            raise ConfigError("q", q.shape, f"finite values, shape ({self._nq},)")
        if dq.shape != (self._nv,) or not np.all(np.isfinite(dq)):
            raise ConfigError("dq", dq.shape, f"finite values, shape ({self._nv},)")
        self._residual = np.zeros(self.n_arm)
        self._skipped_dt = 0.0
        self.last_input_ok = True
        self._reset(q, dq)
        self._is_reset = True

    def update(
        self, q: np.ndarray, dq: np.ndarray, tau_commanded: np.ndarray, dt: float
    ) -> np.ndarray:
        """Advance the observer by one sample and return the filtered residual.

        Shapes are assumed right (checked once in :meth:`reset`); values are not trusted.

        Args:
            q: Configuration at this sample, shape (nq,).
            dq: Generalized velocity at this sample, shape (nv,) [m/s, rad/s].
            tau_commanded: Arm torques that acted since the previous sample, shape (n_arm,) [N m].
            dt: Time since the previous sample [s].

        Returns:
            ``tau_fil``, shape (n_arm,) [N m] (a copy). The previous value when the input is bad
            (then :attr:`last_input_ok` is ``False``); zeros before the first :meth:`reset`.
        """
        # One NaN or inf anywhere makes the sum non-finite: 2 us instead of 5 us for three
        # isfinite passes. (A finite sum that overflows also counts as bad input.)
        total = float(np.sum(q)) + float(np.sum(dq)) + float(np.sum(tau_commanded)) + dt
        ok = self._is_reset and dt > 0.0 and math.isfinite(total)
        self.last_input_ok = ok
        if not ok:
            if self._is_reset and np.isfinite(dt) and dt > 0.0:
                self._skipped_dt += dt
            return self._residual.copy()
        return self.update_checked(q, dq, np.asarray(tau_commanded, dtype=float), dt)

    def update_checked(
        self, q: np.ndarray, dq: np.ndarray, tau_commanded: np.ndarray, dt: float
    ) -> np.ndarray:
        """:meth:`update` for input the caller has already checked: one check per tick.

        Args:
            q: Configuration, shape (nq,), finite float64.
            dq: Generalized velocity, shape (nv,), finite float64 [m/s, rad/s].
            tau_commanded: Arm torques that acted since the previous sample, shape (n_arm,),
                finite float64 [N m].
            dt: Time since the previous sample [s], > 0.

        Returns:
            ``tau_fil``, shape (n_arm,) [N m] (a copy); zeros before the first :meth:`reset`.
        """
        if not self._is_reset:
            self.last_input_ok = False
            return self._residual.copy()
        self.last_input_ok = True
        self.last_dynamics = None  # set again by an observer that computes them at this sample
        dt_total = dt + self._skipped_dt
        self._skipped_dt = 0.0
        self._residual = self._update(q, dq, tau_commanded, dt_total)
        return self._residual.copy()

    @abc.abstractmethod
    def _reset(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Initialise the internal state at ``(q, dq)`` (inputs already checked)."""

    @abc.abstractmethod
    def _update(
        self, q: np.ndarray, dq: np.ndarray, tau_commanded: np.ndarray, dt: float
    ) -> np.ndarray:
        """Advance by ``dt`` [s] with finite inputs; return the new residual (n_arm,) [N m]."""


def per_joint_values(field: str, value: float | np.ndarray, n: int) -> np.ndarray:
    """A positive, finite scalar or (n,) array as a read-only (n,) array (constructor helper).

    Args:
        field: Name used in the error message.
        value: A scalar for every joint or one value per joint.
        n: Number of joints [-].

    Returns:
        A read-only float array of shape (n,).

    Raises:
        ConfigError: Wrong shape, a non-finite or a non-positive value.
    """
    arr = np.full(n, float(value)) if np.ndim(value) == 0 else np.array(value, dtype=float)
    if arr.shape != (n,):
        raise ConfigError(field, value, f"a scalar or an array of shape ({n},)")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
        raise ConfigError(field, value, "finite values > 0")
    arr.setflags(write=False)
    return arr
