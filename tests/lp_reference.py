"""Independent second formulation: an LP with the foot contact forces as variables."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

from steadyarm.robot.robot import GRAVITY, Robot, RobotState


def contact_groups(robot: Robot, state: RobotState) -> list[np.ndarray]:
    """Each foot's contact points, (m, 3) [m]: the point, or a sole's four corners.

    Built here from the foot frames' placements (not from the model's contact surfaces).
    """
    groups = []
    for i, foot in enumerate(robot.feet):
        p = state.foot_points[i]
        if foot.sole is None:
            groups.append(p[None, :])
            continue
        assert state.foot_rotations is not None
        R = state.foot_rotations[i]
        length, width = foot.sole
        corners = [(sx * length / 2, sy * width / 2) for sx in (-1, 1) for sy in (-1, 1)]
        groups.append(np.array([p + x * R[:, 0] + y * R[:, 1] for x, y in corners]))
    return groups


def pyramid_faces(friction: float, sides: int) -> np.ndarray:
    """Face normals of the inscribed pyramid, rows n with n . f <= 0 for f inside, (sides, 3)."""
    # face between edges j and j+1: outward normal (cos(mid), sin(mid), -mu cos(pi/k))
    mid = 2.0 * np.pi * (np.arange(sides) + 0.5) / sides
    apothem = friction * np.cos(np.pi / sides)
    return np.stack([np.cos(mid), np.sin(mid), -apothem * np.ones(sides)], axis=1)


def wrench_feasible(
    state: RobotState,
    ee_wrench: np.ndarray,
    *,
    friction: float,
    min_normal_force: float,
    sides: int = 8,
    reserved_preload: bool = False,
    groups: list[np.ndarray] | None = None,
) -> bool:
    """Can foot forces balance gravity and the end-effector wrench ``ee_wrench`` (on the world)?

    With ``reserved_preload`` each foot force is ``f_min z + u`` with ``u`` in the pyramid;
    otherwise the foot force is in the pyramid with normal component >= f_min. ``groups``
    (:func:`contact_groups`): each foot's points, whose normal forces together keep f_min (a
    sole's corners); None: each foot point alone.
    """
    if groups is None:
        groups = [p[None, :] for p in state.foot_points]
    feet = np.vstack(groups)
    owner = np.concatenate([np.full(len(g), k) for k, g in enumerate(groups)])
    n = len(feet)
    faces = pyramid_faces(friction, sides)
    # variables: f (3n). Balance: sum f + m g - f_e = 0; sum p x f + c x m g - p_e x f_e - n_e = 0
    Aeq = np.zeros((6, 3 * n))
    for i, p in enumerate(feet):
        Aeq[:3, 3 * i : 3 * i + 3] = np.eye(3)
        Aeq[3:, 3 * i : 3 * i + 3] = np.array(
            [[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]]
        )
    mg = state.mass * GRAVITY
    f_e, n_e = ee_wrench[:3], ee_wrench[3:]
    beq = np.concatenate([f_e - mg, np.cross(state.ee_point, f_e) + n_e - np.cross(state.com, mg)])
    if reserved_preload:
        assert len(groups) == n, "the reserved preload is per point here"
    Aub = np.zeros((n * sides + len(groups), 3 * n))
    bub = np.zeros(n * sides + len(groups))
    for i in range(n):
        rows = slice(i * sides, (i + 1) * sides)
        Aub[rows, 3 * i : 3 * i + 3] = faces
        if reserved_preload:
            # u = f - f_min z in the pyramid: faces . f <= faces . (f_min z)
            bub[rows] = faces[:, 2] * min_normal_force
        Aub[n * sides + owner[i], 3 * i + 2] = -1.0  # the foot's normal forces >= f_min
    bub[n * sides :] = -min_normal_force
    res = linprog(
        np.zeros(3 * n),
        A_ub=Aub,
        b_ub=bub,
        A_eq=Aeq,
        b_eq=beq,
        bounds=(None, None),
        method="highs",
    )
    return bool(res.status == 0)


def max_force_along(
    state: RobotState,
    direction: np.ndarray,
    *,
    friction: float,
    min_normal_force: float,
    sides: int = 8,
    reserved_preload: bool = False,
    groups: list[np.ndarray] | None = None,
) -> float:
    """Largest pure force along ``direction`` at the end effector that the feet can balance [N].

    Bisection on the LP's feasibility (independent of the model's facets).
    """

    def feasible(scale: float) -> bool:
        return wrench_feasible(
            state,
            np.concatenate([scale * direction, np.zeros(3)]),
            friction=friction,
            min_normal_force=min_normal_force,
            sides=sides,
            reserved_preload=reserved_preload,
            groups=groups,
        )

    lo, hi = 0.0, 1.0
    while feasible(hi):
        hi *= 2.0
        if hi > 1e6:
            return float("inf")
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if feasible(mid) else (lo, mid)
    return lo
