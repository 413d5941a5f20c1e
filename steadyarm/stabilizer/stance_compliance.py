r"""Stance compliance: how far the base moves, and how the feet share a load, on springy legs.

Claim 2's stability metric is "a threshold amount of movement of the base". The base stands on
its legs as on springs in parallel: each leg joint :math:`j` holds its pose with a stiffness
:math:`k_j` [N m/rad] (its position gain), the feet stay where they are on the ground. At the
current pose, with :math:`J_c` the Jacobian of the feet's contact points with respect to the leg
joints (world axes, shape (3 n_feet, n_legjoints)) and :math:`K_q = \mathrm{diag}(k_j)`:

.. math::
    C_c = J_c K_q^{-1} J_c^\top, \qquad K_c = C_c^{-1}, \qquad
    K = \Phi K_c \Phi^\top - K_g

- :math:`K_c` (3 n_feet square) is the feet's Cartesian stiffness, block diagonal when no two feet
  share a leg joint: per foot :math:`K_i = (J_i K_q^{-1} J_i^\top)^{-1}` (for a redundant leg,
  more joints than 3, this is the stiffness the springs settle to at least energy);
- :math:`\Phi = [\Phi_1 \dots \Phi_n]`, :math:`\Phi_i = [I; [r_i]_\times]`, maps foot forces at
  :math:`r_i` (relative to the stance reference :math:`o`) to a wrench about :math:`o`;
- :math:`K_g` is gravity's share: moving the base by :math:`\delta p` and tilting it by
  :math:`\delta\theta` about :math:`o` carries the centre of gravity with it and adds the moment
  :math:`-[m g]_\times \delta p + [m g]_\times [c - o]_\times \delta\theta` (the tilt term is
  about :math:`m g h` per radian for a centre of gravity :math:`h` above the feet, about 10 % of a
  soft Spot stance's tilt stiffness; the translation term shifts the weight towards the feet the
  base moves over, and without it the stance's load sharing on kp 500 legs was 10-15 N off per
  foot near the limit, against MuJoCo).

An external wrench :math:`w` on the robot about :math:`o` then moves the base by the twist
:math:`\delta x = K^{-1} w` (translation of the point :math:`o` [m], rotation [rad], world axes)
and changes the ground's force on foot :math:`i` by
:math:`\delta f_i = -K_i \Phi_i^\top \delta x` (the legs push back).

The leg masses, the legs' geometric stiffness under their preload and the ground's own
compliance are left out. Legs are the joints on the chain from the base to each foot frame.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pinocchio as pin

from steadyarm.errors import ConfigError, InfeasibleBaseError
from steadyarm.robot.robot import Robot
from steadyarm.spatial import GRAVITY, skew

SINGULAR_RCOND = 1e-9
"""A leg whose compliance has a singular value below this share of its largest is singular."""


def actuator_stiffness(
    robot: Robot, joints: tuple[str, ...], where: str = "leg_joint_stiffness"
) -> dict[str, float]:
    """The position gain kp of the actuator of each of ``joints`` in the robot's MJCF [N m/rad].

    Read from the compiled MuJoCo model (defaults classes resolved): a position actuator is
    ``gain kp, bias -kp q - kv qdot``, so kp is ``-biasprm[1]``.

    Raises:
        ConfigError: The description is not an MJCF, MuJoCo is not installed, or a joint has no
            position actuator.
    """
    path = robot.description
    if path is None or path.suffix.lower() != ".xml":
        raise ConfigError(where, "actuators", "an MJCF description with position actuators")
    try:
        import mujoco
    except ImportError as e:
        raise ConfigError(where, "actuators", "MuJoCo installed (steadyarm[sim])") from e
    m = mujoco.MjModel.from_xml_path(str(path))
    kp: dict[str, float] = {}
    for a in range(m.nu):
        if m.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT:
            continue
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, int(m.actuator_trnid[a, 0]))
        gain, bias = float(m.actuator_gainprm[a, 0]), float(m.actuator_biasprm[a, 1])
        if name in joints and gain > 0 and bias == -gain:  # a position servo
            kp[name] = gain
    missing = [j for j in joints if j not in kp]
    if missing:
        raise ConfigError(where, "actuators", f"a position actuator on every leg joint {missing}")
    return kp


@dataclass(frozen=True)
class LegJointStiffness:
    """The stiffness of every leg joint, resolved against a robot.

    Attributes:
        joints: Leg joint names, in the model's order [-].
        v_idx: Their velocity indices in the model, shape (n,) [-].
        stiffness: Their stiffness, shape (n,) [N m/rad] (or [N/m] for a prismatic joint).
    """

    joints: tuple[str, ...]
    v_idx: np.ndarray
    stiffness: np.ndarray

    @classmethod
    def resolve(
        cls,
        robot: Robot,
        spec: float | Mapping[str, float] | str,
        where: str = "leg_joint_stiffness",
    ) -> LegJointStiffness:
        """Check ``spec`` against the robot's legs.

        Args:
            robot: The robot.
            spec: One stiffness for every leg joint, one per leg joint name [N m/rad], or
                ``"actuators"``: :func:`actuator_stiffness`.
            where: Field name for errors.

        Raises:
            ConfigError: A stiffness is not positive and finite, a name is not a leg joint, a
                leg joint has none, or a leg joint is not 1-DOF.
        """
        names = leg_joints(robot)
        model = robot.model
        if isinstance(spec, str):
            spec = actuator_stiffness(robot, names, where)
        if isinstance(spec, Mapping):
            unknown = sorted(set(spec) - set(names))
            if unknown:
                raise ConfigError(where, unknown, f"leg joint names: {list(names)}")
            missing = [j for j in names if j not in spec]
            if missing:
                raise ConfigError(where, dict(spec), f"a stiffness for every leg joint {missing}")
            values = [spec[j] for j in names]
        else:
            values = [spec] * len(names)
        k = np.empty(len(names))
        for i, (name, v) in enumerate(zip(names, values, strict=True)):
            field = where if not isinstance(spec, Mapping) else f"{where}.{name}"
            if (
                isinstance(v, bool)
                or not isinstance(v, int | float)
                or not np.isfinite(v)
                or v <= 0
            ):
                raise ConfigError(field, v, "a finite stiffness > 0 [N m/rad]")
            k[i] = float(v)
        v_idx = []
        for name in names:
            joint = model.joints[model.getJointId(name)]
            if joint.nv != 1:
                raise ConfigError(where, name, "leg joints of one degree of freedom")
            v_idx.append(joint.idx_v)
        idx = np.array(v_idx, dtype=int)
        for a in (idx, k):
            a.setflags(write=False)
        return cls(joints=names, v_idx=idx, stiffness=k)


def leg_joints(robot: Robot) -> tuple[str, ...]:
    """Joints on the chains from the base to the foot frames, in the model's order."""
    return robot.leg_joints()


