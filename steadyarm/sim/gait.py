"""A gait schedule for the simulated legs: feet that lift, move and land during a task.

A scenario's ``gait`` is a list of steps (YAML)::

    gait:
      - {foot: 2, start: 0.8, duration: 0.8, lift: 0.05, move: [0.1, 0, 0]}
      - {foot: 3, start: 1.8, duration: 0.8, lift: 0.05, move: [0.1, 0, 0]}
      - {foot: 1, start: 0.8, duration: 4.0, move: [0.1, 0, 0], shift: [0, 0.14, 0],
         shift_time: 1.2}                                              # a biped's step

``foot`` is an index into the robot's configured feet, ``start`` the task time the step begins
[s], ``duration`` its length [s], ``lift`` the apex height of the swing above the straight path
[m], ``move`` the foot's displacement from lift-off to touchdown, world axes [m]. Steps may not
overlap.

Each step has three phases: the foot unloads (the first :data:`UNLOAD_SHARE` of the step: the
legs' feed-forward moves the weight onto the other feet, the foot stays), swings (its leg's
joint targets follow a leg IK trajectory, :func:`~steadyarm.sim.leg_ik.move_feet`: the path
plus ``lift * 4 s (1 - s)`` up) and loads (the last :data:`UNLOAD_SHARE`: the feed-forward moves
back). For the whole step (without a ``shift``) the foot is not a support:
:meth:`GaitPlayer.in_contact` is what a contact estimate would report, and the runner gives it
to the controller's base tick.

A biped must first bring its centre of gravity over the sole it will stand on: a step's
``shift`` [m, world] moves the base by that much, every foot in place
(:func:`~steadyarm.sim.leg_ik.shift_base`), over the first ``shift_time`` [s] of the step, and
back over the last ``shift_time``, by ``move / n_feet`` less ``shift`` (as far as the feet's
centroid moved: a biped's base ends between its soles again); both feet are supports meanwhile.
The unload, swing and load phases above take the middle of the step, and only there is the
foot not a support. The shift must be slow: moving the centre of gravity with acceleration
``a`` at height ``h`` moves the centre of pressure by ``a h / g`` (0.14 m in 0.4 s is 5 m/s^2:
0.35 m on the G1, beyond its soles), so ``shift_time`` is about a second; and the joints must
move slower than their torque limit over the legs' damping (the G1's ankles: 35 N m over
150 N m s/rad, 0.23 rad/s), or they lag their targets and the sole rolls.

A stiff position-controlled leg cannot land gently where the ground is only known to a few
millimetres: 1 mm of the target below the ground is about 50 N on the G1's legs. A step with
``touchdown_force`` [N] > 0 lands softly: its swing ends at rest :data:`TOUCHDOWN_CLEARANCE`
above the landing place (height ``lift 16 s^2 (1 - s)^2`` plus the clearance, zero vertical
speed at lift-off and touchdown); in the load phase the landing leg's joint targets are its
measured joints (no stiffness: the leg acts by its feed-forward only) and the feed-forward adds
a push of ``touchdown_force`` down on the ground, so the foot comes down at the legs' damping
speed and touches with that force; over the shift back the leg's targets blend from its measured
joints to the planned ones (its stiffness ramps from 0 to full) while the push gives way to the
planned support forces. The measured joints are the ``q_measured`` the runner passes to
:meth:`GaitPlayer.targets`; without them the planned targets are used.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from steadyarm.errors import ConfigError
from steadyarm.robot import Robot
from steadyarm.sim.leg_ik import move_feet, shift_base
from steadyarm.validation import check_keys, finite_float, integer, mapping, vector3

UNLOAD_SHARE = 0.2
"""Share of a step spent unloading the foot before it lifts, and loading it after [-]."""
SWING_SAMPLES = 40
"""Leg IK samples along a swing; the joint targets are interpolated between them [-]."""
DEFAULT_SHIFT_TIME = 1.2
"""Time a step's ``shift`` takes, each way, when the step gives none [s]."""
TOUCHDOWN_CLEARANCE = 0.005
"""Height above its landing place at which a soft-landing swing ends, at rest [m]: more than
the few millimetres the base's tilt in single support moves the ground relative to the plan."""
STEP_KEYS = ("foot", "start", "duration", "lift", "move", "shift", "shift_time", "touchdown_force")


