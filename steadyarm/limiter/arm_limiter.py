r"""Arm limiter 300 [0045]-[0058]: one high-rate tick from the arm's state to the torques to send.

External torque observer 310 -> contact detector -> torque selector 320 -> (free motion: the
actuator clip and the free-motion limiter of [0054]; contact: the high-speed torque adjuster
330) -> the torques the transmitter 340 sends. The model is re-evaluated at the current arm pose
every tick it limits: the stance (contact wrench set, mass) comes from the newest stored model,
the end-effector point, Jacobian, centre of gravity and g(q) are this tick's. The share of the
base's limit it allows is ``limit_fraction``, or more once the base has settled
(``rest_limit_fraction``, :mod:`steadyarm.limiter.rest_margin`).

Faults never raise. ``ArmCommand.fault`` carries a reason code:

- ``"input_invalid"``: wrong size or non-finite q, dq, request or measured torque, an absurd
  magnitude (|dq| > 1e3, |torque| > 1e6, |q| > 1e4), or q's quaternion is not unit: the safe
  torque is the last good g(q) clipped to the actuator limits (zero before any good tick).
- ``"no_model"``: no base tick yet: safe torque g(q) clipped.
- ``"no_allowable_set"``: the last base tick found no allowable set (the base cannot even hold
  the unloaded arm), or g(q) is outside the refreshed model: safe torque g(q) clipped.
- ``"internal_error"``: anything else went wrong in the tick (a bug, or an input that is not
  numbers at all): safe torque as for ``input_invalid``; the exception is logged.
- ``"stale_model"``: no base tick for longer than ``stale_after``: every request is limited (even
  in free motion) with the base rows scaled by ``limit_fraction * stale_fraction``; it clears
  itself when base ticks resume.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from steadyarm import kernels
from steadyarm.diagnostics import FaultLog
from steadyarm.errors import ConfigError
from steadyarm.limiter.free_motion_limiter import FreeMotionLimiter
from steadyarm.limiter.observers.contact_detector import ContactDetector, ContactThresholds
from steadyarm.limiter.observers.contact_levels import derive_contact_levels
from steadyarm.limiter.observers.torque_observer import OBSERVERS, TorqueObserver, make_observer
from steadyarm.limiter.rest_margin import RestMargin
from steadyarm.limiter.torque_adjuster import Adjustment, make_adjuster
from steadyarm.limiter.torque_rows import TorqueRows
from steadyarm.limiter.torque_selector import TorqueSelector
from steadyarm.params import LimiterParams
from steadyarm.robot.robot import Robot
from steadyarm.stabilizer.storage import StoredModel, TorqueStorage

MAX_VELOCITY = 1e3
"""Largest |dq| entry accepted per tick [rad/s, m/s]; beyond it the tick input is invalid."""
MAX_TORQUE = 1e6
"""Largest |torque| entry accepted per tick [N m]."""
MAX_POSITION = 1e4
"""Largest |q| entry accepted per tick [m, rad, -]."""
JOINT_STOP_MARGIN = 0.02
"""Distance from an arm joint's limit within which the stop's reaction is not a contact [rad, m].

