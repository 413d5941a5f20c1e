r"""Arm evaluator [0039]-[0040]: the allowable base wrench set moved to the end effector.

The end effector exerts :math:`F = [f_e; n_e]` on the world at the point :math:`p_e` (world axes);
the world pushes the robot back with :math:`-F`. About the foot centroid :math:`o` that external
wrench is :math:`-S(p_e - o) F` (the adjoint of the translation), so the allowable end-effector
wrench set is

.. math:: \{F : H S(p_e - o) F \le h\}.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from steadyarm.robot.robot import RobotState
from steadyarm.spatial import shift_matrix
from steadyarm.stabilizer.base_evaluator import AllowableBaseWrenchSet


@dataclass(frozen=True)
class AllowableArmForceSet:
    r"""Wrenches the end effector may exert on the world: :math:`\{F : A F \le b\}`.

    Attributes:
        A: Rows, shape (m, 6), acting on ``[force; moment]`` at the end-effector point, world axes.
        b: Offsets, shape (m,) [N].
        point: The end-effector point, shape (3,) [m].
    """

    A: np.ndarray
    b: np.ndarray
    point: np.ndarray

    def margin(self, wrench: np.ndarray) -> float:
        """Largest row violation (<= 0 allowable) [N]."""
        return float(np.max(self.A @ wrench - self.b))

    def contains(self, wrench: np.ndarray, tol: float = 1e-9) -> bool:
        """True when the end-effector wrench is allowable for the base."""
        return self.margin(wrench) <= tol


def evaluate_arm(
    base: AllowableBaseWrenchSet, state: RobotState, point: np.ndarray | None = None
) -> AllowableArmForceSet:
    """Allowable wrench set at the end effector, or at another point of the arm [0040].

    Args:
        base: The allowable base wrench set.
        state: The robot state it was built from.
        point: Where the wrench is applied [m, world]; the end-effector point by default.
    """
    p = state.ee_point if point is None else np.asarray(point, dtype=float)
    A = base.rows @ shift_matrix(p - base.reference)
    A.setflags(write=False)
    return AllowableArmForceSet(A=A, b=base.offset, point=p)