@dataclass(frozen=True)
class GaitStep:
    """One foot's step (see the module docstring).

    Attributes:
        foot: Index of the configured foot [-].
        start: Task time the step begins [s], >= 0.
        duration: Length of the step [s], > 0.
        lift: Apex of the swing above the straight path [m], >= 0.
        move: Displacement of the foot, world axes [m], (3,).
        shift: Displacement of the base over the stance before the foot unloads, world axes
            [m], (3,); after the foot lands the base moves by ``move / n_feet - shift``. Zero:
            none (the whole step is unload, swing, load).
        shift_time: Time the shift takes, and the shift back [s], > 0; less than half the
            step's duration.
        touchdown_force: Push of a soft landing [N], >= 0; 0: the swing lands on its
            position targets (see the module docstring).
    """

    foot: int
    start: float
    duration: float
    lift: float = 0.05
    move: tuple[float, float, float] = (0.1, 0.0, 0.0)
    shift: tuple[float, float, float] = (0.0, 0.0, 0.0)
    shift_time: float = DEFAULT_SHIFT_TIME
    touchdown_force: float = 0.0

    @property
    def soft(self) -> bool:
        """The step lands softly (``touchdown_force`` > 0)."""
        return self.touchdown_force > 0.0

    @property
    def shifts(self) -> bool:
        """The step moves the base over the stance first."""
        return any(v != 0.0 for v in self.shift)

    def foot_phase(self, t: float) -> float | None:
        """Where task time ``t`` [s] is in the foot's unload-swing-load part, in [0, 1).

        None outside it (before or after the step, or while the base shifts).
        """
        a = self.shift_time if self.shifts else 0.0
        t0 = self.start + a
        span = self.duration - 2.0 * a
        if not t0 <= t < t0 + span:
            return None
        return (t - t0) / span

    @property
    def end(self) -> float:
        """Task time the step ends [s]."""
        return self.start + self.duration


def parse_gait(raw: Any) -> tuple[GaitStep, ...]:
    """The ``gait`` list of a scenario, checked (non-overlapping steps in time order).

    Raises:
        ConfigError: A wrong key or value, or steps that overlap (the field names the step).
    """
    if raw is None:
        return ()
    if not isinstance(raw, list | tuple):
        raise ConfigError("gait", raw, "a list of steps {foot, start, duration, lift, move}")
    steps = []
    for i, item in enumerate(raw):
        where = f"gait[{i}]"
        item = mapping(where, item)
        check_keys(where, item, STEP_KEYS, required=("foot", "start", "duration"))
        steps.append(
            GaitStep(
                foot=integer(f"{where}.foot", item["foot"], minimum=0),
                start=finite_float(f"{where}.start", item["start"], nonneg=True),
                duration=finite_float(f"{where}.duration", item["duration"], positive=True),
                lift=finite_float(f"{where}.lift", item.get("lift", 0.05), nonneg=True),
                move=vector3(f"{where}.move", item.get("move", (0.1, 0.0, 0.0))),
                shift=vector3(f"{where}.shift", item.get("shift", (0.0, 0.0, 0.0))),
                shift_time=finite_float(
                    f"{where}.shift_time",
                    item.get("shift_time", DEFAULT_SHIFT_TIME),
                    positive=True,
                ),
                touchdown_force=finite_float(
                    f"{where}.touchdown_force", item.get("touchdown_force", 0.0), nonneg=True
                ),
            )
        )
        step = steps[-1]
        if step.shifts and 2.0 * step.shift_time >= step.duration:
            raise ConfigError(
                f"{where}.shift_time",
                step.shift_time,
                f"less than half the step ({step.duration} s)",
            )
    for i in range(1, len(steps)):
        if steps[i].start < steps[i - 1].end:
            raise ConfigError(f"gait[{i}].start", steps[i].start, "after the previous step ends")
    return tuple(steps)


def swing_offset(step: GaitStep, s: float) -> np.ndarray:
    """The swing foot's displacement at swing phase ``s`` in [0, 1], world [m], (3,).

    Along the path a smoothstep (``3 s^2 - 2 s^3``: the foot leaves and lands at rest), up a
    parabola ``lift * 4 s (1 - s)``; a soft-landing step (``touchdown_force`` > 0) goes up
    ``lift * 16 s^2 (1 - s)^2`` (at rest at both ends) plus :data:`TOUCHDOWN_CLEARANCE` along
    the smoothstep, so it ends at rest above its landing place.
    """
    s = float(np.clip(s, 0.0, 1.0))
    along = s * s * (3.0 - 2.0 * s)
    if step.soft:
        up = step.lift * 16.0 * s * s * (1.0 - s) ** 2 + TOUCHDOWN_CLEARANCE * along
    else:
        up = step.lift * 4.0 * s * (1.0 - s)
    return np.asarray(step.move) * along + np.array([0.0, 0.0, up])