@dataclass(frozen=True)
class StanceCompliance:
    r"""The base on its legs as springs in parallel, about the stance reference point.

    Frames: world axes; wrenches ``[force; moment]`` about ``reference`` [N, N m]; twists
    ``[translation of reference; rotation]`` [m, rad].

    Attributes:
        reference: Stance reference point :math:`o` (the feet's centroid on the ground) (3,) [m].
        foot_points: Contact points relative to ``reference``, shape (n_feet, 3) [m].
        foot_stiffness: The feet's Cartesian stiffness :math:`K_c`, shape (3 n, 3 n) [N/m];
            foot i's block :math:`K_i` is rows and columns ``3 i : 3 i + 3``.
        leg_stiffness: :math:`\Phi K_c \Phi^\top`, the legs' stiffness of the base, (6, 6).
        gravity_stiffness: :math:`K_g`, gravity's destabilizing share, (6, 6).
        base_stiffness: :math:`K = \Phi K_c \Phi^\top - K_g`, (6, 6) [N/m, N m/rad].
        source: ``"leg_joint_stiffness"`` (from the joints) or ``"leg_stiffness"`` (given per
            foot).
    """

    reference: np.ndarray
    foot_points: np.ndarray
    foot_stiffness: np.ndarray
    leg_stiffness: np.ndarray
    gravity_stiffness: np.ndarray
    base_stiffness: np.ndarray
    source: str

    @property
    def n_feet(self) -> int:
        """Number of feet [-]."""
        return int(self.foot_points.shape[0])

    @property
    def grasp(self) -> np.ndarray:
        r""":math:`\Phi`, foot forces (3 n,) to the wrench about the reference, shape (6, 3 n)."""
        return grasp_matrix(self.foot_points)

    def foot_block(self, i: int) -> np.ndarray:
        """Foot ``i``'s Cartesian stiffness :math:`K_i`, shape (3, 3) [N/m]."""
        return np.array(self.foot_stiffness[3 * i : 3 * i + 3, 3 * i : 3 * i + 3])

    def slip_stiffness(self, i: int, together: tuple[int, ...] = ()) -> np.ndarray:
        r"""How much force foot ``i`` sheds per metre it slips, the other feet holding [N/m].

        A slip :math:`u` of the ground points of the feet :math:`S` (``i`` and ``together``,
        all by the same :math:`u`) moves the base by :math:`K^{-1} \Phi_S K_S u_S`; foot i's
        force changes by row block i of :math:`(K_S - K_S \Phi_S^\top K^{-1} \Phi_S K_S)`
        summed over :math:`S`, shape (3, 3).
        """
        feet = (i, *together)
        return np.asarray(self._shed(feet)[:3].reshape(3, len(feet), 3).sum(axis=1))

    def set_slip_stiffness(self, feet: tuple[int, ...]) -> np.ndarray:
        r"""What the feet ``feet`` shed together per metre they all slip, summed over them [N/m].

        :meth:`slip_stiffness` of each foot of the set (the others of the set slipping with it),
        added: every row and column block of :math:`K_S - K_S \Phi_S^\top K^{-1} \Phi_S K_S`
        summed, shape (3, 3), in one product for the set.
        """
        p = len(feet)
        return np.asarray(self._shed(feet).reshape(p, 3, p, 3).sum(axis=(0, 2)))

    def _shed(self, feet: tuple[int, ...]) -> np.ndarray:
        r""":math:`K_S - K_S \Phi_S^\top K^{-1} \Phi_S K_S` for the feet ``feet``, (3 p, 3 p)."""
        idx = self._foot_index[list(feet)].ravel()
        K_S = self.foot_stiffness[np.ix_(idx, idx)]
        return np.asarray(K_S - K_S @ self._coupling[np.ix_(idx, idx)] @ K_S)

    @cached_property
    def _foot_index(self) -> np.ndarray:
        """Each foot's three rows of the (3 n) foot vectors, (n, 3) [-]."""
        return np.arange(3 * self.n_feet).reshape(-1, 3)

    @cached_property
    def _coupling(self) -> np.ndarray:
        r""":math:`\Phi^\top K^{-1} \Phi` (3 n, 3 n) [m/N], once for every slip set."""
        Phi = self.grasp
        return np.asarray(Phi.T @ np.linalg.solve(self.base_stiffness, Phi))

    def twist(self, wrench: np.ndarray) -> np.ndarray:
        """Base twist under an external wrench on the robot about the reference.

        Args:
            wrench: ``[f; n]`` about ``reference``, world axes (6,) [N, N m].

        Returns:
            ``[dx, dy, dz, rx, ry, rz]`` [m, rad].
        """
        return np.asarray(np.linalg.solve(self.base_stiffness, wrench))

    def load_share(self) -> np.ndarray:
        r"""Map of an external wrench about the reference to the change of the ground's forces.

        :math:`\delta f = -K_c \Phi^\top K^{-1} w`, shape (3 n, 6) [-, 1/m].
        """
        return -self.foot_stiffness @ self.grasp.T @ np.linalg.inv(self.base_stiffness)

    def foot_force_change(self, wrench: np.ndarray) -> np.ndarray:
        """Change of the ground's force on each foot under an external wrench [N], (n_feet, 3)."""
        return (self.load_share() @ wrench).reshape(self.n_feet, 3)


