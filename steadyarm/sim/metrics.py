"""What a simulation run did to the base, from a recorded :class:`Trace` (``steadyarm.sim/1``).

The trace is recorded by the runner from MuJoCo's state, contacts and constraints, which the
controller never sees; :func:`compute_metrics` is a pure function of it, so it can be checked on
synthetic traces.

Definitions (all from the end of settling on, task time ``t >= 0``):

* foot lift: the gap under a foot geom's lowest point, along its ground's normal (on a slope,
  from the tilted floor; on a step, from the step's top; negative while it sinks into the soft
  floor); a foot in swing (a gait, NaN in the trace) is left out while it swings;
  tilt: the angle between the base's z axis now and at the end of settling (on a slope: from
  the tilted start); foot slip: travel along the ground of the material point at the bottom of
  each foot geom while it is a support.
* tipped: tilt above :data:`TIP_TILT_DEG`, or the simulation went unstable.
* failed: tipped, or slip above :data:`MAX_SLIP`, or lift above :data:`MAX_LIFT`.
* contact reached: a contact task's end effector pushed on its object with more than
  :data:`CONTACT_FORCE` on at least one tick (None for a free-motion task).
* verdict: ``"failed"`` when the base failed; else ``"no contact"`` when a contact task never
  reached its contact (a hand that stopped short of the wall held nothing); else ``"held"``.
* foot load: the normal forces on the configured feet only (their contact geoms; the scene keeps
  the robot's other geoms off the floor, :mod:`steadyarm.sim.contact_settings`), and only on
  the ticks each is a support (a foot in swing carries nothing by design).
* end-effector force: the force the robot exerts on the task's objects (wall, table, handle,
  obstacle, payload), world axes. Its direction is the mean direction while in contact; the
  quasi-static limit along it is the torque-limit model's ``max_ee_force`` at the start pose
  (the mean is taken up to the first failure, if any);
  the sustained force is the mean of its component along that direction over the last
  :data:`HOLD_WINDOW` seconds.
* contact detection delay: from the first true contact (force above :data:`CONTACT_FORCE`) to
  the first tick the controller reported contact; false detections: rising edges of the
  controller's contact flag with no true contact in the :data:`FALSE_CONTACT_WINDOW` before.
* friction used: the largest ratio, over time, of the feet's summed tangential (friction) force
  magnitudes to their summed normal force (while they carry at least
  :data:`FRICTION_MIN_NORMAL`). With one coefficient on every foot it cannot exceed the floor's:
  at the floor's coefficient every foot slides.
* model violations: arm ticks whose sent torque is outside the current torque-limit model by
  more than :data:`VIOLATION_MARGIN` (the polytope's signed margin).
* undetected contact violations: model violations on ticks with a true contact that the
  controller had not detected (the contact pushed the torques out before the limiter was on its
  contact path); the longest run of them [ms] should not exceed the detection delay.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

SCHEMA = "steadyarm.sim/1"
TIP_TILT_DEG = 10.0
"""Tilt above which the base counts as tipped [deg]."""
MAX_SLIP = 0.02
"""Foot slip above which a run fails [m]."""
MAX_LIFT = 0.01
"""Foot lift above which a run fails [m]."""
VERDICTS = ("held", "failed", "no contact")
"""Values of :attr:`RunMetrics.verdict`."""
CONTACT_FORCE = 2.0
"""End-effector force above which the hand is truly in contact [N]."""
FALSE_CONTACT_WINDOW = 0.1
"""A detection with no true contact this long before it is false [s]."""
HOLD_WINDOW = 0.5
"""Window at the end of the run over which the sustained force is averaged [s]."""
FRICTION_MIN_NORMAL = 10.0
"""Below this summed normal force on the feet the friction used is not evaluated [N]."""
VIOLATION_MARGIN = 1e-9
"""Margin beyond which a sent torque violates the model [-] (the polytope's margin units)."""


@dataclass(frozen=True)
class Trace:
    """Time series of one run, one sample per arm tick.

    Attributes:
        t: Task time, 0 at the end of settling [s], shape (n,).
        tilt_deg: Base tilt since the end of settling [deg], (n,).
        foot_gap: Gap under each foot [m], (n, n_feet).
        foot_slip: Horizontal slip of each foot since the end of settling [m], (n, n_feet).
        foot_normal: Normal force on each foot [N], (n, n_feet).
        ee_force: Force the end effector exerts on the world, world axes [N], (n, 3).
        limit_along_task: Quasi-static limit along the task's nominal direction from the model
            the controller holds [N], (n,); NaN without a model.
        true_contact: End-effector force above :data:`CONTACT_FORCE`, (n,).
        detected_contact: The controller's contact flag, (n,).
        adjusted: The controller limited the request, (n,).
        tau_requested: Requested arm torques [N m], (n, n_arm).
        tau_sent: Sent arm torques [N m], (n, n_arm).
        tau_coarse: Coarse (hyperplane) step [N m], (n, n_arm); NaN when none.
        residual: Filtered external torque estimate [N m], (n, n_arm).
        model_margin: Polytope margin of the sent torque in the current model [-], (n,).
        com_xy: Centre of gravity over the floor [m], (n, 2).
        ee_xyz: End-effector point [m], (n, 3).
        foot_tangential: Tangential (friction) force on each foot [N], (n, n_feet); None when
            not recorded.
        flagged: The controller flagged a fault on the tick (``ArmCommand.fault``), (n,); None
            when not recorded.
        limit_scale: Share of the request the controller kept (``ArmCommand.scale``) [-],
            (n,); None when not recorded.
        limit_fraction: Share of the base's limit a contact tick allowed (``ArmCommand.
            fraction``; NaN in free motion and with the limiter off) [-], (n,); None when not
            recorded.
        unstable: MuJoCo reported a bad acceleration (the run blew up).
        sim_time: Simulated time, settling included [s].
        wall_time: Wall-clock time of the run [s].
    """

    t: np.ndarray
    tilt_deg: np.ndarray
    foot_gap: np.ndarray
    foot_slip: np.ndarray
    foot_normal: np.ndarray
    ee_force: np.ndarray
    limit_along_task: np.ndarray
    true_contact: np.ndarray
    detected_contact: np.ndarray
    adjusted: np.ndarray
    tau_requested: np.ndarray
    tau_sent: np.ndarray
    tau_coarse: np.ndarray
    residual: np.ndarray
    model_margin: np.ndarray
    com_xy: np.ndarray
    ee_xyz: np.ndarray
    foot_tangential: np.ndarray | None = None
    flagged: np.ndarray | None = None
    limit_scale: np.ndarray | None = None
    limit_fraction: np.ndarray | None = None
    unstable: bool = False
    sim_time: float = 0.0
    wall_time: float = 0.0


@dataclass(frozen=True)
class RunMetrics:
    """Summary of one run (the JSON ``metrics`` object; see the module docstring).

    Attributes:
        tipped: Tilt above :data:`TIP_TILT_DEG` or unstable.
        failed: Tipped, slipped more than :data:`MAX_SLIP` or lifted more than :data:`MAX_LIFT`.
        failure: Reasons (``tip``, ``slip``, ``lift``, ``unstable``), empty when it held.
        max_tilt_deg: Largest base tilt [deg].
        max_foot_lift_m: Largest gap under a foot, >= 0 [m].
        max_foot_slip_m: Largest foot slip [m].
        min_foot_normal_force_N: Smallest normal force on a configured foot (the configured
            contacts only) [N].
        max_friction_used: Largest summed tangential / summed normal force on the feet [-];
            NaN when the trace has no tangential forces.
        peak_ee_force_N: Largest end-effector force magnitude [N].
        mean_ee_force_N: Mean magnitude while in contact [N]; 0 without contact.
        sustained_ee_force_N: Mean component along ``ee_force_direction`` over the last
            :data:`HOLD_WINDOW` [N].
        ee_force_direction: Unit mean direction of the force in contact (the task's nominal
            direction without contact), world axes.
        quasi_static_limit_N: The model's limit along that direction at the start [N].
        limit_fraction_used: ``sustained_ee_force_N / quasi_static_limit_N`` [-].
        peak_limit_fraction: ``peak_ee_force_N / quasi_static_limit_N`` [-].
        contact_detection_delay_ms: First detection after the first true contact [ms]; None
            when either never happened.
        false_contact_detections: Detections with no true contact shortly before [-].
        ticks: Arm ticks evaluated [-].
        ticks_adjusted: Ticks on which the request was limited [-].
        model_violations: Ticks on which the sent torque was outside the model [-].
        undetected_contact_violations: Model violations in a true contact not yet detected [-].
        longest_undetected_contact_violation_ms: Longest run of them [ms]; 0 for none.
        sim_time_s: Simulated time [s].
        wall_time_s: Wall-clock time [s].
        real_time_factor: Simulated per wall-clock time [-].
        contact_task: The task is meant to touch something (False: free motion).
        contact_reached: A contact task's end effector touched its object (force above
            :data:`CONTACT_FORCE` on a tick); None for a free-motion task.
        verdict: ``"held"``, ``"failed"`` (the base failed) or ``"no contact"`` (a contact task
            whose end effector never reached its contact, the base held).
    """

    tipped: bool
    failed: bool
    failure: tuple[str, ...]
    max_tilt_deg: float
    max_foot_lift_m: float
    max_foot_slip_m: float
    min_foot_normal_force_N: float
    max_friction_used: float
    peak_ee_force_N: float
    mean_ee_force_N: float
    sustained_ee_force_N: float
    ee_force_direction: tuple[float, float, float]
    quasi_static_limit_N: float
    limit_fraction_used: float
    peak_limit_fraction: float
    contact_detection_delay_ms: float | None
    false_contact_detections: int
    ticks: int
    ticks_adjusted: int
    model_violations: int
    sim_time_s: float
    wall_time_s: float
    real_time_factor: float
    contact_task: bool = True
    contact_reached: bool | None = None
    verdict: str = "held"
    undetected_contact_violations: int = 0
    longest_undetected_contact_violation_ms: float = 0.0

    def to_json(self) -> dict[str, Any]:
        """The metrics as a JSON-ready dict (NaN and infinities become None)."""
        return {k: _clean(v) for k, v in asdict(self).items()}


def _clean(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, tuple | list):
        return [_clean(x) for x in v]
    if isinstance(v, np.bool_ | np.integer | np.floating):
        return _clean(v.item())
    return v


def compute_metrics(
    trace: Trace,
    nominal_direction: np.ndarray,
    limit_along: Callable[[np.ndarray], float] | None = None,
    *,
    contact_task: bool = True,
) -> RunMetrics:
    """Summarise a run.

    Args:
        trace: The recorded run.
        nominal_direction: The task's direction, used when there was no contact [-], (3,).
        limit_along: The quasi-static limit [N] along a unit world direction (e.g. the start
            model's ``max_ee_force``); None takes the trace's ``limit_along_task`` at the first
            sample (along the nominal direction).
        contact_task: The task is meant to touch something; a run that never did is
            reported ``"no contact"``. False for free motion (``fast-swing``).

    Returns:
        The metrics.
    """
    keep = trace.t >= 0
    n = int(keep.sum())
    base = _base_summary(trace, keep)
    force = _force_summary(trace, keep, base.bad, nominal_direction)
    d = force.direction
    if limit_along is not None:
        lim = float(limit_along(d))
    else:
        limits = trace.limit_along_task[keep]
        finite = limits[np.isfinite(limits)]
        lim = float(finite[0]) if finite.size else math.nan
    delay, false = _contact_detection(
        trace.t[keep], trace.true_contact[keep], trace.detected_contact[keep]
    )
    margin = trace.model_margin[keep]
    outside = np.nan_to_num(margin, nan=-1.0) > VIOLATION_MARGIN
    violations = int(np.sum(outside))
    undetected = outside & trace.true_contact[keep] & ~trace.detected_contact[keep]
    rtf = trace.sim_time / trace.wall_time if trace.wall_time > 0 else math.inf
    reached = bool(trace.true_contact[keep].any()) if contact_task else None
    verdict = "failed" if base.failure else ("no contact" if reached is False else "held")
    return RunMetrics(
        tipped=bool(base.tipped),
        failed=bool(base.failure),
        failure=base.failure,
        max_tilt_deg=base.max_tilt,
        max_foot_lift_m=base.max_lift,
        max_foot_slip_m=base.max_slip,
        min_foot_normal_force_N=base.min_normal,
        max_friction_used=base.friction_used,
        peak_ee_force_N=force.peak,
        mean_ee_force_N=force.mean_magnitude,
        sustained_ee_force_N=force.sustained,
        ee_force_direction=(float(d[0]), float(d[1]), float(d[2])),
        quasi_static_limit_N=lim,
        limit_fraction_used=float(force.sustained / lim if lim > 0 else math.nan),
        peak_limit_fraction=float(force.peak / lim if lim > 0 else math.nan),
        contact_detection_delay_ms=delay,
        false_contact_detections=false,
        ticks=n,
        ticks_adjusted=int(trace.adjusted[keep].sum()),
        model_violations=violations,
        sim_time_s=float(trace.sim_time),
        wall_time_s=float(trace.wall_time),
        real_time_factor=float(rtf),
        contact_task=bool(contact_task),
        contact_reached=reached,
        verdict=verdict,
        undetected_contact_violations=int(undetected.sum()),
        longest_undetected_contact_violation_ms=_longest_run_ms(trace.t[keep], undetected),
    )


def _longest_run_ms(t: np.ndarray, flags: np.ndarray) -> float:
    """Longest run of consecutive set ``flags`` as time [ms] (one sample = one tick); 0 if none."""
    if not flags.any():
        return 0.0
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    edges = np.diff(np.concatenate([[0], flags.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return 1e3 * dt * float(np.max(ends - starts))


@dataclass(frozen=True)
class _BaseSummary:
    """What the run did to the base (see :class:`RunMetrics`); ``bad``: failed samples (n,)."""

    max_tilt: float
    max_lift: float
    max_slip: float
    min_normal: float
    friction_used: float
    tipped: bool
    failure: tuple[str, ...]
    bad: np.ndarray


def _base_summary(trace: Trace, keep: np.ndarray) -> _BaseSummary:
    n = int(keep.sum())
    tilt = trace.tilt_deg[keep]
    gap = trace.foot_gap[keep]
    slip = trace.foot_slip[keep]
    normal = trace.foot_normal[keep]
    max_tilt = float(tilt.max()) if n else 0.0
    swing = np.isnan(gap)  # a foot in swing: no lift to measure, no load expected
    gap = np.where(swing, -np.inf, gap)
    max_lift = float(max(0.0, gap.max())) if n else 0.0
    max_slip = float(slip.max()) if n else 0.0
    friction_used = math.nan
    if trace.foot_tangential is not None and n:
        total_t = trace.foot_tangential[keep].sum(axis=1)
        total_n = normal.sum(axis=1)
        loaded = total_n >= FRICTION_MIN_NORMAL
        if loaded.any():
            friction_used = float(np.max(total_t[loaded] / total_n[loaded]))
    failure = []
    if trace.unstable:
        failure.append("unstable")
    if max_tilt > TIP_TILT_DEG:
        failure.append("tip")
    if max_slip > MAX_SLIP:
        failure.append("slip")
    if max_lift > MAX_LIFT:
        failure.append("lift")
    bad = (
        (tilt > TIP_TILT_DEG) | (slip.max(axis=1) > MAX_SLIP) | (gap.max(axis=1) > MAX_LIFT)
        if n
        else np.zeros(0, dtype=bool)
    )
    return _BaseSummary(
        max_tilt=max_tilt,
        max_lift=max_lift,
        max_slip=max_slip,
        min_normal=float(np.where(swing, np.inf, normal).min()) if n else math.nan,
        friction_used=friction_used,
        tipped=bool(max_tilt > TIP_TILT_DEG or trace.unstable),
        failure=tuple(failure),
        bad=bad,
    )


@dataclass(frozen=True)
class _ForceSummary:
    """The end-effector force of the run (see :class:`RunMetrics`); ``direction`` unit (3,)."""

    direction: np.ndarray
    peak: float
    mean_magnitude: float
    sustained: float


def _force_summary(
    trace: Trace, keep: np.ndarray, bad: np.ndarray, nominal_direction: np.ndarray
) -> _ForceSummary:
    n = int(keep.sum())
    t = trace.t[keep]
    F = trace.ee_force[keep]
    true = trace.true_contact[keep]
    mag = np.linalg.norm(F, axis=1) if n else np.zeros(0)
    # the force that mattered: in contact, up to the first failure (after it the robot may
    # hang on the handle or fall against the wall in any direction)
    upto = np.arange(n) <= (int(np.argmax(bad)) if bad.any() else n)
    if (true & upto).any():
        mean_f = F[true & upto].mean(axis=0)
        norm = np.linalg.norm(mean_f)
        d = mean_f / norm if norm > 1e-9 else np.asarray(nominal_direction, dtype=float)
        mean_mag = float(mag[true].mean())
    else:
        d = np.asarray(nominal_direction, dtype=float)
        mean_mag = 0.0
    d = d / np.linalg.norm(d)
    hold = t >= (t[-1] - HOLD_WINDOW) if n else np.zeros(0, dtype=bool)
    sustained = float((F[hold] @ d).mean()) if hold.any() else 0.0
    peak = float(mag.max()) if n else 0.0
    return _ForceSummary(direction=d, peak=peak, mean_magnitude=mean_mag, sustained=sustained)


def _contact_detection(
    t: np.ndarray, true: np.ndarray, det: np.ndarray
) -> tuple[float | None, int]:
    """Detection delay after the first true contact [ms] (None: none) and false detections."""
    n = len(t)
    delay = None
    if true.any() and det.any():
        k_true = int(np.argmax(true))
        later = np.flatnonzero(det & (np.arange(n) >= k_true))
        if later.size:
            delay = 1e3 * float(t[later[0]] - t[k_true])
    rises = np.flatnonzero(det & ~np.concatenate([[False], det[:-1]])) if n else np.zeros(0, int)
    false = 0
    for k in rises:
        window = (t >= t[k] - FALSE_CONTACT_WINDOW) & (t <= t[k])
        if not true[window].any():
            false += 1
    return delay, false