def support_feedforward(robot: Robot, q: np.ndarray, support: np.ndarray) -> np.ndarray:
    """Joint torques that hold ``q`` with the weight on the ``support`` feet only, (nv-6,) [N m].

    The vertical forces of the supports are the minimum-norm solution of the three static
    equations vertical forces can meet (weight, moments about x and y at the centre of
    gravity), as :func:`~steadyarm.sim.stance.stance_feedforward` for every foot; a foot not in
    ``support`` carries nothing (its leg gets its gravity torques only).

    Args:
        robot: The robot.
        q: Configuration (Pinocchio order).
        support: Which feet carry weight, (n_feet,) bool.

    Returns:
        Torques of the joints in Pinocchio velocity order after the free-flyer [N m].
    """
    model = robot.model
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    com = pin.centerOfMass(model, data, q, False)
    points = robot.foot_points(data)
    p = points - com
    A = np.vstack([np.ones(len(p)), p[:, 1], -p[:, 0]])[:, support]
    fz = np.zeros(len(p))
    fz[support] = np.linalg.pinv(A) @ np.array([robot.mass * 9.81, 0.0, 0.0])
    g = pin.computeGeneralizedGravity(model, data, q).copy()
    J = robot.foot_point_jacobians(data, points)
    return np.asarray((g - J[:, 2, :].T @ fz)[6:])


@dataclass(frozen=True)
class _PlannedStep:
    step: GaitStep
    q_lift: np.ndarray  # the stance at lift-off (Pinocchio q), the base shifted if it shifts
    swing_q: np.ndarray  # (SWING_SAMPLES + 1, nq) along the swing
    ff_all: np.ndarray  # every foot a support, at lift-off [N m]
    ff_swing: np.ndarray  # the step's foot not a support [N m]
    ff_landed: np.ndarray  # every foot a support, after touchdown [N m]
    q_before: np.ndarray  # the stance before the shift (q_lift when none)
    ff_before: np.ndarray  # every foot a support, before the shift [N m]
    q_after: np.ndarray  # the stance after the shift back (landed when none)
    ff_after: np.ndarray  # every foot a support, after the shift back [N m]
    landed: np.ndarray  # the foot on its landing place (swing_q[-1] unless a soft landing)
    push: np.ndarray  # joint torques of a 1 N push of the foot down on the ground [N m / N]
    leg_q: np.ndarray  # configuration indices of the step's leg joints [-]


def _smooth(a: float) -> float:
    """Smoothstep of ``a`` clipped to [0, 1] [-]."""
    a = float(np.clip(a, 0.0, 1.0))
    return a * a * (3.0 - 2.0 * a)