def grasp_matrix(points: np.ndarray) -> np.ndarray:
    """Foot forces at ``points`` (relative to the reference) to their wrench, shape (6, 3 n)."""
    n = points.shape[0]
    Phi = np.zeros((6, 3 * n))
    for i, r in enumerate(points):
        Phi[:3, 3 * i : 3 * i + 3] = np.eye(3)
        Phi[3:, 3 * i : 3 * i + 3] = skew(r)
    return Phi


def gravity_stiffness(mass: float, com_from_reference: np.ndarray) -> np.ndarray:
    r"""Gravity's share :math:`K_g`: a base twist :math:`\delta x` adds :math:`K_g \delta x`.

    The twist moves the centre of gravity by :math:`\delta p + \delta\theta \times (c - o)`, so
    gravity's moment about :math:`o` changes by :math:`-[m g]_\times \delta p + [m g]_\times
    [c - o]_\times \delta\theta` (its force does not change). The translation term is the one a
    soft stance feels most: Spot's base pushed 2 cm forward on kp 500 legs moves 11 N m of its
    weight's moment onto the front feet.

    Args:
        mass: Whole-robot mass [kg].
        com_from_reference: Centre of gravity minus the reference point (3,) [m].

    Returns:
        (6, 6) [N/m, N m/rad]: zero but the moment rows, :math:`-[m g]_\times` (translation) and
        :math:`[m g]_\times [c - o]_\times` (rotation).
    """
    Kg = np.zeros((6, 6))
    mg = skew(mass * GRAVITY)
    Kg[3:, :3] = -mg  # the base's translation carries the centre of gravity with it
    Kg[3:, 3:] = mg @ skew(com_from_reference)
    return Kg


