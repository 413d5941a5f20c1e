"""A stiff standing controller for the simulated legs; the arm is held by PD + gravity compensation.

The legs stand for the real robot's locomotion controller, which steadyarm does not replace: a
joint PD about the standing pose plus the torques that hold the standing pose in static contact.
The other non-leg joints (a gripper) are held by a PD plus gravity compensation; the arm too,
unless another controller drives it (``hold_arm=False``).

Gains (``NOTES.md``): by default legs kp 5000 N m/rad, kv 150 N m s/rad with 0.05 kg m^2
armature (:class:`~steadyarm.sim.scene.SceneOptions`). With these the base fails within a few
percent of the quasi-static limit; the Menagerie's kp 500 legs give way long before (the legs,
not the contacts, fail). Both are presets (:data:`STANCE_GAIN_PRESETS`), chosen per scenario
(YAML ``stance_gains``, :func:`stance_gains`).

The damping is not computed as a torque: the controller adds ``kv`` to MuJoCo's joint damping
(``model.dof_damping``) of the joints it holds, which the ``implicitfast`` integrator treats
implicitly. As an explicit torque, kv = 150 on Spot's 0.35 kg lower leg is unstable at 1 kHz
(kv dt / (I + armature) = 150 * 0.001 / 0.065 = 2.3 > 2); the Menagerie does the same through
its position actuators' ``kv``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
import pinocchio as pin

from steadyarm.errors import ConfigError
from steadyarm.sim.scene import Scene


@dataclass(frozen=True)
class StanceGains:
    """Joint PD gains of the stance controller.

    Attributes:
        leg_kp: Leg stiffness [N m/rad].
        leg_kv: Leg damping [N m s/rad].
        arm_kp: Arm (and other non-leg joints) stiffness [N m/rad].
        arm_kv: Arm damping [N m s/rad].
    """

    leg_kp: float = 5000.0
    leg_kv: float = 150.0
    arm_kp: float = 200.0
    arm_kv: float = 5.0

    def __post_init__(self) -> None:
        for name in ("leg_kp", "leg_kv", "arm_kp", "arm_kv"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ConfigError(name, value, "a finite gain >= 0")


STANCE_GAIN_PRESETS: Mapping[str, StanceGains] = MappingProxyType(
    {
        "stiff": StanceGains(),
        "menagerie": StanceGains(leg_kp=500.0, leg_kv=40.0),
    }
)
"""Named stance gains: ``stiff`` (the default, kp 5000 / kv 150 on the legs) and ``menagerie``
(the stock MuJoCo Menagerie Spot position actuators, kp 500 / kv 40)."""

GAIN_KEYS = ("preset", "leg_kp", "leg_kv", "arm_kp", "arm_kv")


def stance_gains(raw: Any, where: str = "stance_gains") -> StanceGains:
    """Stance gains from a preset name or a mapping (YAML ``stance_gains``).

    ``menagerie``, ``{leg_kp: 500, leg_kv: 40}`` and ``{preset: menagerie, arm_kp: 300}`` are
    all accepted; the fields not given keep the preset's (``stiff`` unless named).

    Raises:
        ConfigError: An unknown preset or key, or a gain that is not finite and >= 0 (the
            message names ``where.key``).
    """
    if isinstance(raw, StanceGains):
        return raw
    if isinstance(raw, str):
        raw = {"preset": raw}
    if not isinstance(raw, Mapping):
        raise ConfigError(where, raw, f"a preset ({', '.join(STANCE_GAIN_PRESETS)}) or a mapping")
    unknown = sorted(set(raw) - set(GAIN_KEYS))
    if unknown:
        raise ConfigError(
            f"{where}.{unknown[0]}", raw[unknown[0]], f"one of {', '.join(GAIN_KEYS)}"
        )
    preset = raw.get("preset", "stiff")
    if preset not in STANCE_GAIN_PRESETS:
        raise ConfigError(f"{where}.preset", preset, f"one of {', '.join(STANCE_GAIN_PRESETS)}")
    values = {}
    for key in GAIN_KEYS[1:]:
        if key in raw:
            v = raw[key]
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise ConfigError(f"{where}.{key}", v, "a finite gain >= 0")
            values[key] = float(v)
    try:
        return dataclasses.replace(STANCE_GAIN_PRESETS[preset], **values)
    except ConfigError as e:
        raise ConfigError(f"{where}.{e.field}", e.value, e.expected) from e


class StanceController:
    r"""Hold the standing pose: leg PD with contact-aware feed-forward, arm PD + gravity.

    Per actuator ``k`` (Pinocchio joint ``6 + k``):

    .. math::
        \tau_k = k_p (q^\star_k - q_k) - k_v \dot q_k + \tau^{ff}_k

    (the :math:`k_v` term realised as MuJoCo joint damping, see the module docstring)

    with, for the legs, :math:`\tau^{ff} = g(q^\star) - \sum_i J_i(q^\star)^T f_i` (the torques
    that hold the standing pose with the weight shared among the feet as vertical forces
    :math:`f_i`, the minimum-norm sharing) and, for the arm and other joints, the live gravity
    and Coriolis torques of MuJoCo (``qfrc_bias``) plus an optional offset (e.g.
    :math:`J^T F` for an end-effector force the arm is to exert).
    """

    def __init__(
        self,
        scene: Scene,
        q_stand: np.ndarray | None = None,
        gains: StanceGains | None = None,
        hold_arm: bool = True,
    ) -> None:
        """Precompute the references and the leg feed-forward; set the joints' damping.

        Side effect: ``scene.model.dof_damping`` of every joint held becomes the description's
        damping plus ``kv`` (:meth:`release` restores it).

        Args:
            scene: The scene to control.
            q_stand: Standing configuration (Pinocchio ordering); the current state of
                ``scene.data`` when None (e.g. right after :func:`~steadyarm.sim.settle`).
            gains: PD gains; :class:`StanceGains` defaults when None.
            hold_arm: Hold the arm joints too; when False the arm gets no torque and keeps
                its damping (another controller drives it). The other non-leg joints (a
                gripper) are held either way.
        """
        self.scene = scene
        self.gains = gains or StanceGains()
        jm = scene.joints
        if q_stand is None:
            q_stand = jm.to_pin_q(scene.data.qpos)
        q_stand = scene.robot.check_configuration(q_stand, "q_stand").copy()
        self.q_stand = q_stand
        n = scene.n_actuators
        kp = np.full(n, self.gains.arm_kp)
        kv = np.full(n, self.gains.arm_kv)
        kp[scene.leg_joint_idx] = self.gains.leg_kp
        kv[scene.leg_joint_idx] = self.gains.leg_kv
        held = np.ones(n, dtype=bool)
        if not hold_arm:
            held[scene.arm_joint_idx] = False
        kp[~held] = 0.0
        kv[~held] = 0.0
        self.kp, self.kv = kp, kv
        self.hold_arm = hold_arm
        self._held = held
        dofs = jm.mj_dof_idx
        self._damping0 = scene.model.dof_damping[dofs].copy()
        scene.model.dof_damping[dofs] = self._damping0 + kv
        self.q_ref = q_stand[jm.pin_q_idx].copy()
        self.leg_feedforward = stance_feedforward(scene, q_stand)
        self._leg = np.zeros(n, dtype=bool)
        self._leg[scene.leg_joint_idx] = True
        self._arm_offset_idx = np.asarray(scene.arm_joint_idx)
        for a in (self.kp, self.kv, self.q_ref, self.leg_feedforward, self.q_stand):
            a.setflags(write=False)

    def torques(self, arm_torque_offset: np.ndarray | None = None) -> np.ndarray:
        """Actuator torques for the current state of ``scene.data``.

        Args:
            arm_torque_offset: Added to the arm joints, ``robot.arm_joints`` order, shape
                (n_arm,) [N m]; None for none.

        Returns:
            Torques in actuator order (Pinocchio joint order), shape (n_actuators,) [N m].
        """
        d, jm = self.scene.data, self.scene.joints
        q = d.qpos[jm.mj_qpos_idx]
        tau = self.kp * (self.q_ref - q)  # damping: model.dof_damping (implicit)
        tau += np.where(self._leg, self.leg_feedforward, d.qfrc_bias[jm.mj_dof_idx])
        tau[~self._held] = 0.0
        if arm_torque_offset is not None:
            tau[self._arm_offset_idx] += arm_torque_offset
        return tau

    def apply(self, arm_torque_offset: np.ndarray | None = None) -> np.ndarray:
        """Write :meth:`torques` to ``scene.data.ctrl`` and return them [N m]."""
        tau = self.torques(arm_torque_offset)
        self.scene.data.ctrl[:] = tau
        return tau

    def release(self) -> None:
        """Restore the joint damping the controller added to ``scene.model``."""
        self.scene.model.dof_damping[self.scene.joints.mj_dof_idx] = self._damping0


def stance_feedforward(scene: Scene, q: np.ndarray) -> np.ndarray:
    """Leg joint torques that hold ``q`` in static contact, the weight shared by the feet.

    The vertical foot forces are the minimum-norm solution of the three static equations that
    vertical forces can meet (total weight, moments about x and y at the centre of gravity).

    Args:
        scene: The scene (for the robot and its joint order).
        q: Configuration (Pinocchio ordering).

    Returns:
        Torques in actuator order, shape (n_actuators,) [N m]; non-leg entries are g(q).
    """
    robot = scene.robot
    model, data = robot.model, robot.data
    state = robot.evaluate(q)
    weight = robot.mass * 9.81
    p = state.foot_points - state.com  # (n_feet, 3) [m]
    A = np.vstack([np.ones(len(p)), p[:, 1], -p[:, 0]])  # fz sum, x moment, y moment
    fz = np.linalg.pinv(A) @ np.array([weight, 0.0, 0.0])
    g = pin.computeGeneralizedGravity(model, data, q).copy()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    J = robot.foot_point_jacobians(data, state.foot_points)
    tau = g - J[:, 2, :].T @ fz  # the floor pushes each foot up by its f
    return tau[scene.joints.pin_v_idx]