class GaitPlayer:
    """Plays a gait on the simulated stance: joint targets, feed-forward and contact flags."""

    def __init__(self, robot: Robot, q_stand: np.ndarray, steps: Sequence[GaitStep]) -> None:
        """Plan every step from ``q_stand`` on (each from where the previous one landed).

        Raises:
            ConfigError: A step names a foot the robot does not have, or its swing is out of the
                leg's reach.
        """
        self.robot = robot
        self.steps = tuple(steps)
        n = len(robot.feet)
        q = robot.check_configuration(q_stand).copy()
        every = np.ones(n, dtype=bool)
        plans = []
        for i, step in enumerate(self.steps):
            if step.foot >= n:
                raise ConfigError(f"gait[{i}].foot", step.foot, f"a foot index below {n}")
            swing = every.copy()
            swing[step.foot] = False
            q_before = q
            if step.shifts:
                q = shift_base(robot, q, np.asarray(step.shift))
            samples = [q]
            for k in range(1, SWING_SAMPLES + 1):
                d = swing_offset(step, k / SWING_SAMPLES)
                samples.append(move_feet(robot, q, {step.foot: d}, q_guess=samples[-1]))
            traj = np.array(samples)
            landed = traj[-1]
            if step.soft:  # the swing ends above the ground; the stance after on it
                landed = move_feet(robot, q, {step.foot: np.asarray(step.move)}, q_guess=landed)
            back = np.asarray(step.move) / n - np.asarray(step.shift)
            after = shift_base(robot, landed, back) if step.shifts else landed
            plans.append(
                _PlannedStep(
                    step=step,
                    q_lift=q,
                    swing_q=traj,
                    ff_all=support_feedforward(robot, q, every),
                    ff_swing=support_feedforward(robot, q, swing),
                    ff_landed=support_feedforward(robot, landed, every),
                    q_before=q_before,
                    ff_before=support_feedforward(robot, q_before, every),
                    q_after=after,
                    ff_after=support_feedforward(robot, after, every),
                    landed=landed,
                    push=_push_torques(robot, landed, step.foot),
                    leg_q=_leg_q_indices(robot, step.foot),
                )
            )
            q = after
        self._plans = plans
        self.q_stand = robot.check_configuration(q_stand).copy()

    def _active(self, t: float) -> _PlannedStep | None:
        for plan in self._plans:
            if plan.step.start <= t < plan.step.end:
                return plan
        return None

    def in_contact(self, t: float) -> np.ndarray:
        """Which feet are supports at task time ``t`` [s], (n_feet,) bool."""
        out = np.ones(len(self.robot.feet), dtype=bool)
        plan = self._active(t)
        if plan is not None and plan.step.foot_phase(t) is not None:
            out[plan.step.foot] = False
        return out

    def targets(
        self, t: float, q_measured: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Stance joint targets (Pinocchio q) and leg feed-forward (nv-6,) at task time ``t``.

        The feed-forward is None before the first step (the stance controller keeps its own).

        Args:
            t: Task time [s].
            q_measured: The simulated robot's configuration now (Pinocchio q); a soft landing's
                leg follows it (module docstring). None: planned targets only.
        """
        if not self._plans or t < self._plans[0].step.start:
            return self.q_stand, None
        plan = self._active(t)
        if plan is None:  # between steps or after the last: stand where the last one landed
            done = [p for p in self._plans if p.step.end <= t]
            last = done[-1]
            return last.q_after, last.ff_after
        q, ff, stiffness, push = self._planned(plan, t)
        if plan.step.soft and q_measured is not None and stiffness < 1.0:
            idx = plan.leg_q
            q = q.copy()
            q[idx] = (1.0 - stiffness) * np.asarray(q_measured)[idx] + stiffness * q[idx]
        if push > 0.0:
            ff = ff + push * plan.push
        return q, ff

    def _planned(self, plan: _PlannedStep, t: float) -> tuple[np.ndarray, np.ndarray, float, float]:
        """Planned targets and feed-forward in a step, the landing leg's stiffness, its push.

        The stiffness is the share of the landing leg's planned targets (1: the PD as
        planned, 0: its measured joints) [-]; the push is down on the ground [N].
        """
        step = plan.step
        force = step.touchdown_force
        phase = step.foot_phase(t)
        if phase is None:  # the base shifting over the stance (t early in the step) or back
            a = (t - step.start) / step.shift_time
            if a < 1.0:
                w = _smooth(a)
                q = (1 - w) * plan.q_before + w * plan.q_lift
                return q, (1 - w) * plan.ff_before + w * plan.ff_all, 1.0, 0.0
            w = _smooth((t - (step.end - step.shift_time)) / step.shift_time)
            q = (1 - w) * plan.landed + w * plan.q_after
            ff = (1 - w) * plan.ff_landed + w * plan.ff_after
            return q, ff, (w if step.soft else 1.0), (1 - w) * force
        if phase < UNLOAD_SHARE:
            a = phase / UNLOAD_SHARE
            return plan.q_lift, (1 - a) * plan.ff_all + a * plan.ff_swing, 1.0, 0.0
        if phase > 1.0 - UNLOAD_SHARE:
            a = (phase - (1.0 - UNLOAD_SHARE)) / UNLOAD_SHARE
            ff = (1 - a) * plan.ff_swing + a * plan.ff_landed
            if step.soft:  # the leg compliant, pushed down: it lands at the legs' damping speed
                return plan.swing_q[-1], ff, 0.0, _smooth(2.0 * a) * force
            return plan.swing_q[-1], ff, 1.0, 0.0
        s = (phase - UNLOAD_SHARE) / (1.0 - 2 * UNLOAD_SHARE)
        x = s * SWING_SAMPLES
        k = min(int(x), SWING_SAMPLES - 1)
        w = x - k
        q = (1 - w) * plan.swing_q[k] + w * plan.swing_q[k + 1]
        return q, plan.ff_swing, 1.0, 0.0


def _leg_q_indices(robot: Robot, foot: int) -> np.ndarray:
    """Configuration indices of the joints of ``foot``'s leg [-]."""
    model = robot.model
    out: list[int] = []
    jid = model.frames[robot.feet[foot].frame_id].parentJoint
    while jid > 1:
        j = model.joints[jid]
        out.extend(range(j.idx_q, j.idx_q + j.nq))
        jid = model.parents[jid]
    return np.array(sorted(out), dtype=int)


def _push_torques(robot: Robot, q: np.ndarray, foot: int) -> np.ndarray:
    """Joint torques (nv-6,) that push foot ``foot``'s contact point 1 N down at ``q`` [N m/N].

    The ground's reaction is 1 N up: ``-J_z^T`` (the sign of :func:`support_feedforward`).
    """
    model = robot.model
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    J = robot.foot_point_jacobians(data, robot.foot_points(data))
    return np.asarray(-J[foot, 2, 6:])