def compliance_from_joints(
    robot: Robot,
    q: np.ndarray,
    joints: LegJointStiffness,
    reference: np.ndarray,
    mass: float,
    com: np.ndarray,
) -> StanceCompliance:
    """The stance compliance at ``q`` from the leg joints' stiffness and the leg Jacobians.

    Args:
        robot: The robot.
        q: Configuration (Pinocchio ordering).
        joints: The leg joints' stiffness.
        reference: Stance reference point, world (3,) [m].
        mass: Whole-robot mass [kg].
        com: Centre of gravity, world (3,) [m].

    Raises:
        InfeasibleBaseError: A leg is singular at this pose (its joints cannot move its foot in
            some direction, e.g. a straight knee or fewer than three joints), or feet that share
            leg joints leave the stance's compliance singular (``reason="singular_leg"``).
    """
    model = robot.model
    data = model.createData()  # its own: do not disturb the caller's kinematics
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    n = len(robot.feet)
    # the material point at the bottom of each foot: it stays put while the leg flexes
    points = robot.foot_points(data)
    Jc = robot.foot_point_jacobians(data, points)[:, :, joints.v_idx].reshape(3 * n, -1)
    C = (Jc / joints.stiffness) @ Jc.T  # J K_q^-1 J^T, (3 n, 3 n) [m/N]
    for i, foot in enumerate(robot.feet):
        block = C[3 * i : 3 * i + 3, 3 * i : 3 * i + 3]
        s = np.linalg.svd(block, compute_uv=False)
        if s[-1] <= SINGULAR_RCOND * s[0]:
            raise InfeasibleBaseError(
                f"leg of foot {i} ({foot.name!r}) is singular at this pose: its joints cannot "
                "move the foot in every direction (a straight knee, or fewer than 3 joints), so "
                "its stiffness cannot be formed from leg_joint_stiffness; give leg_stiffness "
                "(per foot, [N/m]) instead",
                reason="singular_leg",
                details={"foot": i, "singular_values_m_per_N": s.tolist()},
            )
    s = np.linalg.svd(C, compute_uv=False)
    if s[-1] <= SINGULAR_RCOND * s[0]:
        raise InfeasibleBaseError(
            "the feet share leg joints so that the stance's compliance is singular (e.g. two "
            "contact points on one rigid sole); give leg_stiffness (per foot, [N/m]) instead",
            reason="singular_leg",
            details={"singular_values_m_per_N": s.tolist()},
        )
    Kc = np.linalg.inv(C)
    Kc = 0.5 * (Kc + Kc.T)
    return _assemble(points - reference, reference, Kc, mass, com, "leg_joint_stiffness")


def compliance_from_feet(
    foot_points: np.ndarray,
    reference: np.ndarray,
    stiffness_xyz: np.ndarray,
    mass: float,
    com: np.ndarray,
) -> StanceCompliance:
    """The stance compliance from a diagonal stiffness at every foot (the explicit override).

    Args:
        foot_points: Contact points, world (n, 3) [m].
        reference: Stance reference point, world (3,) [m].
        stiffness_xyz: Stiffness of each leg at its foot along world x, y, z (3,) [N/m].
        mass: Whole-robot mass [kg].
        com: Centre of gravity, world (3,) [m].
    """
    n = foot_points.shape[0]
    Kc = np.kron(np.eye(n), np.diag(stiffness_xyz))
    return _assemble(foot_points - reference, reference, Kc, mass, com, "leg_stiffness")


def _assemble(
    rel: np.ndarray,
    reference: np.ndarray,
    Kc: np.ndarray,
    mass: float,
    com: np.ndarray,
    source: str,
) -> StanceCompliance:
    Phi = grasp_matrix(rel)
    K_legs = Phi @ Kc @ Phi.T
    K_legs = 0.5 * (K_legs + K_legs.T)
    Kg = gravity_stiffness(mass, com - reference)
    K = K_legs - Kg
    if np.min(np.linalg.eigvals(0.5 * (K + K.T)).real) <= 0.0:
        raise InfeasibleBaseError(
            "the legs are too soft to hold the base up against gravity's tilt (legs' tilt "
            "stiffness below m g h)",
            reason="stance_too_soft",
            details={"leg_stiffness": K_legs.tolist(), "gravity_stiffness": Kg.tolist()},
        )
    arrays = (np.array(reference, dtype=float), np.array(rel, dtype=float), Kc, K_legs, Kg, K)
    for a in arrays:
        a.setflags(write=False)
    return StanceCompliance(*arrays, source=source)
