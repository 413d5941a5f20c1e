r"""Contact levels scaled to the robot: the smallest external torque that matters to its base.

The contact detector must put the limiter on its contact path before an external contact can
push the sent torques out of the torque-limit model. The external torque a contact force
:math:`F` at the end effector puts on the arm joints is :math:`J^T F` (``J`` the end-effector
point Jacobian, arm columns), and the force that matters along a world direction :math:`d` is the
model's limit along it, :math:`F_d` (``max_ee_force``: the base's or, where they bind first, the
actuators'). The rule, at the robot's default pose and a reference stance
(:data:`REFERENCE_FRICTION`, no minimum normal force):

.. math::

    t_{d,j} = |(J^T d)_j|\,F_d, \qquad
    c = \alpha\,\min_{d \in D}\ \max_j \frac{t_{d,j}}{\tau_{max,j}}, \qquad
    \theta_j = \max(c\,\tau_{max,j},\ k_n\,\nu_j),

with :math:`D` the 18 world directions of the axes and the diagonals between two axes,
:math:`\alpha` = :data:`DETECTION_FRACTION`, :math:`\tau_{max}` the actuator limits,
:math:`\nu` the observer's noise (the robot YAML's ``observer_noise``, 0 when not given) and
:math:`k_n` = :data:`NOISE_MARGIN`. The levels are proportional to each joint's torque limit
(a 5 N m wrist gets a fifth of a 25 N m shoulder's level), and scaled so that a contact along
any direction of :math:`D` at :math:`\alpha` of the limit puts at least one joint over its
level. Where the noise floor raises a level, the guarantee is weaker; the derivation reports, per
direction, the share of the limit at which a contact is detected
(:attr:`ContactLevelDerivation.detected_at`). Levels named in the robot YAML
(``contact_levels``) or in the limiter's parameters replace the derived ones joint by joint.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from steadyarm.errors import ConfigError, InfeasibleBaseError
from steadyarm.limiter.observers.contact_detector import (
    OFF_TICKS,
    ON_TICKS,
    RELEASE_RATIO,
    ContactLevels,
    ContactThresholds,
)
from steadyarm.params import StanceParams
from steadyarm.robot.robot import Robot
from steadyarm.stabilizer.torque_modeler import torque_limit_model

DETECTION_FRACTION = 0.25
r"""Share of the model's limit at which a contact must be detected, :math:`\alpha` [-].

