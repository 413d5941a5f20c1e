r"""ArmController: the spec's arm controller 100, both loops and nothing else (FIG. 1B).

- :meth:`ArmController.base_tick` is the base stabilizer 200 (~200 Hz): base evaluator, arm
  evaluator, torque modeler, low-speed torque optimizer; it publishes a :class:`StoredModel`.
- :meth:`ArmController.arm_tick` is the arm limiter 300 (~1 kHz): external torque observer,
  torque selector, high-speed torque adjuster; it returns the torques to transmit.

The 1 kHz path re-evaluates the model at the current arm pose every tick it limits: the stance
(contact wrench set, mass) comes from the last base tick, while the end-effector point,
Jacobian, centre of gravity and g(q) are those of this tick (a few microseconds), so the output
is inside the model of the pose the arm is actually in.

Margin: ``limit_fraction`` scales the base's rows of the model about g(q) (the actuator rows
are hard limits and are not scaled): the arm may use that share of the quasi-static limit.

Faults never raise in either tick. ``ArmCommand.fault`` carries a reason code:

- ``"input_invalid"``: wrong size or non-finite q, dq, request or measured torque, an absurd
  magnitude (|dq| > 1e3, |torque| > 1e6, |q| > 1e4), or q's quaternion is not unit: the safe
  torque is the last good g(q) clipped to the actuator limits.
- ``"no_model"``: no base tick yet: safe torque g(q) clipped.
- ``"no_allowable_set"``: the last base tick found no allowable set (the base cannot even hold
  the unloaded arm), or g(q) is outside the refreshed model: safe torque g(q) clipped.
- ``"internal_error"``: anything else went wrong in the tick (a bug, or an input that is not
  numbers at all): safe torque as for ``input_invalid``; the exception is logged.
- ``"stale_model"``: no base tick for longer than ``stale_after``: every request is limited (even
  in free motion) with the base rows scaled by ``limit_fraction * stale_fraction``; it clears
  itself when base ticks resume.
Each reason is counted in :attr:`ArmController.diagnostics` and logged once per episode
(:meth:`reset_episode`).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from steadyarm import kernels
from steadyarm.errors import ConfigError, SteadyArmError
from steadyarm.limiter.contact_detector import ContactDetector, ContactThresholds
from steadyarm.limiter.free_motion_limiter import FreeMotionLimiter
from steadyarm.limiter.torque_adjuster import Adjustment, HighSpeedTorqueAdjuster
from steadyarm.limiter.torque_observer import OBSERVERS, make_observer
from steadyarm.limiter.torque_selector import TorqueSelector
from steadyarm.robot.config import finite_float
from steadyarm.robot.robot import Robot
from steadyarm.sets import Polytope
from steadyarm.stabilizer.base_evaluator import BaseEvaluator
from steadyarm.stabilizer.storage import StoredModel, TorqueStorage
from steadyarm.stabilizer.torque_modeler import (
    TorqueLimitModel,
    TorqueModeler,
    TorqueRows,
    inscribed_ellipsoid,
)
from steadyarm.stabilizer.torque_optimizer import METHODS as OPTIMIZER_METHODS
from steadyarm.stabilizer.torque_optimizer import LowSpeedTorqueOptimizer, OptimizedTorque

LOG = logging.getLogger("steadyarm")
MAX_VELOCITY = 1e3
"""Largest |dq| entry accepted per tick [rad/s, m/s]; beyond it the tick input is invalid."""
MAX_TORQUE = 1e6
"""Largest |torque| entry accepted per tick [N m]; beyond it the tick input is invalid."""
MAX_POSITION = 1e4
"""Largest |q| entry accepted per tick [m, rad, -]."""
DEFAULT_LIMIT_FRACTION = 0.85
"""Share of the quasi-static limit the arm may use by default (see the README's measurements)."""


@dataclass(frozen=True)
class BaseUpdate:
    """Result of one base tick.

    Attributes:
        time: Its time [s].
        model: The joint-torque-limit model (unscaled), None on a fault.
        optimized: The optimized request and its local information, None without a request.
        fault: None or a reason code (``"no_allowable_set"``, ``"input_invalid"``, ...).
        detail: Human-readable reason of the fault.
        build_time: Wall time of the tick [s].
    """

    time: float
    model: TorqueLimitModel | None
    optimized: OptimizedTorque | None
    fault: str | None = None
    detail: str = ""
    build_time: float = 0.0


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
        mode: ``"free"``, ``"contact"``, ``"stale"`` or ``"safe"``.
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


@dataclass
class Diagnostics:
    """Counters since the controller was built.

    Attributes:
        arm_ticks: Arm ticks run.
        base_ticks: Base ticks run.
        adjusted: Arm ticks that limited the request.
        inexact: Adjusted ticks whose answer was certified but not exact.
        faults: Arm-tick faults by reason code.
        base_faults: Base-tick faults by reason code.
    """

    arm_ticks: int = 0
    base_ticks: int = 0
    adjusted: int = 0
    inexact: int = 0
    faults: dict[str, int] = field(default_factory=dict)
    base_faults: dict[str, int] = field(default_factory=dict)


class ArmController:
    """Both loops of the spec's arm controller for one robot."""

    def __init__(
        self,
        robot: Robot,
        *,
        friction: float,
        min_normal_force: float,
        friction_sides: int = 8,
        projection: str = "task",
        limit_fraction: float = DEFAULT_LIMIT_FRACTION,
        kind: str = "polytope",
        optimizer: str = "exact",
        observer: str = "momentum",
        observer_options: dict[str, Any] | None = None,
        thresholds: ContactThresholds | None = None,
        stale_after: float = 0.025,
        stale_fraction: float = 0.5,
        foot_tolerance: float = 1e-3,
        min_force_model: str = "exact",
        storage_capacity: int = 8,
        max_iterations: int = 8,
        max_base_displacement: tuple[float, float] | None = None,
        leg_stiffness: tuple[float, float, float] | None = None,
        free_motion_limit: bool = True,
    ) -> None:
        """Build both loops; every argument is checked here, none in the ticks.

        Args:
            robot: The robot.
            friction: Coulomb coefficient of the feet [-].
            min_normal_force: Normal force every foot keeps [N].
            friction_sides: Friction pyramid edges [-].
            projection: ``"task"`` (default: keeps the end-effector wrench direction) or
                ``"euclidean"`` (the nearest allowable torque).
            limit_fraction: Share of the quasi-static base limit the arm may use, in (0, 1].
            kind: Torque model kind, ``"polytope"`` or ``"ellipsoid"``.
            optimizer: Low-speed method for the Euclidean projection: ``"exact"`` or ``"sqp"``.
            observer: External torque observer name (``"momentum"`` or ``"expected"``).
            observer_options: Keyword arguments for the observer (e.g. ``{"gain": 50.0}``).
            thresholds: Contact thresholds; default 8 N m on / 4 N m off per joint, 3 ticks on,
                50 ticks off.
            stale_after: Age of the newest base tick beyond which the arm limiter goes
                conservative [s].
            stale_fraction: Extra factor on ``limit_fraction`` while stale, in (0, 1].
            foot_tolerance: Foot movement below which the stance's contact set is reused [m].
            min_force_model: ``"exact"`` or ``"reserved"`` (see BaseEvaluator).
            storage_capacity: Base ticks kept in storage [-].
            max_iterations: Fine-step iterations of the Euclidean adjuster [-].
            max_base_displacement: Claim 2's metric (translation [m], rotation [rad]); None.
            leg_stiffness: Leg stiffness at the feet [N/m]; default: the robot config's.
            free_motion_limit: In free motion, scale requests whose arm accelerations would push
                the base out of its allowable set (the optional limiter of [0054]).

        Raises:
            ConfigError: An argument is out of range; the message names it.
        """
        if not isinstance(robot, Robot):
            raise ConfigError("robot", robot, "a Robot from steadyarm.load_robot")
        self.robot = robot
        self.limit_fraction = finite_float("limit_fraction", limit_fraction, positive=True)
        if self.limit_fraction > 1.0:
            raise ConfigError("limit_fraction", limit_fraction, "a share in (0, 1]")
        self.stale_fraction = finite_float("stale_fraction", stale_fraction, positive=True)
        if self.stale_fraction > 1.0:
            raise ConfigError("stale_fraction", stale_fraction, "a factor in (0, 1]")
        self.stale_after = finite_float("stale_after", stale_after, positive=True)
        self.base_evaluator = BaseEvaluator(
            robot,
            friction=friction,
            min_normal_force=min_normal_force,
            friction_sides=friction_sides,
            foot_tolerance=foot_tolerance,
            min_force_model=min_force_model,
            max_base_displacement=max_base_displacement,
            leg_stiffness=leg_stiffness
            if leg_stiffness is not None
            else robot.config.leg_stiffness,
        )
        self.modeler = TorqueModeler(robot, self.base_evaluator, kind)
        self.kind = kind
        if optimizer not in OPTIMIZER_METHODS:  # named as the argument, not the optimizer's field
            raise ConfigError("optimizer", optimizer, f"one of {OPTIMIZER_METHODS}")
        self.optimizer = LowSpeedTorqueOptimizer(projection, optimizer)
        self.adjuster = HighSpeedTorqueAdjuster(projection, max_iterations)
        self.projection = projection
        options = {} if observer_options is None else observer_options
        if not isinstance(options, Mapping) or not all(isinstance(k, str) for k in options):
            raise ConfigError("observer_options", options, "a mapping of keyword arguments")
        if observer not in OBSERVERS:
            raise ConfigError("observer", observer, f"one of {sorted(OBSERVERS)}")
        try:
            self.observer = make_observer(observer, robot, **options)
        except TypeError as e:  # an unknown keyword of the observer's constructor
            raise ConfigError(
                "observer_options",
                dict(options),
                f"keyword arguments of observer {observer!r} ({e})",
            ) from e
        except ConfigError as e:  # a bad value: name it as the caller wrote it
            raise ConfigError(f"observer_options.{e.field}", e.value, e.expected) from e
        if thresholds is None:
            thresholds = ContactThresholds.uniform(robot.n_arm, 8.0, 4.0, on_ticks=3, off_ticks=50)
        if not isinstance(thresholds, ContactThresholds):
            raise ConfigError("thresholds", thresholds, "a ContactThresholds or None")
        if thresholds.n_arm != robot.n_arm:
            raise ConfigError("thresholds", thresholds.n_arm, f"levels for {robot.n_arm} joints")
        self.detector = ContactDetector(thresholds)
        self.selector = TorqueSelector(robot.torque_limits)
        self.free_motion = FreeMotionLimiter(robot) if free_motion_limit else None
        if (
            isinstance(storage_capacity, bool)
            or not isinstance(storage_capacity, int)
            or storage_capacity < 1
        ):
            raise ConfigError("storage_capacity", storage_capacity, "an int >= 1 [entries]")
        self.storage = TorqueStorage(storage_capacity)
        self.diagnostics = Diagnostics()
        self._limits = robot.torque_limits
        self._nq, self._nv, self._n = robot.model.nq, robot.model.nv, robot.n_arm
        self._shapes = ((self._nq,), (self._nv,), (self._n,))
        self._input_bounds = np.concatenate(
            [
                np.full(self._nq, MAX_POSITION),
                np.full(self._nv, MAX_VELOCITY),
                np.full(2 * self._n, MAX_TORQUE),
            ]
        )
        self._base_fault: tuple[float, str] | None = None
        self._safe_tau = np.zeros(self._n)
        self._kernel = kernels.compiled
        self._task_polytope = self.kind == "polytope" and self.projection == "task"
        self._observer_ready = False
        self._logged: set[str] = set()
        self._clock0 = time.monotonic()
        self._rows: TorqueRows | None = None

    # -- base stabilizer ---------------------------------------------------------------------

    def base_tick(
        self, q: np.ndarray, tau_request: np.ndarray | None = None, t: float | None = None
    ) -> BaseUpdate:
        """Base stabilizer tick [0035]-[0044]: model at q, request optimized, both stored.

        Never raises: a fault is returned in :attr:`BaseUpdate.fault` and remembered, so the arm
        limiter falls back to the safe torque until a good tick arrives.
        """
        t0 = time.perf_counter()
        now = self._now(t)
        self.diagnostics.base_ticks += 1
        try:
            q = self.robot.check_configuration(q)
            request = None
            if tau_request is not None:
                request = np.asarray(tau_request, dtype=float)
                if request.shape != (self._n,) or not np.all(np.isfinite(request)):
                    request = None  # the model is still worth publishing
            state = self.robot.evaluate(q)
            model = self.modeler.build(state)
            limited = model.limited(self.limit_fraction)
            target_set = (
                limited
                if self.kind == "polytope"
                else inscribed_ellipsoid(limited, state.gravity_torques)
            )
            optimized = (
                None
                if request is None
                else self.optimizer.optimize(target_set, request, state.gravity_torques)
            )
        except SteadyArmError as e:
            reason = "input_invalid" if isinstance(e, ConfigError) else "no_allowable_set"
            self._base_fault = (now, reason)
            self._count(self.diagnostics.base_faults, reason, str(e))
            return BaseUpdate(now, None, None, reason, str(e), time.perf_counter() - t0)
        self._base_fault = None
        self.storage.put(StoredModel(now, state.q, model, model.base_set, optimized))
        return BaseUpdate(now, model, optimized, None, "", time.perf_counter() - t0)

    def receive_base_update(
        self, entry: StoredModel | None, fault: tuple[float, str] | None = None
    ) -> None:
        """Hand over a base-stabilizer result computed elsewhere (another thread or process).

        Args:
            entry: The stored model to publish, or None when that base tick failed.
            fault: ``(time [s], reason code)`` of a failed base tick; ignored with an entry.
        """
        if entry is not None:
            self.storage.put(entry)
            self._base_fault = None
        elif fault is not None:
            self._base_fault = fault

    # -- arm limiter -------------------------------------------------------------------------

    def arm_tick(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        tau_request: np.ndarray,
        tau_measured: np.ndarray,
        contact: bool | None = None,
        t: float | None = None,
        dt: float = 0.001,
    ) -> ArmCommand:
        """Arm limiter tick [0045]-[0058]. Never raises; always returns finite torques.

        Args:
            q: Configuration (nq,), Pinocchio order.
            dq: Velocity (nv,).
            tau_request: Requested arm torques (n_arm,) [N m].
            tau_measured: Arm torques that acted during the last tick (n_arm,) [N m].
            contact: The caller's contact state; None lets the observer decide.
            t: Time [s]; default: a monotonic clock.
            dt: Time since the previous arm tick [s].
        """
        try:
            return self._arm_tick(q, dq, tau_request, tau_measured, contact, t, dt)
        except Exception as e:  # a bug or an odd input must not stop the 1 kHz loop
            try:
                request = np.asarray(tau_request, dtype=float)
            except Exception:  # the safe path must not raise
                request = np.full(self._n, np.nan)
            return self._safe(request, "internal_error", f"{type(e).__name__}: {e}")

    def _arm_tick(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        tau_request: np.ndarray,
        tau_measured: np.ndarray,
        contact: bool | None,
        t: float | None,
        dt: float,
    ) -> ArmCommand:
        """The body of :meth:`arm_tick`; it may raise only on a bug or an unusable input."""
        self.diagnostics.arm_ticks += 1
        now = time.monotonic() - self._clock0 if t is None else float(t)
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        request = np.asarray(tau_request, dtype=float)
        measured = np.asarray(tau_measured, dtype=float)
        shape_q, shape_v, shape_arm = self._shapes
        ok_shapes = (
            q.shape == shape_q
            and dq.shape == shape_v
            and request.shape == shape_arm
            and measured.shape == shape_arm
        )
        sane = False
        if ok_shapes and self._kernel is not None:
            sane = self._kernel.tick_input_ok(self._input_bounds, q, dq, request, measured)
        elif ok_shapes:
            # one pass for NaN, Inf and absurd magnitudes (which would poison the observer):
            # every comparison with NaN is False
            x = np.concatenate((q, dq, request, measured))
            np.abs(x, out=x)
            sane = (
                bool((x <= self._input_bounds).all()) and abs(float(q[3:7] @ q[3:7]) - 1.0) < 1e-3
            )
        if not (sane and math.isfinite(dt) and dt > 0):
            return self._safe(request, "input_invalid", "bad tick input")
        # observer: contact from the torques that acted during the last tick
        if not self._observer_ready:
            self.observer.reset(q, dq)
            self._observer_ready = True
            residual = np.zeros(self._n)
        else:
            residual = self.observer.update_checked(q, dq, measured, dt)
        observed = self.detector.update(residual)
        selection = self.selector.select(observed, contact)
        entry = self.storage.latest()
        stale = entry is not None and now - entry.time > self.stale_after
        if self._base_fault is not None:
            return self._safe(
                request,
                "no_allowable_set",
                "last base tick had no allowable set",
                q=q,
                residual=residual,
                contact=selection.contact,
            )
        if entry is None:
            return self._safe(
                request,
                "no_model",
                "no base tick yet",
                q=q,
                residual=residual,
                contact=selection.contact,
            )
        if not (selection.adjust or stale):
            tau = self.selector.free_motion(request)
            if self.free_motion is not None:
                # clip first, then scale towards b_a (the torques that keep the arm from
                # accelerating)
                tau = self.free_motion.limit(
                    q, dq, tau, entry.base_set, self.limit_fraction, self.observer.last_dynamics
                ).tau
                # at high arm speed b_a itself can exceed the motors: they cannot give more
                tau = self.selector.free_motion(tau)
            self._safe_tau = tau
            return ArmCommand(
                tau,
                False,
                bool(np.any(tau != request)),
                None,
                request,
                tau,
                residual,
                math.nan,
                True,
                "free",
            )
        fraction = self.limit_fraction * (self.stale_fraction if stale else 1.0)
        terms = self.robot.arm_terms(q)
        g = terms.gravity_torques
        if self._rows is None:
            self._rows = TorqueRows(entry.base_set, self._limits)
        elif self._rows.base is not entry.base_set:
            self._rows = self._rows.rebase(entry.base_set)
        if self._task_polytope:
            fast = self._task_fast(terms, g, request, fraction, entry)
            if fast is not None:
                return self._contact_command(fast, selection.contact, request, residual, g, stale)
        A, b = self._rows.update(terms.ee_point, terms.com, terms.ee_jacobian, g, fraction)
        if self._rows.g_margin > 0.0:
            return self._safe(
                request,
                "no_allowable_set",
                "g(q) outside the model at this pose",
                q=q,
                residual=residual,
                contact=selection.contact,
                g=g,
            )
        adj = self._adjust(A, b, g, request, entry)
        return self._contact_command(adj, selection.contact, request, residual, g, stale)

    def _task_fast(
        self, terms: Any, g: np.ndarray, request: np.ndarray, fraction: float, entry: StoredModel
    ) -> Adjustment | None:
        """The task projection without building the rows; None to take the full path.

        The full path is taken when g(q) itself is not allowable (the safe fallback lives
        there) or when rounding leaves the answer a hair outside (its certified back-off).
        """
        assert self._rows is not None
        tau, s, margin, g_inside = self._rows.task_limit(
            terms.ee_point, terms.com, terms.ee_jacobian, g, request, fraction
        )
        if not g_inside or margin > 1e-9:
            return None
        if s >= 1.0:
            return Adjustment(request, request, False, True, 0, margin)
        coarse = None
        opt = entry.optimized
        if opt is not None and opt.tangent is not None:
            # coarse step [0056]: where the ray meets the stored tangent hyperplane
            coarse = opt.tangent.segment_point(g, request)
        return Adjustment(tau, tau if coarse is None else coarse, True, True, 0, margin)

    def _contact_command(
        self,
        adj: Adjustment,
        contact: bool,
        request: np.ndarray,
        residual: np.ndarray,
        g: np.ndarray,
        stale: bool,
    ) -> ArmCommand:
        """The in-contact (or stale) command for an adjustment, with diagnostics."""
        self.diagnostics.adjusted += adj.adjusted
        self.diagnostics.inexact += adj.adjusted and not adj.exact
        self._safe_tau = g  # clipped when used: most ticks never need it
        fault = None
        if stale:
            fault = "stale_model"
            self._count(self.diagnostics.faults, fault, "no base tick for too long")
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
        )

    def _adjust(
        self, A: np.ndarray, b: np.ndarray, g: np.ndarray, request: np.ndarray, entry: StoredModel
    ) -> Adjustment:
        if self.kind == "polytope":
            # only optima of this stance: their active rows index these rows
            stored = self.storage.nearest_optimum(request, base_set=entry.base_set)
            return self.adjuster.adjust(A, b, g, request, stored)
        ellipsoid = inscribed_ellipsoid(Polytope(A, b), g)
        m = ellipsoid.margin(request)
        if m <= 0.0:
            return Adjustment(request, request, False, True, 0, m)
        if self.projection == "task":
            d = request - g
            tau = g + min(1.0, ellipsoid.ray_limit(g, d)) * d
        else:
            tau = ellipsoid.project(request).point
        margin = ellipsoid.margin(tau)
        if margin > 1e-9:
            tau = g.copy()
            margin = ellipsoid.margin(tau)
        return Adjustment(tau, tau, True, True, 0, margin)

    # -- faults ------------------------------------------------------------------------------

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
        self._count(self.diagnostics.faults, reason, detail)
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
            tau.copy(), contact, True, reason, req, tau.copy(), res, math.nan, False, "safe"
        )

    def _count(self, table: dict[str, int], reason: str, detail: str) -> None:
        table[reason] = table.get(reason, 0) + 1
        if reason not in self._logged:
            self._logged.add(reason)
            LOG.warning("steadyarm fault %s: %s (logged once per episode)", reason, detail)

    def reset_episode(self) -> None:
        """Start a new episode: observer, detector and the once-per-episode log are reset."""
        self._observer_ready = False
        self.detector.reset()
        self._logged.clear()

    def _now(self, t: float | None) -> float:
        if t is None:
            return time.monotonic() - self._clock0
        return float(t)
