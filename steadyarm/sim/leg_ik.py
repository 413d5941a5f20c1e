"""Leg inverse kinematics: move some feet to new places, the base and the other feet fixed.

A few damped Newton steps on the joints of each moved foot's leg (the chain from the base to the
foot frame; the legs are independent chains, so the other feet do not move). A point or sphere
foot gets a 3-D target (its contact point); a sole a 6-D one (its centre point and its
orientation at the start: a level sole stays level). Used for a standing pose with some feet on
a step (:mod:`steadyarm.sim.terrain`), for a swing foot's trajectory and for a biped's weight
shift (the base moved, every foot kept: :func:`shift_base`; :mod:`steadyarm.sim.gait`).

Frames: world axes; displacements [m].
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pinocchio as pin

from steadyarm.errors import ConfigError
from steadyarm.robot import Robot

IK_TOLERANCE = 1e-6
"""Largest position [m] and orientation [rad] error of a solved foot."""
IK_ITERATIONS = 30
"""Newton steps at most per solve."""
IK_DAMPING = 1e-6
"""Damping of the least-squares steps [-] (Levenberg-Marquardt, squared singular units)."""


def leg_velocity_indices(robot: Robot, foot: int) -> np.ndarray:
    """Velocity indices of the joints on the chain from the base to foot ``foot`` [-]."""
    model = robot.model
    jid = model.frames[robot.feet[foot].frame_id].parentJoint
    idx: list[int] = []
    while jid > 1:  # joint 1 is the free-flyer
        j = model.joints[jid]
        idx.extend(range(j.idx_v, j.idx_v + j.nv))
        jid = model.parents[jid]
    return np.array(sorted(idx), dtype=int)


def _foot_point(robot: Robot, data: pin.Data, foot: int) -> np.ndarray:
    """The foot's target point: the contact point (sphere's lowest point; a sole's centre)."""
    f = robot.feet[foot]
    p = data.oMf[f.frame_id].act(f.offset)
    p[2] -= f.radius
    return np.asarray(p)


def move_feet(
    robot: Robot,
    q: np.ndarray,
    moves: Mapping[int, np.ndarray],
    *,
    q_guess: np.ndarray | None = None,
    turns: Mapping[int, np.ndarray] | None = None,
) -> np.ndarray:
    """``q`` with each foot ``i`` of ``moves`` displaced by ``moves[i]`` (world, [m]).

    Args:
        robot: The robot.
        q: Start configuration (Pinocchio order); base and other legs are kept.
        moves: Foot index -> displacement of its contact point, world axes [m], (3,).
        q_guess: Start the Newton steps here (e.g. the previous sample of a trajectory);
            ``q`` when None. Targets are always relative to ``q``.
        turns: Foot index -> a rotation (world axes, (3, 3)) applied to a sole's orientation at
            ``q`` (about its centre point); a sole not in it keeps its orientation.

    Returns:
        The configuration with the feet moved (only the moved legs' joints differ).

    Raises:
        ConfigError: A foot cannot reach its target within :data:`IK_TOLERANCE` (out of
            reach or against a singularity; the message gives the residual), or only with a
            joint outside its range (the message names it).
    """
    q = robot.check_configuration(q)
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    targets = {}
    for i, d in moves.items():
        f = robot.feet[i]
        turn = np.eye(3) if turns is None or i not in turns else np.asarray(turns[i])
        targets[i] = (
            _foot_point(robot, data, i) + np.asarray(d, dtype=float),
            turn @ data.oMf[f.frame_id].rotation,
        )
    out = (q if q_guess is None else robot.check_configuration(q_guess)).copy()
    out[:7] = q[:7]
    for i, (p_t, R_t) in targets.items():
        out = _solve_foot(robot, data, out, i, p_t, R_t)
        _check_limits(robot, out, i)
    return out


def _check_limits(robot: Robot, q: np.ndarray, foot: int) -> None:
    """Refuse a solution outside a joint's position range (the solve itself ignores them)."""
    model = robot.model
    jid = model.frames[robot.feet[foot].frame_id].parentJoint
    while jid > 1:
        j = model.joints[jid]
        k = j.idx_q
        lo, hi = model.lowerPositionLimit[k], model.upperPositionLimit[k]
        if j.nq == 1 and not lo <= q[k] <= hi:
            raise ConfigError(
                f"feet[{foot}]",
                f"{model.names[jid]} = {q[k]:.4f} rad",
                f"a place its leg reaches within the joint's range [{lo:.4f}, {hi:.4f}] rad",
            )
        jid = model.parents[jid]


def _solve_foot(
    robot: Robot, data: pin.Data, q: np.ndarray, i: int, p_t: np.ndarray, R_t: np.ndarray
) -> np.ndarray:
    """Damped Newton steps on foot ``i``'s leg joints to put it at ``p_t`` (and ``R_t``)."""
    model = robot.model
    foot = robot.feet[i]
    cols = leg_velocity_indices(robot, i)
    six = foot.sole is not None
    err = np.inf
    for _ in range(IK_ITERATIONS):
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        p = _foot_point(robot, data, i)
        e = p_t - p
        if six:
            e = np.concatenate([e, pin.log3(R_t @ data.oMf[foot.frame_id].rotation.T)])
        err = float(np.max(np.abs(e)))
        if err <= IK_TOLERANCE:
            return q
        J6 = pin.getFrameJacobian(model, data, foot.frame_id, pin.LOCAL_WORLD_ALIGNED)[:, cols]
        r = p - data.oMf[foot.frame_id].translation
        J = J6[:3] - np.cross(r, J6[3:].T).T
        if six:
            J = np.vstack([J, J6[3:]])
        dq = J.T @ np.linalg.solve(J @ J.T + IK_DAMPING * np.eye(len(e)), e)
        v = np.zeros(model.nv)
        v[cols] = dq
        q = pin.integrate(model, q, v)
    pin.framesForwardKinematics(model, data, q)
    p = _foot_point(robot, data, i)
    err = float(np.max(np.abs(p_t - p)))
    if six:
        err = max(err, float(np.max(np.abs(pin.log3(R_t @ data.oMf[foot.frame_id].rotation.T)))))
    if err > IK_TOLERANCE:
        raise ConfigError(
            f"feet[{i}]",
            np.round(p_t, 4).tolist(),
            f"a place its leg reaches (residual {err:.2e} after {IK_ITERATIONS} steps)",
        )
    return q


def shift_base(robot: Robot, q: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """``q`` with the base moved by ``shift`` (world, [m]) and every foot where it was.

    A biped's weight shift: the legs' joints change so that the feet (and soles' orientations)
    stay; the base keeps its orientation.

    Raises:
        ConfigError: A foot cannot stay in place (out of reach, or a joint out of range).
    """
    d = np.asarray(shift, dtype=float)
    moved = robot.check_configuration(q).copy()
    moved[:3] += d
    return move_feet(robot, moved, {i: -d for i in range(len(robot.feet))}, q_guess=moved)