It leaves 0.85 - 0.25 = 0.6 of the limit (the default ``limit_fraction`` less this) for the
observer's lag and the debounce; much lower levels reach the observer's free-motion noise (up to
2 N m on the b1-z1's arm in a fast swing)."""
NOISE_MARGIN = 3.0
"""No level below this many times the observer's noise on its joint, :math:`k_n` [-]."""
REFERENCE_FRICTION = 0.5
"""Friction coefficient of the stance the levels are derived for [-] (the detector is built
before any stance is known; a lower friction gives lower limits, hence lower levels)."""


def _directions() -> np.ndarray:
    """The 18 unit world directions: axes and diagonals between two axes, shape (18, 3)."""
    out = [
        np.array(v, dtype=float) / np.linalg.norm(v)
        for v in itertools.product((-1, 0, 1), repeat=3)
        if 0 < np.count_nonzero(v) <= 2
    ]
    arr = np.array(out)
    arr.setflags(write=False)
    return arr


DIRECTIONS = _directions()
"""The directions :math:`D` the levels are checked along (world axes) [-], shape (18, 3)."""


@dataclass(frozen=True, eq=False)
class ContactLevelDerivation:
    """The derived contact levels of a robot and the evidence behind them.

    Attributes:
        thresholds: The detector's levels (derived, then the overrides applied).
        derived_on: The derived contact levels before overrides, shape (n_arm,) [N m].
        scale: :math:`c`, derived level per N m of torque limit [-].
        limit_N: The model's end-effector force limit along each of :data:`DIRECTIONS` at the
            default pose and the reference stance, shape (18,) [N].
        detected_at: Per direction, the share of that limit at which a contact along it puts
            a joint over its final level, shape (18,) [-]; ``inf`` where no joint sees it.
        overridden: Names of the joints whose level was given, not derived.
    """

    thresholds: ContactThresholds
    derived_on: np.ndarray
    scale: float
    limit_N: np.ndarray
    detected_at: np.ndarray
    overridden: tuple[str, ...]

    @property
    def worst_detected_at(self) -> float:
        """Largest share of the limit at which a contact is detected, over :data:`DIRECTIONS`."""
        return float(np.max(self.detected_at))


def noise_levels(robot: Robot) -> np.ndarray:
    """The observer noise of the robot YAML per arm joint, shape (n_arm,) [N m]; 0 if not given."""
    noise = robot.config.observer_noise
    if noise is None:
        return np.zeros(robot.n_arm)
    if isinstance(noise, Mapping):
        return np.array([float(noise.get(j, 0.0)) for j in robot.arm_joints])
    return np.full(robot.n_arm, float(noise))


def derive_contact_levels(
    robot: Robot, overrides: ContactLevels | None = None
) -> ContactLevelDerivation:
    """Contact levels of ``robot`` by the module's rule, the robot YAML's and ``overrides`` on top.

    Args:
        robot: The robot; its default pose, torque limits, ``observer_noise`` and
            ``contact_levels`` are used.
        overrides: Levels by joint name that replace the derived (and the YAML's) ones, and the
            debounce counts; None for none.

    Returns:
        The levels, release levels at :data:`RELEASE_RATIO` of them, and the evidence.

    Raises:
        ConfigError: An override names a joint that is not an arm joint, or the base cannot
            hold the unloaded arm at the default pose and a joint has no level given.
    """
    given: dict[str, float] = dict(robot.config.contact_levels)
    on_ticks, off_ticks = ON_TICKS, OFF_TICKS
    if overrides is not None:
        given.update(overrides.contact_on)
        on_ticks, off_ticks = overrides.on_ticks, overrides.off_ticks
    unknown = sorted(set(given) - set(robot.arm_joints))
    if unknown:
        raise ConfigError("contact_levels", unknown, f"arm joint names {list(robot.arm_joints)}")
    tau_max = np.asarray(robot.torque_limits, dtype=float)
    try:
        model = torque_limit_model(
            robot, robot.pose(), StanceParams(REFERENCE_FRICTION, min_normal_force=0.0)
        )
    except InfeasibleBaseError as e:
        if set(given) == set(robot.arm_joints):
            model = None
        else:
            raise ConfigError(
                "contact_levels",
                sorted(given),
                f"a level for every arm joint: at the default pose {e}",
            ) from e
    if model is None:
        limit = np.full(len(DIRECTIONS), np.nan)
        torque = np.full((len(DIRECTIONS), robot.n_arm), np.nan)
        scale = float("nan")
        derived = np.full(robot.n_arm, np.nan)
    else:
        J = model.state.ee_jacobian[:3]  # (3, n_arm): linear rows, world axes
        limit = np.array([model.max_ee_force(d) for d in DIRECTIONS])
        torque = np.abs(DIRECTIONS @ J) * limit[:, None]  # t_dj, (18, n_arm) [N m]
        scale = DETECTION_FRACTION * float(np.min(np.max(torque / tau_max, axis=1)))
        derived = np.maximum(scale * tau_max, NOISE_MARGIN * noise_levels(robot))
    on = derived.copy()
    for k, name in enumerate(robot.arm_joints):
        if name in given:
            on[k] = given[name]
    thresholds = ContactThresholds(
        contact_on=on, contact_off=RELEASE_RATIO * on, on_ticks=on_ticks, off_ticks=off_ticks
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        share = np.where(torque > 0, on / torque, np.inf)  # share of the limit to reach a level
    detected = np.min(share, axis=1)
    for a in (derived, limit, detected):
        a.setflags(write=False)
    return ContactLevelDerivation(
        thresholds=thresholds,
        derived_on=derived,
        scale=scale,
        limit_N=limit,
        detected_at=detected,
        overridden=tuple(j for j in robot.arm_joints if j in given),
    )
