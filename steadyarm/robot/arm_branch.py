"""The arm's branch of a robot: the joints that carry the arm and the bodies the arm carries.

The arm rows of the joint-space inertia :math:`M(q)` and of :math:`n(q, \\dot q) = C \\dot q + g`
involve only the arm joints' subtrees (the bodies each arm joint moves) and the joints on the
chain from the world to the arm: the entry of :math:`M` for two joints on different branches of
the tree is 0, and an arm joint's torque is the wrench of its subtree projected on its axis,
the subtree moving with the chain. The legs (and a humanoid's other arm) never enter. So the
observer computes these rows on a model of the branch alone (the other joints and their
bodies dropped), which on a quadruped with a 6-joint arm is half the joints and half the time
of the whole model's, with the same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin


@dataclass(frozen=True)
class ArmBranch:
    """A model of the arm's branch and where its coordinates sit in the robot's.

    Attributes:
        model: The branch: the free-flyer, the joints between it and the arm, the arm joints
            and every joint they carry (a gripper's), with their bodies; the other joints and
            their bodies dropped.
        q_index: The robot's configuration entries the branch's configuration takes, (nq_b,).
        v_index: The robot's velocity entries the branch's velocity takes, (nv_b,).
        arm_v: The arm joints' velocity indices in the branch (contiguous, as in the robot).
    """

    model: pin.Model
    q_index: np.ndarray
    v_index: np.ndarray
    arm_v: slice


def arm_branch(model: pin.Model, arm_joints: tuple[str, ...]) -> ArmBranch | None:
    """The arm's branch of ``model``, or None when it is the whole model (nothing to drop).

    Args:
        model: The robot's model (free-flyer first).
        arm_joints: The arm's joint names, 1-DOF joints of ``model`` whose velocity indices
            are contiguous.
    """
    ids = [model.getJointId(name) for name in arm_joints]
    keep = set()
    for j in ids:  # the chain from the world to each arm joint
        while j > 0:
            keep.add(j)
            j = model.parents[j]
    for j in range(1, model.njoints):  # and every joint an arm joint carries
        k = j
        while k > 0 and k not in ids:
            k = model.parents[k]
        if k > 0:
            keep.add(j)
    if len(keep) == model.njoints - 1:
        return None
    # the kept joints are closed under their parents: rebuilt in order with their own
    # placements and inertias; the dropped subtrees go with their bodies (they enter no arm row)
    branch = pin.Model()
    branch.gravity = model.gravity
    new_id = {0: 0}
    q_index: list[int] = []
    v_index: list[int] = []
    for j in sorted(keep):
        jm = model.joints[j]
        parent, placement = new_id[model.parents[j]], model.jointPlacements[j]
        jid = branch.addJoint(parent, jm, placement, model.names[j])
        branch.appendBodyToJoint(jid, model.inertias[j], pin.SE3.Identity())
        new_id[j] = jid
        q_index.extend(range(jm.idx_q, jm.idx_q + jm.nq))
        v_index.extend(range(jm.idx_v, jm.idx_v + jm.nv))
    branch.armature = np.asarray(model.armature)[v_index]
    arm = [branch.joints[branch.getJointId(name)].idx_v for name in arm_joints]
    if arm != list(range(arm[0], arm[0] + len(arm))):
        return None  # the arm's rows not one block: the kernels take them only so
    return ArmBranch(
        model=branch,
        q_index=np.array(q_index, dtype=int),
        v_index=np.array(v_index, dtype=int),
        arm_v=slice(arm[0], arm[0] + len(arm)),
    )