The stop pushes the joint away from it: an observer reads that torque as external. Within this
distance of a limit, the residual's component in the stop's direction is left out of contact
detection (MuJoCo's soft limits let a joint sit a few milliradians past its range)."""
FRICTION_VELOCITY = 0.01
"""Joint speed over which the description's Coulomb friction reaches its full value [rad/s]."""
INPUT_OK, INPUT_INVALID, INPUT_IMPLAUSIBLE = 0, 1, 2
"""The input check's answers (the compiled check returns the same codes)."""
IMPLAUSIBLE_DETAIL = (
    "the base orientation puts a contact at or above the centre of gravity: a quaternion in "
    "(w, x, y, z) order instead of Pinocchio's (x, y, z, w), or a capsized base"
)


class ArmCommand(NamedTuple):
    """Result of one arm tick: an immutable value.

    A NamedTuple because it is built 1000 times a second: a frozen dataclass costs five times as
    much to build.

    Attributes:
        tau: Torques to transmit (n_arm,) [N m]; always finite.
        contact: The contact state the torque selector used.
        adjusted: True when the request was limited.
        fault: None or a reason code (see the module docstring).
        requested: The request as given (n_arm,) [N m] (NaN where it was not finite).
        coarse: The coarse adjustment step (n_arm,) [N m] (= tau when not adjusted).
        residual: Filtered external torque estimate (n_arm,) [N m].
        margin: Margin of ``tau`` in the model at this pose (<= 1e-9 when adjusted), NaN if
            the model was not evaluated this tick.
        exact: True when ``tau`` is the exact answer of the chosen projection.
        mode: ``"free"``, ``"contact"``, ``"stale"``, ``"safe"`` or ``"off"`` (limiter off).
        scale: How much of the request was kept, in [0, 1] [-]: in free motion the share of
            the request's arm acceleration (about b_a), in contact the share of the interaction
            torque (about g(q)) along the request; 1.0 when nothing was limited. A planner or
            instructor that sees it below 1 should slow down rather than push harder (the
            error of an impedance grows while the limit binds).
        bound: What limited the request: ``"base"`` (the base's allowable set: the
            free-motion limiter), ``"base_exceeded"`` (the base's own motion already leaves its
            set: the least-violating scale), ``"model"`` (the torque-limit model, in contact or
            stale), ``"actuators"`` (the torque limits alone), ``"safe"`` (a fault's safe
            torque), or None.
        fraction: Share of the base's limit the model rows allowed, in contact or stale
            (:mod:`steadyarm.limiter.rest_margin`; ``stale_fraction`` included) [-]; NaN
            otherwise.
    """

    tau: np.ndarray
    contact: bool
    adjusted: bool
    fault: str | None
    requested: np.ndarray
    coarse: np.ndarray
    residual: np.ndarray
    margin: float
    exact: bool
    mode: str
    scale: float = 1.0
    bound: str | None = None
    fraction: float = math.nan


def make_torque_observer(robot: Robot, params: LimiterParams) -> TorqueObserver:
    """The external torque observer 310 named in ``params``.

    Raises:
        ConfigError: Unknown observer, or options its constructor does not take.
    """
    name, options = params.observer, params.observer_options
    if name not in OBSERVERS:
        raise ConfigError("observer", name, f"one of {sorted(OBSERVERS)}")
    try:
        return make_observer(name, robot, backend=params.backend, **options)
    except TypeError as e:  # an unknown keyword of the observer's constructor
        raise ConfigError(
            "observer_options", dict(options), f"keyword arguments of observer {name!r} ({e})"
        ) from e
    except ConfigError as e:  # a bad value: name it as the caller wrote it
        raise ConfigError(f"observer_options.{e.field}", e.value, e.expected) from e


def make_detector(robot: Robot, params: LimiterParams) -> ContactDetector:
    """The contact detector with the levels of ``params``, else levels scaled to the robot.

    ``params.thresholds`` a :class:`ContactThresholds`: those levels as they are. Otherwise (None
    or a :class:`ContactLevels`) the levels are derived from the robot's torque limits, its
    torque-limit model at the default pose and its observer noise, the robot YAML's
    ``contact_levels`` and the :class:`ContactLevels` applied on top
    (:func:`~steadyarm.limiter.observers.contact_levels.derive_contact_levels`).

    Raises:
        ConfigError: Thresholds for another number of joints, a level for a joint that is not an
            arm joint, or levels that cannot be derived (the base cannot hold the default pose).
    """
    thresholds = params.thresholds
    if not isinstance(thresholds, ContactThresholds):
        thresholds = derive_contact_levels(robot, thresholds).thresholds
    if thresholds.n_arm != robot.n_arm:
        raise ConfigError("thresholds", thresholds.n_arm, f"levels for {robot.n_arm} joints")
    return ContactDetector(thresholds, params.backend)


class ArmLimiter:
    """The arm limiter of one robot, reading the base stabilizer's results from ``storage``."""

    def __init__(
        self, robot: Robot, params: LimiterParams, storage: TorqueStorage, faults: FaultLog
    ) -> None:
        """Build the boxes of FIG. 3A from checked parameters.

        Raises:
            ConfigError: An observer, threshold or backend does not fit the robot.
        """
        self.robot, self.params, self.storage, self.faults = robot, params, storage, faults
        self.observer = make_torque_observer(robot, params)
        self.detector = make_detector(robot, params)
        self.selector = TorqueSelector(robot.torque_limits)
        self.adjuster = make_adjuster(params)
        self.rest = RestMargin(params)
        self.free_motion = (
            FreeMotionLimiter(robot, params.backend) if params.free_motion_limit else None
        )
        self.base_fault: tuple[float, str] | None = None
        """``(time [s], reason)`` of the last base tick when it failed, else None."""
        self._kernel = kernels.resolve(params.backend)
        self._limits = robot.torque_limits
        self._n = robot.n_arm
        nq, nv = robot.model.nq, robot.model.nv
        self._shapes = ((nq,), (nv,), (self._n,))
        bounds = (
            np.full(nq, MAX_POSITION),
            np.full(nv, MAX_VELOCITY),
            np.full(2 * self._n, MAX_TORQUE),
        )
        self._input_bounds = np.concatenate(bounds)
        self._contacts = contact_offsets(robot)
        self._safe_tau = np.zeros(self._n)
        self._zeros = np.zeros(self._n)
        self._zeros.setflags(write=False)
        self._observer_ready = False
        self._rows: TorqueRows | None = None
        model = robot.model
        q_arm = np.asarray(robot.arm_q_idx)
        contiguous = q_arm.size > 0 and bool(np.all(np.diff(q_arm) == 1))
        self._q_arm: slice | np.ndarray = (
            slice(int(q_arm[0]), int(q_arm[-1]) + 1) if contiguous else q_arm
        )
        # within the margin of a stop: q below lower + margin or above upper - margin
        self._near_lower = np.asarray(model.lowerPositionLimit[q_arm], float) + JOINT_STOP_MARGIN
        self._near_upper = np.asarray(model.upperPositionLimit[q_arm], float) - JOINT_STOP_MARGIN
        self._stop_out = np.empty(self._n)
        # the description's joint damping and friction act inside the arm, not from outside
        arm_v = robot.arm_v_idx
        self._damping = np.asarray(model.damping[arm_v], dtype=float)
        self._friction = np.asarray(model.friction[arm_v], dtype=float)
        self._dissipates = bool(np.any(self._damping) or np.any(self._friction))

    def tick(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        tau_request: np.ndarray,
        tau_measured: np.ndarray,
        contact: bool | None,
        now: float,
        dt: float,
    ) -> ArmCommand:
        """One tick [0045]-[0058]. Never raises; always returns finite torques.

        Args:
            q: Configuration (nq,), Pinocchio order.
            dq: Velocity (nv,).
            tau_request: Requested arm torques (n_arm,) [N m].
            tau_measured: Arm torques that acted during the last tick (n_arm,) [N m].
            contact: The caller's contact state; None lets the observer decide.
            now: Time [s].
            dt: Time since the previous arm tick [s].
        """
        try:
            if not self.params.enabled:
                return self._off(tau_request, contact)
            q = np.asarray(q, dtype=float)
            dq = np.asarray(dq, dtype=float)
            request = np.asarray(tau_request, dtype=float)
            measured = np.asarray(tau_measured, dtype=float)
            check = self._input_check(q, dq, request, measured)
            if check or not (math.isfinite(dt) and dt > 0):
                if check == INPUT_IMPLAUSIBLE:
                    return self._safe(request, "input_implausible", IMPLAUSIBLE_DETAIL)
                return self._safe(request, "input_invalid", "bad tick input")
            residual = self._observe(q, dq, measured, dt)
            if self.free_motion is not None:
                self.free_motion.observe(dq, dt)
            detected = self.detector.update(self._without_joint_stops(q, residual))
            selection = self.selector.select(detected, contact)
            entry = self.storage.latest()
            if self.base_fault is not None or entry is None:
                reason, detail = (
                    ("no_allowable_set", "last base tick had no allowable set")
                    if self.base_fault is not None
                    else ("no_model", "no base tick yet")
                )
                return self._safe(request, reason, detail, q=q, residual=residual,
                                  contact=selection.contact)  # fmt: skip
            stale = now - entry.time > self.params.stale_after
            if not (selection.adjust or stale):
                self.rest.reset()
                return self._free(q, dq, request, residual, entry)
            return self._limit(q, dq, request, residual, entry, selection.contact, stale, dt)
        except Exception as e:  # a bug or an odd input must not stop the 1 kHz loop
            return self._internal_error(tau_request, e)

    def hold_at(self, q: np.ndarray) -> None:
        """Make g(q), clipped to the actuator limits, the safe torque until a good tick.

        Before any good tick the safe torque is zero (nothing is known of the arm's pose): a
        first tick with an invalid q would let the arm go limp. Call this once at start-up with
        a configuration the arm is known to be near.

        Raises:
            ConfigError: ``q`` is not a valid configuration.
        """
        q = self.robot.check_configuration(q)
        g = self.robot.arm_terms(q).gravity_torques
        self._safe_tau = np.clip(g, -self._limits, self._limits)

    def take_over(self, entry: StoredModel) -> None:
        """Prepare the model rows of a new base update, between ticks rather than in the next.

        The update is published in :attr:`storage` by the caller; re-pointing the rows (a few
        microseconds, more for a new stance) here keeps it out of the tick that first limits.
        Never raises: whatever fails here is left to that tick, which reports it as a fault.
        """
        try:
            self._rows_for(entry)
        except Exception:  # the tick rebuilds the rows inside its own fault handling
            self._rows = None

    def _rows_for(self, entry: StoredModel) -> TorqueRows:
        """The model rows of ``entry``'s allowable set (re-pointed or built when it changed)."""
        rows = self._rows
        if rows is None:
            rows = TorqueRows(entry.base_set, self._limits, self.params.backend)
        elif rows.base is not entry.base_set:
            rows = rows.rebase(entry.base_set)
        self._rows = rows
        return rows

    def reset_episode(self) -> None:
        """Start a new episode: the observer restarts and the detector returns to free."""
        self._observer_ready = False
        self.detector.reset()
        if self.free_motion is not None:
            self.free_motion.reset()

    def _without_joint_stops(self, q: np.ndarray, residual: np.ndarray) -> np.ndarray:
        """The residual without the reaction of the arm's joint stops (a known constraint).

        At a lower limit the stop pushes the joint up (a positive residual), at an upper limit
        down: that component is dropped for the joints within :data:`JOINT_STOP_MARGIN`.
        """
        q_arm = q[self._q_arm]
        if self._kernel is not None:
            out = self._stop_out
            dropped = self._kernel.joint_stop_filter(
                q_arm, self._near_lower, self._near_upper, residual, out
            )
            return out.copy() if dropped else residual
        lower, upper = q_arm < self._near_lower, q_arm > self._near_upper
        if not (lower.any() or upper.any()):  # the common tick: no joint near a stop
            return residual
        stops = (lower & (residual > 0.0)) | (upper & (residual < 0.0))
        return np.where(stops, 0.0, residual)

    def _internal_error(self, tau_request: np.ndarray, e: Exception) -> ArmCommand:
        """The safe torque for anything raised inside a tick; the exception is logged."""
        try:
            request = np.asarray(tau_request, dtype=float)
        except Exception:  # the safe path must not raise
            request = np.full(self._n, np.nan)
        return self._safe(request, "internal_error", f"{type(e).__name__}: {e}")

    def _input_check(
        self, q: np.ndarray, dq: np.ndarray, request: np.ndarray, measured: np.ndarray
    ) -> int:
        """The input check in one pass: INPUT_OK, INPUT_INVALID or INPUT_IMPLAUSIBLE.

        Invalid: wrong shapes, NaN/Inf, absurd magnitudes, a non-unit quaternion. Implausible:
        the base orientation puts a contact at or above the centre of gravity.
        """
        shape_q, shape_v, shape_arm = self._shapes
        if not (
            q.shape == shape_q
            and dq.shape == shape_v
            and request.shape == shape_arm
            and measured.shape == shape_arm
        ):
            return INPUT_INVALID
        if self._kernel is not None:
            return int(
                self._kernel.tick_input_check(
                    self._input_bounds, q, dq, request, measured, self._contacts
                )
            )
        # every comparison with NaN is False
        x = np.concatenate((q, dq, request, measured))
        np.abs(x, out=x)
        if not (bool((x <= self._input_bounds).all()) and abs(float(q[3:7] @ q[3:7]) - 1.0) < 1e-3):
            return INPUT_INVALID
        if not bool((self._contacts @ world_height_row(q[3:7]) < 0.0).all()):
            return INPUT_IMPLAUSIBLE
        return INPUT_OK

    def _observe(
        self, q: np.ndarray, dq: np.ndarray, measured: np.ndarray, dt: float
    ) -> np.ndarray:
        """The external torque residual from the torques that acted during the last tick.

        The description's joint damping and Coulomb friction (a URDF's ``<dynamics>``) are
        taken off the measured torques first: at 5 rad/s a Z1 joint's 1 N m s/rad and 1 N m
        read as 6 N m of external torque, close to the contact level.
        """
        if self._dissipates:
            dq_arm = dq[self.robot.arm_v]
            measured = measured - self._damping * dq_arm
            measured -= self._friction * np.tanh(dq_arm / FRICTION_VELOCITY)
        if not self._observer_ready:
            self.observer.reset(q, dq)
            self._observer_ready = True
            return np.zeros(self._n)
        return self.observer.update_checked(q, dq, measured, dt)

    def _free(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        request: np.ndarray,
        residual: np.ndarray,
        entry: StoredModel,
    ) -> ArmCommand:
        """Free motion [0054]: the actuator clip, then the free-motion limiter."""
        tau = self.selector.free_motion(request)
        scale, bound = self._clip_scale(tau, request)
        if self.free_motion is not None:
            # scaled towards b_a (the torques that keep the arm from accelerating)
            limit = self.free_motion.limit(
                q, dq, tau, entry.base_set, self.params.limit_fraction,
                self.observer.last_dynamics,
            )  # fmt: skip
            # at high arm speed b_a itself can exceed the motors: they cannot give more
            tau = self.selector.free_motion(limit.tau)
            if limit.adjusted:
                scale *= limit.scale
                bound = "base" if limit.feasible else "base_exceeded"
        self._safe_tau = tau
        adjusted = bool((tau != request).any())
        return ArmCommand(
            tau, False, adjusted, None, request, tau, residual, math.nan, True, "free",
            scale, bound,
        )  # fmt: skip

    def _clip_scale(self, tau: np.ndarray, request: np.ndarray) -> tuple[float, str | None]:
        """The share of the request an actuator clip kept, and ``"actuators"`` if it bound."""
        if not (tau != request).any():
            return 1.0, None
        with np.errstate(divide="ignore", invalid="ignore"):
            kept = np.where(tau != request, np.abs(tau) / np.abs(request), 1.0)
        return _unit(float(kept.min())), "actuators"

    def _limit(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        request: np.ndarray,
        residual: np.ndarray,
        entry: StoredModel,
        contact: bool,
        stale: bool,
        dt: float,
    ) -> ArmCommand:
        """In contact (or stale): the request adjusted onto the model at this pose."""
        rows = self._rows_for(entry)
        # a new stance gets new rows: the rows object is the stance's identity
        fraction = self.rest.update(dq, not stale, rows, dt)
        if stale:
            fraction *= self.params.stale_fraction
        terms = self.robot.arm_terms(q)
        adj = self.adjuster.adjust(rows, terms, request, fraction, entry, self.storage)
        g = terms.gravity_torques
        if adj is None:
            return self._safe(request, "no_allowable_set", "g(q) outside the model at this pose",
                              q=q, residual=residual, contact=contact, g=g)  # fmt: skip
        return self._contact_command(adj, contact, request, residual, g, stale, fraction)

    def _contact_command(
        self,
        adj: Adjustment,
        contact: bool,
        request: np.ndarray,
        residual: np.ndarray,
        g: np.ndarray,
        stale: bool,
        fraction: float,
    ) -> ArmCommand:
        """The in-contact (or stale) command for an adjustment, with diagnostics."""
        diagnostics = self.faults.diagnostics
        diagnostics.adjusted += adj.adjusted
        diagnostics.inexact += adj.adjusted and not adj.exact
        self._safe_tau = g  # clipped when used: most ticks never need it
        fault = None
        if stale:
            fault = "stale_model"
            self.faults.arm(fault, "no base tick for too long")
        scale = 1.0
        if adj.adjusted and adj.scale == adj.scale:  # the adjuster's own scale (not NaN)
            scale = _unit(adj.scale)
        elif adj.adjusted:  # the interaction torque kept, along the request
            d = request - g
            dd = float(d @ d)
            scale = _unit(float((adj.tau - g) @ d) / dd) if dd > 0.0 else 0.0
        return ArmCommand(
            adj.tau,
            contact,
            adj.adjusted,
            fault,
            request,
            adj.coarse,
            residual,
            adj.margin,
            adj.exact,
            "stale" if stale else "contact",
            scale,
            "model" if adj.adjusted else None,
            fraction,
        )

    def _off(self, tau_request: np.ndarray, contact: bool | None) -> ArmCommand:
        """Limiter off: the request clipped to the actuator limits; non-finite entries -> 0."""
        request = np.array(tau_request, dtype=float)
        if request.shape != (self._n,):
            return self._safe(request, "input_invalid", "bad tick input")
        tau = self.selector.free_motion(request)
        fault = None
        if not np.all(np.isfinite(tau)):
            tau = np.where(np.isfinite(tau), tau, 0.0)
            fault = "input_invalid"
            self.faults.arm(fault, "non-finite request with the limiter off")
        scale, bound = self._clip_scale(tau, request) if fault is None else (0.0, "safe")
        return ArmCommand(
            tau, bool(contact), False, fault, request, tau, self._zeros, math.nan, True, "off",
            scale, bound,
        )  # fmt: skip

    def _safe(
        self,
        request: np.ndarray,
        reason: str,
        detail: str,
        *,
        q: np.ndarray | None = None,
        residual: np.ndarray | None = None,
        contact: bool = True,
        g: np.ndarray | None = None,
    ) -> ArmCommand:
        """The arm held against gravity, clipped to the actuator limits, flagged."""
        self.faults.arm(reason, detail)
        self.rest.reset()
        if g is None and q is not None:
            try:
                g = self.robot.arm_terms(q).gravity_torques
            except Exception:  # the safe path must not raise
                g = None
        tau = np.clip(self._safe_tau if g is None else g, -self._limits, self._limits)
        tau = np.where(np.isfinite(tau), tau, 0.0)
        self._safe_tau = tau
        req = request if request.shape == (self._n,) else np.full(self._n, np.nan)
        res = residual if residual is not None else np.zeros(self._n)
        return ArmCommand(
            tau.copy(), contact, True, reason, req, tau.copy(), res, math.nan, False, "safe",
            0.0, "safe",
        )  # fmt: skip


def _unit(x: float) -> float:
    """``x`` clipped to [0, 1] (NaN -> 0): ``np.clip`` costs 4 us on a scalar, a tenth of a tick."""
    return min(x, 1.0) if x > 0.0 else 0.0


def contact_offsets(robot: Robot) -> np.ndarray:
    """Each contact's offset from the centre of gravity in the base frame [m], shape (k, 3).

    At the robot's default pose with the base level: the plausibility check rotates these by
    the tick's base orientation, and the legs' own motion changes them little next to the
    height of the centre of gravity over the feet.
    """
    q = robot.pose()
    state = robot.evaluate(q)
    rotation = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()  # w, x, y, z
    offsets = (state.foot_points - state.com) @ rotation  # R^T (p - c), row by row
    offsets.setflags(write=False)
    return np.ascontiguousarray(offsets)


def world_height_row(quaternion: np.ndarray) -> np.ndarray:
    """Third row of the rotation of a unit quaternion (x, y, z, w): world z of R v = row @ v."""
    x, y, z, w = (float(v) for v in quaternion)
    return np.array([2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)])
